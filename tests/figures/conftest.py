"""Fixtures of the figure tests: the synthetic campaign of :mod:`synthetic`."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pandas as pd
import pytest
from synthetic import LS, MUS, RHOS, FakeCampaign


@pytest.fixture(scope="session")
def campaign() -> FakeCampaign:
    conds = [(l, r, 0.0) for l in LS for r in RHOS]
    conds += [(l, r, mu) for mu in MUS for l in LS for r in RHOS]
    return FakeCampaign(conds)


@pytest.fixture(scope="session")
def summary(campaign) -> pd.DataFrame:
    table = campaign.summary()
    return table[table["mu"] == 0.0].reset_index(drop=True)


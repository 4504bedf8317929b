"""Fixtures of the sweep tests."""

import pytest
from sweep_helpers import TINY

from rodfall.sweep import parse_spec


@pytest.fixture
def tiny_spec():
    return parse_spec({"sweep": dict(TINY)})

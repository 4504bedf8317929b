"""Opening a campaign: a directory or an export, read the same way."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .campaign import Campaign
from .export_read import ExportedCampaign

__all__ = ["load_campaign"]


def load_campaign(out: str | Path) -> Any:
    """Open a campaign: a directory (:class:`~.campaign.Campaign`) or an export file
    written by ``rodfall sweep export`` (:class:`~.export_read.ExportedCampaign`, read the
    same way). Several parts of one grid are combined by exporting them together
    (``rodfall sweep export DIR1 DIR2 ... OUT.h5``)."""
    path = Path(out)
    if path.is_file():
        return ExportedCampaign(path)
    return Campaign(path)

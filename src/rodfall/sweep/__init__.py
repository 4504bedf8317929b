"""Campaigns: a grid of conditions x realizations, run anywhere, resumable.

- :mod:`.spec`: the campaign file (TOML) and its validation; :mod:`.presets`: built-in
  campaigns (``paper``, ``fig2``, ``friction``, ``demo``);
- :mod:`.seeding`, :mod:`.plan`: per-run seeds and state-point hashes (file names);
- :mod:`.storage`: the campaign directory (atomic run files, manifest, failures);
- :mod:`.select`: part of a campaign (``--where``, ``--shard``), with its own run ids;
- :mod:`.execute`: :func:`run_campaign`, which joins :mod:`.session` (the core: plan,
  done / stale / failed, manifest, report; no processes), :mod:`.batching` (one run per
  unit, or batches in lanes), :mod:`.executors` (this process, a local process pool, a
  Dask cluster; one protocol) and :mod:`.control` (the time limit and the signals);
  :mod:`.worker` is what a worker does with a unit;
- :mod:`.campaign`, :mod:`.load`: reading a campaign back (records, trajectories,
  summary table);
- :mod:`.estimate`: rough CPU-time and disk estimates;
- :mod:`.export`: one compact file of a campaign (or its parts); :mod:`.rest`: the
  conditions a part left undone, as a campaign file.
"""

from . import presets
from .campaign import SUMMARY_COLUMNS, Campaign, write_summary
from .estimate import CampaignEstimate, estimate
from .execute import (
    CampaignInterrupted,
    CampaignMismatchError,
    CampaignReport,
    StaleRunsError,
    default_workers,
    run_campaign,
)
from .load import load_campaign
from .plan import RunTask, plan_tasks, run_id, state_point
from .seeding import run_seed
from .spec import CampaignSpec, Condition, RunPoint, SpecError, load_spec, parse_spec
from .storage import CampaignBusyError
from .worker import RunOutcome, execute_task

PRESETS = presets.NAMES

__all__ = [
    "PRESETS",
    "SUMMARY_COLUMNS",
    "Campaign",
    "CampaignBusyError",
    "CampaignEstimate",
    "CampaignInterrupted",
    "CampaignMismatchError",
    "CampaignReport",
    "CampaignSpec",
    "Condition",
    "RunOutcome",
    "RunPoint",
    "RunTask",
    "SpecError",
    "StaleRunsError",
    "default_workers",
    "estimate",
    "execute_task",
    "load_campaign",
    "load_spec",
    "parse_spec",
    "plan_tasks",
    "presets",
    "run_campaign",
    "run_id",
    "run_seed",
    "state_point",
    "write_summary",
]

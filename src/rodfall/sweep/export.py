"""One compact, self-describing HDF5 file for a campaign's results (``rodfall sweep export``).

An export holds what the figures and the summary rest on, a few MB where the run files
take a GB: the provenance of every part (spec, spec hash, rodfall and algorithm
versions, counts, failures), the planned runs, the summary table, every finished run's
record, and the stored trajectories the figures draw (Fig. 2's conditions, Fig. 1's
pick; ``trajectories=N`` adds the first ``N`` of every condition). :func:`load_campaign`
reads it as it reads a directory, so ``rodfall figure N OUT.h5`` draws the same figure.

Several parts of one grid (``campaigns/paper-exact-*.toml``, split by rod length) are
combined by exporting them together: ``rodfall sweep export DIR1 DIR2 ... OUT.h5``; a
source may itself be an export, so parts exported on different machines combine the
same way. Parts that plan the same condition with different runs are refused.

Records: scalars and ``lags, C`` are kept exactly. ``vbar_y`` and ``t_coarse`` are kept
exactly for the conditions whose trajectories are kept (those Fig. 2 draws) and, with
``full_records=True``, for all; otherwise they are thinned to :data:`THIN_POINTS`
log-spaced points of the coarse grid (the first and last included), and such records
carry ``vbar_y_thinned = True``. The summary table is computed from the full records.

Layout::

    /                      attrs format, format_version, rodfall_version, created,
                           manifest (JSON: name, spec_hash, counts, algorithm_versions,
                           parts [{name, spec, spec_hash, rodfall_version, counts, cut,
                           failures, kept_stale, source}], trajectories, records)
    /runs/<column>         every planned run: run_id, part, l, rho_l2, mu, realization,
                           seed, done, method, algorithm_version, rodfall_version, axes
                           (JSON of the other axes' values, ``{}`` without other axes),
                           and each finished run's cost: wall_seconds, cpu_seconds,
                           steps_integrated (NaN / -1 where unknown)
    /records/run           row in /runs of each record (finished runs)
    /records/<key>         scalar record fields, one value per record
    /records/<key>/values, /offsets   array fields, concatenated (offsets: n + 1)
    /summary/<column>      the summary table (SUMMARY_COLUMNS)
    /trajectories/<run_id> a stored trajectory (Trajectory.to_group)
    /checkpoints/run_id, /checkpoints/data/values, /offsets
                           (format 2) each finished run's end: its checkpoint, final
                           state, parameters, seed, stats and own sample_dt, as bytes
                           (rodfall.checkpoint.end_bytes, concatenated), from which
                           rodfall.resume(EXPORT, T, run_id=...) continues it

Format 1 exports (before the run ends) load as before; their runs cannot be continued.

The reader is :mod:`.export_read` (:class:`ExportedCampaign`), the writer
:mod:`.export_write` (:func:`export_campaign`); this module gathers both.
"""

from __future__ import annotations

from .export_read import EXPORT_FORMAT, EXPORT_VERSION, THIN_POINTS, ExportedCampaign, thin_indices
from .export_write import ExportReport, export_campaign

__all__ = ["EXPORT_FORMAT", "EXPORT_VERSION", "THIN_POINTS", "ExportReport", "ExportedCampaign",
           "export_campaign", "thin_indices"]

"""Two campaigns' mean descent speeds at common times, for one condition.

The plateau speed's 70% rule reads each ensemble at the latest time its own survivors are
at least 70% of it, so two ensembles of one condition may be read at different times;
where the speed still grows with time, their plateau speeds then differ though the
dynamics agree. This compares ``-<vbar_y(t)>`` over the runs not trapped by ``t`` (from
each record's stored, possibly thinned, ``vbar_y``: its displacement interpolated) at the
times given; ``compare_campaigns.py``'s ``plateau_common`` does this at the earlier of the
two plateau times for every condition.

Run: ``.venv/bin/python benchmarks/speed_at_common_times.py A B --l 1000 --rho-l2 158.113883008
--mu 0.3 --times 403 1094 1643`` (``A``, ``B``: campaign directories or exports).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from rodfall.analysis.agreement import untrapped_speed_at
from rodfall.sweep import load_campaign


def speed_at(records: list[dict], t: float) -> tuple[float, float, int]:
    """Mean of ``-vbar_y(t)`` over the runs untrapped at ``t``, its standard error, count
    (:func:`rodfall.analysis.agreement.untrapped_speed_at` per run)."""
    v = np.array([untrapped_speed_at(r, t) for r in records])
    v = v[np.isfinite(v)]
    if v.size < 2:
        return math.nan, math.nan, int(v.size)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--l", type=float, required=True)
    ap.add_argument("--rho-l2", type=float, required=True)
    ap.add_argument("--mu", type=float, default=0.0)
    ap.add_argument("--times", type=float, nargs="+", required=True)
    ap.add_argument("--names", nargs=2, default=("exact", "fast"))
    args = ap.parse_args()
    recs = []
    for path in (args.a, args.b):
        camp = load_campaign(path)
        (c,) = [c for c in camp.conditions() if c.l == args.l and c.mu == args.mu
                and math.isclose(c.rho_l2, args.rho_l2, rel_tol=1e-9)]
        recs.append(camp.records(c))
    for t in args.times:
        (ma, sa, na), (mb, sb, nb) = speed_at(recs[0], t), speed_at(recs[1], t)
        print(f"t = {t:g}: {args.names[0]} {ma:.2f} +- {sa:.2f} ({na} runs), {args.names[1]} "
              f"{mb:.2f} +- {sb:.2f} ({nb}), z = {(mb - ma) / math.hypot(sa, sb):+.2f}")


if __name__ == "__main__":
    main()

"""Where the kernels spend their time, by numba function, with Linux ``perf``.

``perf`` sees JIT-compiled code as anonymous addresses; this script compiles the kernels
afresh (a private numba cache: functions loaded from a cache have no symbol table),
writes ``/tmp/perf-<pid>.map`` naming every compiled function, then runs the
simulations, so that ``perf report`` attributes samples to ``implicit_contact_kick``,
``free_flight_steps``, ... (functions numba or LLVM inlined count in their caller).

Run::

    perf record -F 4000 -o /tmp/perf.data .venv/bin/python benchmarks/perf_kernels.py \\
        --l 10000 --rho-l2 50 --method fast --seeds 1 2 3
    .venv/bin/python benchmarks/perf_kernels.py --report /tmp/perf.data

The report lists the kernels' samples by function (share of the kernels' samples, and
microseconds per run at the sampling frequency), the kernels' share of all samples
(the rest is Python, compilation and the field's set-up), and the libm functions
sampled (called by kernels and by numpy alike).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from collections import Counter


def write_perf_map() -> int:
    """Name every compiled overload of the kernel modules in ``/tmp/perf-<pid>.map``;
    returns the number of symbols (0: the kernels came from a cache)."""
    import importlib
    import pkgutil

    import numba

    import rodfall._kernels as kernels

    entries = set()
    for info in pkgutil.iter_modules(kernels.__path__):
        module = importlib.import_module(f"rodfall._kernels.{info.name}")
        for obj in vars(module).values():
            if not isinstance(obj, numba.core.registry.CPUDispatcher):
                continue
            for cres in obj.overloads.values():
                library = cres.library
                module_ir = getattr(library, "_final_module", None)
                if module_ir is None:
                    continue
                for fn in module_ir.functions:
                    if fn.is_declaration:
                        continue
                    address = library.get_pointer_to_function(fn.name)
                    if address:
                        entries.add((address, fn.name))
    ordered = sorted(entries)
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for i, (address, name) in enumerate(ordered):
            size = ordered[i + 1][0] - address if i + 1 < len(ordered) else 4096
            fh.write(f"{address:x} {min(size, 1 << 20):x} {name}\n")
    return len(ordered)


def simulate_all(args: argparse.Namespace) -> None:
    from rodfall.engine import simulate
    from rodfall.params import Params

    def params(T: float | None = None) -> Params:
        return Params(l=args.l, rho_l2=args.rho_l2, mu=args.mu, T=T)

    simulate(params(T=1.0), 0, method=args.method)  # compile
    print(f"perf map: {write_perf_map()} symbols", file=sys.stderr)
    start = time.perf_counter()
    for seed in args.seeds:
        stats = simulate(params(), seed, method=args.method, T=args.T).stats
        print(f"seed {seed}: kernels {stats['cpu_seconds']:.3f} s CPU, "
              f"{stats['steps_integrated']} steps integrated", file=sys.stderr)
    print(f"{len(args.seeds)} runs in {time.perf_counter() - start:.2f} s", file=sys.stderr)


def _short(symbol: str) -> str:
    """``<module>.<function>`` of a mangled numba symbol (its overloads share the name)."""
    rest = symbol[3:] if symbol.startswith("_ZN") else ""
    parts = []
    while rest[:1].isdigit():
        digits = re.match(r"\d+", rest).group()  # type: ignore[union-attr]
        size = int(digits)
        parts.append(rest[len(digits):len(digits) + size])
        rest = rest[len(digits) + size:]
    if parts[:2] == ["rodfall", "_kernels"]:
        parts = parts[2:]
    return ".".join(parts) or symbol[:60]


def report(path: str, runs: int) -> None:
    out = subprocess.run(["perf", "report", "-i", path, "-n", "--no-children", "--sort",
                          "dso,symbol", "--stdio"], capture_output=True, text=True,
                         check=True).stdout
    freq = 4000
    header = re.search(r"sample_freq \} = (\d+)", subprocess.run(
        ["perf", "report", "-i", path, "--header-only"], capture_output=True,
        text=True).stdout)
    if header:
        freq = int(header.group(1))
    total, by_fn, libm = 0, Counter(), Counter()
    for line in out.splitlines():
        cols = line.split()
        if len(cols) < 5 or not cols[0].endswith("%"):
            continue
        samples = int(cols[1])
        total += samples
        symbol = re.search(r"\[\.\] (\S+)", line)
        if "[JIT]" in line and symbol:
            by_fn[_short(symbol.group(1))] += samples
        elif "libm" in line and symbol:  # sqrt is inlined; pow, sincos, ... are calls
            libm[symbol.group(1)] += samples
    jit = sum(by_fn.values())
    print(f"kernels: {jit} of {total} samples ({100 * jit / max(total, 1):.1f}%), "
          f"{freq} Hz")
    for name, n in by_fn.most_common(20):
        print(f"  {100 * n / jit:5.1f}%  {1e6 * n / freq / max(runs, 1):10.0f} us/run  {name}")
    for name, n in libm.most_common(5):  # the kernels' calls and the Python layer's alike
        print(f"  libm {name}: {n} samples ({100 * n / max(jit, 1):.1f}% of the kernels')")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--l", type=float, default=10000.0)
    ap.add_argument("--rho-l2", type=float, default=50.0)
    ap.add_argument("--mu", type=float, default=0.0)
    ap.add_argument("--method", default="fast", choices=("exact", "fast", "verlet"))
    ap.add_argument("--T", type=float, default=None, help="run length (default: the paper's)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--report", metavar="PERF_DATA",
                    help="summarize a perf record of this script instead of running")
    ap.add_argument("--runs", type=int, default=None,
                    help="runs recorded, for the per-run column (default: len(--seeds))")
    args = ap.parse_args()
    if args.report:
        report(args.report, args.runs or len(args.seeds))
        return
    simulate_all(args)


if __name__ == "__main__":
    if "--report" not in sys.argv:
        # before numba is imported: compile afresh, so the functions have symbols
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="rodfall-perf-")
    main()

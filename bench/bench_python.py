#!/usr/bin/env python3
"""The Python module's two targets, measured in one process each:

* mrid.fit on fixtures/bench within 10 % of what `mrid fit` runs in process
  (build/bench/bench_fit's "load + fit_campaign_record" line, same threads);
* Fit.simulate of a 37 000-sample signal in at most 5 ms.

    python bench/bench_python.py [--bench-fit build/bench/bench_fit] [--threads N] [--rounds N] [--reps N]

Run it with the interpreter mrid is installed for (docs/python.md), e.g.
build/python-venv/bin/python after tests/python/run_pytest.sh. It prints its
circumstances (interpreter, numpy, cores, load), each median with its min
and max, and whether each target holds; it exits 1 when one does not. The
two fits are timed in turn, --rounds times (a round: --reps fits in Python,
then bench_fit's --reps), and the ratio is the median of the rounds' ratios
of medians, so that a drift of a shared machine's speed falls on both sides.
"""
import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import mrid

ROOT = Path(__file__).resolve().parents[1]


def timed(call, reps):
    """Wall times [ms] of `reps` calls, after one untimed call (first-touch of pages and caches)."""
    call()
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        call()
        times.append(1e3 * (time.perf_counter() - start))
    return times


def summary(times, what="reps"):
    return f"median {statistics.median(times):.2f} ms, min {min(times):.2f} ms, max {max(times):.2f} ms ({len(times)} {what})"


def cli_in_process_ms(bench_fit, threads, reps):
    """bench_fit's median of `mrid fit` in process [ms]."""
    out = subprocess.run([str(bench_fit), str(threads), str(reps)], capture_output=True, text=True, check=True).stdout
    line = next(l for l in out.splitlines() if l.startswith("load + fit_campaign_record"))
    return float(re.search(r"median ([0-9.]+) ms", line).group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench-fit", default=ROOT / "build" / "bench" / "bench_fit")
    parser.add_argument("--threads", type=int, default=0, help="fit threads, both sides (0: all cores)")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--reps", type=int, default=9, help="fits per round and side")
    args = parser.parse_args()

    print(f"python {platform.python_version()} ({sys.executable}), numpy {np.__version__}, mrid {mrid.__version__} "
          f"({Path(mrid.__file__).parent})")
    print(f"{os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"threads={args.threads}, {platform.machine()} {platform.release()}")

    bench = ROOT / "fixtures" / "bench"
    python_ms, cli_ms, ratios = [], [], []
    for _ in range(args.rounds):
        python_ms.append(statistics.median(timed(lambda: mrid.fit(bench, threads=args.threads), args.reps)))
        cli_ms.append(cli_in_process_ms(args.bench_fit, args.threads, args.reps))
        ratios.append(python_ms[-1] / cli_ms[-1])
    print(f"mrid.fit(fixtures/bench), rounds' medians: {summary(python_ms, 'rounds')}")
    print(f"bench_fit's load + fit_campaign_record, rounds' medians: {summary(cli_ms, 'rounds')}")
    ratio = statistics.median(ratios)
    fit_ok = ratio <= 1.10
    print(f"  ratio mrid.fit / in-process mrid fit: median {ratio:.3f}, min {min(ratios):.3f}, max {max(ratios):.3f} "
          f"over {args.rounds} rounds of {args.reps} (target <= 1.10): {'holds' if fit_ok else 'MISSED'}")

    fit = mrid.fit(bench, threads=args.threads)
    n = 37000  # 37 s at 1 kHz, a 4 mm 4 Hz stroke; the current constant, then ramping
    t = np.arange(n) / 1000.0
    x = 4.0 * np.sin(2 * np.pi * 4.0 * t)
    sim_ok = True
    for label, current in (("0.5 A", 0.5), ("0 -> 1.1 A ramp", np.linspace(0.0, 1.1, n))):
        simulate = timed(lambda: fit.simulate(t, x, current), 100)
        sim_ok &= statistics.median(simulate) <= 5.0
        print(f"Fit.simulate, {n} samples, {fit.family} model, {label}: {summary(simulate)}")
    damper = fit.damper()
    print(f"  of which Damper.simulate (no Damper made): {summary(timed(lambda: damper.simulate(t, x, 0.5), 100))}")
    print(f"  target <= 5 ms (median): {'holds' if sim_ok else 'MISSED'}")
    sys.exit(0 if fit_ok and sim_ok else 1)


if __name__ == "__main__":
    main()

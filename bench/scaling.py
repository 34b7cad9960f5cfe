#!/usr/bin/python3
"""Scaling of `mrid fit`: time and peak memory versus samples per run, number of
runs and threads, on synthetic campaigns from `mrid synth` (4 Hz, 4 mm stroke).

Run by bench/run, or alone:  bench/scaling.py MRID [--quick] [--work DIR]
"""
import argparse
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True  # keep bench/ free of __pycache__
sys.path.insert(0, HERE)

from bench_util import loglog_slope, markdown_table, repeat_measured, run_measured  # noqa: E402

import numpy as np  # noqa: E402


def synth(mrid, folder, sample_rate, duration, currents):
    """Writes a synthetic campaign once (cached by folder); returns its bench/ folder."""
    bench = os.path.join(folder, "bench")
    if not os.path.isdir(bench):
        run_measured([mrid, "synth", "-o", folder, "--sample-rate", sample_rate,
                      "--duration", duration, "--currents", *currents])
    return bench


def fit(mrid, campaign, out, threads=None, reps=1):
    cmd = [mrid, "fit", campaign, "-o", out, "--no-report", "-q", "--allow-unconverged"]
    if threads:
        cmd += ["--threads", threads]
    return repeat_measured(cmd, reps)


def versus_samples(mrid, work, quick):
    """One run (0.5 A); samples = duration × rate. Single-threaded: one run uses one core."""
    sizes = [1000, 10000, 50000] if quick else [1000, 3000, 10000, 30000, 100000, 200000]
    cases = [(800.0, n) for n in sizes]
    if not quick:
        cases.append((8000.0, 200000))  # same samples from a 10x faster ADC (25 s)
    rows, points = [], []
    for rate, n in cases:
        duration = n / rate
        folder = os.path.join(work, f"samples-{int(rate)}-{n}")
        campaign = synth(mrid, folder, rate, f"{duration:g}", ["0.5"])
        m = fit(mrid, campaign, os.path.join(folder, "out"), threads=1,
                reps=3 if n <= 30000 else 1)
        rows.append([n, rate, duration, m])
        if rate == 800.0:
            points.append((n, m.wall_s, m.cpu_s, m.max_rss_kb / 1024))
        print(f"  {n} samples at {rate:g} Hz: {m.cpu_s:.3f} s CPU, "
              f"{m.max_rss_kb / 1024:.1f} MB", flush=True)
    base_rss_kb = rows[0][3].max_rss_kb  # the smallest campaign: libraries + fixed buffers
    table = [[f"{n:,}", f"{rate:g}", f"{duration:g}", f"{m.wall_s:.3f}", f"{m.cpu_s:.3f}",
              f"{1e6 * m.cpu_s / n:.2f}", f"{m.max_rss_kb / 1024:.1f}",
              f"{1024 * (m.max_rss_kb - base_rss_kb) / (n - rows[0][0]):.0f}" if n > rows[0][0]
              else "-"] for n, rate, duration, m in rows]
    print("\n## Fit time and peak memory versus samples per run (one run, --threads 1)\n")
    print(markdown_table(["samples", "rate [Hz]", "duration [s]", "wall [s]", "CPU [s]",
                          "CPU µs / sample", "peak RSS [MB]",
                          f"RSS growth [B / sample] over {rows[0][0]:,}"], table))
    n, wall, cpu, rss = map(np.array, zip(*points))
    top = n >= n[-3]  # the three largest sizes, where the fixed start-up cost is small
    result = {"cpu_exponent": loglog_slope(n, cpu), "cpu_exponent_top": loglog_slope(n[top], cpu[top]),
              "wall_exponent": loglog_slope(n, wall), "wall_exponent_top": loglog_slope(n[top], wall[top]),
              "max_samples": int(n[-1]), "rss_mb_at_max": float(rss[-1])}
    print(f"\nexponent of time vs samples (log-log least squares, 800 Hz points):"
          f"\n  all sizes: CPU {result['cpu_exponent']:.3f}, wall {result['wall_exponent']:.3f}"
          f"\n  {n[top][0]:,} samples and up: CPU {result['cpu_exponent_top']:.3f}, "
          f"wall {result['wall_exponent_top']:.3f}")
    slope, base = np.polyfit(n, rss, 1)
    print(f"peak memory: {base:.1f} MB + {slope * 1e5:.1f} MB per 100k samples (linear fit); "
          f"{rss[-1]:.1f} MB at {n[-1]:,} samples")
    return result


def versus_runs(mrid, work, quick):
    """Campaigns of 2.5 s runs at 800 Hz (as the bench); all cores."""
    counts = [1, 4, 16] if quick else [1, 2, 4, 8, 16, 32, 48]
    rows, points = [], []
    for count in counts:
        currents = [f"{0.025 * i:g}" for i in range(count)]  # distinct currents, 0 … 1.175 A
        folder = os.path.join(work, f"runs-{count}")
        campaign = synth(mrid, folder, 800.0, "2.5", currents)
        m = fit(mrid, campaign, os.path.join(folder, "out"), reps=1 if quick else 3)
        rows.append([count, f"{m.wall_s:.3f}", f"{m.cpu_s:.3f}", f"{m.wall_s / count:.4f}",
                     f"{m.max_rss_kb / 1024:.1f}"])
        points.append((count, m.wall_s, m.cpu_s))
        print(f"  {count} runs: {m.wall_s:.3f} s wall", flush=True)
    print("\n## Fit time versus number of runs (2000 samples each, all cores)\n")
    print(markdown_table(["runs", "wall [s]", "CPU [s]", "wall per run [s]", "peak RSS [MB]"],
                         rows))
    c, wall, cpu = map(np.array, zip(*points))
    big = c >= 4
    print(f"\nexponent of time vs runs (>= 4 runs): wall {loglog_slope(c[big], wall[big]):.3f}, "
          f"CPU {loglog_slope(c[big], cpu[big]):.3f}")
    return os.path.join(work, f"runs-{counts[-1]}", "bench"), counts[-1]


def versus_threads(mrid, work, campaigns, quick):
    rows = []
    for name, campaign in campaigns:
        times = {}
        for threads in ("1", "2"):
            m = fit(mrid, campaign, os.path.join(work, f"threads-{threads}"), threads=threads,
                    reps=1 if quick else 3)
            times[threads] = m
        rows.append([name, f"{times['1'].wall_s:.3f}", f"{times['2'].wall_s:.3f}",
                     f"{times['1'].wall_s / times['2'].wall_s:.2f}x",
                     f"{times['1'].cpu_s:.3f}", f"{times['2'].cpu_s:.3f}"])
    print("\n## --threads 1 versus 2\n")
    print(markdown_table(["campaign", "wall 1 thread [s]", "wall 2 threads [s]", "speed-up",
                          "CPU 1 thread [s]", "CPU 2 threads [s]"], rows))


def run_all(mrid, work, quick):
    os.makedirs(work, exist_ok=True)
    print("\nScaling:", flush=True)
    result = versus_samples(mrid, work, quick)
    biggest, count = versus_runs(mrid, work, quick)
    fixture = os.path.join(os.path.dirname(HERE), "fixtures", "bench")
    versus_threads(mrid, work, [("fixtures/bench (12 runs)", fixture),
                                (f"synthetic, {count} runs", biggest)], quick)
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mrid", help="path of the mrid binary")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--work", help="scratch folder (default: a fresh temporary folder)")
    args = ap.parse_args()
    run_all(os.path.abspath(args.mrid), args.work or tempfile.mkdtemp(prefix="mrid-scaling-"),
            args.quick)


if __name__ == "__main__":
    main()

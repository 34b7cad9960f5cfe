"""Helpers shared by bench/run and bench/scaling.py: measured child processes,
medians, log-log slopes, markdown tables."""
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


class Measurement:
    """One child process: wall time, CPU time (user+sys) and peak RSS."""

    def __init__(self, wall_s, cpu_s, max_rss_kb, stdout):
        self.wall_s, self.cpu_s, self.max_rss_kb, self.stdout = wall_s, cpu_s, max_rss_kb, stdout


TIME = "/usr/bin/time"  # GNU time (Debian package `time`)


def run_measured(cmd, cwd=None):
    """Runs `cmd`, returns its Measurement; exits with the child's stderr on failure.

    Wall time from this process; CPU time from os.wait4, which on Linux
    includes the child's own reaped children. Peak RSS comes from GNU time's
    %M, because ru_maxrss of a child forked from this Python process keeps
    the Python process's pre-exec high-water mark (~30 MB with numpy loaded),
    which would hide everything below it. Output goes to temporary files, so
    a chatty child can never block on a full pipe."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err, \
            tempfile.NamedTemporaryFile("r", suffix=".rss") as rss:
        wrapped = [str(c) for c in cmd]
        if os.access(TIME, os.X_OK):
            wrapped = [TIME, "-f", "%M", "-o", rss.name] + wrapped
        start = time.perf_counter()
        proc = subprocess.Popen(wrapped, cwd=cwd, stdout=out, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
        rss_text = rss.read().strip().splitlines()
    if proc.returncode != 0:
        sys.exit(f"bench: command failed (exit {proc.returncode}): "
                 f"{' '.join(map(str, cmd))}\n{stderr}")
    # GNU time writes its figure last (after any "Command exited ..." line).
    max_rss_kb = int(rss_text[-1]) if rss_text else usage.ru_maxrss
    return Measurement(wall, usage.ru_utime + usage.ru_stime, max_rss_kb, stdout)


def repeat_measured(cmd, repetitions):
    """Median wall and CPU time over `repetitions` runs; peak RSS is the maximum."""
    runs = [run_measured(cmd) for _ in range(repetitions)]
    return Measurement(statistics.median(r.wall_s for r in runs),
                       statistics.median(r.cpu_s for r in runs),
                       max(r.max_rss_kb for r in runs), runs[-1].stdout)


def loglog_slope(xs, ys):
    """Least-squares exponent p of y = c·x^p."""
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def markdown_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def build_mrid(repo, build_dir):
    """Configures (once) and builds the mrid CLI in Release; returns its path.
    Compiler output is shown only if the build fails."""
    steps = [["cmake", "--build", build_dir, "--target", "mrid", "-j2"]]
    if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
        steps.insert(0, ["cmake", "-S", repo, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release"])
    print(f"building mrid (Release) in {build_dir} ...", flush=True)
    for step in steps:
        done = subprocess.run(step, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"bench: `{' '.join(step)}` failed (exit {done.returncode}):\n"
                     f"{(done.stdout + done.stderr)[-6000:]}")
    exe = os.path.join(build_dir, "src", "mrid")
    if not os.access(exe, os.X_OK):
        sys.exit(f"bench: built, but {exe} is not there")
    return exe

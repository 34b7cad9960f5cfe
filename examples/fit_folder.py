#!/usr/bin/env python3
"""Fits a campaign with the Python module, prints the joint model's
parameters and draws each run's force-velocity loop as the fit predicts it.

    python examples/fit_folder.py [CAMPAIGN] [--model NAME] [--plot FILE.png]

CAMPAIGN is a folder of bench .mat files, a folder with a campaign.toml or the
manifest (default: the repository's fixtures/bench). The loops are drawn
with matplotlib when it is installed (into FILE.png, default loops.png);
without it the script says so and skips the plot.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

import mrid


def print_parameters(fit):
    print(f"{fit.family} model of campaign {fit.campaign_name}: parameters at the fitted currents")
    parameters = fit.parameters
    currents = next(iter(parameters.values()))["current_a"]
    print(f"{'parameter':>10} {'unit':>10} " + " ".join(f"{c:>9.2f} A" for c in currents))
    for name, p in parameters.items():
        print(f"{name:>10} {p['unit']:>10} " + " ".join(f"{v:>11.4g}" for v in p["values"]))


def steady_loops(fit, cycles=3, rate_hz=1000.0):
    """Each fitted current's loop on the campaign's stroke: the last of `cycles` sine cycles from rest."""
    frequency, amplitude = fit.record["stroke"]["frequency_hz"], fit.record["stroke"]["amplitude_mm"]
    t = np.arange(int(round(cycles * rate_hz / frequency)) + 1) / rate_hz
    w = 2 * np.pi * frequency
    x, v = amplitude * np.sin(w * t), amplitude * w * np.cos(w * t)
    last = t >= (cycles - 1) / frequency
    currents = next(iter(fit.parameters.values()))["current_a"]
    return [(c, v[last], fit.simulate(t, x, c, v=v)[last]) for c in currents]


def plot(loops, file):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (apt-get install python3-matplotlib to draw the loops)")
        return
    figure, axes = plt.subplots()
    for current, v, force in loops:
        axes.plot(v, force, label=f"{current:g} A")
    axes.set_xlabel("velocity [mm/s]")
    axes.set_ylabel("force [N]")
    axes.legend(fontsize="small")
    figure.savefig(file, dpi=120)
    print(f"wrote {file}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("campaign", nargs="?", default=Path(__file__).resolve().parents[1] / "fixtures" / "bench")
    parser.add_argument("--model", default=None, help="model family (default: the manifest's, else boucwen)")
    parser.add_argument("--plot", default="loops.png", help="image to draw the loops into")
    args = parser.parse_args()
    try:
        fit = mrid.fit(args.campaign, model=args.model)
    except mrid.Error as e:
        sys.exit(f"fit_folder: {e}")
    print(fit.brief_report())
    print_parameters(fit)
    if fit.record.get("stroke") is None:
        print("the campaign has no single stroke: no loops to draw")
        return
    plot(steady_loops(fit), args.plot)


if __name__ == "__main__":
    main()

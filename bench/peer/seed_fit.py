#!/usr/bin/python3
"""The peer: what mrid's users run today, re-implemented in Python.

A faithful port of the seed thesis's appendix procedure (MATLAB lsqcurvefit +
ode15s), written with scipy the way a user translating that appendix would:

  * load <I>A4Hz.mat (C1V = LVDT volts = mm, C2V = load-cell volts, 1 V = 1000 N);
  * [b,a] = butter(2, 0.09); F = filter(b,a,C2V)*1000; x = filter(b,a,C1V)
    (causal filter, as the seed);
  * span = 100:350 (MATLAB, 1-based) -> python 99:350, t restarted at 0;
  * inside boucwen: vv = [30; diff(x_span)/0.00125] (the seed's velocity is the
    backward difference of the *filtered displacement*, first value 30 mm/s);
    z' = -gamma|v| z|z| - beta v |z|^2 + A v with z(0) = 0, v interpolated
    linearly (interp1 -> np.interp), integrated by an ode15s-like stiff solver
    (scipy BDF by default) at ode15s's default tolerances (RelTol 1e-3,
    AbsTol 1e-6), output at the sample times;
    F = c vv + k x + alpha z + f0;
  * lsqcurvefit defaults -> least_squares 'trf' (MATLAB's trust-region-
    reflective), forward-difference Jacobian, MaxFunEval 2000, TolX 1e-9,
    TolFun 1e-6, from the seed's hand-tuned par0;
  * like the seed, cubic polynomials of alpha and k0 over current; the other
    parameters are taken constant (here: their medians over the runs).

Writes a fit.json in mrid's format (src/fit/fit_json.cpp) so `mrid compare`
scores this peer exactly like mrid. Runs are fitted one after the other, as
the seed's `for i = ...` loop does.
"""
import argparse
import json
import math
import os
import re
import sys
import time

import numpy as np
import scipy.io
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares
from scipy.signal import butter, lfilter

PAR0 = np.array([2.0005, 0.0992, 30.0404, 2.3690, 5.7678, 66.5138, -31.2081])
PARAM_NAMES = ["gamma", "beta", "A", "c0", "k0", "alpha", "f0"]
SEED_DT = 0.00125          # the appendix hard-codes the 800 Hz sample time
SEED_FIRST_VELOCITY = 30.0  # vv = [30; diff(...)]: the seed's first velocity sample
SPAN = slice(99, 350)       # MATLAB span = 100:350
BUTTER_WN = 0.09            # butter(2, 0.09): normalised to Nyquist
# An integration that fails (a trial step with wild parameters) gives this
# residual so the optimiser rejects the step; MATLAB would warn and return a
# short solution, which lsqcurvefit likewise rejects.
FAILED_RESIDUAL = 1e6

FILE_PATTERN = re.compile(r"^([0-9]+(?:\.[0-9]+)?)A4Hz\.mat$")


def list_runs(folder):
    runs = []
    for name in os.listdir(folder):
        match = FILE_PATTERN.match(name)
        if match:
            runs.append((float(match.group(1)), os.path.join(folder, name)))
    if not runs:
        sys.exit(f"seed_fit: {folder}: no <I>A4Hz.mat files")
    return sorted(runs)


def load_run(path):
    try:
        mat = scipy.io.loadmat(path)
    except Exception as e:  # scipy raises several types for a bad file
        sys.exit(f"seed_fit: {path}: cannot read MAT file ({e})")
    for var in ("C1V", "C2V"):
        if var not in mat:
            sys.exit(f"seed_fit: {path}: variable {var} missing")
    return np.ravel(mat["C1V"]).astype(float), np.ravel(mat["C2V"]).astype(float)


def condition(c1v, c2v, dt):
    """The seed's preprocessing: causal Butterworth, span 100:350."""
    b, a = butter(2, BUTTER_WN)
    force = lfilter(b, a, c2v) * 1000.0
    x = lfilter(b, a, c1v)
    if len(x) < SPAN.stop:
        sys.exit(f"seed_fit: run has {len(x)} samples, span 100:350 needs 350")
    xs, fs = x[SPAN], force[SPAN]
    t = np.arange(len(xs)) * dt
    return t, xs, fs


def boucwen(par, t, x, dt, rtol, atol, method):
    """The appendix's boucwen(par, X): force along the span from z(0) = 0."""
    gamma, beta, A, c, k, alpha, f0 = par
    vv = np.concatenate(([SEED_FIRST_VELOCITY], np.diff(x) / dt))

    def dz(tau, z):
        v = np.interp(tau, t, vv)
        return -gamma * abs(v) * z * abs(z) - beta * v * abs(z) ** 2 + A * v

    sol = solve_ivp(dz, (t[0], t[-1]), [0.0], method=method, t_eval=t, rtol=rtol, atol=atol)
    if not sol.success or sol.y.shape[1] != len(t):
        return None
    return c * vv + k * x + alpha * sol.y[0] + f0


def fit_run(t, x, force, dt, args):
    def residual(par):
        model = boucwen(par, t, x, dt, args.rtol, args.atol, args.ode)
        if model is None or not np.all(np.isfinite(model)):
            return np.full_like(force, FAILED_RESIDUAL)
        return model - force

    start = time.perf_counter()
    res = least_squares(residual, PAR0, method=args.method, jac="2-point",
                        max_nfev=args.max_nfev, xtol=1e-9, ftol=1e-6, gtol=1e-6)
    seconds = time.perf_counter() - start
    rms = math.sqrt(np.mean(res.fun ** 2))
    ss_tot = np.sum((force - force.mean()) ** 2)
    return {
        "params": dict(zip(PARAM_NAMES, map(float, res.x)), n=2.0),
        "rmse_n": rms,
        "nrmse": rms / float(np.max(np.abs(force))),
        "r2": 1.0 - float(np.sum(res.fun ** 2)) / float(ss_tot),
        "converged": bool(res.status > 0),
        "termination": res.message,
        # trf evaluates one Jacobian per iteration
        "iterations": int(res.njev) if res.njev is not None else int(res.nfev),
        "function_evaluations": int(res.nfev),
        "seconds": seconds,
    }


def ascending_cubic(currents, values):
    """np.polyfit (MATLAB polyfit) of degree 3, returned in ascending powers."""
    coeffs = np.polyfit(currents, values, 3)[::-1]
    fitted = np.polyval(coeffs[::-1], currents)
    return [float(c) for c in coeffs], [float(v) for v in np.asarray(values) - fitted]


def joint_model(runs):
    """The seed's campaign model: alpha(I), k0(I) cubics, the rest constant."""
    currents = np.array([r["current_a"] for r in runs])
    p = {name: np.array([r["params"][name] for r in runs]) for name in PARAM_NAMES}
    alpha_c, alpha_r = ascending_cubic(currents, p["alpha"])
    k0_c, k0_r = ascending_cubic(currents, p["k0"])
    model = {name: float(np.median(p[name])) for name in ("gamma", "beta", "A", "c0", "f0")}
    model.update(n=2.0, alpha_poly=alpha_c, k0_poly=k0_c)
    return model, {"alpha": {"coefficients": alpha_c, "residuals": alpha_r},
                   "k0": {"coefficients": k0_c, "residuals": k0_r}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("campaign", help="folder of <I>A4Hz.mat bench files")
    ap.add_argument("-o", "--out", required=True, help="output fit.json")
    ap.add_argument("--dt", type=float, default=SEED_DT, help="sample time [s] (seed: 0.00125)")
    ap.add_argument("--ode", default="BDF", help="solve_ivp method (BDF ~ ode15s, LSODA)")
    ap.add_argument("--method", default="trf", help="least_squares method (trf ~ lsqcurvefit)")
    ap.add_argument("--rtol", type=float, default=1e-3, help="ode15s default RelTol")
    ap.add_argument("--atol", type=float, default=1e-6, help="ode15s default AbsTol")
    ap.add_argument("--max-nfev", type=int, default=2000, help="lsqcurvefit MaxFunEval")
    ap.add_argument("--limit", type=int, default=0, help="fit only the first N runs (0 = all)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()

    campaign_start = time.perf_counter()
    files = list_runs(args.campaign)
    if args.limit > 0:
        files = files[: args.limit]
    runs = []
    for current, path in files:
        t, x, force = condition(*load_run(path), args.dt)
        run = {"current_a": current, "file": os.path.basename(path)}
        run.update(fit_run(t, x, force, args.dt, args))
        runs.append(run)
        if not args.quiet:
            p = run["params"]
            print(f"{run['file']:>12} {run['seconds']:7.2f} s  nfev {run['function_evaluations']:4d}"
                  f"  alpha {p['alpha']:8.3f}  k0 {p['k0']:7.3f}  rms {run['rmse_n']:7.2f} N"
                  f"  {'ok' if run['converged'] else 'NOT CONVERGED'}", flush=True)
    model, polynomials = joint_model(runs)
    total = time.perf_counter() - campaign_start
    model.update(converged=all(r["converged"] for r in runs), termination="polyfit",
                 iterations=0, seconds=0.0)
    record = {
        "tool": {"name": "seed-peer", "version": f"scipy {scipy.__version__}"},
        "campaign": {"name": os.path.basename(os.path.normpath(args.campaign)),
                     "source": os.path.abspath(args.campaign)},
        "conditioning": {"cutoff_hz": BUTTER_WN * 0.5 / args.dt, "zero_phase": False,
                         "thesis": True, "filter": "2nd-order Butterworth low-pass (causal)",
                         "velocity": "backward differences of the filtered displacement"},
        "gauge": "none (the seed's procedure: all seven parameters free)",
        "units": {"displacement": "mm", "velocity": "mm/s", "force": "N", "current": "A",
                  "time": "s"},
        "peer": {"ode": args.ode, "least_squares": args.method, "rtol": args.rtol,
                 "atol": args.atol, "jacobian": "2-point finite differences"},
        "stroke": {"frequency_hz": 4.0, "amplitude_mm": 4.0},
        "runs": [{k: v for k, v in r.items() if k != "function_evaluations"} | {
                  "std_error": {name: None for name in PARAM_NAMES + ["n"]},
                  "prelude_cycles": 0} for r in runs],
        "polynomials": polynomials,
        "model": model,
        "converged": model["converged"],
        "seconds": total,
    }
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(record, f, indent=2)
        f.write("\n")
    os.replace(tmp, args.out)  # atomic, like mrid's outputs
    if not args.quiet:
        print(f"seed-peer: {len(runs)} runs in {total:.2f} s, wrote {args.out}")


if __name__ == "__main__":
    main()

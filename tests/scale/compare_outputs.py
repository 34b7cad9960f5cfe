#!/usr/bin/python3
"""tests/scale/compare_outputs.py: checks that a distributed re-fit (Slurm
array, GNU parallel) of an archive gave the same outputs as a local
`mrid batch` of it.

  compare_outputs.py LOCAL_OUT OTHER_OUT --campaigns N --broken REL --broken-file NAME

LOCAL_OUT is a plain `mrid batch ROOT -o OUT` run moved aside after it
finished, OTHER_OUT the distributed run into the same OUT path (so the paths
recorded in the outputs are the same). Checks:

- OTHER_OUT/batch.json, written by the merge run: N campaigns, the same
  names, sources and outputs as the local run; every campaign but REL
  "skipped (up to date)" (its task did it), REL "failed" with the local run's
  reason, which names NAME; counts and status to match.
- every campaign's folder holds the same files in both (the up-to-date stamp
  .mrid-batch.json included), and each is byte-identical, except for the
  tool's timing fields, which are dropped from both before comparing
  (TIMING_FIELDS below); report.html, which differs between any two runs,
  is only required to be there (NOT_COMPARED).
- the failed campaign has no fit.json, tables or stamp in either.

Exits 1 with one line per mismatch; prints what it compared otherwise. Not
vacuous: the number of campaigns and of files compared are checked against
N and the outputs every fitted campaign must have.
"""
import argparse
import json
import os
import sys

# JSON paths (key lists; "*" = every element of a list) of wall-clock
# measurements, which differ from run to run. Nothing else is excluded.
TIMING_FIELDS = {
    "fit.json": [["seconds"], ["model", "seconds"], ["runs", "*", "seconds"]],
    ".mrid-batch.json": [["result", "seconds"]],
}
# Not compared byte for byte, only required: report.html differs between any
# two runs (the fit time, fit.json's modification time and, in the SVG
# titles, the names of the report's temporary gnuplot data files).
NOT_COMPARED = {"report.html"}
# What every fitted campaign of a single stroke must have written.
REQUIRED = ["fit.json", ".mrid-batch.json", "report.html", "DataLookup.mat", "CurrentLookup.mat",
            "tables.json", "force_accel.csv", "force_decel.csv", "current_accel.csv",
            "current_decel.csv", "mrid_tables.h"]

problems = []


def problem(msg):
    problems.append(msg)


def drop(node, path, where):
    """Removes the key at path from node (in place); complains if it is missing,
    so a renamed timing field is noticed instead of silently compared."""
    key, rest = path[0], path[1:]
    if key == "*":
        if not isinstance(node, list):
            problem(f"{where}: expected a list")
            return
        for i, item in enumerate(node):
            drop(item, rest, f"{where}[{i}]")
        return
    if not isinstance(node, dict) or key not in node:
        problem(f"{where}: no key '{key}' (TIMING_FIELDS out of date?)")
        return
    if rest:
        drop(node[key], rest, f"{where}.{key}")
    else:
        del node[key]


def normalised(path, name):
    with open(path, "rb") as f:
        data = f.read()
    if name in TIMING_FIELDS:
        j = json.loads(data, object_pairs_hook=dict)  # dicts keep the file's key order
        for p in TIMING_FIELDS[name]:
            drop(j, p, f"{path}: {'.'.join(p)}")
        return json.dumps(j, indent=1).encode()
    return data


def files_below(d):
    out = set()
    for base, _, files in os.walk(d):
        for f in files:
            out.add(os.path.relpath(os.path.join(base, f), d))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("local_out")
    ap.add_argument("other_out")
    ap.add_argument("--campaigns", type=int, required=True, help="campaigns in the archive")
    ap.add_argument("--broken", required=True, help="the campaign (relative name) that must fail")
    ap.add_argument("--broken-file", required=True, help="file name its error must mention")
    ap.add_argument("--label", default="distributed", help="name of OTHER_OUT's run in messages")
    a = ap.parse_args()
    label = a.label

    with open(os.path.join(a.local_out, "batch.json")) as f:
        local = json.load(f)
    with open(os.path.join(a.other_out, "batch.json")) as f:
        other = json.load(f)
    lc = {c["campaign"]: c for c in local["campaigns"]}
    oc = {c["campaign"]: c for c in other["campaigns"]}
    if len(lc) != a.campaigns:
        problem(f"local batch.json lists {len(lc)} campaigns, the archive has {a.campaigns}")
    if sorted(oc) != sorted(lc):
        problem(f"{label} batch.json campaigns {sorted(oc)} != local {sorted(lc)}")
    if a.broken not in lc:
        problem(f"broken campaign {a.broken} is not in the local batch.json")
    good = a.campaigns - 1
    want_local = {"fitted": good, "skipped": 0, "failed": 1, "interrupted": 0}
    want_other = {"fitted": 0, "skipped": good, "failed": 1, "interrupted": 0}
    if local["counts"] != want_local:
        problem(f"local batch.json counts {local['counts']}, expected {want_local}")
    if other["counts"] != want_other:
        problem(f"{label} merged batch.json counts {other['counts']}, expected {want_other} "
                "(every good campaign done by its task, so skipped by the merge)")
    for j, name in ((local, "local"), (other, label)):
        if j["status"] != "failed":
            problem(f"{name} batch.json status {j['status']!r}, expected 'failed'")
    for rel in sorted(set(lc) & set(oc)):
        l, o = lc[rel], oc[rel]
        for key in ("source", "output"):
            if l[key] != o[key]:
                problem(f"{rel}: {key} {o[key]!r} ({label}) != {l[key]!r} (local)")
        if rel == a.broken:
            for j, name in ((l, "local"), (o, label)):
                if j["status"] != "failed":
                    problem(f"{rel}: {name} status {j['status']!r}, expected 'failed'")
                if a.broken_file not in j["reason"]:
                    problem(f"{rel}: {name} reason does not name {a.broken_file}: {j['reason']!r}")
            if l["reason"] != o["reason"]:
                problem(f"{rel}: {label} reason {o['reason']!r} != local {l['reason']!r}")
        else:
            if l["status"] != "fitted":
                problem(f"{rel}: local status {l['status']!r} ({l['reason']}), expected 'fitted'")
            if (o["status"], o["reason"]) != ("skipped", "up to date"):
                problem(f"{rel}: {label} merge status {o['status']!r} ({o['reason']}), expected "
                        "skipped (up to date): its task did not leave a finished campaign")
            for key in ("runs", "worst_nrmse", "converged"):
                if l.get(key) != o.get(key):
                    problem(f"{rel}: {key} {o.get(key)!r} ({label}) != {l.get(key)!r} (local)")

    compared_campaigns = compared_files = 0
    for rel in sorted(lc):
        ld = os.path.join(a.local_out, rel)
        od = os.path.join(a.other_out, rel)
        lf = files_below(ld) if os.path.isdir(ld) else set()
        of = files_below(od) if os.path.isdir(od) else set()
        if rel == a.broken:
            for name, files in (("local", lf), (label, of)):
                left = sorted(set(files) & {"fit.json", ".mrid-batch.json", "tables.json"})
                if left:
                    problem(f"{rel} (failed): {name} output has {left}")
            continue
        missing = [f for f in REQUIRED if f not in lf]
        if missing:
            problem(f"{rel}: local output lacks {missing}")
        if lf != of:
            problem(f"{rel}: files differ: only local {sorted(lf - of)}, only {label} {sorted(of - lf)}")
        for name in sorted(lf & of):
            if os.path.basename(name) in NOT_COMPARED:
                if os.path.getsize(os.path.join(od, name)) == 0:
                    problem(f"{rel}/{name}: empty in the {label} output")
                continue
            compared_files += 1
            if normalised(os.path.join(ld, name), os.path.basename(name)) != \
                    normalised(os.path.join(od, name), os.path.basename(name)):
                problem(f"{rel}/{name}: differs between local and {label} "
                        f"(cmp {os.path.join(ld, name)} {os.path.join(od, name)})")
        compared_campaigns += 1
    if compared_campaigns != good:
        problem(f"compared {compared_campaigns} campaigns' outputs, expected {good}")
    least = good * len(set(REQUIRED) - NOT_COMPARED)
    if compared_files < least:
        problem(f"compared only {compared_files} files, expected at least {least}")

    if problems:
        print(f"compare_outputs: FAIL: {label} run differs from the local batch:", file=sys.stderr)
        for p in problems:
            print(f"  - {p}", file=sys.stderr)
        sys.exit(1)
    print(f"compare_outputs: {label} == local: {compared_campaigns} campaigns, {compared_files} files "
          f"identical (timing fields dropped); {a.broken} failed in both: {lc[a.broken]['reason']}")


if __name__ == "__main__":
    main()

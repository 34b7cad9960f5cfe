#!/usr/bin/env bash
# Scale test: scripts/parallel-refit (GNU parallel, one `mrid batch --only`
# per campaign, then the merge run) against a local `mrid batch` of the same
# archive.
#
#   tests/scale/parallel_refit.sh MRID SOURCE_DIR     (CTest: scale_parallel_refit)
#
# The 7-campaign archive with one broken campaign of tests/scale/lib.sh goes
# through `MRID=… scripts/parallel-refit ROOT OUT 2`; parallel's --joblog
# (passed through its PARALLEL environment variable, the script is run as it
# is) gives each task's exit code. Checks: the script exits 6 (the merge's
# status: a campaign failed); the job log has one line per campaign and only
# the broken campaign's task exited non-zero (6); OUT/batch.json and every
# campaign's outputs against the local batch (tests/scale/compare_outputs.py:
# byte-identical but for timing fields). About 25 s on 2 cores.
set -euo pipefail
test_name=parallel_refit
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
scale_init "$@"
command -v parallel >/dev/null || fail "GNU parallel not found: scripts/install-deps installs it"
parallel --version 2>/dev/null | head -n 1 | grep -q '^GNU parallel' || fail "'parallel' is not GNU parallel (moreutils'?)"
trap 'rc=$?; remove_work; ((rc == 0)) && note "passed in $((SECONDS - t_start)) s"; exit $rc' EXIT

make_archive
local_reference
mapfile -t campaigns < <("$mrid" batch "$archive" -o "$work/out" --list)
((${#campaigns[@]} == campaign_count)) || fail "--list gives ${#campaigns[@]} campaigns, expected $campaign_count"

t=$SECONDS
rc=0
MRID=$mrid PARALLEL="--joblog $work/joblog" \
  bounded 180 "$src/scripts/parallel-refit" "$archive" "$work/out" 2 >"$work/parallel.log" 2>&1 || rc=$?
note "scripts/parallel-refit (2 jobs) and merge: $((SECONDS - t)) s"
((rc == 6)) || { cat "$work/parallel.log" >&2; fail "scripts/parallel-refit exited $rc, expected 6 (one campaign broken)"; }
grep -qF "wrote $work/out/batch.json" "$work/parallel.log" || fail "no 'wrote $work/out/batch.json' in the output"

# Job log: Seq Host Starttime JobRuntime Send Receive Exitval Signal Command
# (tab-separated, a header line first); the campaign is the command's last word.
[[ -s $work/joblog ]] || fail "parallel wrote no job log (PARALLEL=--joblog not honoured?)"
declare -A exitval=()
while IFS=$'\t' read -r _ _ _ _ _ _ ev sig cmd; do
  rel=${cmd##* }
  [[ -z ${exitval[$rel]+x} ]] || fail "campaign $rel ran twice (job log)"
  [[ $sig == 0 ]] || fail "the task of $rel died of signal $sig"
  exitval[$rel]=$ev
done < <(tail -n +2 "$work/joblog")
((${#exitval[@]} == campaign_count)) || fail "job log has ${#exitval[@]} tasks, expected $campaign_count: $(cat "$work/joblog")"
for rel in "${campaigns[@]}"; do
  [[ -n ${exitval[$rel]+x} ]] || fail "no task for $rel in the job log"
  if [[ $rel == "$broken_rel" ]]; then
    [[ ${exitval[$rel]} == 6 ]] || fail "the task of $rel (broken) exited ${exitval[$rel]}, expected 6"
  else
    [[ ${exitval[$rel]} == 0 ]] || fail "the task of $rel exited ${exitval[$rel]}, expected 0"
  fi
done
note "tasks: $((campaign_count - 1)) exited 0, $broken_rel alone exited 6"
compare_with_local parallel

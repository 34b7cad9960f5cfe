#!/usr/bin/env bash
# Scale test: scripts/slurm-refit.sbatch on a real (single-node, throw-away)
# Slurm cluster, against a local `mrid batch` of the same archive.
#
#   tests/scale/slurm_refit.sh MRID SOURCE_DIR     (CTest: scale_slurm_refit)
#
# Starts munged, slurmctld and slurmd in a temporary folder (scripts/slurm-local),
# submits the array job over a 7-campaign archive with one broken campaign
# (tests/scale/lib.sh), the merge run as a job depending on it
# (--dependency=afterany:), waits for the merge and checks:
# - each array task's state and exit code (scontrol show job, kept for
#   MinJobAge since there is no accounting daemon) and log: the broken
#   campaign's task FAILED with exit 6 and its log names the file, every
#   other task COMPLETED and fitted its campaign;
# - the merge job exited 6 and wrote OUT/batch.json;
# - OUT/batch.json and every campaign's outputs against the local batch
#   (tests/scale/compare_outputs.py: byte-identical but for timing fields).
# The EXIT trap stops the daemons by pid (also when a check fails), checks
# that they are gone and removes the folder. About 30 s on 2 cores.
set -euo pipefail
test_name=slurm_refit
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
scale_init "$@"
for t in munged mungekey slurmctld slurmd sbatch scontrol squeue sinfo; do
  command -v "$t" >/dev/null || fail "$t not found: scripts/install-deps installs slurm-wlm and munge"
done
# A run inside a Slurm job must not hand that job's settings to sbatch.
while read -r v; do unset "$v"; done < <(env | grep -Eo '^(SLURM|SBATCH|SALLOC|SRUN)_[A-Za-z0-9_]*' || true)

cluster=$work/cluster
daemon_pids=()
cleanup() {
  local rc=$? pid
  if [[ -d $cluster ]]; then
    if ((rc)) && [[ -d $cluster/log ]]; then
      echo "--- last lines of the cluster's logs ($test_name failed) ---" >&2
      tail -n 15 "$cluster"/log/slurmctld.log "$cluster"/log/slurmd.log >&2 2>/dev/null || true
    fi
    "$src/scripts/slurm-local" stop "$cluster" || rc=1
    for pid in "${daemon_pids[@]}"; do
      if kill -0 "$pid" 2>/dev/null; then
        echo "$test_name: FAIL: daemon pid $pid ($(cat /proc/"$pid"/comm 2>/dev/null)) still running after stop" >&2
        rc=1
      fi
    done
  fi
  remove_work
  ((rc == 0)) && note "passed in $((SECONDS - t_start)) s"
  exit "$rc"
}
trap cleanup EXIT

make_archive
local_reference

t=$SECONDS
eval "$("$src/scripts/slurm-local" start "$cluster")"
for f in munged slurmctld slurmd; do daemon_pids+=("$(cat "$cluster/$f.pid")"); done
note "cluster up in $((SECONDS - t)) s (munged, slurmctld, slurmd: pids ${daemon_pids[*]})"

mapfile -t campaigns < <("$mrid" batch "$archive" -o "$work/out" --list)
count=${#campaigns[@]}
((count == campaign_count)) || fail "--list gives $count campaigns, expected $campaign_count"
bad=$(broken_index)
logs=$work/logs
mkdir -p "$logs"
t=$SECONDS
# The script's own #SBATCH lines (1 CPU, 1G, log name mrid-refit-%A_%a.log in
# the submit folder); only the array range is set here, as the README says.
array=$(cd "$logs" && ROOT=$archive OUT=$work/out MRID=$mrid \
  sbatch --parsable --array=0-$((count - 1)) "$src/scripts/slurm-refit.sbatch")
array=${array%%;*}
merge=$(cd "$logs" && sbatch --parsable --job-name=mrid-merge --dependency=afterany:"$array" \
  --mem=1G --output="$logs/merge-%j.log" --wrap "exec '$mrid' batch '$archive' -o '$work/out'")
merge=${merge%%;*}
[[ $array =~ ^[0-9]+$ && $merge =~ ^[0-9]+$ ]] || fail "sbatch printed job ids '$array' and '$merge'"
note "submitted array job $array (tasks 0-$((count - 1))) and merge job $merge"

# The value of KEY= in a `scontrol show job -o` line on stdin.
field() { awk -v k="$1=" '{ for (i = 1; i <= NF; i++) if (index($i, k) == 1) { print substr($i, length(k) + 1); exit } }'; }
state=
deadline=$((SECONDS + 180))
while ((SECONDS < deadline)); do
  line=$(bounded 20 scontrol show job -o "$merge" 2>/dev/null || true)
  state=$(field JobState <<<"$line")
  case $state in
    COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED) break ;;
  esac
  [[ $(field Reason <<<"$line") == DependencyNeverSatisfied ]] && fail "merge job $merge: DependencyNeverSatisfied"
  sleep 0.25
done
[[ $state == COMPLETED || $state == FAILED ]] || fail "merge job $merge is ${state:-unknown} after 180 s: $(scontrol show job "$array" "$merge" 2>&1)"
note "array and merge done in $((SECONDS - t)) s (merge job $state)"

# Every task: state, exit code, log.
tasks=$(scontrol show job -o "$array")
seen=0
for ((i = 0; i < count; i++)); do
  line=$(grep -E "\bArrayTaskId=$i\b" <<<"$tasks" || true)
  [[ -n $line ]] || fail "array task $i: no record in scontrol show job $array"
  seen=$((seen + 1))
  st=$(field JobState <<<"$line")
  ec=$(field ExitCode <<<"$line")
  log=$logs/mrid-refit-${array}_$i.log
  [[ -f $log ]] || fail "array task $i: no log $log"
  rel=${campaigns[i]}
  if ((i == bad)); then
    [[ $st == FAILED && $ec == 6:0 ]] || fail "array task $i ($rel, broken): $st exit $ec, expected FAILED exit 6:0"
    grep -qF "campaign $rel (" "$log" && grep -qF "$broken_file" "$log" ||
      fail "array task $i's log does not report $rel failing on $broken_file: $(cat "$log")"
  else
    [[ $st == COMPLETED && $ec == 0:0 ]] || fail "array task $i ($rel): $st exit $ec, expected COMPLETED 0:0 (log: $(cat "$log"))"
    grep -qF "] $rel: fitted" "$log" || fail "array task $i's log does not say $rel was fitted: $(cat "$log")"
  fi
done
((seen == count)) || fail "checked $seen array tasks, expected $count"
(($(grep -c 'ArrayTaskId=' <<<"$tasks") == count)) || fail "array job $array has $(grep -c 'ArrayTaskId=' <<<"$tasks") tasks, expected $count"
note "array tasks: $((count - 1)) COMPLETED, task $bad ($broken_rel) alone FAILED with exit 6"

mline=$(scontrol show job -o "$merge")
[[ $state == FAILED && $(field ExitCode <<<"$mline") == 6:0 ]] ||
  fail "merge job $merge: $state exit $(field ExitCode <<<"$mline"), expected FAILED 6:0 (the broken campaign): $(cat "$logs"/merge-*.log)"
grep -qF "wrote $work/out/batch.json" "$logs/merge-$merge.log" || fail "merge log: no 'wrote $work/out/batch.json': $(cat "$logs/merge-$merge.log")"
compare_with_local slurm

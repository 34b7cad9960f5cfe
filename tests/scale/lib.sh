# Shared by the scale tests (sourced): the test archive, the local reference
# batch, failure reporting. The caller sets `test_name` and calls scale_init
# MRID SOURCE_DIR first.

fail() {
  echo "$test_name: FAIL: $*" >&2
  exit 1
}

note() { echo "$test_name: $*"; }

scale_init() {
  (($# == 2)) || { echo "usage: $0 MRID SOURCE_DIR" >&2; exit 2; }
  mrid=$1
  src=$(cd "$2" && pwd)
  [[ -x $mrid ]] || fail "$mrid is not an executable"
  [[ -d $src/fixtures/bench && -d $src/fixtures/csv ]] || fail "$src has no fixtures/bench and fixtures/csv"
  command -v python3 >/dev/null || fail "python3 not found (scripts/install-deps)"
  work=$(mktemp -d "${TMPDIR:-/tmp}/mrid-$test_name.XXXXXX")
  t_start=$SECONDS
}

# Runs a command with a deadline (SIGTERM, then SIGKILL 10 s later; exit 124
# when it was cut off): every step has one, so the test ends by itself, its
# EXIT trap cleaning up, well before CTest's TIMEOUT (which would kill it
# without running the trap).
bounded() {
  local secs=$1
  shift
  timeout --kill-after=10 "$secs" "$@"
}

# For the caller's EXIT trap, after it has stopped what it started.
remove_work() {
  if [[ ${MRID_SCALE_KEEP:-0} == 1 ]]; then
    echo "$test_name: kept $work (MRID_SCALE_KEEP=1)" >&2
  else
    rm -rf "$work"
  fi
}

# The archive: 7 campaigns in nested folders, each different (a campaign
# mixed up with another would not go unnoticed):
#   rigA/2024-01/run{0,1,2}, rigB/run{3,4}: fixtures/bench less one run file
#     each (the k-th in name order), 11 runs, bench layout;
#   rigB/csv: fixtures/csv, a campaign.toml manifest with CSV runs;
#   rigB/broken: fixtures/bench with 0.5A4Hz.mat cut to 1000 bytes.
# The archive's folder name has a space, as users' folders do.
# Sets archive, campaign_count, broken_rel, broken_file.
make_archive() {
  archive="$work/bench archive"
  local mats k d
  mapfile -t mats < <(cd "$src/fixtures/bench" && ls -- *.mat | sort)
  ((${#mats[@]} >= 6)) || fail "fixtures/bench holds ${#mats[@]} .mat files"
  for k in 0 1 2 3 4; do
    if ((k < 3)); then d=$archive/rigA/2024-01/run$k; else d=$archive/rigB/run$k; fi
    mkdir -p "$d"
    local i
    for i in "${!mats[@]}"; do
      ((i == k)) || cp "$src/fixtures/bench/${mats[i]}" "$d/"
    done
  done
  mkdir -p "$archive/rigB"
  cp -r "$src/fixtures/csv" "$archive/rigB/csv"
  rm -f "$archive/rigB/csv/truth.json"
  broken_rel=rigB/broken
  broken_file=0.5A4Hz.mat
  mkdir -p "$archive/$broken_rel"
  cp "$src"/fixtures/bench/*.mat "$archive/$broken_rel/"
  truncate -s 1000 "$archive/$broken_rel/$broken_file"
  campaign_count=7
  local listed
  listed=$("$mrid" batch "$archive" -o "$work/out" --list | wc -l)
  ((listed == campaign_count)) || fail "mrid batch --list finds $listed campaigns in the test archive, expected $campaign_count"
}

# Index of the broken campaign in --list order (what --index and the Slurm
# array task id number).
broken_index() {
  local i
  i=$("$mrid" batch "$archive" -o "$work/out" --list | grep -nxF "$broken_rel" | cut -d: -f1)
  [[ -n $i ]] || fail "$broken_rel is not in mrid batch --list"
  echo $((i - 1))
}

# The reference: a plain local `mrid batch` of the archive into $work/out
# (the path the distributed run will use too, so the paths recorded in the
# outputs agree), moved to $work/out.local. Exit 6: the broken campaign.
local_reference() {
  local rc=0 t=$SECONDS
  bounded 120 "$mrid" batch "$archive" -o "$work/out" --jobs 2 >"$work/local.log" 2>&1 || rc=$?
  ((rc == 6)) || { cat "$work/local.log" >&2; fail "local mrid batch exited $rc, expected 6 (one campaign broken)"; }
  mv "$work/out" "$work/out.local"
  note "local batch (--jobs 2): $((SECONDS - t)) s"
}

compare_with_local() {
  python3 "$src/tests/scale/compare_outputs.py" "$work/out.local" "$work/out" \
    --campaigns "$campaign_count" --broken "$broken_rel" --broken-file "$broken_file" --label "$1" ||
    fail "the $1 outputs differ from the local batch's (MRID_SCALE_KEEP=1 keeps $work to look at)"
}

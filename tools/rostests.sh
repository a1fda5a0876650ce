#!/usr/bin/env bash
# The rostest tier: tools/rostests.sh [-j JOBS] [--stress [ROUNDS]] FILE...
#
# Each rostest starts its own master on a free port (rostest's ROSTestLaunchParent asks for port 0), and no two
# files share a port, a /tmp folder or a checkpoint, so JOBS files run side by side (default 2: most files wait on
# their nodes more than they compute). Files start in the order given; list the longest first so the last lane
# does not run alone. CI shows only the end of a run's output, so the end names each failed file and repeats its
# failure lines.
#
# --stress runs each file ROUNDS times (default 3) in a row, one file at a time, beside two busy processes that
# keep both cores loaded (issue #27): a test that fails under load is a bug, not noise. It ends with each file's
# passes out of ROUNDS and its times.
set -uo pipefail
cd "$(dirname "$0")/.."
jobs=${ROSTEST_JOBS:-2}
rounds=0
while [ $# -gt 0 ]; do
  case "$1" in
    -j) jobs=$2; shift 2 ;;
    --stress)
      rounds=3; shift
      if [[ ${1:-} =~ ^[0-9]+$ ]]; then rounds=$1; shift; fi ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] || { echo "usage: tools/rostests.sh [-j JOBS] [--stress [ROUNDS]] FILE..." >&2; exit 2; }
logs=$(mktemp -d /tmp/tf_node_rostests.XXXXXX)
start_all=$SECONDS

# one run of one file: its log in $logs/<name>[.<round>].log, "exit seconds" in the matching .rc
run_one() {
  local name=$1 tag=$2 start=$SECONDS
  tools/run.sh rostest tf_node "$name" >"$logs/$tag.log" 2>&1
  echo "$? $((SECONDS - start))" >"$logs/$tag.rc"
}

failure_lines() {  # rostest's report of each failed test case: its name, the assertion's message, the check's line
  if grep -q -E "\]\[(FAILURE|ERROR)\]" "$1"; then
    grep -A 25 -E "\]\[(FAILURE|ERROR)\]" "$1" \
      | awk '/File ".*\/unittest\// {skip = 2} skip > 0 {skip--; next} !/^[ \t]+\^+$/' | head -n 30
  else
    tail -n 15 "$1"
  fi
}

if [ "$rounds" -gt 0 ]; then
  # two spinning processes, one per core, for as long as the rounds last
  busy=()
  for _ in 1 2; do
    python3 -c "while True: pass" &
    busy+=($!)
  done
  trap 'kill "${busy[@]}" 2>/dev/null' EXIT
  echo "== stress: $rounds rounds of each file beside ${#busy[@]} busy processes (pids ${busy[*]})"
  report=()
  all_passed=1
  for t in "$@"; do
    name=$(basename "$t")
    passed=0
    times=()
    for round in $(seq 1 "$rounds"); do
      run_one "$name" "$name.$round"
      read -r rc took <"$logs/$name.$round.rc"
      times+=("${took}s")
      echo "== rostest $t round $round took $took s (exit $rc)"
      if [ "$rc" -eq 0 ]; then
        passed=$((passed + 1))
      else
        echo "== $name round $round failed (whole log: $logs/$name.$round.log):"
        failure_lines "$logs/$name.$round.log"
      fi
    done
    [ "$passed" -eq "$rounds" ] || all_passed=0
    report+=("$name: $passed of $rounds passed (${times[*]})")
  done
  printf '%s\n' "== stress summary (load stays at 2 extra busy processes):" "${report[@]}"
  [ "$all_passed" -eq 1 ] && rm -rf "$logs"
  [ "$all_passed" -eq 1 ]
  exit
fi

declare -A file_of=()
failed=()
finish() {  # report the file whose run ended as $1 (a pid)
  local name=${file_of[$1]} rc took
  read -r rc took <"$logs/$name.rc"
  echo "== rostest $name took $took s (exit $rc)"
  [ "$rc" -eq 0 ] || failed+=("$name")
  unset "file_of[$1]"
}
for t in "$@"; do
  while [ "${#file_of[@]}" -ge "$jobs" ]; do
    wait -n -p ended "${!file_of[@]}"
    finish "$ended"
  done
  name=$(basename "$t")
  echo "== rostest $t started"
  run_one "$name" "$name" &
  file_of[$!]=$name
done
while [ "${#file_of[@]}" -gt 0 ]; do
  wait -n -p ended "${!file_of[@]}"
  finish "$ended"
done
for name in "${failed[@]}"; do
  echo "== $name failed (whole log: $logs/$name.log):"
  failure_lines "$logs/$name.log"
done
echo "rostest: $(( $# - ${#failed[@]} )) passed, ${#failed[@]} failed${failed:+: ${failed[*]}}" \
  "in $((SECONDS - start_all)) s, $jobs at a time"
[ "${#failed[@]}" -eq 0 ] && rm -rf "$logs"
[ "${#failed[@]}" -eq 0 ]

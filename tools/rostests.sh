#!/usr/bin/env bash
# The rostest tier, one file at a time (each starts its own master on rostest's port): tools/rostests.sh FILE...
# CI shows only the end of a run's output, so the end names each failed file and repeats its failure lines.
set -uo pipefail
cd "$(dirname "$0")/.."
logs=$(mktemp -d /tmp/tf_node_rostests.XXXXXX)
failed=()
for t in "$@"; do
  name=$(basename "$t")
  echo "== rostest $t"
  start=$SECONDS
  tools/run.sh rostest tf_node "$name" 2>&1 | tee "$logs/$name.log"
  rc=${PIPESTATUS[0]}
  echo "== rostest $t took $((SECONDS - start)) s (exit $rc)"
  [ "$rc" -eq 0 ] || failed+=("$name")
done
for name in "${failed[@]}"; do
  echo "== $name failed (whole log: $logs/$name.log):"
  # rostest's report of each failed test case: its name, the assertion's message, the line of the check
  if grep -q -E "\]\[(FAILURE|ERROR)\]" "$logs/$name.log"; then
    grep -A 25 -E "\]\[(FAILURE|ERROR)\]" "$logs/$name.log" \
      | awk '/File ".*\/unittest\// {skip = 2} skip > 0 {skip--; next} !/^[ \t]+\^+$/' | head -n 30
  else
    tail -n 15 "$logs/$name.log"
  fi
done
echo "rostest: $(( $# - ${#failed[@]} )) passed, ${#failed[@]} failed${failed:+: ${failed[*]}}"
[ "${#failed[@]}" -eq 0 ] && rm -rf "$logs"
[ "${#failed[@]}" -eq 0 ]

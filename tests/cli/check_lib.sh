# Shared by the shell tests: `check NAME CONDITION` counts a pass or prints FAIL; `finish`
# prints the tally and fails the script if any check failed.
fails=0 passes=0
check() {  # name, condition (command)
  if eval "$2"; then passes=$((passes + 1)); else echo "FAIL: $1"; fails=$((fails + 1)); fi
}
finish() {
  echo "$passes passed, $fails failed"
  [ "$fails" -eq 0 ]
}

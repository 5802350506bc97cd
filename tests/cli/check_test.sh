#!/usr/bin/env bash
# simip check: a folder with a passing, a failing, a known-failure and a malformed scenario
# gives the right exit code, lines and JUnit XML (parsed, not grepped).
set -uo pipefail
simip=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work/suite/nested"
source "$(dirname "$0")/check_lib.sh"
cp "$src/scenes/one_object.json" "$work/suite/passing.json"
# One step is needed, zero expected: fails.
sed 's/"expect": {.*}/"expect": {"plan_status": "solved", "max_steps": 0}/' \
  "$src/scenes/one_object.json" > "$work/suite/failing.json"
sed 's/"expect": {.*}/"expect": {"plan_status": "no_valid_action", "known_failure": "planning"}/' \
  "$src/scenes/plate_does_not_fit.json" > "$work/suite/nested/known.json"
printf '{"format": "simip-scene/1",\n "box": {"asset": "box_a", "x": 0, "y": 0},\n "objects": [],\n "expect": {"plan_status": "solved", "colour": 1}}\n' \
  > "$work/suite/malformed.json"
cp "$src/scenes/design_example.json" "$work/suite/nested/placements.json"
python3 - "$work/suite/nested/placements.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["expect"] = {"plan_status": "solved", "objects_packed": ["red_apple", "yellow_cup"],
               "placements": {"red_apple": "in yellow_cup", "blue_bowl": "in box_a/compartment_2",
                              "blue_cuboid": "upright"},
               "methods": {"random": {"plan_status": "no_valid_action", "known_failure": "planning"}}}
json.dump(s, open(sys.argv[1], "w"), indent=1)
PY

"$simip" check "$work/suite" --jobs 2 --junit "$work/all.xml" --no-timing > "$work/out.txt" 2>&1
rc=$?
check "malformed scenario: exit 2" "[ $rc -eq 2 ]"
check "malformed line names file:line: field" "grep -q '^ERROR .*malformed.json:4: expect.colour: unknown key' '$work/out.txt'"
check "passing line" "grep -q '^PASS  passing ' '$work/out.txt'"
check "known failure passes" "grep -q '^PASS  known .*known failure planning' '$work/out.txt'"
check "placements pass" "grep -q '^PASS  placements ' '$work/out.txt'"
check "failing line says why" "grep -q '^FAIL  failing .*1 steps (expected ≤ 0)' '$work/out.txt'"
check "summary line" "grep -q '^5 scenarios: 3 passed, 1 failed, 1 errors' '$work/out.txt'"
python3 - "$work/all.xml" > "$work/xml.txt" <<'PY'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuites", root.tag
suites = root.findall("testsuite")
assert len(suites) == 1
s = suites[0]
cases = s.findall("testcase")
fails = [c for c in cases if c.find("failure") is not None]
errs = [c for c in cases if c.find("error") is not None]
assert int(s.get("tests")) == len(cases) == 5, (s.get("tests"), len(cases))
assert int(s.get("failures")) == len(fails) == 1
assert int(s.get("errors")) == len(errs) == 1
assert int(root.get("tests")) == 5 and int(root.get("failures")) == 1
assert fails[0].get("name") == "failing"
assert "expected" in fails[0].find("failure").get("message")
assert errs[0].get("name") == "malformed"
for c in cases:
    assert c.get("classname") == "simip.simip" and c.get("time") is not None
print("xml ok")
PY
check "JUnit XML parses and its counts add up" "grep -q 'xml ok' '$work/xml.txt'"

rm "$work/suite/malformed.json"
"$simip" check "$work/suite" --no-timing --junit "$work/b.xml" >/dev/null 2>&1
check "a failing scenario: exit 1" "[ $? -eq 1 ]"
rm "$work/suite/failing.json"
"$simip" check "$work/suite" --no-timing --out "$work/report" > "$work/ok.txt" 2>&1
check "all pass: exit 0" "[ $? -eq 0 ]"
check "report.html and each run kept" "[ -s '$work/report/report.html' ] && [ -s '$work/report/placements/run.json' ]"
"$simip" check "$work/suite/nested/placements.json" --method random --no-timing >"$work/random.txt" 2>&1
check "per-method block applies" "[ $? -eq 0 ]"
"$simip" check "$work/suite" --no-timing --junit "$work/c1.xml" >/dev/null 2>&1
"$simip" check "$work/suite" --no-timing --jobs 2 --junit "$work/c2.xml" >/dev/null 2>&1
check "deterministic XML (jobs 1 = jobs 2)" "cmp -s '$work/c1.xml' '$work/c2.xml'"
"$simip" check "$work/nope" 2>"$work/err" >/dev/null
check "missing path: exit 2" "[ $? -eq 2 ] && grep -q '^error: .*nope: no such file' '$work/err'"

# The closed loop's flags reach the loop as in `run`: completion, execution noise, the view.
"$simip" check "$src/scenes/two_objects.json" --out "$work/plain" --no-timing >/dev/null 2>&1
"$simip" check "$src/scenes/two_objects.json" --out "$work/flags" --no-timing \
  --completion off --exec-noise 3,2 >/dev/null 2>&1
check "check --completion off reaches the plan" \
  "grep -q '\"completion\": \"off\"' '$work/flags/two_objects/plan.json' && grep -q '\"completion\": \"oracle\"' '$work/plain/two_objects/plan.json'"
check "check --exec-noise moves the execution" \
  "! cmp -s '$work/plain/two_objects/run.json' '$work/flags/two_objects/run.json'"
"$simip" check "$src/scenes/two_objects.json" --view ipm 2>"$work/err" >/dev/null
check "check --view ipm with oracle perception: exit 2" "[ $? -eq 2 ] && grep -q '^error: --view: ' '$work/err'"
"$simip" check "$src/scenes/two_objects.json" --exec-noise 2x 2>"$work/err" >/dev/null
check "check --exec-noise malformed: exit 2" "[ $? -eq 2 ] && grep -q '^error: --exec-noise: ' '$work/err'"

finish

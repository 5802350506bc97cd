#!/usr/bin/env python3
"""scripts/results.sh regenerates docs/results.md: every command the page quotes beside a
figure (`build/simip SUB …`, `build/bench/NAME`, `build/tests/…`, `python3 scripts/…`) is one
the script runs, with the same subcommand and the same --seed, --scenes and --perception.

Usage: results_test.py SOURCE_DIR
"""
import re
import subprocess
import sys

src = sys.argv[1]
page = open(src + "/docs/results.md", encoding="utf-8").read()
listed = subprocess.run(["bash", src + "/scripts/results.sh", "--list"], stdout=subprocess.PIPE,
                        text=True, check=True, env={"BUILD": "build", "PATH": "/usr/bin:/bin"}).stdout
# A line as the command it times: what comes after `/usr/bin/time -f …`.
script_lines = [re.sub(r"^.*?(?=build/|python3 )", "", " ".join(l.split()))
                for l in listed.splitlines() if l.startswith("    ")]

quoted = [" ".join(q.split()) for q in re.findall(r"`((?:build/|python3 scripts/)[^`]+)`", page, re.S)]
fails = 0
for q in quoted:
    words = q.split()
    key = words[:2] if words[0] in ("build/simip", "python3") else words[:1]
    wanted = [w for w in re.findall(r"--(?:seed|scenes|perception|view|folds) \S+", q)
              if not re.search(r" [A-Z]$", w)]  # `--perception P`: a placeholder
    ok = any(l.split()[:len(key)] == key and all(w in l for w in wanted) for l in script_lines)
    if not ok:
        fails += 1
        print("FAIL: scripts/results.sh does not run: " + q)
print("%d commands of docs/results.md, %d not in scripts/results.sh" % (len(quoted), fails))
sys.exit(1 if fails else 0)

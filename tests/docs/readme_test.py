#!/usr/bin/env python3
"""Every command in the README's code blocks (or those of other pages) runs, scaled down, and
does what it says.

Usage: readme_test.py SIMIP SOURCE_DIR WORK_DIR [PAGE.md ...]   (default: README.md)

The commands are read from README.md itself (```sh and ```python blocks), so a command that
is changed or added there is tested as written, with these substitutions to keep the test
short and out of the source tree (each printed before it runs):
- `build/simip` is the binary under test; `out/…` is WORK_DIR/out/…;
- `--scenes N` becomes 2 for bench (with --folds, 2 per fold); for generate, the fewest scenes
  that give every split one (simip's own error message says how many);
- optional parts in [brackets] are dropped; placeholders get values: `--seed S` 1,
  `my_plan.json` a plan written by the README's `plan` command, `my_planner.py` the example
  planner, `...` in the shard and merge lines two concrete shards;
- `posedict --out models/posedict` writes to WORK_DIR instead of the committed dictionary;
- `make demo` / `make test` are not run (this test runs inside `make test`);
- the pages' placeholders: `my_robot_objects/jar.urdf` a URDF of the example bottle written
  into WORK_DIR, `my_assets`, `ds`, `my_models/` and `my_scene.json` (two jars) in WORK_DIR,
  with the completion weights copied into `my_models/` as the page's `cp` line does; `train`
  runs one epoch of batch 2; `check scenes/` without a planner checks two scenarios of it.
Exit status and the files each command says it writes are checked.
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

simip, src, work = sys.argv[1], sys.argv[2], sys.argv[3]
pages = sys.argv[4:] or ["README.md"]
shutil.rmtree(work, ignore_errors=True)  # a dataset of an earlier run would be refused
os.makedirs(work, exist_ok=True)
readme = "\n".join(open(os.path.join(src, p), encoding="utf-8").read() for p in pages)

# The pages' placeholders (docs/assets.md): a URDF object, a scene of two of it.
os.makedirs(os.path.join(work, "my_robot_objects"), exist_ok=True)
shutil.copy(os.path.join(src, "assets/examples/bottle.ply"), os.path.join(work, "my_robot_objects"))
with open(os.path.join(work, "my_robot_objects/jar.urdf"), "w") as f:
    f.write('<?xml version="1.0"?>\n<robot name="jar"><link name="body"><inertial>'
            '<mass value="0.25"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" '
            'izz="1e-4"/></inertial><visual><geometry><mesh filename="bottle.ply" '
            'scale="0.8 0.8 0.8"/></geometry></visual></link></robot>\n')
with open(os.path.join(work, "my_scene.json"), "w") as f:
    f.write('{"format": "simip-scene/1", "box": {"asset": "box_a", "x": -0.25, "y": 0.0},\n'
            ' "objects": [{"name": "jar_1", "asset": "jar", "x": 0.12, "y": -0.1},\n'
            '             {"name": "jar_2", "asset": "jar", "x": 0.15, "y": 0.12}]}\n')

blocks = re.findall(r"```(sh|python)\n(.*?)```", readme, re.S)
commands, python_blocks = [], []
for kind, body in blocks:
    if kind == "python":
        python_blocks.append(body)
        continue
    body = re.sub(r"\\\n\s*", " ", body)
    for line in body.splitlines():
        line = line.split("   #")[0].split("  #")[0].strip()
        if line.startswith("build/simip"):
            commands.append(line)

fails = 0


def run(argv, what, expect_files=()):
    global fails
    print("$", " ".join(shlex.quote(a) for a in argv), flush=True)
    r = subprocess.run(argv, cwd=src, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    missing = [f for f in expect_files if not os.path.exists(f)]
    if r.returncode != 0 or missing:
        fails += 1
        print("FAIL: %s (exit %d, missing %s)\n%s" % (what, r.returncode, missing, r.stdout[-2000:]))
    return r


def scaled(cmd):
    cmd = re.sub(r"\[[^\]]*\]", "", cmd)  # optional parts
    cmd = cmd.replace("build/simip", simip, 1)
    cmd = re.sub(r"(?<![\w/])out/", work + "/out/", cmd)
    sub = cmd.split()[1] if len(cmd.split()) > 1 else ""
    if sub == "bench":
        cmd = re.sub(r"--scenes \d+", "--scenes 2", cmd)
        if "--scenes" not in cmd and " ... " not in cmd:
            cmd += " --scenes 2"
    if sub == "generate":
        cmd = re.sub(r"--scenes \d+", "--scenes 2", cmd)
        cmd = re.sub(r"--captures \d+", "--captures 2", cmd)
        if "--captures-per-scene" not in cmd:
            cmd += " --captures-per-scene 1"
    cmd = cmd.replace("--seed S", "--seed 1")
    cmd = cmd.replace("my_plan.json", work + "/out/plan/plan.json")
    cmd = cmd.replace("my_planner.py", os.path.join(src, "examples/planners/one_per_compartment.py"))
    cmd = cmd.replace("--out models/posedict", "--out " + work + "/posedict")
    cmd = cmd.replace("my_robot_objects/", work + "/my_robot_objects/")
    cmd = re.sub(r"(?<![\w/])my_assets\b", work + "/my_assets", cmd)
    cmd = re.sub(r"(?<![\w/])my_models/", work + "/my_models/", cmd)
    cmd = re.sub(r"(?<![\w/])my_models\b", work + "/my_models", cmd)
    cmd = cmd.replace("my_scene.json", work + "/my_scene.json")
    cmd = re.sub(r"(--out|--data) ds\b", r"\1 " + work + "/ds", cmd)
    if sub == "train":
        cmd = re.sub(r"--epochs \d+", "--epochs 1 --batch 2 --threads 2", cmd)
    if sub == "check" and " scenes/ " in cmd + " " and "--planner-cmd" not in cmd:
        cmd = cmd.replace(" scenes/", " scenes/one_object.json scenes/two_objects.json", 1)
    return cmd


for line in commands:
    cmd = scaled(line)
    if " ... --shard-index I --num-shards K" in cmd:
        for i in (0, 1):
            c = cmd.replace(" ...", " --scenes 2 --seed 5 --methods simip,random").replace(
                "--shard-index I --num-shards K", "--shard-index %d --num-shards 2 --out %s/out/shard%d" % (i, work, i))
            run(shlex.split(c), line, [work + "/out/shard%d/runs" % i])
        continue
    if cmd.split()[1] == "merge":
        cmd = cmd.replace(" ...", "")
        run(shlex.split(cmd), line, [work + "/out/bench/results.md"])
        continue
    argv = shlex.split(cmd)
    if argv[1] == "train":
        os.makedirs(os.path.join(work, "my_models"), exist_ok=True)
    if argv[1] == "plan" and "--models" in argv:
        # The page's `cp models/learned/completion_*.pt my_models/`.
        for n in ("completion_mask.pt", "completion_content.pt"):
            shutil.copy(os.path.join(src, "models/learned", n), argv[argv.index("--models") + 1])
    outs = []
    if "--out" in argv:
        o = argv[argv.index("--out") + 1]
        sub = argv[1]
        outs = {"render": ["top/rgb.png", "labels.json", "top/instance_vis.png"],
                "plan": ["plan.json", "plan.txt", "step_00.png", "tree.png"],
                "run": ["run.json", "report.html", "compare_step_01.png"],
                "execute": ["run.json", "report.html"],
                "bench": ["results.md", "report.html"],
                "generate": ["annotations.json", "manifest.json"],
                "posedict": ["posedict.json"]}.get(sub, [])
        if "--exec-noise-sweep" in argv:
            outs = ["noise_sweep.md"]
        outs = [os.path.join(o, f) for f in outs]
    if argv[1] == "generate":
        # Too few scenes for the splits: the warning names the count that fills them all.
        probe = subprocess.run(argv, cwd=src, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
        m = re.search(r"every split has one from --scenes (\d+)", probe.stdout)
        if m:
            argv[argv.index("--scenes") + 1] = m.group(1)
    if argv[1] == "check" and "--junit" in argv:
        # With an outside planner a scenario may fail (exit 1): the command is that it runs and
        # writes the JUnit file; exit 2 would be bad input.
        junit = argv[argv.index("--junit") + 1]
        r = subprocess.run(argv, cwd=src, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
        print("$", " ".join(shlex.quote(a) for a in argv))
        if r.returncode not in (0, 1) or not os.path.exists(junit):
            fails += 1
            print("FAIL: %s (exit %d)\n%s" % (line, r.returncode, r.stdout[-2000:]))
        continue
    run(argv, line, outs)

env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(simip), "python"))
try:
    import gymnasium  # noqa: F401
    have_gymnasium = True
except ImportError:
    have_gymnasium = False
for body in python_blocks:
    if "import gymnasium" in body and not have_gymnasium:
        print("SKIP: a python block that needs gymnasium (not importable here)\n" + body)
        continue
    print("$ python3 <<README block>>\n" + body, flush=True)
    r = subprocess.run([sys.executable, "-c", body], cwd=src, env=env, stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    print(r.stdout[-500:])
    if r.returncode != 0:
        fails += 1
        print("FAIL: the README's python block")

print("%s: %d commands and %d python blocks, %d failed" %
      (", ".join(pages), len(commands), len(python_blocks), fails))
sys.exit(1 if fails else 0)

#!/usr/bin/env python3
"""The completion ablation where completion can act: the bench scenes that start with a stack.

    python3 scripts/stack_ablation.py BENCH_OUT --out OUT [--simip build/simip]
        [--perception learned] [--methods simip,simip-nocompletion] [--jobs 2]
    python3 scripts/ablation.py OUT

Completion (PCNet-M's amodal masks, then PCNet-C's fill of what they add) changes a parse only
where an object hides part of another at the start; on the `paper` scenes that means an object
resting in another. This picks those scenes from a finished bench's runs (their recorded
`initial_state`: the scene's truth, not any planner's model), runs each with both methods
through `simip run` with the bench run's own seed, and writes the run files to OUT/runs/ for
scripts/ablation.py. Standard library only.
"""
import argparse
import concurrent.futures
import glob
import json
import os
import shutil
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bench")
    ap.add_argument("--out", required=True)
    ap.add_argument("--simip", default="build/simip")
    ap.add_argument("--perception", default="learned")
    ap.add_argument("--methods", default="simip,simip-nocompletion")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    files = sorted(glob.glob(os.path.join(args.bench, "runs", "**", "*.json"), recursive=True))
    if not files:
        sys.exit(f"error: {args.bench}/runs: no run files (run `simip bench` first)")
    scenes = {}
    for f in files:
        with open(f) as fh:
            r = json.load(fh)
        names = {o["name"] for o in r.get("initial_state", [])}
        if any(o.get("container") in names for o in r.get("initial_state", [])):
            scenes.setdefault(r["scene"], (r["seed"], r.get("fold", 0)))
    methods = args.methods.split(",")
    os.makedirs(os.path.join(args.out, "runs"), exist_ok=True)

    def one(job):
        scene, seed, fold, method = job
        tag = scene.replace(":", "_") + "_" + method
        raw = os.path.join(args.out, "raw", tag)
        cmd = [args.simip, "run", scene, "--seed", str(seed), "--method", method,
               "--perception", args.perception, "--out", raw, "--quiet", "--no-timing"]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if p.returncode not in (0, 1):
            return f"error: {' '.join(cmd)}: exit {p.returncode}\n{p.stdout[-500:]}"
        with open(os.path.join(raw, "run.json")) as fh:
            r = json.load(fh)
        r["fold"] = fold
        tmp = os.path.join(args.out, "runs", tag + ".json.tmp")
        with open(tmp, "w") as fh:
            json.dump(r, fh)
        os.replace(tmp, tmp[:-4])
        shutil.rmtree(raw, ignore_errors=True)
        return None

    jobs = [(s, seed, fold, m) for s, (seed, fold) in sorted(scenes.items()) for m in methods]
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        for err in ex.map(one, jobs):
            if err:
                sys.exit(err)
    print(f"{len(scenes)} scenes with a stack at the start, {len(jobs)} runs in {args.out}/runs")


if __name__ == "__main__":
    main()

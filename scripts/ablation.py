#!/usr/bin/env python3
"""The completion ablation from a bench's runs: simip vs simip-nocompletion on the same scenes.

    python3 scripts/ablation.py OUT [--a simip] [--b simip-nocompletion] [--json FILE]
    python3 scripts/ablation.py OUT --a simip-replan --b simip-replan --b-out OTHER_OUT

Reads OUT/runs/*.json (simip bench output) and prints, for all scenes, for plans of 4+ steps
(the case length) and for scenes that start with a stack (an object resting in another object),
the imagined and executed success of both methods per fold and overall, and the paired
difference a − b with its 95% interval (normal approximation over the paired scenes; with
several folds also mean (SD) over folds); then the fidelity of the imagined images — median
mask IoU and PSNR inside the moved objects' box (`psnr_moved_db`) of the steps with fidelity
figures — of both methods on each subset, which is what completion changes even where the plans
are the same. Standard library only.
"""
import argparse
import glob
import json
import math
import os
import sys


def load(out):
    runs = {}
    files = sorted(glob.glob(os.path.join(out, "runs", "**", "*.json"), recursive=True))
    if not files:
        sys.exit(f"error: {out}/runs: no run files (run `simip bench` first)")
    for f in files:
        with open(f) as fh:
            try:
                r = json.load(fh)
            except json.JSONDecodeError as e:
                sys.exit(f"error: {f}:{e.lineno}: {e.msg}")
        if "method" not in r or "scene" not in r:
            continue
        runs[(r["method"], r["scene"], r.get("fold", 0))] = r
    return runs


def has_stack(run):
    names = {o["name"] for o in run.get("initial_state", [])}
    return any(o.get("container") in names for o in run.get("initial_state", []))


def paired(rows):
    """rows: list of (a, b) booleans → (n, rate a, rate b, diff, half-width of 95% CI)."""
    n = len(rows)
    if n == 0:
        return 0, 0.0, 0.0, 0.0, 0.0
    d = [int(a) - int(b) for a, b in rows]
    mean = sum(d) / n
    var = sum((x - mean) ** 2 for x in d) / (n - 1) if n > 1 else 0.0
    return (n, 100.0 * sum(a for a, _ in rows) / n, 100.0 * sum(b for _, b in rows) / n,
            100.0 * mean, 100.0 * 1.959964 * math.sqrt(var / n))


def median(v):
    if not v:
        return 0.0
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--a", default="simip")
    ap.add_argument("--b", default="simip-nocompletion")
    ap.add_argument("--b-out", help="read method b from this bench (same scenes and seed)")
    ap.add_argument("--json")
    args = ap.parse_args()
    runs = load(args.out)
    runs_b = load(args.b_out) if args.b_out else runs
    keys = sorted({(s, f) for (m, s, f) in runs if m == args.a and (args.b, s, f) in runs_b})
    if not keys:
        sys.exit(f"error: {args.out}/runs: no scene run with both {args.a} and {args.b}")
    subsets = {
        "all": lambda r: True,
        "4+ steps": lambda r: r.get("case_length", len(r.get("steps", []))) >= 4,
        "stacks": has_stack,
    }
    result = {}
    print(f"{args.a} vs {args.b} on {len(keys)} paired scene runs ({args.out}"
          + (f" vs {args.b_out})" if args.b_out else ")"))
    print(f"{'subset':<10} {'what':<9} {'n':>4} {args.a:>10} {args.b:>20} {'a-b (95% CI)':>22}")
    for name, pick in subsets.items():
        for what in ("imagined", "executed"):
            rows, by_fold = [], {}
            for s, f in keys:
                ra, rb = runs[(args.a, s, f)], runs_b[(args.b, s, f)]
                if not pick(ra):
                    continue
                row = (bool(ra[f"{what}_success"]), bool(rb[f"{what}_success"]))
                rows.append(row)
                by_fold.setdefault(f, []).append(row)
            n, pa, pb, diff, half = paired(rows)
            folds = [paired(v) for _, v in sorted(by_fold.items())]
            entry = {"n": n, "a": pa, "b": pb, "diff": diff, "ci95": [diff - half, diff + half],
                     "folds": [{"n": x[0], "a": x[1], "b": x[2]} for x in folds]}
            if len(folds) > 1:
                fa = [x[1] for x in folds]
                fb = [x[2] for x in folds]
                m = lambda v: sum(v) / len(v)
                sd = lambda v: math.sqrt(sum((x - m(v)) ** 2 for x in v) / (len(v) - 1))
                entry["fold_mean_sd"] = {"a": [m(fa), sd(fa)], "b": [m(fb), sd(fb)]}
            result.setdefault(name, {})[what] = entry
            line = (f"{name:<10} {what:<9} {n:>4} {pa:>9.2f}% {pb:>19.2f}% "
                    f"{diff:>+8.2f} [{diff - half:+.2f}, {diff + half:+.2f}]")
            if "fold_mean_sd" in entry:
                fa, fb = entry["fold_mean_sd"]["a"], entry["fold_mean_sd"]["b"]
                line += f"   folds: {fa[0]:.2f} ({fa[1]:.2f}) vs {fb[0]:.2f} ({fb[1]:.2f})"
            print(line)
    print(f"{'subset':<10} {'steps a':>8} {'IoU a':>7} {'PSNR a':>8} {'steps b':>8} {'IoU b':>7} "
          f"{'PSNR b':>8}  (medians over steps with fidelity)")
    for name, pick in subsets.items():
        fid = {}
        for which, rr, m in (("a", runs, args.a), ("b", runs_b, args.b)):
            iou, psnr = [], []
            for s, f in keys:
                r = rr[(m, s, f)]
                if not pick(runs[(args.a, s, f)]):
                    continue
                for st in r.get("steps", []):
                    if st.get("fidelity"):
                        iou.append(st["mask_iou"])
                        psnr.append(st["psnr_moved_db"])
            fid[which] = {"steps": len(iou), "mask_iou_median": median(iou),
                          "psnr_moved_db_median": median(psnr)}
        result.setdefault(name, {})["fidelity"] = fid
        a, b = fid["a"], fid["b"]
        print(f"{name:<10} {a['steps']:>8} {a['mask_iou_median']:>7.3f} "
              f"{a['psnr_moved_db_median']:>8.2f} {b['steps']:>8} {b['mask_iou_median']:>7.3f} "
              f"{b['psnr_moved_db_median']:>8.2f}")
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(result, fh, indent=2)
        os.replace(tmp, args.json)


if __name__ == "__main__":
    main()

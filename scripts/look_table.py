#!/usr/bin/env python3
"""The table of docs/datasets.md's look experiment from scripts/look_experiment.sh's evals.

python3 scripts/look_table.py [OUT]   (default out/look_experiment)

mAP is COCO's bbox AP@[.50:.95] averaged over the seven task classes (the randomised networks
also know `distractor`; its AP is left out so that both rows average the same classes);
instance and affordance mIoU are `simip eval`'s over every object of the split. The closed
loop's rows (when the benches ran): plans that succeed imagined and executed, and the failure
classes, of `bench --perception learned` with each network set on scenes in the held-out look.
"""
import json
import os
import sys

TASK = ["can", "cup", "plate", "bowl", "apple", "cuboid", "box"]


def row(path):
    m = json.load(open(os.path.join(path, "metrics.json")))
    per = m["detection"]["per_category"]
    task_map = sum(per[c]["ap"] for c in TASK if c in per) / len(TASK)
    return task_map, m["instance_miou"], m["affordance_miou"]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/look_experiment"
    print("| trained on | mAP clean | mAP shifted | loss | instance mIoU clean | shifted "
          "| affordance mIoU clean | shifted |")
    print("|---|---|---|---|---|---|---|---|")
    for m, name in (("flat", "flat look"), ("look", "randomised look")):
        c = row(os.path.join(out, f"eval_{m}_on_clean"))
        s = row(os.path.join(out, f"eval_{m}_on_shifted"))
        print(f"| {name} | {c[0]:.3f} | {s[0]:.3f} | {c[0] - s[0]:+.3f} | {c[1]:.3f} | {s[1]:.3f} "
              f"| {c[2]:.3f} | {s[2]:.3f} |")
    benches = [(name, os.path.join(out, f"bench_{m}_shifted", "results.json"))
               for m, name in (("flat", "flat look"), ("look", "randomised look"))]
    if not all(os.path.exists(p) for _, p in benches):
        return
    print()
    print("| networks trained on | scenes | imagined | executed | failure classes |")
    print("|---|---|---|---|---|")
    for name, path in benches:
        r = json.load(open(path))
        methods = r["methods"]
        m = methods["simip"] if isinstance(methods, dict) else methods[0]
        fc = ", ".join(f"{k} {v}" for k, v in sorted(m.get("failure_classes", {}).items(),
                                                       key=lambda kv: -kv[1]))
        print(f"| {name} | {m['runs']} | {100 * m['plan_success_imagined']:.1f}% "
              f"| {100 * m['plan_success_executed']:.1f}% | {fc or 'none'} |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The table of docs/datasets.md's look experiment from scripts/look_experiment.sh's evals.

python3 scripts/look_table.py [OUT]   (default out/look_experiment)

mAP is COCO's bbox AP@[.50:.95] averaged over the seven task classes (the randomised networks
also know `distractor`; its AP is left out so that both rows average the same classes);
instance and affordance mIoU are `simip eval`'s over every object of the split.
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


if __name__ == "__main__":
    main()

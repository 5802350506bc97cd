#!/usr/bin/env python3
"""A tiny external planner for simip (standard library only).

It speaks simip's planner protocol (docs/protocol.md): it says which observation channels it
reads, gets one observation (files: depth, instance and part images, the camera model), and
answers with a plan. Its rule is simple on purpose: every object outside the box goes, as it
lies, to the middle of a free compartment, largest object first. It never rotates, flips or
stacks, so scenes that need those fail — which is what a benchmark is for.

    simip bench --planner-cmd "python3 examples/planners/one_per_compartment.py" --scenes 20
"""
import json
import sys
from array import array


def read_pgm(path):
    """Netpbm P5, 8- or 16-bit (big-endian): (width, height, flat list of values)."""
    with open(path, "rb") as f:
        data = f.read()
    tokens, pos = [], 0
    while len(tokens) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        start = pos
        while not data[pos:pos + 1].isspace():
            pos += 1
        tokens.append(data[start:pos])
    pos += 1  # the single whitespace after maxval
    w, h, maxval = int(tokens[1]), int(tokens[2]), int(tokens[3])
    if maxval < 256:
        return w, h, list(data[pos:pos + w * h])
    values = array("H")
    values.frombytes(data[pos:pos + 2 * w * h])
    if sys.byteorder == "little":
        values.byteswap()
    return w, h, values


def read_f32(path):
    values = array("f")
    with open(path, "rb") as f:
        values.frombytes(f.read())
    if sys.byteorder != "little":
        values.byteswap()
    return values


def unproject(camera, u, v, depth):
    """World point seen at pixel (u, v) at optical-axis depth `depth` (OpenCV camera axes)."""
    k = camera["K"]
    x = (u - k[0][2]) / k[0][0] * depth
    y = (v - k[1][2]) / k[1][1] * depth
    m = camera["X_WC"]
    return [m[r][0] * x + m[r][1] * y + m[r][2] * depth + m[r][3] for r in range(3)]


def plan(obs):
    cam, w = obs["camera"], obs["width"]
    d = obs["dir"] + "/"
    _, _, inst = read_pgm(d + obs["instance"])
    _, _, part = read_pgm(d + obs["part"])
    depth = read_f32(d + obs["depth"])

    # The box is the instance whose pixels carry compartment numbers (its floors).
    box_id = next((inst[i] for i in range(len(part)) if part[i]), None)
    # Every 2nd pixel is plenty: world points of each object's top and of each compartment floor.
    objects, floors = {}, {}
    for i in range(0, len(inst), 2):
        z = depth[i]
        if z <= 0:
            continue
        u, v = i % w, i // w
        if part[i]:
            floors.setdefault(part[i], []).append(unproject(cam, u, v, z))
        elif inst[i] and inst[i] != box_id:
            objects.setdefault(inst[i], []).append((u, v, z))

    def extent(points):
        xs, ys = [p[0] for p in points], [p[1] for p in points]
        return min(xs), max(xs), min(ys), max(ys)

    compartments = {}
    for k, pts in floors.items():
        x0, x1, y0, y1 = extent(pts)
        z = sorted(p[2] for p in pts)[len(pts) // 2]
        compartments[k] = {"box": (x0, x1, y0, y1), "centre": [(x0 + x1) / 2, (y0 + y1) / 2, z],
                           "free": True}

    outside = []
    for oid, px in objects.items():
        pts = [unproject(cam, u, v, z) for (u, v, z) in px]
        x0, x1, y0, y1 = extent(pts)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        inside = None
        for k, c in compartments.items():
            bx0, bx1, by0, by1 = c["box"]
            if bx0 - 0.01 <= cx <= bx1 + 0.01 and by0 - 0.01 <= cy <= by1 + 0.01:
                inside = k
        if inside is not None:
            compartments[inside]["free"] = False
            continue
        # Grasp at the pixel nearest the mask's centre, at the depth seen there.
        mu = sum(p[0] for p in px) / len(px)
        mv = sum(p[1] for p in px) / len(px)
        u, v, z = min(px, key=lambda p: (p[0] - mu) ** 2 + (p[1] - mv) ** 2)
        outside.append({"id": oid, "size": (x1 - x0, y1 - y0), "grasp": unproject(cam, u, v, z),
                        "centre": [cx, cy, 0.0]})

    steps = []
    for o in sorted(outside, key=lambda o: -o["size"][0] * o["size"][1]):
        fits = [k for k, c in compartments.items() if c["free"]
                and c["box"][1] - c["box"][0] > o["size"][0] + 0.004
                and c["box"][3] - c["box"][2] > o["size"][1] + 0.004]
        if not fits:
            continue
        k = max(fits, key=lambda k: (compartments[k]["box"][1] - compartments[k]["box"][0]) *
                (compartments[k]["box"][3] - compartments[k]["box"][2]))
        compartments[k]["free"] = False
        name = obs.get("names", {}).get("objects", {}).get(str(o["id"]), "")
        # The footprint centre it believes (the seen top's extent on the table) goes onto the
        # compartment's centre; simip moves the gripper by the same offset (docs/protocol.md).
        step = {"grasp_world": [round(c, 4) for c in o["grasp"]],
                "object_world": [round(c, 4) for c in o["centre"]],
                "place_world": [round(c, 4) for c in compartments[k]["centre"]],
                "rotate_deg": 0, "flip": False}
        if name:
            step["object"] = name
        steps.append(step)
    status = "solved" if len(steps) == len(outside) else "no_valid_action"
    if not outside:
        status = "already_packed"
    return {"status": status, "steps": steps}


def main():
    print(json.dumps({"protocol": "simip-planner/2",
                      "channels": ["depth", "instance", "part", "names"]}), flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        if request.get("type") != "plan":
            continue
        try:
            reply = {"plan": plan(request["observation"])}
        except Exception as e:  # say what went wrong instead of dying silently
            reply = {"error": "%s: %s" % (type(e).__name__, e)}
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    main()

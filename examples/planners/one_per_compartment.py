#!/usr/bin/env python3
"""A tiny external planner for simip (standard library only).

It speaks simip's planner protocol (docs/protocol.md): it says which observation channels it
reads, gets one observation (files: depth, instance and part images, the camera model), and
answers with a plan. Its rule is simple on purpose: every object outside the box goes to the
middle of a free compartment, its long side turned along the compartment's (a small search
puts as many objects as fit, largest first, tightest compartment first). It never flips or
stacks, so scenes that need those (flip_needed, stack_apple_in_cup, stack_cup_in_can) fail —
which is what a benchmark is for; what another object holds (an apple in a cup) travels with
it. Of the 17 scenarios in scenes/ (scenes/examples/ aside) it passes 13; it cannot do
flip_needed, seven_objects (needs a stack), stack_apple_in_cup and stack_cup_in_can.

    simip bench --planner-cmd "python3 examples/planners/one_per_compartment.py" --scenes 20

With --closed-loop it re-plans from the render after every executed step (simip-planner/3).
"""
import json
import math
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


MARGIN = 0.001  # metres of room an object needs in a compartment (what it is seen to need; the
# seen sizes run a millimetre or two over the true ones, the seen compartments under)


def footprint(points, span=None):
    """Principal axes of world points on the table: (angle of the long side in degrees,
    length, width, centre) — the oriented rectangle that `span` (default: the points) covers
    along the points' axes."""
    n = len(points)
    mx = sum(p[0] for p in points) / n
    my = sum(p[1] for p in points) / n
    sxx = sum((p[0] - mx) ** 2 for p in points) / n
    syy = sum((p[1] - my) ** 2 for p in points) / n
    sxy = sum((p[0] - mx) * (p[1] - my) for p in points) / n
    a = 0.5 * math.atan2(2 * sxy, sxx - syy)
    ca, sa = math.cos(a), math.sin(a)
    span = points if span is None else span
    us = [(p[0] - mx) * ca + (p[1] - my) * sa for p in span]
    vs = [-(p[0] - mx) * sa + (p[1] - my) * ca for p in span]
    u0, u1, v0, v1 = min(us), max(us), min(vs), max(vs)
    length, width = u1 - u0, v1 - v0
    cu, cv = (u0 + u1) / 2, (v0 + v1) / 2
    centre = (mx + cu * ca - cv * sa, my + cu * sa + cv * ca)
    if width > length:
        length, width, a = width, length, a + math.pi / 2
    return math.degrees(a), length, width, centre


def unproject_to_height(camera, u, v, z):
    """World point where the ray through pixel (u, v) meets the horizontal plane at height z."""
    k, m = camera["K"], camera["X_WC"]
    d = [(u - k[0][2]) / k[0][0], (v - k[1][2]) / k[1][1], 1.0]
    ray = [sum(m[r][c] * d[c] for c in range(3)) for r in range(3)]
    origin = [m[r][3] for r in range(3)]
    s = (z - origin[2]) / ray[2]
    return [origin[r] + s * ray[r] for r in range(3)]


def plan(obs):
    cam, w = obs["camera"], obs["width"]
    d = obs["dir"] + "/"
    _, _, inst = read_pgm(d + obs["instance"])
    _, _, part = read_pgm(d + obs["part"])
    depth = read_f32(d + obs["depth"])

    # The box is the instance whose pixels carry compartment numbers (its floors).
    box_id = next((inst[i] for i in range(len(part)) if part[i]), None)
    # Every 2nd pixel is plenty: world points of each object's top and of each compartment floor.
    objects, floors, box_heights = {}, {}, []
    for i in range(0, len(inst), 2):
        z = depth[i]
        if z <= 0:
            continue
        u, v = i % w, i // w
        if part[i]:
            floors.setdefault(part[i], []).append((u, v, unproject(cam, u, v, z)))
        elif inst[i] == box_id:
            box_heights.append(unproject(cam, u, v, z)[2])
        elif inst[i]:
            objects.setdefault(inst[i], []).append((u, v, z))

    def extent(points):
        xs, ys = [p[0] for p in points], [p[1] for p in points]
        return min(xs), max(xs), min(ys), max(ys)

    # A wall hides the floor next to it on the side towards the camera's axis; where the floor
    # is hidden, its edge in the image is the wall's top: seen at rim height, the same pixels
    # give the compartment's real extent there. So each compartment spans its floor pixels
    # seen at floor height and at rim height.
    box_heights.sort()
    rim = box_heights[int(0.9 * (len(box_heights) - 1))] if box_heights else 0.0
    compartments = {}
    for k, seen in floors.items():
        pts = [p for (_, _, p) in seen]
        z = sorted(p[2] for p in pts)[len(pts) // 2]
        both = pts + [unproject_to_height(cam, u, v, rim) for (u, v, _) in seen]
        angle, length, width, centre = footprint(pts, both)
        compartments[k] = {"box": extent(both), "angle": angle, "size": (length, width),
                           "centre": [centre[0], centre[1], z], "free": True}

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
        angle, length, width, centre = footprint(pts)
        # Grasp at the pixel nearest the mask's centre, at the depth seen there.
        mu = sum(p[0] for p in px) / len(px)
        mv = sum(p[1] for p in px) / len(px)
        u, v, z = min(px, key=lambda p: (p[0] - mu) ** 2 + (p[1] - mv) ** 2)
        outside.append({"id": oid, "angle": angle, "size": (length, width), "extent": (x0, x1, y0, y1),
                        "grasp": unproject(cam, u, v, z), "centre": [centre[0], centre[1], 0.0]})

    # An object seen within another's outline (an apple in a cup) goes where its container
    # goes: it is not planned on its own.
    def within(a, b):
        (ax, ay), ext = a["centre"][:2], b["extent"]
        return a is not b and ext[0] <= ax <= ext[1] and ext[2] <= ay <= ext[3] and \
            a["size"][0] * a["size"][1] < b["size"][0] * b["size"][1]
    outside = [o for o in outside if not any(within(o, b) for b in outside)]

    def turn(o, c):
        """Degrees that lay the object's long side along the compartment's, if it then fits."""
        (ol, ow), (cl, cw) = o["size"], c["size"]
        if ol + MARGIN > cl or ow + MARGIN > cw:
            return None
        t = c["angle"] - o["angle"]
        while t > 90:
            t -= 180
        while t <= -90:
            t += 180
        return t

    # A tiny search: put as many objects as possible, each in a free compartment it fits
    # (largest objects first, and among compartments the tightest first).
    order = sorted(outside, key=lambda o: -o["size"][0] * o["size"][1])
    free = sorted((k for k, c in compartments.items() if c["free"]),
                  key=lambda k: compartments[k]["size"][0] * compartments[k]["size"][1])
    best = []

    def search(i, used, chosen):
        nonlocal best
        if len(chosen) > len(best):
            best = list(chosen)
        if i == len(order) or len(chosen) + len(order) - i <= len(best):
            return
        for k in free:
            if k in used:
                continue
            t = turn(order[i], compartments[k])
            if t is not None:
                chosen.append((order[i], k, t))
                search(i + 1, used | {k}, chosen)
                chosen.pop()
        search(i + 1, used, chosen)

    search(0, frozenset(), [])
    steps = []
    for o, k, t in best:
        name = obs.get("names", {}).get("objects", {}).get(str(o["id"]), "")
        # The footprint centre it believes (the seen top's extent on the table) goes onto the
        # compartment's centre, turned by `t`; simip moves the gripper by the same offset
        # (docs/protocol.md).
        step = {"grasp_world": [round(c, 4) for c in o["grasp"]],
                "object_world": [round(c, 4) for c in o["centre"]],
                "place_world": [round(c, 4) for c in compartments[k]["centre"]],
                "rotate_deg": round(t, 2), "flip": False}
        if name:
            step["object"] = name
        steps.append(step)
    status = "solved" if len(steps) == len(outside) else "no_valid_action"
    if not outside:
        status = "already_packed"
    return {"status": status, "steps": steps}


def main():
    # With --closed-loop it speaks simip-planner/3: after every executed step it gets the new
    # observation and plans again from it (an object that fell where it was not meant to go is
    # seen, and planned for, again).
    closed_loop = "--closed-loop" in sys.argv[1:]
    print(json.dumps({"protocol": "simip-planner/3" if closed_loop else "simip-planner/2",
                      "channels": ["depth", "instance", "part", "names"]}), flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        if request.get("type") not in ("plan", "observe"):
            continue
        try:
            reply = {"plan": plan(request["observation"])}
        except Exception as e:  # say what went wrong instead of dying silently
            reply = {"error": "%s: %s" % (type(e).__name__, e)}
        print(json.dumps(reply), flush=True)


if __name__ == "__main__":
    main()

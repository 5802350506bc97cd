#!/usr/bin/env python3
"""Writes the example mesh assets of assets/examples/ (meshes, a texture and their JSON).

Every mesh is made here from numbers, nothing is downloaded: a mug with a handle (OBJ, mm), a
bottle (PLY with vertex colours, m), a tray (STL, mm, y up) and a textured box (OBJ + MTL +
PNG, cm). Run from anywhere: python3 scripts/make_example_assets.py [OUT_DIR]
"""
import json
import math
import os
import struct
import sys
import zlib

SEGMENTS = 48


def revolve(profile, segments=SEGMENTS):
    """Closed surface of revolution about z of a closed (r, z) polyline, outward faces.

    The profile runs so that the solid lies to its left (counter-clockwise in the r-z plane);
    points with r == 0 become one vertex on the axis.
    """
    verts, faces, ring_of = [], [], []
    for r, z in profile:
        if r == 0:
            ring_of.append([len(verts)] * segments)
            verts.append((0.0, 0.0, z))
        else:
            ring = []
            for k in range(segments):
                t = 2 * math.pi * k / segments
                ring.append(len(verts))
                verts.append((r * math.cos(t), r * math.sin(t), z))
            ring_of.append(ring)
    n = len(profile)
    for i in range(n):
        a, b = ring_of[i], ring_of[(i + 1) % n]
        for k in range(segments):
            k1 = (k + 1) % segments
            quad = [a[k], b[k], b[k1], a[k1]]
            for tri in ([quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]):
                if len(set(tri)) == 3:
                    faces.append(tri)
    return verts, faces


def torus_arc(R, r, centre, a0, a1, n_major=16, n_minor=12):
    """A closed piece of torus in the x-z plane (the handle): capped at both ends."""
    cx, cy, cz = centre
    verts, faces = [], []
    rings = []
    for i in range(n_major + 1):
        u = a0 + (a1 - a0) * i / n_major
        ring = []
        for j in range(n_minor):
            v = 2 * math.pi * j / n_minor
            d = R + r * math.cos(v)
            ring.append(len(verts))
            verts.append((cx + d * math.cos(u), cy + r * math.sin(v), cz + d * math.sin(u)))
        rings.append(ring)
    for i in range(n_major):
        for j in range(n_minor):
            j1 = (j + 1) % n_minor
            a, b, c, d = rings[i][j], rings[i + 1][j], rings[i + 1][j1], rings[i][j1]
            faces += [[a, d, c], [a, c, b]]
    for end, flip in ((0, True), (n_major, False)):
        u = a0 + (a1 - a0) * end / n_major
        centre_idx = len(verts)
        verts.append((cx + R * math.cos(u), cy, cz + R * math.sin(u)))
        ring = rings[end]
        for j in range(n_minor):
            tri = [centre_idx, ring[j], ring[(j + 1) % n_minor]]
            faces.append(tri[::-1] if not flip else tri)
    return verts, faces


def orient_outward(verts, faces):
    """Flips faces so that the signed volume of each closed piece is positive."""
    vol = 0.0
    for a, b, c in faces:
        ax, ay, az = verts[a]
        bx, by, bz = verts[b]
        cx, cy, cz = verts[c]
        vol += (ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx))
    return faces if vol > 0 else [f[::-1] for f in faces]


def merge(*pieces):
    verts, faces = [], []
    for v, f in pieces:
        base = len(verts)
        verts += v
        faces += [[base + i for i in tri] for tri in f]
    return verts, faces


def write_obj(path, verts, faces, mtl=None, material=None, uvs=None, group="body"):
    with open(path, "w") as f:
        f.write("# made by scripts/make_example_assets.py\n")
        if mtl:
            f.write(f"mtllib {mtl}\n")
        for x, y, z in verts:
            f.write(f"v {x:.4f} {y:.4f} {z:.4f}\n")
        if uvs:
            for u, v in uvs:
                f.write(f"vt {u:.5f} {v:.5f}\n")
        f.write(f"o {group}\n")
        if material:
            f.write(f"usemtl {material}\n")
        for tri in faces:
            if uvs:
                f.write("f " + " ".join(f"{i + 1}/{i + 1}" for i in tri) + "\n")
            else:
                f.write("f " + " ".join(str(i + 1) for i in tri) + "\n")


def write_ply(path, verts, faces, colors):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\ncomment made by scripts/make_example_assets.py\n")
        f.write(f"element vertex {len(verts)}\n")
        f.write("property float x\nproperty float y\nproperty float z\n")
        f.write("property uchar red\nproperty uchar green\nproperty uchar blue\n")
        f.write(f"element face {len(faces)}\nproperty list uchar int vertex_indices\n")
        f.write("end_header\n")
        for (x, y, z), (r, g, b) in zip(verts, colors):
            f.write(f"{x:.6f} {y:.6f} {z:.6f} {r} {g} {b}\n")
        for tri in faces:
            f.write("3 " + " ".join(map(str, tri)) + "\n")


def write_stl(path, verts, faces):
    with open(path, "wb") as f:
        f.write(b"made by scripts/make_example_assets.py".ljust(80, b" "))
        f.write(struct.pack("<I", len(faces)))
        for a, b, c in faces:
            pa, pb, pc = verts[a], verts[b], verts[c]
            u = [pb[i] - pa[i] for i in range(3)]
            v = [pc[i] - pa[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            ln = math.sqrt(sum(x * x for x in n)) or 1.0
            f.write(struct.pack("<3f", *[x / ln for x in n]))
            for p in (pa, pb, pc):
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def write_png(path, width, height, pixel):
    rows = b""
    for y in range(height):
        rows += b"\0" + bytes(c for x in range(width) for c in pixel(x, y))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def textured_box(sx, sy, sz):
    """A cuboid (bottom face at z = 0) whose six faces each map the whole texture."""
    hx, hy = sx / 2, sy / 2
    faces_def = [  # (corner list, counter-clockwise seen from outside)
        [(-hx, -hy, sz), (hx, -hy, sz), (hx, hy, sz), (-hx, hy, sz)],
        [(-hx, -hy, 0), (-hx, hy, 0), (hx, hy, 0), (hx, -hy, 0)],
        [(-hx, -hy, 0), (hx, -hy, 0), (hx, -hy, sz), (-hx, -hy, sz)],
        [(hx, hy, 0), (-hx, hy, 0), (-hx, hy, sz), (hx, hy, sz)],
        [(hx, -hy, 0), (hx, hy, 0), (hx, hy, sz), (hx, -hy, sz)],
        [(-hx, hy, 0), (-hx, -hy, 0), (-hx, -hy, sz), (-hx, hy, sz)],
    ]
    verts, uvs, faces = [], [], []
    for quad in faces_def:
        base = len(verts)
        verts += quad
        uvs += [(0, 0), (1, 0), (1, 1), (0, 1)]
        faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return verts, faces, uvs


def asset(name, cls, shape, color, mass, extra=None):
    a = {"format": "simip-asset/1", "name": name, "class": cls, "shape": shape,
         "color": color, "mass_kg": mass, "friction": 0.7, "rolling_friction": 0.002,
         "restitution": 0.05}
    a.update(extra or {})
    return a


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    final = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "assets", "examples")
    os.makedirs(final, exist_ok=True)
    # Everything is written beside the folder first, then each file replaces its old version at
    # once: a reader of the folder (a test, a running simip) never sees a half-written mesh.
    out = os.path.join(final, f".tmp-{os.getpid()}")
    os.makedirs(out, exist_ok=True)
    assets = []

    # The mug: a cup body (outer radius 40 mm, 95 mm high, 4 mm wall, 6 mm floor) and a handle.
    body = revolve([(0, 0), (40, 0), (40, 95), (36, 95), (36, 6), (0, 6)])
    body = (body[0], orient_outward(*body))
    handle = torus_arc(26, 5.5, (40, 0, 50), -math.pi / 2 * 0.95, math.pi / 2 * 0.95)
    handle = (handle[0], orient_outward(*handle))
    write_obj(os.path.join(out, "mug.obj"), *merge(body, handle), mtl="mug.mtl", material="glaze")
    with open(os.path.join(out, "mug.mtl"), "w") as f:
        f.write("# made by scripts/make_example_assets.py\nnewmtl glaze\nKd 0.85 0.25 0.20\n")
    assets.append(asset("mug", "cup", {"type": "mesh", "visual": "mug.obj", "unit": "mm",
                                       "collision": "decompose"}, [0.85, 0.25, 0.2], 0.3))

    # The bottle: solid, 64 mm wide, 150 mm high, with a neck; coloured by vertex (PLY, metres).
    prof = [(0, 0), (0.032, 0), (0.032, 0.095), (0.026, 0.11), (0.013, 0.125), (0.013, 0.15),
            (0, 0.15)]
    bv, bf = revolve(prof)
    bf = orient_outward(bv, bf)
    colors = [(40, 140, 60) if z < 0.1 else (230, 230, 225) for _, _, z in bv]
    write_ply(os.path.join(out, "bottle.ply"), bv, bf, colors)
    assets.append(asset("bottle", "can", {"type": "mesh", "visual": "bottle.ply", "unit": "m",
                                          "collision": "hull"}, [0.2, 0.55, 0.25], 0.35))

    # The tray: 150 × 110 mm, a 4 mm floor and a 12 mm lip, written y up (as many tools do).
    def tray_mesh():
        outer, inner, h, floor = (75.0, 55.0), (69.0, 49.0), 16.0, 4.0
        pts = []  # a closed box-with-a-recess built from two boxes' faces
        def quad(a, b, c, d):
            base = len(pts)
            pts.extend([a, b, c, d])
            return [[base, base + 1, base + 2], [base, base + 2, base + 3]]
        ox, oy = outer
        ix, iy = inner
        f = []
        f += quad((-ox, -oy, 0), (-ox, oy, 0), (ox, oy, 0), (ox, -oy, 0))  # bottom
        f += quad((-ox, -oy, 0), (ox, -oy, 0), (ox, -oy, h), (-ox, -oy, h))
        f += quad((ox, oy, 0), (-ox, oy, 0), (-ox, oy, h), (ox, oy, h))
        f += quad((ox, -oy, 0), (ox, oy, 0), (ox, oy, h), (ox, -oy, h))
        f += quad((-ox, oy, 0), (-ox, -oy, 0), (-ox, -oy, h), (-ox, oy, h))
        # rim (four strips between outer and inner outlines at z = h)
        f += quad((-ox, -oy, h), (ox, -oy, h), (ix, -iy, h), (-ix, -iy, h))
        f += quad((ox, -oy, h), (ox, oy, h), (ix, iy, h), (ix, -iy, h))
        f += quad((ox, oy, h), (-ox, oy, h), (-ix, iy, h), (ix, iy, h))
        f += quad((-ox, oy, h), (-ox, -oy, h), (-ix, -iy, h), (-ix, iy, h))
        # inner walls (facing inwards) and the floor of the recess
        f += quad((-ix, -iy, floor), (-ix, -iy, h), (ix, -iy, h), (ix, -iy, floor))
        f += quad((ix, iy, floor), (ix, iy, h), (-ix, iy, h), (-ix, iy, floor))
        f += quad((ix, -iy, floor), (ix, -iy, h), (ix, iy, h), (ix, iy, floor))
        f += quad((-ix, iy, floor), (-ix, iy, h), (-ix, -iy, h), (-ix, -iy, floor))
        f += quad((-ix, -iy, floor), (ix, -iy, floor), (ix, iy, floor), (-ix, iy, floor))
        return pts, f
    tv, tf = tray_mesh()
    tv_yup = [(x, z, -y) for x, y, z in tv]  # z up -> y up: (x, y, z) -> (x, z, -y)
    write_stl(os.path.join(out, "tray.stl"), tv_yup, tf)
    assets.append(asset("tray", "plate", {"type": "mesh", "visual": "tray.stl", "unit": "mm",
                                          "up": "y", "collision": "decompose"},
                        [0.55, 0.55, 0.6], 0.25))

    # The textured box: 12 × 7 × 5 cm, every face showing a label texture (OBJ + MTL + PNG, cm).
    xv, xf, xuv = textured_box(12.0, 7.0, 5.0)
    write_obj(os.path.join(out, "crate.obj"), xv, xf, mtl="crate.mtl", material="label", uvs=xuv)
    with open(os.path.join(out, "crate.mtl"), "w") as f:
        f.write("# made by scripts/make_example_assets.py\nnewmtl label\nKd 1 1 1\n"
                "map_Kd crate.png\n")

    def label(x, y):
        stripe = (x // 16 + y // 16) % 2
        border = x < 6 or y < 6 or x > 121 or y > 121
        if border:
            return (30, 30, 30)
        return (235, 180, 40) if stripe else (40, 90, 200)
    write_png(os.path.join(out, "crate.png"), 128, 128, label)
    assets.append(asset("crate", "cuboid", {"type": "mesh", "visual": "crate.obj", "unit": "cm",
                                            "collision": "hull"}, [0.8, 0.8, 0.8], 0.3,
                        {"poses": "auto"}))

    for a in assets:
        with open(os.path.join(out, a["name"] + ".json"), "w") as f:
            f.write(json.dumps(a, indent=2) + "\n")
    for name in sorted(os.listdir(out)):
        os.replace(os.path.join(out, name), os.path.join(final, name))
    os.rmdir(out)
    print(f"wrote {len(assets)} assets to {os.path.relpath(final)}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""`simip generate --format coco,bop` read back with bop_toolkit's loaders (bop_inout.py).

Every file loads; each GT's model (its PLY, posed with cam_R_m2c / cam_t_m2c and projected
with cam_K by a small z-buffer rasteriser) reproduces `mask`, the z-buffer of all GTs of the
image reproduces `mask_visib`, and the depth image lies on the posed models; scene_gt_info
agrees with the masks and the depth; the world poses composed from cam_*_w2c and cam_*_m2c
agree across the cameras of a capture and with the COCO annotations' X_WO.

Usage: bop_test.py SIMIP WORKDIR. Prints the figures docs/datasets.md quotes.
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bop_inout as inout  # noqa: E402

SEED = 7
SCENES = 6
CAMERAS = ["top", "side0", "side1", "side2", "side3"]
MIN_IOU = 0.95  # mask and mask_visib against the rasterised models
MIN_VISIB_PX = 50  # mask_visib is compared where px_count_visib reaches this
DEPTH_TOL_MM = 2.0
MIN_DEPTH_FRACTION = 0.99  # of an object's visible pixels within DEPTH_TOL_MM of its model

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def rasterise(pts_c, faces, K, width, height):
    """Depth (mm; inf where the model is not) of the triangles `faces` of points `pts_c` (camera
    frame, mm, z forward), the pixel centres at integer coordinates (u = fx x / z + cx)."""
    depth = np.full(width * height, np.inf)
    z = pts_c[:, 2]
    u = K[0, 0] * pts_c[:, 0] / z + K[0, 1] * pts_c[:, 1] / z + K[0, 2]
    v = K[1, 1] * pts_c[:, 1] / z + K[1, 2]
    f = faces.astype(np.int64)
    u0, u1, u2 = u[f[:, 0]], u[f[:, 1]], u[f[:, 2]]
    v0, v1, v2 = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    iz0, iz1, iz2 = 1 / z[f[:, 0]], 1 / z[f[:, 1]], 1 / z[f[:, 2]]
    area = (u1 - u0) * (v2 - v0) - (u2 - u0) * (v1 - v0)
    x_lo = np.maximum(np.ceil(np.minimum(np.minimum(u0, u1), u2)), 0).astype(np.int64)
    x_hi = np.minimum(np.floor(np.maximum(np.maximum(u0, u1), u2)), width - 1).astype(np.int64)
    y_lo = np.maximum(np.ceil(np.minimum(np.minimum(v0, v1), v2)), 0).astype(np.int64)
    y_hi = np.minimum(np.floor(np.maximum(np.maximum(v0, v1), v2)), height - 1).astype(np.int64)
    nx, ny = x_hi - x_lo + 1, y_hi - y_lo + 1
    keep = np.nonzero((nx > 0) & (ny > 0) & (np.abs(area) > 1e-12) & (z[f].min(axis=1) > 0))[0]
    counts = (nx * ny)[keep]
    # Every (triangle, pixel of its bounding box) pair, in chunks of about 4M pairs.
    start = 0
    while start < len(keep):
        end = start + max(1, np.searchsorted(np.cumsum(counts[start:]), 4_000_000))
        t = np.repeat(keep[start:end], counts[start:end])
        first = np.repeat(np.cumsum(counts[start:end]) - counts[start:end], counts[start:end])
        local = np.arange(len(t)) - first
        px = x_lo[t] + local % nx[t]
        py = y_lo[t] + local // nx[t]
        w0 = ((u1[t] - px) * (v2[t] - py) - (u2[t] - px) * (v1[t] - py)) / area[t]
        w1 = ((u2[t] - px) * (v0[t] - py) - (u0[t] - px) * (v2[t] - py)) / area[t]
        w2 = 1 - w0 - w1
        inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
        t, px, py = t[inside], px[inside], py[inside]
        # Screen-space barycentrics interpolate 1/z.
        d = 1 / (w0[inside] * iz0[t] + w1[inside] * iz1[t] + w2[inside] * iz2[t])
        np.minimum.at(depth, py * width + px, d)
        start = end
    return depth.reshape(height, width)


def iou(a, b):
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


def bop_bbox(mask):
    """bop_toolkit's misc.calc_2d_bbox of a mask's pixels; -1s when empty."""
    ys, xs = mask.nonzero()
    if len(xs) == 0:
        return [-1, -1, -1, -1]
    return [int(xs.min()), int(ys.min()), int(xs.max() - xs.min()), int(ys.max() - ys.min())]


def pose(R, t):
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = np.asarray(t).ravel()
    return X


def main():
    simip, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    out = os.path.join(work, "ds")
    cmd = [simip, "generate", "--out", out, "--scenes", str(SCENES), "--captures-per-scene", "1",
           "--cameras", "all", "--format", "coco,bop", "--seed", str(SEED), "--quiet"]
    print("$", " ".join(["simip"] + cmd[1:]))
    subprocess.run(cmd, check=True)
    check(subprocess.run([simip, "verify", out, "--quiet"]).returncode == 0, "simip verify")
    bop = os.path.join(out, "bop")
    manifest = {f["path"] for f in json.load(open(os.path.join(out, "manifest.json")))["files"]}
    for root, _, names in os.walk(bop):
        for n in names:
            rel = os.path.relpath(os.path.join(root, n), out)
            check(rel in manifest, f"{rel} in the manifest")

    # Models.
    obj_names = inout.load_json(os.path.join(bop, "models", "obj_names.json"), keys_to_int=True)
    models_info = inout.load_json(os.path.join(bop, "models", "models_info.json"),
                                  keys_to_int=True)
    check(list(obj_names) == list(range(1, len(obj_names) + 1)), "obj_ids 1…n in order")
    check(list(obj_names.values()) == sorted(obj_names.values()), "obj_ids in name order")
    check(sorted(models_info) == sorted(obj_names), "models_info has every obj_id")
    models = {}
    for obj_id in obj_names:
        m = inout.load_ply(os.path.join(bop, "models", f"obj_{obj_id:06d}.ply"))
        models[obj_id] = m
        pts, info = m["pts"], models_info[obj_id]
        check("normals" in m and "faces" in m and "colors" in m, f"obj {obj_id}: normals, faces")
        check(np.allclose(np.linalg.norm(m["normals"], axis=1), 1, atol=1e-3),
              f"obj {obj_id}: unit normals")
        check(m["faces"].max() < len(pts), f"obj {obj_id}: face indices")
        lo, size = pts.min(axis=0), pts.max(axis=0) - pts.min(axis=0)
        check(np.allclose([info["min_x"], info["min_y"], info["min_z"]], lo, atol=1e-4) and
              np.allclose([info["size_x"], info["size_y"], info["size_z"]], size, atol=1e-4),
              f"obj {obj_id}: bounding box")
        u = np.unique(pts, axis=0)
        diameter = max(np.sqrt(((u[i:i + 256, None, :] - u[None, :, :]) ** 2).sum(-1)).max()
                       for i in range(0, len(u), 256))
        check(abs(info["diameter"] - diameter) < 1e-3,
              f"obj {obj_id}: diameter {info['diameter']} (brute force {diameter})")
    cam = inout.load_cam_params(os.path.join(bop, "camera.json"))

    coco = json.load(open(os.path.join(out, "annotations.json")))
    coco_images = {(im["capture"], im["camera"]): im for im in coco["images"]}
    coco_anns = {}
    for a in coco["annotations"]:
        coco_anns.setdefault(a["image_id"], []).append(a)

    mask_ious, visib_ious, depth_fractions, depth_errors, pose_errors = [], [], [], [], []
    n_images = n_gts = n_masks_checked = n_visib_checked = 0
    for split in sorted(os.listdir(bop)):
        if split == "models" or not os.path.isdir(os.path.join(bop, split)):
            continue
        for scene in sorted(os.listdir(os.path.join(bop, split))):
            sdir = os.path.join(bop, split, scene)
            scene_id = int(scene)
            scene_camera = inout.load_scene_camera(os.path.join(sdir, "scene_camera.json"))
            scene_gt = inout.load_scene_gt(os.path.join(sdir, "scene_gt.json"))
            gt_info = inout.load_json(os.path.join(sdir, "scene_gt_info.json"), keys_to_int=True)
            check(list(scene_camera) == sorted(scene_camera) == sorted(scene_gt) == list(scene_gt)
                  == list(gt_info), f"{split}/{scene}: image ids in numeric order")
            check(sorted(scene_camera) == list(range(len(CAMERAS))),
                  f"{split}/{scene}: one image per camera")
            X_WO_first = None
            for im_id in scene_camera:
                n_images += 1
                c = scene_camera[im_id]
                K, capture, camera = c["cam_K"], scene_id, CAMERAS[im_id % len(CAMERAS)]
                coco_im = coco_images[(capture, camera)]
                check(coco_im["split"] == split, f"{split}/{scene}/{im_id}: split")
                X_CW = pose(c["cam_R_w2c"], c["cam_t_w2c"])
                X_WC_coco = np.array(coco_im["camera_model"]["X_WC"])
                X_WC_coco[:3, 3] *= 1000
                check(np.allclose(X_CW @ X_WC_coco, np.eye(4), atol=1e-6),
                      f"{split}/{scene}/{im_id}: cam_*_w2c = inverse of the COCO X_WC")
                check(np.allclose(K, coco_im["camera_model"]["K"]), f"{im_id}: cam_K")
                if camera == "top":
                    check(np.allclose(K, cam["K"]) and cam["depth_scale"] == c["depth_scale"],
                          f"{split}/{scene}/{im_id}: camera.json")
                rgb_path = os.path.join(sdir, "rgb", f"{im_id:06d}.png")
                rgb = inout.load_im(rgb_path)
                h, w = rgb.shape[:2]
                check((w, h) == (coco_im["width"], coco_im["height"]), f"{im_id}: image size")
                coco_rgb = os.path.join(out, coco_im["file_name"])
                check(open(rgb_path, "rb").read() == open(coco_rgb, "rb").read(),
                      f"{split}/{scene}/{im_id}: rgb = the COCO rgb bytes")
                depth = inout.load_depth(os.path.join(sdir, "depth", f"{im_id:06d}.png"))
                depth *= c["depth_scale"]
                coco_depth = inout.load_depth(os.path.join(out, coco_im["depth_file"]))
                check(np.array_equal(depth > 0, coco_depth > 0) and
                      np.abs(depth - coco_depth).max() <= 0.5 + 1e-3,
                      f"{split}/{scene}/{im_id}: depth = the COCO depth (mm) within 0.5 mm")

                gts, infos = scene_gt[im_id], gt_info[im_id]
                check(len(gts) == len(infos), f"{im_id}: as many gt_info as gt")
                raster, X_WO = [], []
                for gt in gts:
                    n_gts += 1
                    m = models[gt["obj_id"]]
                    pts_c = (gt["cam_R_m2c"] @ m["pts"].T + gt["cam_t_m2c"]).T
                    raster.append(rasterise(pts_c, m["faces"], K, w, h))
                    X_WO.append(np.linalg.inv(X_CW) @ pose(gt["cam_R_m2c"], gt["cam_t_m2c"]))
                # The world poses are the same from every camera of the capture.
                if X_WO_first is None:
                    X_WO_first = X_WO
                else:
                    check(len(X_WO) == len(X_WO_first), f"{im_id}: the same GTs in every view")
                    for a, b in zip(X_WO, X_WO_first):
                        pose_errors.append(np.abs(a - b).max())
                # Each COCO annotation's object is a GT with its pose.
                for a in coco_anns.get(coco_im["id"], []):
                    X = np.array(a["X_WO"])
                    X[:3, 3] *= 1000
                    err = min(np.abs(X - Y).max() for Y in X_WO) if X_WO else np.inf
                    pose_errors.append(err)
                    check(err < 1e-3, f"{im_id}: COCO object {a['name']} is a GT ({err})")
                zbuf = np.stack(raster) if raster else np.zeros((0, h, w))
                nearest = np.argmin(zbuf, axis=0) if raster else None
                hit = np.isfinite(zbuf.min(axis=0)) if raster else None
                for gt_id, (gt, info) in enumerate(zip(gts, infos)):
                    name = f"{im_id:06d}_{gt_id:06d}.png"
                    mask = inout.load_im(os.path.join(sdir, "mask", name))
                    visib = inout.load_im(os.path.join(sdir, "mask_visib", name))
                    check(mask.dtype == np.uint8 and set(np.unique(mask)) <= {0, 255} and
                          set(np.unique(visib)) <= {0, 255}, f"{name}: 0/255 masks")
                    mask, visib = mask > 0, visib > 0
                    where = f"{split}/{scene}/{name}"
                    check(not (visib & ~mask).any(), f"{where}: mask_visib inside mask")
                    all_px, vis_px = np.count_nonzero(mask), np.count_nonzero(visib)
                    check(info["px_count_all"] == all_px, f"{where}: px_count_all")
                    check(info["px_count_visib"] == vis_px, f"{where}: px_count_visib")
                    check(info["px_count_valid"] == np.count_nonzero(mask & (depth > 0)),
                          f"{where}: px_count_valid")
                    check(abs(info["visib_fract"] - (vis_px / all_px if all_px else 0)) < 1e-12,
                          f"{where}: visib_fract")
                    check(info["bbox_obj"] == bop_bbox(mask), f"{where}: bbox_obj")
                    check(info["bbox_visib"] == bop_bbox(visib), f"{where}: bbox_visib")
                    model_mask = np.isfinite(raster[gt_id])
                    if all_px or model_mask.any():
                        n_masks_checked += 1
                        mask_ious.append(iou(mask, model_mask))
                        check(mask_ious[-1] >= MIN_IOU,
                              f"{where}: mask IoU {mask_ious[-1]:.3f} ({all_px} px)")
                    if vis_px >= MIN_VISIB_PX:
                        n_visib_checked += 1
                        visib_ious.append(iou(visib, hit & (nearest == gt_id)))
                        check(visib_ious[-1] >= MIN_IOU,
                              f"{where}: mask_visib IoU {visib_ious[-1]:.3f} ({vis_px} px)")
                        on = visib & model_mask
                        err = np.abs(depth[on] - raster[gt_id][on])
                        depth_errors.append(np.median(err))
                        depth_fractions.append(np.count_nonzero(err <= DEPTH_TOL_MM) / vis_px)
                        check(depth_fractions[-1] >= MIN_DEPTH_FRACTION,
                              f"{where}: {depth_fractions[-1]:.3f} of the visible pixels' depth "
                              f"within {DEPTH_TOL_MM} mm of the model")

    check(n_images == SCENES * len(CAMERAS), f"{n_images} images (want {SCENES * len(CAMERAS)})")
    print(f"{n_images} images, {n_gts} GTs, {len(models)} models")
    print(f"mask vs rasterised model: {n_masks_checked} GTs, min IoU {min(mask_ious):.4f}, "
          f"median {np.median(mask_ious):.4f}")
    print(f"mask_visib vs z-buffer of the image's GTs (px_count_visib >= {MIN_VISIB_PX}): "
          f"{n_visib_checked} GTs, min IoU {min(visib_ious):.4f}, median "
          f"{np.median(visib_ious):.4f}")
    print(f"depth on the posed model (visible pixels within {DEPTH_TOL_MM} mm): min "
          f"{min(depth_fractions):.4f} of an object's pixels, largest median error "
          f"{max(depth_errors):.4f} mm")
    print(f"world poses from cam_*_w2c and cam_*_m2c: largest disagreement between cameras "
          f"and with COCO X_WO {max(pose_errors):.2e} (rotation entries / mm)")
    digest = hashlib.sha256()
    for root, _, names in sorted(os.walk(bop)):
        for n in sorted(names):
            digest.update(open(os.path.join(root, n), "rb").read())
    print(f"bop/ sha256 {digest.hexdigest()[:16]}")
    if failures:
        print(f"{len(failures)} checks failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())

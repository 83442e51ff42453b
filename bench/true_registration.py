#!/usr/bin/env python3
"""True misregistration of every stitched photo of a synthetic scene (#5).

    bench/true_registration.py SCENE OUT      (OUT: a `twintex texture SCENE --out OUT` folder)

For each plane and each photo its stitching registered (report.json, `stitch.images`): where
the written, noisy calibration (SCENE/sparse; for a photo whose pose the run refined,
report.json's `poses`) puts the content of 49 points of the plane's
stitching raster, against where the true pose (SCENE/gt/photometric.json) puts it, in texels
(the mean displacement D); then what is left after the registration's shift t (|D + t|; the
rotation, below 1 degree, is left out). `held` marks a first image whose one-edge shift
registration.single_edge_max_shift did not take. Prints one row per photo and the medians.
"""
import json
import math
import sys


def rotation(q):
    w, x, y, z = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def mul(A, v):
    return [sum(A[i][k] * v[k] for k in range(3)) for i in range(3)]


def inverse(A):
    (a, b, c), (d, e, f), (g, h, i) = A
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return [[(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det],
            [(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det],
            [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det]]


def written_poses(scene):
    """The calibration as written (SCENE/sparse/images.txt): name -> (R, t), world to camera."""
    poses = {}
    lines = [l for l in open(f"{scene}/sparse/images.txt") if not l.startswith("#")]
    for k in range(0, len(lines), 2):
        t = lines[k].split()
        if len(t) >= 10:
            poses[t[9]] = (rotation([float(v) for v in t[1:5]]), [float(v) for v in t[5:8]])
    return poses


def main(scene, out):
    noisy = written_poses(scene)
    cam = [l for l in open(f"{scene}/sparse/cameras.txt") if not l.startswith("#")][0].split()
    f, cx, cy = float(cam[4]), float(cam[-2]), float(cam[-1])
    K = [[f, 0, cx], [0, f, cy], [0, 0, 1]]
    truth = json.load(open(f"{scene}/gt/photometric.json"))["views"]
    report = json.load(open(f"{out}/report.json"))
    # Photos whose pose the run refined (stitch/pose_refinement) were projected with that pose.
    refined = set()
    for q in report.get("poses", []):
        if q.get("accepted"):
            noisy[q["view"]] = (rotation(q["qvec"]), q["tvec"])
            refined.add(q["view"])
    before, after = [], []
    print(f"{'plane':>5} {'image':>5} {'view':<10} {'how':<6} {'none':>6} {'registered':>10}")
    for p in report["planes"]:
        st = p.get("stitch")
        if not st or "raster" not in st:
            continue
        r = st["raster"]
        C, u, v, tx = r["corner"], r["u"], r["v"], r["texel"]
        W, H = p["texture_size"]
        m = st["margin_texels"]
        for k, im in enumerate(st["images"]):
            Rn, tn = noisy[im["view"]]
            tp = truth[im["view"]]["true_pose"]
            Rt, tt = rotation(tp["qvec"]), tp["tvec"]
            # Texel (col, row) -> noisy pixel: K [Rn (tx u), Rn (-tx v), Rn C + tn].
            cols = [mul(Rn, [tx * a for a in u]), mul(Rn, [-tx * a for a in v]),
                    [a + b for a, b in zip(mul(Rn, C), tn)]]
            A = [mul(K, [cols[0][i] if j == 0 else cols[1][i] if j == 1 else cols[2][i]
                         for i in range(3)]) for j in range(3)]
            A = [[A[j][i] for j in range(3)] for i in range(3)]  # columns -> rows
            Ai = inverse(A)
            dx = dy = n = 0
            for a in range(7):
                for b in range(7):
                    c, rr = m + W * a / 6, m + H * b / 6
                    X = [C[i] + c * tx * u[i] - rr * tx * v[i] for i in range(3)]
                    x = mul(K, [s + t for s, t in zip(mul(Rt, X), tt)])
                    if x[2] <= 0:
                        continue
                    q = mul(Ai, x)
                    dx += q[0] / q[2] - c
                    dy += q[1] / q[2] - rr
                    n += 1
            if not n:
                continue
            dx, dy = dx / n, dy / n
            how = im["registration"]
            e = im.get("edges", {})
            if how in ("edges", "reference"):
                t = im[how]["translation_px"]
            elif how == "icp" and im["icp"].get("used"):
                t = im["icp"]["translation_px"]
            else:
                t = [0.0, 0.0]
            none, reg = math.hypot(dx, dy), math.hypot(dx + t[0], dy + t[1])
            before.append(none)
            after.append(reg)
            held = (" held" if e.get("single_edge_held") else "") + \
                (" pose refined" if im["view"] in refined else "")
            print(f"{p['id']:>5} {k:>5} {im['view']:<10} {how:<6} {none:6.1f} {reg:10.1f}{held}")
    med = lambda x: sorted(x)[len(x) // 2] if x else float("nan")
    print(f"median: none {med(before):.2f}, registered {med(after):.2f} texels ({len(after)} photos)")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

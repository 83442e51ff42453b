#!/usr/bin/env python3
"""Pose error of a synthetic scene's photos before and after the pose refinement (#5).

    bench/pose_error.py SCENE OUT [-v]   (OUT: a `twintex texture SCENE --out OUT` folder)

Per photo report.json's `poses` lists: the median image distance (px) between where the true
pose (SCENE/gt/photometric.json) and where the written calibration (SCENE/sparse), then the
pose the run used (refined where `accepted`), put points of the proxy's edges (11 per edge,
in front of the camera and inside the photo). Prints the medians over the photos; -v per photo.
"""
import json
import sys

from true_registration import rotation, written_poses


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")


def main(scene, out, verbose):
    cam = [l for l in open(f"{scene}/sparse/cameras.txt") if not l.startswith("#")][0].split()
    W, H, f, cx, cy = int(cam[2]), int(cam[3]), float(cam[4]), float(cam[-2]), float(cam[-1])
    lines = open(f"{scene}/proxy.ply").read().split("\n")
    nv = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
    nf = int(next(l for l in lines if l.startswith("element face")).split()[2])
    s = lines.index("end_header") + 1
    V = [[float(x) for x in lines[s + i].split()[:3]] for i in range(nv)]
    points = []
    for i in range(nf):
        ids = [int(x) for x in lines[s + nv + i].split()[1:]]
        for a, b in zip(ids, ids[1:] + ids[:1]):
            for k in range(11):
                u = k / 10
                points.append([V[a][j] * (1 - u) + V[b][j] * u for j in range(3)])

    def project(R, t):
        out = []
        for X in points:
            x = [sum(R[i][j] * X[j] for j in range(3)) + t[i] for i in range(3)]
            if x[2] <= 0.1:
                out.append(None)
                continue
            p = (f * x[0] / x[2] + cx, f * x[1] / x[2] + cy)
            out.append(p if 0 < p[0] < W and 0 < p[1] < H else None)
        return out

    truth = json.load(open(f"{scene}/gt/photometric.json"))["views"]
    noisy = written_poses(scene)
    before, after = [], []
    for q in json.load(open(f"{out}/report.json")).get("poses", []):
        tp = truth[q["view"]]["true_pose"]
        pt = project(rotation(tp["qvec"]), tp["tvec"])
        pn = project(*noisy[q["view"]])
        pr = project(rotation(q["qvec"]), q["tvec"])
        d = lambda a: [((u[0] - v[0]) ** 2 + (u[1] - v[1]) ** 2) ** 0.5
                       for u, v in zip(a, pt) if u and v]
        if len(d(pn)) < 5:
            continue
        before.append(median(d(pn)))
        after.append(median(d(pr)))
        if verbose:
            print(f"{q['view']:<10} {before[-1]:7.2f} {after[-1]:7.2f} "
                  f"{'refined' if q['accepted'] else 'kept'}")
    print(f"median over {len(after)} photos: written {median(before):.2f} px, "
          f"used {median(after):.2f} px; mean {sum(before) / len(before):.2f} -> "
          f"{sum(after) / len(after):.2f}; worse by > 0.5 px: "
          f"{sum(a > b + 0.5 for a, b in zip(after, before))}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], "-v" in sys.argv[3:])

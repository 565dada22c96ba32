#!/usr/bin/env python3
"""gpucv's SIFT against cv2.SIFT on pairs with known homographies (issue 18's targets).

    pip install opencv-python-headless numpy && pip install ./python
    python3 benches/features_accuracy.py --data DIR [--sk DIR]

DIR holds opencv-doc's graf1.png, graf3.png and H1to3p.xml (Debian's opencv-doc package,
usr/share/doc/opencv-doc/examples/data); --sk a folder of photographs (scikit-image's
skimage/data) to warp by three known homographies. For each pair and each detector:
keypoints in A and B; matches after Lowe's ratio test (0.75, brute force L2); correct matches
(A's point mapped by the true H within 3 px of B's); the corner error of H from
cv2.findHomography(RANSAC, 3) on those matches (mean distance of A's four corners mapped by it
and by the true H, B's pixels); and repeatability (A's keypoints whose mapped position lies
in B with a keypoint of B within 1.5 px, over those that map inside B). Then SIFT's agreement
with cv2 on each A (cv2's keypoints found by gpucv within 1 px and 10% of size; the L2
distance between the descriptors of those) and the time of both on the 1080p bench scene.
"""
import argparse
import os
import time

import cv2
import numpy as np

import gpucv


def read_h(path):
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
    node = fs.getFirstTopLevelNode()
    h = node.mat() if not node.isSeq() else None
    if h is None:  # the file holds the numbers as text
        h = np.loadtxt(path)
    return h


def warps(w, h):
    c = np.array([[1, 0, -w / 2], [0, 1, -h / 2], [0, 0, 1]])
    back = np.linalg.inv(c)
    out = []
    for deg, s, p in ((20, 0.9, 0.0), (-35, 0.7, 2e-4), (60, 1.1, -3e-4)):
        r = np.deg2rad(deg)
        m = np.array([[s * np.cos(r), -s * np.sin(r), 0], [s * np.sin(r), s * np.cos(r), 0], [p, p / 2, 1]])
        out.append((f"rot{deg}_s{s}", back @ m @ c))
    return out


def detect(name, img):
    if name == "cv2":
        return cv2.SIFT_create().detectAndCompute(img, None)
    return gpucv.SIFT_create().detectAndCompute(img, None)


def project(h, pts):
    p = np.c_[pts, np.ones(len(pts))] @ h.T
    return p[:, :2] / p[:, 2:]


def evaluate(a, b, h_true):
    rows = {}
    corners = np.array([[0, 0], [a.shape[1], 0], [a.shape[1], a.shape[0]], [0, a.shape[0]]], float)
    for name in ("cv2", "gpucv"):
        ka, da = detect(name, a)
        kb, db = detect(name, b)
        pa = np.array([k.pt for k in ka])
        pb = np.array([k.pt for k in kb])
        knn = cv2.BFMatcher(cv2.NORM_L2).knnMatch(da, db, k=2)
        good = [m[0] for m in knn if len(m) == 2 and m[0].distance < 0.75 * m[1].distance]
        src = pa[[m.queryIdx for m in good]]
        dst = pb[[m.trainIdx for m in good]]
        correct = int((np.linalg.norm(project(h_true, src) - dst, axis=1) < 3).sum())
        h_est, _ = cv2.findHomography(src, dst, cv2.RANSAC, 3.0)
        err = float(np.linalg.norm(project(h_est, corners) - project(h_true, corners), axis=1).mean()) if h_est is not None else float("inf")
        mapped = project(h_true, pa)
        inside = (mapped[:, 0] >= 0) & (mapped[:, 1] >= 0) & (mapped[:, 0] < b.shape[1]) & (mapped[:, 1] < b.shape[0])
        near = np.array([np.min(np.linalg.norm(pb - m, axis=1)) < 1.5 for m in mapped[inside]])
        rows[name] = (len(ka), len(kb), len(good), correct, err, 100.0 * near.mean() if len(near) else 0.0)
    return rows


def agreement(img):
    kc, dc = cv2.SIFT_create().detectAndCompute(img, None)
    kg, dg = gpucv.SIFT_create().detectAndCompute(img, None)
    pg = np.array([k.pt for k in kg])
    sg = np.array([k.size for k in kg])
    found, dist = 0, []
    for i, k in enumerate(kc):
        d = np.linalg.norm(pg - k.pt, axis=1)
        ok = np.where((d < 1) & (np.abs(sg / k.size - 1) < 0.1))[0]
        if len(ok):
            found += 1
            dist.append(min(np.linalg.norm(dg[j] - dc[i]) for j in ok))
    return len(kc), len(kg), 100.0 * found / max(len(kc), 1), float(np.median(dist)), float(np.max(dist))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--sk")
    args = ap.parse_args()
    pairs = []
    g1 = cv2.imread(os.path.join(args.data, "graf1.png"), cv2.IMREAD_GRAYSCALE)
    g3 = cv2.imread(os.path.join(args.data, "graf3.png"), cv2.IMREAD_GRAYSCALE)
    pairs.append(("graf1->graf3", g1, g3, read_h(os.path.join(args.data, "H1to3p.xml"))))
    if args.sk:
        for f in ("astronaut.png", "coffee.png", "chelsea.png"):
            a = cv2.imread(os.path.join(args.sk, f), cv2.IMREAD_GRAYSCALE)
            for tag, h in warps(a.shape[1], a.shape[0]):
                pairs.append((f"{f[:-4]} {tag}", a, cv2.warpPerspective(a, h, (a.shape[1], a.shape[0])), h))
    print(f"{'pair':28} {'detector':7} {'kp A':>6} {'kp B':>6} {'ratio':>6} {'correct':>7} {'H err px':>9} {'repeat %':>8}")
    for label, a, b, h in pairs:
        for name, r in evaluate(a, b, h).items():
            print(f"{label:28} {name:7} {r[0]:6d} {r[1]:6d} {r[2]:6d} {r[3]:7d} {r[4]:9.3f} {r[5]:8.1f}")
    print()
    print(f"{'image':28} {'cv2 kp':>7} {'gpucv kp':>8} {'found %':>8} {'desc L2 median':>15} {'max':>6}")
    seen = []
    for label, a, _, _ in pairs:
        key = label.split()[0]
        if key in seen:
            continue
        seen.append(key)
        n, m, f, med, mx = agreement(a)
        print(f"{key:28} {n:7d} {m:8d} {f:8.1f} {med:15.2f} {mx:6.2f}")


if __name__ == "__main__":
    main()

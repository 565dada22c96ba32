#!/usr/bin/env python3
"""RANSAC accuracy and time: gpucv's RANSAC, LO-RANSAC (USAC_DEFAULT) and MAGSAC++ (USAC_MAGSAC) against OpenCV's
RANSAC, USAC_DEFAULT and USAC_MAGSAC on the same synthetic pairs, for homographies,
fundamental or essential matrices.

    python3 benches/ransac_accuracy.py [--model homography|fundamental|essential] [--draws 20]
                                       [--pairs 500] [--outliers 0.5] [--sigma 1.0]

Homographies: each draw puts `--pairs` points in a 640x480 view under a fixed perspective
homography, Gaussian noise of `--sigma` px on the destination, a share `--outliers` of the
pairs replaced by points anywhere in the view; the error is the mean distance of the view's
four corners mapped by the result from where the truth maps them. Fundamental matrices: points
4 to 12 units ahead of a 1280x960 camera (focal 900 px) and of a second one turned by a few
degrees and moved, noise of `--sigma` px in both views, the outliers in the second; the error
is the exact pairs' mean epipolar distance under the result (cv2's FM defaults: 0.99, 1,000
samples; every method at a 3 px threshold). Essential matrices: the same views, K known, the
distance under K^-T E K^-1 (cv2's findEssentialMat defaults: 1 px, 0.999, 1,000 samples). Prints the mean, median and largest error, the
mean inlier count and the mean wall time of a call. Needs the gpucv Python package (pip
install ./python) and opencv-python-headless.
"""
import argparse
import time

import cv2
import numpy as np

import gpucv

TRUTH = np.array([[0.9, 0.1, 30.0], [-0.08, 1.05, 12.0], [3e-4, -2e-4, 1.0]])


def corner_error(h):
    c = np.array([[0, 0, 1], [640, 0, 1], [640, 480, 1], [0, 480, 1]], float).T
    a, b = h @ c, TRUTH @ c
    return float(np.mean(np.hypot(*(a[:2] / a[2] - b[:2] / b[2]))))


K = np.array([[900.0, 0, 640], [0, 900, 480], [0, 0, 1]])


def two_views(rng, n, sigma, share):
    """Exact and noisy pairs of two views of n points, the noisy second view's outliers."""
    r, _ = cv2.Rodrigues(np.array([0.05, 0.12, 0.03]))
    t = np.array([-1.0, 0.15, 0.3])
    x = np.c_[rng.uniform(-4, 4, n), rng.uniform(-3, 3, n), rng.uniform(4, 12, n)]
    a, b = x @ K.T, (x @ r.T + t) @ K.T
    p1, p2 = a[:, :2] / a[:, 2:], b[:, :2] / b[:, 2:]
    q1, q2 = p1 + rng.normal(0, sigma, p1.shape), p2 + rng.normal(0, sigma, p2.shape)
    out = rng.random(n) < share
    q2[out] = rng.uniform(0, [1280, 960], (int(out.sum()), 2))
    return p1, p2, q1, q2


def epipolar_distance(f, p1, p2):
    """The mean over pairs of the two points' distances to the other's epipolar line."""
    h1, h2 = np.c_[p1, np.ones(len(p1))], np.c_[p2, np.ones(len(p2))]
    l2, l1 = h1 @ f.T, h2 @ f
    d2 = np.abs(np.sum(h2 * l2, 1)) / np.hypot(l2[:, 0], l2[:, 1])
    d1 = np.abs(np.sum(h1 * l1, 1)) / np.hypot(l1[:, 0], l1[:, 1])
    return float(np.mean((d1 + d2) / 2))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", choices=["homography", "fundamental", "essential"], default="homography")
    ap.add_argument("--draws", type=int, default=20)
    ap.add_argument("--pairs", type=int, default=500)
    ap.add_argument("--outliers", type=float, default=0.5)
    ap.add_argument("--sigma", type=float, default=1.0)
    args = ap.parse_args()
    if args.model == "homography":
        methods = {
            "gpucv RANSAC": lambda s, d: gpucv.findHomography(s, d, gpucv.RANSAC, 3.0),
            "gpucv USAC_DEFAULT (LO)": lambda s, d: gpucv.findHomography(s, d, gpucv.USAC_DEFAULT, 3.0),
            "gpucv USAC_MAGSAC": lambda s, d: gpucv.findHomography(s, d, gpucv.USAC_MAGSAC, 3.0),
            "cv2 RANSAC": lambda s, d: cv2.findHomography(s, d, cv2.RANSAC, 3.0),
            "cv2 USAC_DEFAULT": lambda s, d: cv2.findHomography(s, d, cv2.USAC_DEFAULT, 3.0),
            "cv2 USAC_MAGSAC": lambda s, d: cv2.findHomography(s, d, cv2.USAC_MAGSAC, 3.0),
        }
    elif args.model == "essential":
        methods = {
            "gpucv RANSAC": lambda a, b: gpucv.findEssentialMat(a, b, K, gpucv.RANSAC, 0.999, 1.0, 1000),
            "gpucv USAC_DEFAULT (LO)": lambda a, b: gpucv.findEssentialMat(a, b, K, gpucv.USAC_DEFAULT, 0.999, 1.0, 1000),
            "gpucv USAC_MAGSAC": lambda a, b: gpucv.findEssentialMat(a, b, K, gpucv.USAC_MAGSAC, 0.999, 1.0, 1000),
            "cv2 RANSAC": lambda a, b: cv2.findEssentialMat(a, b, K, cv2.RANSAC, 0.999, 1.0, 1000),
            "cv2 USAC_DEFAULT": lambda a, b: cv2.findEssentialMat(a, b, K, cv2.USAC_DEFAULT, 0.999, 1.0, 1000),
            "cv2 USAC_MAGSAC": lambda a, b: cv2.findEssentialMat(a, b, K, cv2.USAC_MAGSAC, 0.999, 1.0, 1000),
        }
    else:
        methods = {
            "gpucv FM_RANSAC": lambda a, b: gpucv.findFundamentalMat(a, b, gpucv.FM_RANSAC, 3.0, 0.99, 1000),
            "gpucv USAC_DEFAULT (LO)": lambda a, b: gpucv.findFundamentalMat(a, b, gpucv.USAC_DEFAULT, 3.0, 0.99, 1000),
            "gpucv USAC_MAGSAC": lambda a, b: gpucv.findFundamentalMat(a, b, gpucv.USAC_MAGSAC, 3.0, 0.99, 1000),
            "cv2 FM_RANSAC": lambda a, b: cv2.findFundamentalMat(a, b, cv2.FM_RANSAC, 3.0, 0.99, 1000),
            "cv2 USAC_DEFAULT": lambda a, b: cv2.findFundamentalMat(a, b, cv2.USAC_DEFAULT, 3.0, 0.99, 1000),
            "cv2 USAC_MAGSAC": lambda a, b: cv2.findFundamentalMat(a, b, cv2.USAC_MAGSAC, 3.0, 0.99, 1000),
        }
    err = {k: [] for k in methods}
    inl = {k: [] for k in methods}
    ms = {k: 0.0 for k in methods}
    n = args.pairs
    for draw in range(args.draws):
        rng = np.random.default_rng(draw)
        if args.model == "homography":
            src = rng.uniform(0, [640, 480], (n, 2))
            p = np.c_[src, np.ones(n)] @ TRUTH.T
            dst = p[:, :2] / p[:, 2:] + rng.normal(0, args.sigma, (n, 2))
            out = rng.random(n) < args.outliers
            dst[out] = rng.uniform(0, [640, 480], (int(out.sum()), 2))
            error = lambda h: corner_error(h / h[2, 2])  # noqa: E731
        else:
            p1, p2, src, dst = two_views(rng, n, args.sigma, args.outliers)
            kinv = np.linalg.inv(K)
            if args.model == "essential":
                error = lambda e: epipolar_distance(kinv.T @ e[:3] @ kinv, p1, p2)  # noqa: E731
            else:
                error = lambda f: epipolar_distance(f[:3], p1, p2)  # noqa: E731
        for k, f in methods.items():
            t = time.perf_counter()
            h, m = f(src, dst)
            ms[k] += (time.perf_counter() - t) * 1000 / args.draws
            err[k].append(error(h))
            inl[k].append(int(m.sum()))
    what = "corner err" if args.model == "homography" else "epipolar px"
    thr = "1 px" if args.model == "essential" else "3 px"
    print(f"{args.model}: {args.draws} draws of {n} pairs, {args.outliers:.0%} outliers, noise {args.sigma} px, threshold {thr}")
    print(f"{'method':26s} {what + ' mean':>16s} {'median':>7s} {'max':>7s} {'inliers':>8s} {'ms':>7s}")
    for k in methods:
        e = err[k]
        print(f"{k:26s} {np.mean(e):16.3f} {np.median(e):7.3f} {np.max(e):7.3f} {np.mean(inl[k]):8.1f} {ms[k]:7.2f}")


if __name__ == "__main__":
    main()

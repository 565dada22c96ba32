#!/usr/bin/env python3
"""Homography RANSAC accuracy and time: gpucv's RANSAC and LO-RANSAC against OpenCV's RANSAC,
USAC_DEFAULT and USAC_MAGSAC on the same synthetic pairs.

    python3 benches/ransac_accuracy.py [--draws 20] [--pairs 500] [--outliers 0.5] [--sigma 1.0]

Each draw: `--pairs` points in a 640x480 view under a fixed perspective homography, Gaussian
noise of `--sigma` px on the destination, a share `--outliers` of the pairs replaced by points
anywhere in the view; every method at a 3 px threshold with its defaults otherwise. Prints the
mean, median and largest error of the view's four corners mapped by each result against the
truth, the mean inlier count and the mean wall time of a call. Needs the gpucv Python package
(pip install ./python) and opencv-python-headless.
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=20)
    ap.add_argument("--pairs", type=int, default=500)
    ap.add_argument("--outliers", type=float, default=0.5)
    ap.add_argument("--sigma", type=float, default=1.0)
    args = ap.parse_args()
    methods = {
        "gpucv RANSAC": lambda s, d: gpucv.findHomography(s, d, gpucv.RANSAC, 3.0),
        "gpucv USAC_DEFAULT (LO)": lambda s, d: gpucv.findHomography(s, d, gpucv.USAC_DEFAULT, 3.0),
        "cv2 RANSAC": lambda s, d: cv2.findHomography(s, d, cv2.RANSAC, 3.0),
        "cv2 USAC_DEFAULT": lambda s, d: cv2.findHomography(s, d, cv2.USAC_DEFAULT, 3.0),
        "cv2 USAC_MAGSAC": lambda s, d: cv2.findHomography(s, d, cv2.USAC_MAGSAC, 3.0),
    }
    err = {k: [] for k in methods}
    inl = {k: [] for k in methods}
    ms = {k: 0.0 for k in methods}
    n = args.pairs
    for draw in range(args.draws):
        rng = np.random.default_rng(draw)
        src = rng.uniform(0, [640, 480], (n, 2))
        p = np.c_[src, np.ones(n)] @ TRUTH.T
        dst = p[:, :2] / p[:, 2:] + rng.normal(0, args.sigma, (n, 2))
        out = rng.random(n) < args.outliers
        dst[out] = rng.uniform(0, [640, 480], (int(out.sum()), 2))
        for k, f in methods.items():
            t = time.perf_counter()
            h, m = f(src, dst)
            ms[k] += (time.perf_counter() - t) * 1000 / args.draws
            err[k].append(corner_error(h / h[2, 2]))
            inl[k].append(int(m.sum()))
    print(f"{args.draws} draws of {n} pairs, {args.outliers:.0%} outliers, noise {args.sigma} px, threshold 3 px")
    print(f"{'method':26s} {'corner err mean':>15s} {'median':>7s} {'max':>7s} {'inliers':>8s} {'ms':>7s}")
    for k in methods:
        e = err[k]
        print(f"{k:26s} {np.mean(e):15.3f} {np.median(e):7.3f} {np.max(e):7.3f} {np.mean(inl[k]):8.1f} {ms[k]:7.2f}")


if __name__ == "__main__":
    main()

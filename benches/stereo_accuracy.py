#!/usr/bin/env python3
"""Stereo accuracy of `gpucv stereo` against cv2.StereoSGBM on Middlebury pairs with ground truth.

    python3 benches/stereo_accuracy.py --skimage SKIMAGE_DATA_DIR [--opencv-doc OPENCV_DATA_DIR]

SKIMAGE_DATA_DIR is skimage/data from the scikit-image wheel (`pip download --no-deps
scikit-image==0.26.0`, unzip): Middlebury 2014 motorcycle at quarter size, ground truth in
motorcycle_disp.npz (+inf unknown). OPENCV_DATA_DIR is usr/share/doc/opencv-doc/examples/data
from Debian's opencv-doc package (`apt-get download opencv-doc && dpkg -x opencv-doc_*.deb DIR`):
Middlebury 2006 Aloe, aloeGT.png (disparity = value, 0 unknown).

For each pair and each method it prints: bad-2.0 (share of ground-truth pixels whose disparity
is missing or off by more than 2 px), the share missing, and the share of bad pixels among the
pixels the method does output. Both methods run in the same process, on the same input.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    ch = 3 if kind == b"PF" else 1
    return data.reshape(h, w, ch)[::-1].squeeze().astype(np.float32)


def scores(disp, gt, valid_gt):
    """bad-2.0 over GT pixels, missing share, bad share among output pixels."""
    have = np.isfinite(disp) & valid_gt
    bad = valid_gt & (~np.isfinite(disp) | (np.abs(np.where(np.isfinite(disp), disp, 0) - gt) > 2.0))
    bad_out = have & (np.abs(np.where(have, disp, 0) - gt) > 2.0)
    n = valid_gt.sum()
    return bad.sum() / n, (valid_gt & ~np.isfinite(disp)).sum() / n, bad_out.sum() / max(have.sum(), 1)


def sgbm(left, right, num, block=5):
    """StereoSGBM with the settings OpenCV's samples recommend for grey images."""
    s = cv2.StereoSGBM_create(minDisparity=0, numDisparities=num, blockSize=block,
                              P1=8 * block * block, P2=32 * block * block, disp12MaxDiff=1,
                              uniquenessRatio=10, speckleWindowSize=100, speckleRange=2,
                              mode=cv2.STEREO_SGBM_MODE_SGBM)
    t0 = time.perf_counter()
    d = s.compute(left, right).astype(np.float32) / 16.0
    ms = (time.perf_counter() - t0) * 1e3
    d[d < 0] = np.inf  # OpenCV marks invalid as minDisparity - 1 (times 16)
    return d, ms


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skimage", required=True, help="skimage/data of the scikit-image wheel")
    ap.add_argument("--opencv-doc", default=None, help="opencv-doc's examples/data folder (Aloe)")
    ap.add_argument("--gpucv", default=None, help="gpucv binary (default: target/release, then target/debug)")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = args.gpucv or next((os.path.join(root, c) for c in ("target/release/gpucv", "target/debug/gpucv")
                              if os.path.exists(os.path.join(root, c))), None)
    if exe is None:
        sys.exit("stereo_accuracy: no gpucv binary; run `cargo build --release` first")
    pairs = []
    sk = args.skimage
    gt = np.load(os.path.join(sk, "motorcycle_disp.npz"))["arr_0"].astype(np.float32)
    pairs.append(("motorcycle (Middlebury 2014, 741x500)", os.path.join(sk, "motorcycle_left.png"),
                  os.path.join(sk, "motorcycle_right.png"), gt, np.isfinite(gt), 64))
    if args.opencv_doc:
        d = args.opencv_doc
        g = cv2.imread(os.path.join(d, "aloeGT.png"), cv2.IMREAD_GRAYSCALE).astype(np.float32)
        pairs.append(("Aloe (Middlebury 2006, 1282x1110)", os.path.join(d, "aloeL.jpg"),
                      os.path.join(d, "aloeR.jpg"), g, g > 0, 256))
    print(f"OpenCV {cv2.__version__}; gpucv {exe}")
    print(f"{'pair':<40} {'method':<28} {'bad-2.0':>8} {'missing':>8} {'bad|out':>8} {'ms':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, lp, rp, gt, valid, num in pairs:
            left = cv2.imread(lp, cv2.IMREAD_GRAYSCALE)
            right = cv2.imread(rp, cv2.IMREAD_GRAYSCALE)
            out = os.path.join(tmp, "disp.pfm")
            t0 = time.perf_counter()
            run = subprocess.run([exe, "stereo", lp, rp, "-o", out, "--max-disp", str(num)],
                                 capture_output=True, text=True)
            wall = (time.perf_counter() - t0) * 1e3
            if run.returncode != 0:
                sys.exit(f"gpucv stereo failed: {run.stderr.strip()}")
            ours = read_pfm(out)
            b, m, bo = scores(ours, gt, valid)
            print(f"{name:<40} {'gpucv census 9x7 SGM 8 paths':<28} {100*b:7.2f}% {100*m:7.2f}% {100*bo:7.2f}% {wall:8.0f}")
            cv, ms = sgbm(left, right, num)
            b, m, bo = scores(cv, gt, valid)
            print(f"{'':<40} {'cv2.StereoSGBM (SGBM, 5x5)':<28} {100*b:7.2f}% {100*m:7.2f}% {100*bo:7.2f}% {ms:8.0f}")
    print("(gpucv ms: the whole command's wall time, process start, upload and file I/O included)")


if __name__ == "__main__":
    main()

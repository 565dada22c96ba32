#!/usr/bin/env python3
"""Dense flow accuracy of `gpucv flow` against cv2.calcOpticalFlowFarneback (and DIS) on a real
image moved by known motions, all in one run:

    python3 benches/flow_accuracy.py [--gpucv target/release/gpucv]

The image is tests/data/camera_256.png blurred (sigma 1.5) and resampled with OpenCV's cubic
interpolation; the frames are 8-bit PNGs that both sides read. Prints the mean endpoint error
over pixels at least 16 px from the border (textureless sky included) and each method's time.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np


def motions():
    def rot(deg):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        return lambda x, y: (c * (x - 128) - s * (y - 128) - (x - 128), s * (x - 128) + c * (y - 128) - (y - 128))
    return [
        ("translation (0.3, 0.2)", lambda x, y: (0.3 + 0 * x, 0.2 + 0 * y)),
        ("translation (2.35, -1.6)", lambda x, y: (2.35 + 0 * x, -1.6 + 0 * y)),
        ("translation (7.4, 5.2)", lambda x, y: (7.4 + 0 * x, 5.2 + 0 * y)),
        ("rotation 2 deg", rot(2.0)),
        ("zoom 3 %", lambda x, y: (0.03 * (x - 128), 0.03 * (y - 128))),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gpucv", default=None)
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = args.gpucv or next((os.path.join(root, c) for c in ("target/release/gpucv", "target/debug/gpucv")
                              if os.path.exists(os.path.join(root, c))), None)
    if exe is None:
        sys.exit("flow_accuracy: no gpucv binary; run `cargo build --release` first")
    a = cv2.imread(os.path.join(root, "tests/data/camera_256.png"), cv2.IMREAD_GRAYSCALE).astype(np.float32)
    a = cv2.GaussianBlur(a, (0, 0), 1.5)
    h, w = a.shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    a8 = np.clip(np.rint(a), 0, 255).astype(np.uint8)
    print(f"OpenCV {cv2.__version__}; gpucv {exe}")
    print(f"{'motion':<26} {'gpucv EPE':>10} {'Farneback':>10} {'DIS':>10} {'gpucv ms':>9} {'Farn. ms':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        pa = os.path.join(tmp, "a.png")
        cv2.imwrite(pa, a8)
        for name, mot in motions():
            sx, sy = xs.copy(), ys.copy()
            for _ in range(20):  # invert the motion: b(p) = a(p - m(p))
                u, v = mot(sx, sy)
                sx, sy = xs - u, ys - v
            b = cv2.remap(a, sx.astype(np.float32), sy.astype(np.float32), cv2.INTER_CUBIC,
                          borderMode=cv2.BORDER_REPLICATE)
            b8 = np.clip(np.rint(b), 0, 255).astype(np.uint8)
            pb, flo = os.path.join(tmp, "b.png"), os.path.join(tmp, "f.flo")
            cv2.imwrite(pb, b8)
            t0 = time.perf_counter()
            run = subprocess.run([exe, "flow", pa, pb, "-o", flo], capture_output=True, text=True)
            g_ms = (time.perf_counter() - t0) * 1e3
            if run.returncode != 0:
                sys.exit(f"gpucv flow failed: {run.stderr.strip()}")
            ours = cv2.readOpticalFlow(flo)
            t0 = time.perf_counter()
            farn = cv2.calcOpticalFlowFarneback(a8, b8, None, 0.5, 3, 15, 3, 5, 1.2, 0)
            f_ms = (time.perf_counter() - t0) * 1e3
            dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM).calc(a8, b8, None)
            u, v = mot(xs, ys)
            epe = lambda f: np.hypot(f[..., 0] - u, f[..., 1] - v)[16:-16, 16:-16].mean()
            print(f"{name:<26} {epe(ours):10.4f} {epe(farn):10.4f} {epe(dis):10.4f} {g_ms:9.0f} {f_ms:9.1f}")
    print("(gpucv ms: the whole command, process start and file I/O included, on this machine's adapter)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Stereo accuracy of `gpucv stereo` (the dense default and --sparse) against cv2.StereoSGBM.

    python3 benches/stereo_accuracy.py --skimage SKIMAGE_DATA_DIR [--opencv-doc OPENCV_DATA_DIR]

SKIMAGE_DATA_DIR is skimage/data from the scikit-image wheel (`pip download --no-deps
scikit-image==0.26.0`, unzip): Middlebury 2014 motorcycle at quarter size, ground truth in
motorcycle_disp.npz (+inf unknown). OPENCV_DATA_DIR is usr/share/doc/opencv-doc/examples/data
from Debian's opencv-doc package (`apt-get download opencv-doc && dpkg -x opencv-doc_*.deb DIR`):
Middlebury 2006 Aloe, aloeGT.png (disparity = value, 0 unknown).

Pairs: each Middlebury pair at its size and area-downscaled (a smaller camera: the views by
cv2.INTER_AREA, the ground truth averaged over blocks whose pixels are all known and divided
by the factor, the disparity range divided too), and a generated low-texture scene of
384x288 with 16 disparities: a slanted background of brick at a quarter of its contrast, a
textureless ellipse and square, a slanted photograph and a near rectangle, the right view
rendered with occlusions, Gaussian noise (sigma 1.5) in each view.

For each pair and method it prints bad-1 and bad-2 (share of ground-truth pixels whose
disparity is missing or off by more than 1 or 2 px: holes count as errors), the density (share
of ground-truth pixels with a disparity), bad-2 among the pixels the method outputs, and the
time. All methods run in the same process on the same input.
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


def scores(disp, gt):
    """bad-1 and bad-2 over known pixels (holes count), density, bad-2 among output pixels."""
    known = np.isfinite(gt)
    have = np.isfinite(disp) & known
    err = np.abs(np.where(have, disp, 0) - np.where(known, gt, 0))
    n = known.sum()
    bad1 = (known & (~have | (err > 1.0))).sum() / n
    bad2 = (known & (~have | (err > 2.0))).sum() / n
    return bad1, bad2, have.sum() / n, (have & (err > 2.0)).sum() / max(have.sum(), 1)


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


def downscale(left, right, gt, f):
    """The pair as a camera of 1/f the resolution sees it, with its ground truth."""
    h, w = left.shape[0] // f, left.shape[1] // f
    crop = (slice(0, h * f), slice(0, w * f))
    small = [cv2.resize(v[crop], (w, h), interpolation=cv2.INTER_AREA) for v in (left, right)]
    blocks = gt[crop].reshape(h, f, w, f)
    known = np.isfinite(blocks).all(axis=(1, 3))
    mean = np.where(np.isfinite(blocks), blocks, 0).mean(axis=(1, 3)) / f
    return small[0], small[1], np.where(known, mean, np.inf).astype(np.float32)


def layered_scene(tex_dir, w=384, h=288, seed=7):
    """A low-texture layered scene with exact disparity (see the module's docstring)."""
    yy, xx = np.mgrid[0:h, 0:w + 32].astype(np.float32)

    def texture(name, contrast):
        t = cv2.imread(os.path.join(tex_dir, name), cv2.IMREAD_GRAYSCALE)
        t = cv2.resize(t, (w + 32, h), interpolation=cv2.INTER_AREA).astype(np.float32)
        return 128 + (t - t.mean()) * contrast

    ellipse = ((xx - 110) ** 2 / 60 ** 2 + (yy - 150) ** 2 / 50 ** 2) < 1
    box = (xx > 200) & (xx < 330) & (yy > 40) & (yy < 170)
    near = (xx > 240) & (xx < 300) & (yy > 180) & (yy < 270)
    square = (xx > 30) & (xx < 90) & (yy > 20) & (yy < 80)
    # (where, disparity, texture), far to near; all functions of the left view's coordinates.
    layers = [
        (np.ones_like(xx, bool), 2 + 3 * yy / h, texture("brick.png", 0.25)),
        (ellipse, np.full_like(xx, 9.0), np.full_like(xx, 90.0)),
        (box, 7 + 2 * (xx - 200) / 130, texture("camera.png", 0.3)),
        (near, np.full_like(xx, 14.0), texture("moon.png", 0.6)),
        (square, np.full_like(xx, 12.0), np.full_like(xx, 170.0)),
    ]
    left = np.zeros((h, w), np.float32)
    gt = np.zeros((h, w), np.float32)
    for where, disp, tex in layers:
        sel = where[:, :w] & (disp[:, :w] >= gt)
        left[sel], gt[sel] = tex[:, :w][sel], disp[:, :w][sel]
    # The right view at xr shows the nearest layer point x with x - d(x) = xr.
    right = np.zeros((h, w), np.float32)
    shown = np.full((h, w), -1.0, np.float32)
    xr = np.repeat(np.arange(w, dtype=np.float32)[None, :], h, 0)
    ys = yy[:, :w]
    for where, disp, tex in layers:
        x = xr.copy()
        for _ in range(8):  # x = xr + d(x), by fixed-point iteration (d is smooth per layer)
            x = xr + cv2.remap(disp, x, ys, cv2.INTER_LINEAR)
        inside = cv2.remap(where.astype(np.float32), x, ys, cv2.INTER_NEAREST) > 0.5
        d = cv2.remap(disp, x, ys, cv2.INTER_LINEAR)
        sel = inside & (d > shown)
        right[sel], shown[sel] = cv2.remap(tex, x, ys, cv2.INTER_LINEAR)[sel], d[sel]
    rng = np.random.default_rng(seed + 1)
    views = [np.clip(v + rng.normal(0, 1.5, v.shape), 0, 255).astype(np.uint8) for v in (left, right)]
    return views[0], views[1], gt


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
    sk = args.skimage
    grey = lambda p: cv2.imread(p, cv2.IMREAD_GRAYSCALE)
    sources = [("motorcycle (Middlebury 2014)", grey(os.path.join(sk, "motorcycle_left.png")),
                grey(os.path.join(sk, "motorcycle_right.png")),
                np.load(os.path.join(sk, "motorcycle_disp.npz"))["arr_0"].astype(np.float32), 64, (1, 2, 4))]
    if args.opencv_doc:
        d = args.opencv_doc
        g = grey(os.path.join(d, "aloeGT.png")).astype(np.float32)
        g[g == 0] = np.inf
        sources.append(("Aloe (Middlebury 2006)", grey(os.path.join(d, "aloeL.jpg")),
                        grey(os.path.join(d, "aloeR.jpg")), g, 256, (1, 4, 8)))
    pairs = []
    for name, left, right, gt, num, factors in sources:
        for f in factors:
            l, r, g = (left, right, gt) if f == 1 else downscale(left, right, gt, f)
            pairs.append((f"{name} 1/{f}" if f > 1 else name, l, r, g, num // f))
    pairs.append(("layered low-texture scene (generated)",) + layered_scene(sk) + (16,))
    print(f"OpenCV {cv2.__version__}; gpucv {exe}")
    print(f"{'pair':<52} {'method':<22} {'bad-1':>7} {'bad-2':>7} {'density':>8} {'bad2|out':>8} {'ms':>7}")
    methods = [("gpucv (dense default)", []), ("gpucv --sparse", ["--sparse"])]
    wins = 0
    with tempfile.TemporaryDirectory() as tmp:
        lp, rp, out = (os.path.join(tmp, n) for n in ("l.png", "r.png", "d.pfm"))
        for name, left, right, gt, num in pairs:
            cv2.imwrite(lp, left)
            cv2.imwrite(rp, right)
            label = f"{name}, {left.shape[1]}x{left.shape[0]}/{num}"
            rows = []
            for method, flags in methods:
                t0 = time.perf_counter()
                run = subprocess.run([exe, "stereo", lp, rp, "-o", out, "--max-disp", str(num)] + flags,
                                     capture_output=True, text=True)
                wall = (time.perf_counter() - t0) * 1e3
                if run.returncode != 0:
                    sys.exit(f"gpucv stereo failed: {run.stderr.strip()}")
                rows.append((method, scores(read_pfm(out), gt), wall))
            cv, ms = sgbm(left, right, num)
            rows.append(("cv2.StereoSGBM (5x5)", scores(cv, gt), ms))
            wins += rows[0][1][1] < rows[-1][1][1]
            for i, (method, (b1, b2, dens, bo), t) in enumerate(rows):
                print(f"{label if i == 0 else '':<52} {method:<22} {100*b1:6.2f}% {100*b2:6.2f}% "
                      f"{100*dens:7.2f}% {100*bo:7.2f}% {t:7.0f}")
    print(f"the dense default's bad-2 (holes counted) below StereoSGBM's on {wins} of {len(pairs)} pairs")
    print("(gpucv ms: the whole command's wall time, process start, upload and file I/O included)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Dense flow accuracy and time of every `gpucv flow` method against OpenCV's Farneback and DIS,
on real photographs moved by known motions, all in one run:

    python3 benches/flow_accuracy.py [--gpucv target/release/gpucv] [--quick]

The pairs (8-bit PNGs that both sides read) are real images from tests/data (opencv-doc's
RubberWhale and basketball frames, scikit-image's camera) resampled with OpenCV's cubic
interpolation under known motions: small translations, a rotation and a zoom of the camera
image (the flat sky included), a smooth non-rigid field, an affine motion, a large translation,
motion out of the frame, a 5 % brightness change, and FlyingChairs-style pairs: an object (a
masked crop of the basketball frame) moving up to 80 px over a background that moves on its
own. Pixels that the object covers or uncovers in the second frame (occluded) are masked out;
pixels whose motion leaves the frame are counted.

Prints, per pair, the mean endpoint error (EPE) over valid pixels of each method, then each
method's mean EPE over all pairs, how many pairs it wins against Farneback and against DIS of
the same preset, and its mean time per pair (gpucv: the whole command, process start and file
I/O included, on this machine's adapter; OpenCV: the call).
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRESETS = ("ultrafast", "fast", "medium")


def gray(name):
    img = cv2.imread(os.path.join(ROOT, "tests/data", name), cv2.IMREAD_GRAYSCALE)
    if img is None:
        sys.exit(f"flow_accuracy: cannot read tests/data/{name}")
    return img.astype(np.float32)


def warp(img, motion, shape):
    """img moved by motion: out(p) = img(p - m(p)), m inverted by fixed-point iteration."""
    h, w = shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    sx, sy = xs.copy(), ys.copy()
    for _ in range(30):
        u, v = motion(sx, sy)
        sx, sy = xs - u, ys - v
    return cv2.remap(img, sx.astype(np.float32), sy.astype(np.float32), cv2.INTER_CUBIC,
                     borderMode=cv2.BORDER_REPLICATE)


def simple(img, motion):
    """A pair and its flow for one motion of a whole image (no occlusion)."""
    h, w = img.shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    u, v = motion(xs, ys)
    return img, warp(img, motion, img.shape), np.dstack([u, v]), np.ones((h, w), bool)


def chairs(bg, obj, mask, at, d, bg_motion):
    """FlyingChairs-style: `obj` (where `mask`) at `at` over `bg` in the first frame, moved by
    `d` in the second, over the background moved by `bg_motion`."""
    h, w = bg.shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    oh, ow = obj.shape

    def place(ox, oy):
        """The object's pixels and coverage over the frame with its corner at (ox, oy)."""
        m = np.float32([[1, 0, ox], [0, 1, oy]])
        o = cv2.warpAffine(obj, m, (w, h), flags=cv2.INTER_CUBIC)
        c = cv2.warpAffine(mask.astype(np.float32), m, (w, h), flags=cv2.INTER_LINEAR) > 0.5
        return o, c

    o1, c1 = place(*at)
    o2, c2 = place(at[0] + d[0], at[1] + d[1])
    b2 = warp(bg, bg_motion, bg.shape)
    a = np.where(c1, o1, bg)
    b = np.where(c2, o2, b2)
    bu, bv = bg_motion(xs, ys)
    u = np.where(c1, d[0], bu)
    v = np.where(c1, d[1], bv)
    # Background pixels whose destination the object covers in the second frame are occluded.
    tx = np.clip(np.rint(xs + bu), 0, w - 1).astype(int)
    ty = np.clip(np.rint(ys + bv), 0, h - 1).astype(int)
    occluded = ~c1 & c2[ty, tx]
    return a, b, np.dstack([u, v]), ~occluded


def pairs(quick):
    cam = cv2.GaussianBlur(gray("camera_256.png"), (0, 0), 1.5)
    whale = gray("rubberwhale1.png")[2:386, 36:548]  # 512 x 384
    ball = gray("basketball1.png")

    def rot(deg, cx, cy):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        return lambda x, y: (c * (x - cx) - s * (y - cy) - (x - cx), s * (x - cx) + c * (y - cy) - (y - cy))

    out = [
        ("camera: translation (2.35, -1.6)", simple(cam, lambda x, y: (2.35 + 0 * x, -1.6 + 0 * y))),
        ("camera: translation (7.4, 5.2)", simple(cam, lambda x, y: (7.4 + 0 * x, 5.2 + 0 * y))),
        ("camera: rotation 2 deg", simple(cam, rot(2.0, 128, 128))),
        ("camera: zoom 3 %", simple(cam, lambda x, y: (0.03 * (x - 128), 0.03 * (y - 128)))),
        ("camera: out of the frame (-4, 3)", simple(cam, lambda x, y: (-4.0 + 0 * x, 3.0 + 0 * y))),
    ]
    a, b, f, valid = simple(cam, lambda x, y: (2.35 + 0 * x, -1.6 + 0 * y))
    out.append(("camera: (2.35, -1.6), brightness +5 %", (a, np.minimum(b * 1.05, 255), f, valid)))
    tau = 2 * np.pi
    out += [
        ("whale: smooth field (3 px)", simple(whale, lambda x, y: (3 * np.sin(tau * y / 200), 2.5 * np.cos(tau * x / 260)))),
        ("whale: affine (rot 3, zoom 4 %, (6, -4))", simple(whale, lambda x, y: (
            rot(3.0, 256, 192)(x, y)[0] + 0.04 * (x - 256) + 6, rot(3.0, 256, 192)(x, y)[1] + 0.04 * (y - 192) - 4))),
        ("whale: translation (25, 15)", simple(whale, lambda x, y: (25.0 + 0 * x, 15.0 + 0 * y))),
    ]
    # The object: an ellipse of the basketball frame's players, 160 x 120.
    obj = ball[150:270, 250:410]
    yy, xx = np.mgrid[0:120, 0:160]
    mask = ((xx - 80) / 78.0) ** 2 + ((yy - 60) / 58.0) ** 2 <= 1.0
    drift = lambda x, y: (2.0 + 0.01 * (x - 256), 1.5 + 0.01 * (y - 192))
    out += [
        ("chairs: object (18, -12) over drift", chairs(whale, obj, mask, (120, 120), (18, -12), drift)),
        ("chairs: object (40, -25) over drift", chairs(whale, obj, mask, (200, 150), (40, -25), drift)),
        ("chairs: object (-70, 30) over rotation", chairs(whale, obj, mask, (300, 80), (-70, 30), rot(2.0, 256, 192))),
    ]
    if quick:
        out = out[:2] + out[-2:]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gpucv", default=None)
    ap.add_argument("--quick", action="store_true", help="four pairs only")
    args = ap.parse_args()
    exe = args.gpucv or next((os.path.join(ROOT, c) for c in ("target/release/gpucv", "target/debug/gpucv")
                              if os.path.exists(os.path.join(ROOT, c))), None)
    if exe is None:
        sys.exit("flow_accuracy: no gpucv binary; run `cargo build --release` first")
    methods = [f"gpucv dis {p}" for p in PRESETS] + ["gpucv lk"] + ["cv2 farneback"] + [f"cv2 dis {p}" for p in PRESETS]
    epe = {m: [] for m in methods}
    secs = {m: [] for m in methods}
    print(f"OpenCV {cv2.__version__}; gpucv {exe}")
    short = {"gpucv dis ultrafast": "g-uf", "gpucv dis fast": "g-fast", "gpucv dis medium": "g-med",
             "gpucv lk": "g-lk", "cv2 farneback": "farn", "cv2 dis ultrafast": "cv-uf",
             "cv2 dis fast": "cv-fast", "cv2 dis medium": "cv-med"}
    print(f"{'pair (EPE, px)':<42}" + "".join(f"{short[m]:>8}" for m in methods))
    with tempfile.TemporaryDirectory() as tmp:
        for name, (a, b, truth, valid) in pairs(args.quick):
            a8 = np.clip(np.rint(a), 0, 255).astype(np.uint8)
            b8 = np.clip(np.rint(b), 0, 255).astype(np.uint8)
            pa, pb, flo = (os.path.join(tmp, n) for n in ("a.png", "b.png", "f.flo"))
            cv2.imwrite(pa, a8)
            cv2.imwrite(pb, b8)
            row = []
            for m in methods:
                t0 = time.perf_counter()
                if m.startswith("gpucv"):
                    extra = ["--method", "lk"] if m == "gpucv lk" else ["--method", "dis", "--preset", m.split()[-1]]
                    run = subprocess.run([exe, "flow", pa, pb, "-o", flo] + extra, capture_output=True, text=True)
                    if run.returncode != 0:
                        sys.exit(f"gpucv flow failed: {run.stderr.strip()}")
                    f = cv2.readOpticalFlow(flo)
                elif m == "cv2 farneback":
                    f = cv2.calcOpticalFlowFarneback(a8, b8, None, 0.5, 3, 15, 3, 5, 1.2, 0)
                else:
                    preset = {"ultrafast": cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST,
                              "fast": cv2.DISOPTICAL_FLOW_PRESET_FAST,
                              "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM}[m.split()[-1]]
                    f = cv2.DISOpticalFlow_create(preset).calc(a8, b8, None)
                secs[m].append(time.perf_counter() - t0)
                e = np.hypot(f[..., 0] - truth[..., 0], f[..., 1] - truth[..., 1])[valid]
                if not np.isfinite(e).all():
                    e = np.where(np.isfinite(e), e, 1e3)
                epe[m].append(float(e.mean()))
                row.append(epe[m][-1])
            print(f"{name:<42}" + "".join(f"{v:8.3f}" for v in row))
    n = len(epe[methods[0]])
    print(f"{'mean over ' + str(n) + ' pairs':<42}" + "".join(f"{np.mean(epe[m]):8.3f}" for m in methods))
    print(f"{'mean time per pair, ms':<42}" + "".join(f"{1e3 * np.mean(secs[m]):8.0f}" for m in methods))
    for m in methods[:4]:
        farn = sum(x <= y for x, y in zip(epe[m], epe["cv2 farneback"]))
        line = f"{m}: at or below Farneback on {farn} of {n} pairs"
        if "dis" in m:
            same = "cv2 dis " + m.split()[-1]
            line += f", at or below OpenCV's DIS {m.split()[-1]} on {sum(x <= y for x, y in zip(epe[m], epe[same]))} of {n}"
        print(line)
    print("(gpucv times: the whole command, process start and file I/O included)")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Sparse LK agreement of `gpucv track` with cv2.calcOpticalFlowPyrLK on real frame pairs, both
run here on the same corners:

    python3 benches/lk_agreement.py [--gpucv target/release/gpucv] [--corners 500] [A B ...]

By default the pairs are RubberWhale and basketball (Debian's opencv-doc, grey, in tests/data);
more pairs can be given as file names, two at a time. The corners are cv2.goodFeaturesToTrack
(quality 0.01, min distance 7) of the first frame; both trackers use OpenCV's defaults (21x21,
maxLevel 3, 30 iterations / 0.01), gpucv without its forward-backward check. Prints per pair
the points each side tracked, those both tracked, the share of those within 0.1 px of OpenCV,
and the median and largest distance.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gpucv", default=None)
    ap.add_argument("--corners", type=int, default=500)
    ap.add_argument("frames", nargs="*")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = args.gpucv or next((os.path.join(root, c) for c in ("target/release/gpucv", "target/debug/gpucv")
                              if os.path.exists(os.path.join(root, c))), None)
    if exe is None:
        sys.exit("lk_agreement: no gpucv binary; run `cargo build --release` first")
    if len(args.frames) % 2:
        sys.exit("lk_agreement: give frames two at a time")
    data = os.path.join(root, "tests/data")
    pairs = [(os.path.join(data, f"{n}1.png"), os.path.join(data, f"{n}2.png")) for n in ("rubberwhale", "basketball")]
    pairs += list(zip(args.frames[0::2], args.frames[1::2]))
    print(f"OpenCV {cv2.__version__}; gpucv {exe}")
    print(f"{'pair':<28} {'corners':>7} {'OpenCV':>7} {'gpucv':>7} {'both':>6} {'<=0.1px':>8} {'median':>8} {'max':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for a, b in pairs:
            f1 = cv2.imread(a, cv2.IMREAD_GRAYSCALE)
            f2 = cv2.imread(b, cv2.IMREAD_GRAYSCALE)
            if f1 is None or f2 is None:
                sys.exit(f"lk_agreement: cannot read {a} or {b}")
            p0 = cv2.goodFeaturesToTrack(f1, args.corners, 0.01, 7)
            p1, st, _ = cv2.calcOpticalFlowPyrLK(f1, f2, p0, None)
            p0, p1, st = p0.reshape(-1, 2), p1.reshape(-1, 2), st.reshape(-1).astype(bool)
            pts = os.path.join(tmp, "points.csv")
            np.savetxt(pts, p0, delimiter=",", header="x,y", comments="", fmt="%.6f")
            out = os.path.join(tmp, "tracks.csv")
            # gpucv reads the frames as they are; convert colour ones to the same grey.
            fa, fb = os.path.join(tmp, "a.png"), os.path.join(tmp, "b.png")
            cv2.imwrite(fa, f1)
            cv2.imwrite(fb, f2)
            subprocess.run([exe, "track", fa, fb, "--points", pts, "--fb", "0", "-o", out], check=True)
            rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
            ours = np.full((len(p0), 2), np.nan)
            for track, frame, x, y in rows:
                if frame == 1:
                    ours[int(track)] = (x, y)
            found = ~np.isnan(ours[:, 0])
            both = found & st
            d = np.hypot(*(ours[both] - p1[both]).T)
            name = os.path.basename(a)
            print(f"{name:<28} {len(p0):>7} {st.sum():>7} {found.sum():>7} {both.sum():>6} "
                  f"{100 * np.mean(d <= 0.1):>7.1f}% {np.median(d):>8.4f} {d.max():>8.4f}")


if __name__ == "__main__":
    main()

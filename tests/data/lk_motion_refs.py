#!/usr/bin/env python3
"""cv2.calcOpticalFlowPyrLK on the motions of tests/suite/flow.rs's
sparse_lk_recovers_subpixel_translations_and_rotations: the bounds that test holds gpucv to.

    python3 tests/data/lk_motion_refs.py

The same image (camera_256.png blurred with sigma 1.5), the same corners (goodFeaturesToTrack:
300, 0.01, 7, 24 px from the edges), the same motions, with OpenCV's cubic resampling and
8-bit frames. Prints the share of points within 0.3 px and the median error of each.
"""
import os

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def run(a, name, motion, tol=0.3):
    h, w = a.shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    sx, sy = xs.copy(), ys.copy()
    for _ in range(20):  # invert the motion by fixed-point iteration, as the test does
        u, v = motion(sx, sy)
        sx, sy = xs - u, ys - v
    b = cv2.remap(a, sx.astype(np.float32), sy.astype(np.float32), cv2.INTER_CUBIC,
                  borderMode=cv2.BORDER_REFLECT_101)
    a8, b8 = (np.clip(np.rint(x), 0, 255).astype(np.uint8) for x in (a, b))
    c = cv2.goodFeaturesToTrack(a8, 300, 0.01, 7).reshape(-1, 2)
    c = c[(c[:, 0] > 24) & (c[:, 1] > 24) & (c[:, 0] < w - 24) & (c[:, 1] < h - 24)]
    p1, st, _ = cv2.calcOpticalFlowPyrLK(a8, b8, c.astype(np.float32), None, winSize=(21, 21), maxLevel=3)
    u, v = motion(c[:, 0].astype(np.float64), c[:, 1].astype(np.float64))
    e = np.hypot(p1[:, 0] - c[:, 0] - u, p1[:, 1] - c[:, 1] - v)
    ok = st.ravel() == 1
    good = int(np.sum(ok & (e <= tol)))
    print(f"{name}: {good} of {len(c)} points ({100 * good / len(c):.2f} %) within {tol} px, "
          f"median error {np.median(e[ok]):.4f}")


def main():
    cam = cv2.imread(os.path.join(HERE, "camera_256.png"), cv2.IMREAD_GRAYSCALE).astype(np.float32)
    a = cv2.GaussianBlur(cam, (0, 0), 1.5)

    def rot(deg):
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        return lambda x, y: (c * (x - 128) - s * (y - 128) - (x - 128), s * (x - 128) + c * (y - 128) - (y - 128))

    tau = 2 * np.pi
    run(a, "rotation 1.5 deg", rot(1.5))
    run(a, "affine", lambda x, y: (0.02 * (x - 128) - 0.01 * (y - 128) + 1.0, 0.01 * (x - 128) + 0.02 * (y - 128) - 0.5))
    run(a, "smooth non-rigid", lambda x, y: (1.5 * np.sin(tau * y / 128.0), np.cos(tau * x / 160.0)))
    print(f"OpenCV {cv2.__version__}")


if __name__ == "__main__":
    main()

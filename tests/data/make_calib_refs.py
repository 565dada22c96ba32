#!/usr/bin/env python3
"""Make the calibration references of tests/suite/calib.rs (needs opencv-python-headless 5.1
and numpy; the tests need no Python):

    python3 tests/data/make_calib_refs.py DIR/usr/share/doc/opencv-doc/examples/data

Copies opencv-doc's left01..left14.jpg and right01..right14.jpg (a stereo rig's views of a
board of 9x6 inner corners; there is no 10) to tests/data/calib/ and writes, for each, cv2.findChessboardCorners refined by
cv2.cornerSubPix(winSize (11, 11), zeroZone (-1, -1), criteria (EPS + MAX_ITER, 30, 0.001))
(NAME_corners.csv, x,y a line in cv2's order), and cv2.calibrateCamera of those corners with
25-unit squares for each camera (calibration.csv, calibration_right.csv: `rms`, then fx fy cx
cy, then k1 k2 p1 p2 k3), and cv2.stereoCalibrate of the pairs with those intrinsics fixed
(stereo.csv: `rms`, then R row-major, then T).
"""
import os
import shutil
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "calib")
BOARD = (9, 6)
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)


def main():
    src = sys.argv[1]
    os.makedirs(OUT, exist_ok=True)
    obj = np.zeros((BOARD[0] * BOARD[1], 3), np.float32)
    obj[:, :2] = np.mgrid[0:BOARD[0], 0:BOARD[1]].T.reshape(-1, 2) * 25
    views = {}
    for side in ("left", "right"):
        views[side] = calibrate(src, side, obj)
    (_, k1, d1, objects, left), (_, k2, d2, _, right) = views["left"], views["right"]
    rms, _, _, _, _, r, t, _, _ = cv2.stereoCalibrate(objects, left, right, k1, d1, k2, d2, (640, 480),
                                                      flags=cv2.CALIB_FIX_INTRINSIC)
    with open(os.path.join(OUT, "stereo.csv"), "w") as f:
        f.write(f"{rms!r}\n")
        f.write(",".join(repr(float(v)) for v in r.ravel()) + "\n")
        f.write(",".join(repr(float(v)) for v in t.ravel()) + "\n")
    print("stereo rms", rms, "R", r.ravel(), "T", t.ravel())


def calibrate(src, side, obj):
    objects, images = [], []
    size = None
    for i in (1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14):
        name = f"{side}{i:02d}"
        shutil.copy(os.path.join(src, f"{name}.jpg"), os.path.join(OUT, f"{name}.jpg"))
        grey = cv2.imread(os.path.join(OUT, f"{name}.jpg"), cv2.IMREAD_GRAYSCALE)
        size = grey.shape[::-1]
        ok, corners = cv2.findChessboardCorners(grey, BOARD)
        assert ok, name
        corners = cv2.cornerSubPix(grey, corners, (11, 11), (-1, -1), CRITERIA)
        np.savetxt(os.path.join(OUT, f"{name}_corners.csv"), corners.reshape(-1, 2), delimiter=",", fmt="%.6f")
        objects.append(obj)
        images.append(corners)
    rms, k, dist, _, _ = cv2.calibrateCamera(objects, images, size, None, None)
    suffix = "" if side == "left" else "_right"
    with open(os.path.join(OUT, f"calibration{suffix}.csv"), "w") as f:
        f.write(f"{rms!r}\n")
        f.write(",".join(repr(float(v)) for v in (k[0, 0], k[1, 1], k[0, 2], k[1, 2])) + "\n")
        f.write(",".join(repr(float(v)) for v in dist.ravel()) + "\n")
    print(side, "rms", rms, "K", k.ravel(), "dist", dist.ravel())
    return rms, k, dist, objects, images


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Make the colour-to-grey references: cv2.cvtColor(COLOR_BGR2GRAY) on 8-bit colour.

    python3 tests/data/make_gray_refs.py /path/to/skimage/data

Writes to tests/data/gray/: three real colour photographs (128x96 crops of scikit-image's
chelsea, coffee and astronaut, as 8-bit PNG) with OpenCV's grey of each, and every 8-bit colour
on which OpenCV 5's 15-bit weights and OpenCV 4's 14-bit weights round differently (the
boundary cases of the fixed-point formula), with OpenCV's grey of those.
"""
import os
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "gray")


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else "skimage/data"
    os.makedirs(OUT, exist_ok=True)
    crops = {"chelsea": (60, 140), "coffee": (150, 250), "astronaut": (40, 180)}
    for name, (y, x) in crops.items():
        bgr = cv2.imread(os.path.join(src, name + ".png"), cv2.IMREAD_COLOR)[y:y + 96, x:x + 128]
        cv2.imwrite(os.path.join(OUT, name + ".png"), bgr)
        cv2.imwrite(os.path.join(OUT, name + "_cv_gray.png"), cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY))
    v = np.arange(1 << 24, dtype=np.int64)
    b, g, r = v & 255, (v >> 8) & 255, v >> 16
    every = np.stack([b, g, r], -1).astype(np.uint8).reshape(4096, 4096, 3)
    cv = cv2.cvtColor(every, cv2.COLOR_BGR2GRAY).reshape(-1)
    old = ((r * 4899 + g * 9617 + b * 1868 + 8192) >> 14).astype(np.uint8)
    boundary = np.flatnonzero(cv != old)
    side = int(np.ceil(np.sqrt(boundary.size)))
    pick = np.resize(boundary, side * side)  # repeat the first few to fill the square
    cv2.imwrite(os.path.join(OUT, "boundary.png"), every.reshape(-1, 3)[pick].reshape(side, side, 3))
    cv2.imwrite(os.path.join(OUT, "boundary_cv_gray.png"), cv.reshape(-1)[pick].reshape(side, side))
    print(f"{boundary.size} boundary colours in a {side}x{side} image; OpenCV {cv2.__version__}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Make the OpenCV Hough references of tests/suite/hough.rs (needs opencv-python-headless 5.1,
numpy and Debian's opencv-doc images, see ../shared/DATA.md; the tests need no Python):

    python3 tests/data/make_hough_refs.py DIR/usr/share/doc/opencv-doc/examples/data

For sudoku.png and building.jpg: the cv2.Canny edge map (PNG, 0/255) and, on it,
cv2.HoughLinesWithAccumulator's lines (rho,theta,votes; floats as Python writes them, exact)
for a threshold and for a range of angles, and cv2.HoughLinesP's segments (x1,y1,x2,y2), all
with rho 1 and theta pi/180; for smarties.png, its grey levels as cv2.imread reads them (PNG)
and cv2.HoughCircles's circles (x,y,radius) with HOUGH_GRADIENT for a few parameter sets; all
to tests/data/hough/.
"""
import os
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "hough")
# image, Canny thresholds, lines threshold, segments threshold, min length, max gap
CASES = (
    ("sudoku", "sudoku.png", 50, 150, 150, 80, 30, 10),
    ("building", "building.jpg", 50, 200, 120, 60, 40, 5),
)
THETA = np.pi / 180
# name, dp, minDist, param1, param2, minRadius, maxRadius
CIRCLES = (
    ("default", 1, 20, 100, 30, 0, 0),
    ("dp2_r10_40", 2, 20, 100, 30, 10, 40),
    ("centres", 1, 20, 100, 30, 0, -1),
)


def write_lines(path, lines):
    with open(path, "w") as f:
        f.write("rho,theta,votes\n")
        for rho, theta, votes in (lines.reshape(-1, 3) if lines is not None else []):
            f.write(f"{float(rho)!r},{float(theta)!r},{int(votes)}\n")


def main():
    src = sys.argv[1]
    os.makedirs(OUT, exist_ok=True)
    for name, image, lo, hi, t_lines, t_segs, length, gap in CASES:
        img = cv2.imread(os.path.join(src, image), cv2.IMREAD_GRAYSCALE)
        edges = cv2.Canny(img, lo, hi)
        cv2.imwrite(os.path.join(OUT, f"{name}_edges.png"), edges)
        write_lines(os.path.join(OUT, f"{name}_lines_t{t_lines}.csv"),
                    cv2.HoughLinesWithAccumulator(edges, 1, THETA, t_lines))
        write_lines(os.path.join(OUT, f"{name}_lines_t{t_lines}_range.csv"),
                    cv2.HoughLinesWithAccumulator(edges, 1, THETA, t_lines,
                                                  min_theta=0.5, max_theta=2.0))
        segs = cv2.HoughLinesP(edges, 1, THETA, t_segs, minLineLength=length, maxLineGap=gap)
        with open(os.path.join(OUT, f"{name}_segments_t{t_segs}_l{length}_g{gap}.csv"), "w") as f:
            f.write("x1,y1,x2,y2\n")
            for x1, y1, x2, y2 in segs.reshape(-1, 4):
                f.write(f"{x1},{y1},{x2},{y2}\n")
        print(name, edges.shape, int((edges > 0).sum()), "edge pixels")
    grey = cv2.imread(os.path.join(src, "smarties.png"), cv2.IMREAD_GRAYSCALE)
    cv2.imwrite(os.path.join(OUT, "smarties_gray.png"), grey)
    for tag, dp, min_dist, p1, p2, min_r, max_r in CIRCLES:
        found = cv2.HoughCircles(grey, cv2.HOUGH_GRADIENT, dp, min_dist, param1=p1, param2=p2,
                                 minRadius=min_r, maxRadius=max_r)
        with open(os.path.join(OUT, f"smarties_circles_{tag}.csv"), "w") as f:
            f.write("x,y,radius\n")
            for x, y, r in (found.reshape(-1, 3) if found is not None else []):
                f.write(f"{float(x)!r},{float(y)!r},{float(r)!r}\n")
        print("smarties", tag, 0 if found is None else found.shape[1], "circles")


if __name__ == "__main__":
    main()

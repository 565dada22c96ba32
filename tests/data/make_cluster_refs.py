#!/usr/bin/env python3
"""Make the OpenCV k-means references of tests/suite/cluster.rs (needs opencv-python-headless
5.1 and numpy; the tests need no Python):

    python3 tests/data/make_cluster_refs.py [DIR/usr/share/doc/opencv-doc/examples/data]

For astronaut_128x96.png (its pixels as cv2.imread gives them: B, G, R floats) and
camera_128x96.png (grey, one value a pixel): cv2.setRNGSeed(seed) then cv2.kmeans with
criteria (EPS + MAX_ITER, 10, 1.0) for a few (K, attempts, flags, seed); writes the
compactness and the centres (NAME.csv: a first line `compactness`, then a centre a line) and
the labels (NAME_labels.png, a grey label map) to tests/data/cluster/; cv2.pyrMeanShiftFiltering
of the colour image for a few (sp, sr, maxLevel, termcrit); with opencv-doc's
image folder, also cv2.connectedComponentsWithStats's statistics of a binarised sudoku.png.
"""
import os
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "cluster")
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 10, 1.0)
# name, image, grey, K, attempts, flags, seed
CASES = (
    ("astronaut_k8_pp", "astronaut_128x96.png", False, 8, 3, cv2.KMEANS_PP_CENTERS, 1),
    ("astronaut_k5_random", "astronaut_128x96.png", False, 5, 2, cv2.KMEANS_RANDOM_CENTERS, 9),
    ("camera_k4_pp", "camera_128x96.png", True, 4, 3, cv2.KMEANS_PP_CENTERS, 3),
)


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, image, grey, k, attempts, flags, seed in CASES:
        img = cv2.imread(os.path.join(HERE, image), cv2.IMREAD_GRAYSCALE if grey else cv2.IMREAD_COLOR)
        z = img.reshape(-1, 1 if grey else 3).astype(np.float32)
        cv2.setRNGSeed(seed)
        compactness, labels, centres = cv2.kmeans(z, k, None, CRITERIA, attempts, flags)
        with open(os.path.join(OUT, f"{name}.csv"), "w") as f:
            f.write(f"{compactness!r}\n")
            for c in centres:
                f.write(",".join(repr(float(v)) for v in c) + "\n")
        cv2.imwrite(os.path.join(OUT, f"{name}_labels.png"),
                    labels.reshape(img.shape[:2]).astype(np.uint8))
        print(name, compactness)
    # Two tight blobs and five random centres: some clusters start empty (OpenCV moves the
    # farthest sample of the largest cluster into each).
    rng = np.random.default_rng(4)
    blobs = np.concatenate([rng.normal((20, 30), 1.5, (120, 2)), rng.normal((200, 180), 1.5, (80, 2))])
    blobs = blobs.astype(np.float32)
    np.savetxt(os.path.join(OUT, "blobs.csv"), blobs, delimiter=",", fmt="%.9g")
    cv2.setRNGSeed(5)
    compactness, labels, centres = cv2.kmeans(blobs, 5, None, CRITERIA, 1, cv2.KMEANS_RANDOM_CENTERS)
    with open(os.path.join(OUT, "blobs_k5_random.csv"), "w") as f:
        f.write(f"{compactness!r}\n")
        for c in centres:
            f.write(",".join(repr(float(v)) for v in c) + "\n")
    np.savetxt(os.path.join(OUT, "blobs_k5_random_labels.csv"), labels, fmt="%d")
    print("blobs", compactness, np.bincount(labels.ravel(), minlength=5))
    mean_shift()
    # Connected components of a binarised sudoku.png (opencv-doc; the path as the first
    # argument): the map, and cv2's statistics of each label for 4- and 8-connectivity.
    if len(sys.argv) > 1:
        grey = cv2.imread(os.path.join(sys.argv[1], "sudoku.png"), cv2.IMREAD_GRAYSCALE)
        binary = cv2.adaptiveThreshold(grey, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, 11, 2)
        cv2.imwrite(os.path.join(OUT, "sudoku_binary.png"), binary)
        for conn in (4, 8):
            n, _, stats, centroids = cv2.connectedComponentsWithStats(binary, connectivity=conn)
            with open(os.path.join(OUT, f"sudoku_components_{conn}.csv"), "w") as f:
                f.write("left,top,width,height,area,cx,cy\n")
                for st, c in zip(stats, centroids):
                    f.write(",".join(str(int(v)) for v in st) + f",{float(c[0])!r},{float(c[1])!r}\n")
            print("sudoku components", conn, n)


# name, crop (width, height) of astronaut_128x96.png from the top left, sp, sr, maxLevel,
# termcrit (None: cv2's default)
MEAN_SHIFT = (
    ("meanshift_l0", (128, 96), 6, 20, 0, None),
    ("meanshift_l1", (128, 96), 8, 16, 1, None),
    ("meanshift_odd_l2", (127, 95), 12, 24, 2, None),
    ("meanshift_frac", (128, 96), 5.5, 12.5, 1, (cv2.TERM_CRITERIA_MAX_ITER + cv2.TERM_CRITERIA_EPS, 10, 3)),
)


def mean_shift():
    """cv2.pyrMeanShiftFiltering of astronaut_128x96.png (colour) and a crop of odd size:
    NAME.png, the filtered image."""
    img = cv2.imread(os.path.join(HERE, "astronaut_128x96.png"), cv2.IMREAD_COLOR)
    for name, (w, h), sp, sr, level, crit in MEAN_SHIFT:
        src = np.ascontiguousarray(img[:h, :w])
        if crit is None:
            out = cv2.pyrMeanShiftFiltering(src, sp, sr, maxLevel=level)
        else:
            out = cv2.pyrMeanShiftFiltering(src, sp, sr, maxLevel=level, termcrit=crit)
        cv2.imwrite(os.path.join(OUT, f"{name}.png"), out)
        print(name, "changed pixels", int(np.any(out != src, axis=2).sum()))


if __name__ == "__main__":
    main()

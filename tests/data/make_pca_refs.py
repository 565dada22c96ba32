#!/usr/bin/env python3
"""Make the PCA references of tests/suite/pca.rs (needs opencv-python-headless 5.1 and numpy;
the tests need no Python):

    python3 tests/data/make_pca_refs.py

Two sample sets cut from test images, as tests/suite/pca.rs cuts them (grey values / 255):
`patches`, the 8x8 blocks of camera_256.png (1,024 samples of 64 values: more samples
than values, the covariance case), and `crops`, 48 crops of 24x24 of astronaut_256_gray.png
on a grid (48 samples of 576 values: OpenCV's scrambled Gram-matrix case). For each: numpy's
eigenvalues of the f64 covariance (scaled by 1 / N, descending; NAME_values.csv) and
cv2.PCACompute2's mean and first 8 eigenvectors (NAME_cv2.csv: the mean on the first line,
then a vector a line), and the components cv2.PCACompute keeps for a retained variance
of 0.5, 0.9 and 0.99 (NAME_retained.csv).
"""
import os

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "pca")


def patches():
    img = cv2.imread(os.path.join(HERE, "camera_256.png"), cv2.IMREAD_GRAYSCALE)
    rows = []
    for by in range(0, 256, 8):
        for bx in range(0, 256, 8):
            rows.append(img[by:by + 8, bx:bx + 8].reshape(-1))
    return np.array(rows, dtype=np.float32) / np.float32(255)


def crops():
    img = cv2.imread(os.path.join(HERE, "astronaut_256_gray.png"), cv2.IMREAD_GRAYSCALE)
    rows = []
    for gy in range(6):
        for gx in range(8):
            y, x = 10 + gy * 38, 4 + gx * 31
            rows.append(img[y:y + 24, x:x + 24].reshape(-1))
    return np.array(rows, dtype=np.float32) / np.float32(255)


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, x in (("patches", patches()), ("crops", crops())):
        x64 = x.astype(np.float64)
        c = x64 - x64.mean(axis=0)
        cov = c.T @ c / len(x) if x.shape[1] <= len(x) else c @ c.T / len(x)
        values = np.linalg.eigvalsh(cov)[::-1]
        np.savetxt(os.path.join(OUT, f"{name}_values.csv"), values, fmt="%.17g")
        mean, vectors, _ = cv2.PCACompute2(x, None, maxComponents=8)
        with open(os.path.join(OUT, f"{name}_cv2.csv"), "w") as f:
            for row in np.vstack([mean, vectors]):
                f.write(",".join(f"{v:.9g}" for v in row) + "\n")
        with open(os.path.join(OUT, f"{name}_retained.csv"), "w") as f:
            for fraction in (0.5, 0.9, 0.99):
                _, kept = cv2.PCACompute(x, None, retainedVariance=fraction)
                f.write(f"{fraction},{len(kept)}\n")
        print(name, x.shape, "top eigenvalues", values[:4])


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Eigenfaces on scikit-image's LFW subset, with gpucv's PCA on the GPU.

    python3 examples/python/eigenfaces.py OUT_DIR [--train 60] [--components 4]

`skimage.data.lfw_subset()` holds 200 grey 25x25 images (shipped in the wheel): 100 faces, then
100 non-faces, each taken to zero mean and unit contrast here. The first --train faces make the subspace (gpucv.PCACompute2: the 625 x 625
covariance would be larger than the Gram matrix of the samples, so the Gram matrix is made on
the GPU, as cv2 does); the held-out faces and the non-faces are projected on it and rebuilt
(gpucv.PCAProject, gpucv.PCABackProject), and their reconstruction errors separate them.
Writes OUT_DIR/mean_face.png, eigenfaces.png (the first 8), reconstructions.png (held-out faces
and non-faces, each over its reconstruction), and prints the retained variance, the mean error
of each class and the separation: the area under the ROC curve of the error as a face/non-face
score, and the accuracy at the threshold that is best on half the held-out faces and the first
50 non-faces, measured on the other halves.
"""
import argparse
import os

import numpy as np
from skimage import data

import gpucv


def tile(images, cols, scale=4):
    """Images in 0..1 as one uint8 grid, each enlarged `scale` times."""
    h, w = images[0].shape
    rows = (len(images) + cols - 1) // cols
    grid = np.zeros((rows * h, cols * w), np.float32)
    for i, img in enumerate(images):
        r, c = divmod(i, cols)
        grid[r * h:(r + 1) * h, c * w:(c + 1) * w] = img
    grid = np.clip(grid * 255 + 0.5, 0, 255).astype(np.uint8)
    return gpucv.resize(grid, (cols * w * scale, rows * h * scale), interpolation=gpucv.INTER_NEAREST)


def stretch(v):
    """A component's values mapped to 0..1."""
    return (v - v.min()) / max(float(v.max() - v.min()), 1e-12)


def auc(pos, neg):
    """The probability that a random `pos` scores below a random `neg` (ties count half)."""
    pos, neg = np.asarray(pos)[:, None], np.asarray(neg)[None, :]
    return float(np.mean((pos < neg) + 0.5 * (pos == neg)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--train", type=int, default=60, help="faces that make the subspace (of 100)")
    ap.add_argument("--components", type=int, default=4)
    args = ap.parse_args()
    if not 2 <= args.train <= 98:
        ap.error("--train takes 2 to 98 faces")
    os.makedirs(args.out, exist_ok=True)
    images = data.lfw_subset().astype(np.float32)
    h, w = images.shape[1:]
    # Each image to zero mean and unit contrast, so that the error measures shape, not
    # brightness (smooth non-faces would otherwise be rebuilt best).
    flat = images.reshape(len(images), -1)
    flat = (flat - flat.mean(1, keepdims=True)) / flat.std(1, keepdims=True)
    faces, others = flat[:100], flat[100:]
    train, held = faces[:args.train], faces[args.train:]

    mean, vectors, values = gpucv.PCACompute2(train, None, maxComponents=args.components)
    k = len(values)
    _, all_values = gpucv.PCACompute2(train, None)[1:]
    retained = float(values.sum() / all_values.sum())

    def error(x):
        back = gpucv.PCABackProject(gpucv.PCAProject(x, mean, vectors), mean, vectors)
        return np.sqrt(np.mean((back - x) ** 2, axis=1)), back

    e_train, _ = error(train)
    e_held, back_held = error(held)
    e_other, back_other = error(others)

    gpucv.imwrite(os.path.join(args.out, "mean_face.png"), tile([stretch(mean.reshape(h, w))], 1, 8))
    gpucv.imwrite(os.path.join(args.out, "eigenfaces.png"),
                  tile([stretch(v.reshape(h, w)) for v in vectors[:8]], 8))
    pairs = []
    for x, b in list(zip(held[:6], back_held[:6])) + list(zip(others[:6], back_other[:6])):
        lo, hi = x.min(), x.max()
        pairs += [stretch(x).reshape(h, w), np.clip((b - lo) / (hi - lo), 0, 1).reshape(h, w)]
    gpucv.imwrite(os.path.join(args.out, "reconstructions.png"), tile(pairs, 12))

    # The threshold best on half the held-out faces and half the non-faces, measured on the
    # other halves.
    hv = len(e_held) // 2
    candidates = np.sort(np.concatenate([e_held[:hv], e_other[:50]]))
    best = max(candidates, key=lambda t: np.mean(e_held[:hv] <= t) + np.mean(e_other[:50] > t))
    rest = len(e_held) - hv
    accuracy = (np.sum(e_held[hv:] <= best) + np.sum(e_other[50:] > best)) / (rest + 50)
    print(f"subspace: {k} eigenfaces of {len(train)} training faces ({w}x{h}), "
          f"{100 * retained:.1f}% of the variance")
    print(f"rms reconstruction error: training faces {e_train.mean():.4f}, held-out faces "
          f"{e_held.mean():.4f}, non-faces {e_other.mean():.4f}")
    print(f"face/non-face separation: AUC {auc(e_held, e_other):.3f} (held-out faces against "
          f"non-faces), accuracy {100 * accuracy:.1f}% on the test halves at threshold {best:.4f}")
    print(f"wrote {args.out}/mean_face.png, eigenfaces.png, reconstructions.png")


if __name__ == "__main__":
    main()

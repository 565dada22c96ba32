#!/usr/bin/env python3
"""Write small images in every format gpucv reads, with OpenCV's encoders, from formulas the
Rust tests recompute (tests/suite/formats.rs), so that the decoders are checked value for value.

    python3 tests/data/make_format_refs.py

Grey: v(x, y) = (1237 x + 4099 y) mod 2^bits. Colour channel c (R, G, B): the same with
x + 7 c in place of x. Images are 40x30.
"""
import os

import cv2
import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "formats")
W, H = 40, 30


def plane(bits, shift=0):
    y, x = np.mgrid[0:H, 0:W].astype(np.int64)
    return ((1237 * (x + shift) + 4099 * y) % (1 << bits)).astype(np.uint16 if bits == 16 else np.uint8)


def colour(bits):
    rgb = [plane(bits, 7 * c) for c in range(3)]
    return np.stack(rgb[::-1], -1)  # OpenCV's BGR order


def main():
    os.makedirs(OUT, exist_ok=True)
    ascii_pxm = [cv2.IMWRITE_PXM_BINARY, 0]
    for bits in (8, 16):
        g, c = plane(bits), colour(bits)
        cv2.imwrite(os.path.join(OUT, f"gray{bits}.pgm"), g)
        cv2.imwrite(os.path.join(OUT, f"rgb{bits}.ppm"), c)
        cv2.imwrite(os.path.join(OUT, f"gray{bits}.png"), g)
        cv2.imwrite(os.path.join(OUT, f"rgb{bits}.png"), c)
        cv2.imwrite(os.path.join(OUT, f"gray{bits}.tif"), g)
        cv2.imwrite(os.path.join(OUT, f"rgb{bits}.tif"), c)
    cv2.imwrite(os.path.join(OUT, "gray8_ascii.pgm"), plane(8), ascii_pxm)
    cv2.imwrite(os.path.join(OUT, "rgb8_ascii.ppm"), colour(8), ascii_pxm)
    cv2.imwrite(os.path.join(OUT, "rgb8.bmp"), colour(8))
    cv2.imwrite(os.path.join(OUT, "gray8.bmp"), plane(8))
    cv2.imwrite(os.path.join(OUT, "rgb8.webp"), colour(8), [cv2.IMWRITE_WEBP_QUALITY, 101])  # lossless
    print(sorted(os.listdir(OUT)))


if __name__ == "__main__":
    main()

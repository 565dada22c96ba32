#!/usr/bin/env python3
"""Make the OpenCV SIFT and ORB references of tests/suite/sift.rs (needs opencv-python-headless
5.1 and numpy; the tests need no Python):

    python3 tests/data/make_sift_refs.py

For each grey test image, cv2.SIFT_create() with its defaults (and, for camera_256, with
nfeatures=100) detects and describes; the keypoints go to tests/data/sift/NAME.csv
(x,y,size,angle,response,octave, floats as Python writes them, exact) and the descriptors,
integers 0..255 as cv2 rounds them, to NAME_desc.png (128 columns, a row per keypoint).
cv2.ORB_create()'s keypoints of the same images go to NAME_orb.csv (gpucv's ORB samples its
own pattern, so only the keypoints are compared), and cv2.SIFT's descriptors of those ORB
keypoints (`compute`: a scale space from the undoubled image, octave = the ORB level, layer 0)
to NAME_orb_sift_desc.png.
"""
import os

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "sift")
CASES = (
    ("camera_256", "camera_256.png", 0),
    ("camera_256_n100", "camera_256.png", 100),
    ("astronaut_256", "astronaut_256_gray.png", 0),
)


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, image, nfeatures in CASES:
        img = cv2.imread(os.path.join(HERE, image), cv2.IMREAD_GRAYSCALE)
        kps, desc = cv2.SIFT_create(nfeatures=nfeatures).detectAndCompute(img, None)
        with open(os.path.join(OUT, f"{name}.csv"), "w") as f:
            f.write("x,y,size,angle,response,octave\n")
            for k in kps:
                f.write(f"{k.pt[0]!r},{k.pt[1]!r},{k.size!r},{k.angle!r},{k.response!r},{k.octave}\n")
        assert np.array_equal(desc, np.rint(desc)) and desc.max() <= 255
        cv2.imwrite(os.path.join(OUT, f"{name}_desc.png"), desc.astype(np.uint8))
        print(name, len(kps))
        if nfeatures == 0:
            orb = cv2.ORB_create().detect(img, None)
            with open(os.path.join(OUT, f"{name}_orb.csv"), "w") as f:
                f.write("x,y,size,angle,response,octave\n")
                for k in orb:
                    f.write(f"{k.pt[0]!r},{k.pt[1]!r},{k.size!r},{k.angle!r},{k.response!r},{k.octave}\n")
            print(name, "orb", len(orb))
            kept, odesc = cv2.SIFT_create().compute(img, orb)
            assert len(kept) == len(orb) and np.array_equal(odesc, np.rint(odesc))
            cv2.imwrite(os.path.join(OUT, f"{name}_orb_sift_desc.png"), odesc.astype(np.uint8))


if __name__ == "__main__":
    main()

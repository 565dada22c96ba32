#!/usr/bin/env python3
"""Make the OpenCV DIS references of tests/suite/flow.rs (needs opencv-python-headless 5.1
and numpy; the tests need no Python):

    python3 tests/data/make_dis_refs.py

Crops 192x144 from the basketball pair (opencv-doc, in tests/data) and writes the crops
(PNG) and cv2.DISOpticalFlow's flow between them for each preset (.flo) to tests/data/dis/.
"""
import os

import cv2

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "dis")
CROP = (slice(160, 304), slice(224, 416))


def main():
    os.makedirs(OUT, exist_ok=True)
    frames = []
    for k in (1, 2):
        img = cv2.imread(os.path.join(HERE, f"basketball{k}.png"), cv2.IMREAD_GRAYSCALE)[CROP].copy()
        cv2.imwrite(os.path.join(OUT, f"basketball{k}_192x144.png"), img)
        frames.append(img)
    for name, preset in (("ultrafast", cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST),
                         ("fast", cv2.DISOPTICAL_FLOW_PRESET_FAST),
                         ("medium", cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)):
        flow = cv2.DISOpticalFlow_create(preset).calc(frames[0], frames[1], None)
        cv2.writeOpticalFlow(os.path.join(OUT, f"basketball_192x144_dis_{name}.flo"), flow)
        print(name, "mean |flow|", float((flow ** 2).sum(-1).mean() ** 0.5))


if __name__ == "__main__":
    main()

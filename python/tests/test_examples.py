"""The Python examples run as a user runs them."""
import os
import re
import subprocess
import sys

import numpy as np

import gpucv

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_eigenfaces_separates_faces(tmp_path):
    # examples/python/eigenfaces.py on scikit-image's LFW subset: the images it writes, and the
    # held-out faces rebuilt better than the non-faces (AUC 0.938 with the defaults on
    # lavapipe; 0.85 asserted, 0.5 being chance).
    out = subprocess.run(
        [sys.executable, os.path.join(ROOT, "examples", "python", "eigenfaces.py"), str(tmp_path)],
        capture_output=True, text=True, check=True).stdout
    auc = float(re.search(r"AUC ([0-9.]+)", out).group(1))
    assert auc >= 0.85, out
    for name, shape in (("mean_face.png", (200, 200)), ("eigenfaces.png", (100, 800)),
                        ("reconstructions.png", (200, 1200))):
        img = gpucv.imread(str(tmp_path / name), 0)
        assert img.shape == shape and img.dtype == np.uint8 and img.max() > img.min()

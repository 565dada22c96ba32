"""gpucv: GPU compute-shader computer vision with OpenCV's names and semantics.

The functions take and return numpy arrays (uint8 or float32; HxW or HxWxC with C = 1, 3 or 4,
three channels being BGR as cv2 reads them) and run on the best adapter there is: a Vulkan,
Metal or DX12 GPU, or lavapipe (software Vulkan) where there is none. Each is named and
behaves as its cv2 counterpart; where it differs its docstring says so. uint8 results are
rounded half to even and saturated, as OpenCV's saturate_cast.

    import cv2, gpucv
    img = cv2.imread("photo.png")
    blurred = gpucv.GaussianBlur(img, (0, 0), 2.0)
    edges = gpucv.Canny(gpucv.cvtColor(img, gpucv.COLOR_BGR2GRAY), 50, 150)

gpucv.Gpu() opens a context of its own and reports the adapter (`Gpu().info()`); its images
stay on the GPU, and a recording chains operations into one submission:

    gpu = gpucv.Gpu()
    img = gpu.upload(grey)
    with gpu.record() as r:
        edges = r.Canny(r.GaussianBlur(img, (5, 5), 1.2), 50, 150)
    print(r.timings)            # [(operation, GPU ms), ...]
    out = edges.download()
"""

from ._gpucv import *  # noqa: F401,F403 - the functions and classes, named as in cv2
from ._gpucv import __version__  # noqa: F401

# OpenCV's constants, with the same values, for code that passes them to either library.
BORDER_CONSTANT = 0
BORDER_REPLICATE = 1
BORDER_REFLECT = 2
BORDER_WRAP = 3
BORDER_REFLECT_101 = 4
BORDER_DEFAULT = 4
COLOR_BGR2GRAY = 6
COLOR_RGB2GRAY = 7
COLOR_BGRA2GRAY = 10
COLOR_RGBA2GRAY = 11
CV_32F = 5
INTER_NEAREST = 0
INTER_LINEAR = 1
INTER_CUBIC = 2
INTER_AREA = 3
WARP_INVERSE_MAP = 16
DFT_INVERSE = 1
DFT_SCALE = 2
DFT_ROWS = 4
DFT_COMPLEX_OUTPUT = 16
DFT_REAL_OUTPUT = 32
DFT_COMPLEX_INPUT = 64
CALIB_ZERO_DISPARITY = 1024
CALIB_FIX_INTRINSIC = 256
CALIB_CB_ADAPTIVE_THRESH = 1
CALIB_CB_NORMALIZE_IMAGE = 2
CALIB_CB_FAST_CHECK = 8
TM_SQDIFF = 0
TM_CCORR_NORMED = 3
TM_CCOEFF_NORMED = 5
RANSAC = 8
USAC_DEFAULT = 32
USAC_MAGSAC = 38
LMEDS = 4
FM_7POINT = 1
FM_8POINT = 2
FM_LMEDS = 4
FM_RANSAC = 8
HOUGH_GRADIENT = 3
KMEANS_RANDOM_CENTERS = 0
KMEANS_PP_CENTERS = 2
TERM_CRITERIA_COUNT = 1
TERM_CRITERIA_MAX_ITER = 1
TERM_CRITERIA_EPS = 2
CV_32S = 4
CC_STAT_LEFT = 0
CC_STAT_TOP = 1
CC_STAT_WIDTH = 2
CC_STAT_HEIGHT = 3
CC_STAT_AREA = 4
NORM_L1 = 2
NORM_L2 = 4
ORB_HARRIS_SCORE = 0
ORB_FAST_SCORE = 1
Stitcher_PANORAMA = 0
Stitcher_SCANS = 1
Stitcher_OK = 0
Stitcher_ERR_NEED_MORE_IMGS = 1
NORM_HAMMING = 6
DISOPTICAL_FLOW_PRESET_ULTRAFAST = 0
DISOPTICAL_FLOW_PRESET_FAST = 1
DISOPTICAL_FLOW_PRESET_MEDIUM = 2
IMREAD_UNCHANGED = -1
IMREAD_GRAYSCALE = 0
IMREAD_COLOR = 1

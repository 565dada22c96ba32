#!/usr/bin/env python3
"""gpucv against OpenCV on the same workloads, in the same run.

    pip install opencv-python-headless numpy
    cargo build --release
    python3 benches/opencv_compare.py [--size 1920x1080] [--iters 20] [--suite all|filters|fft|stereo|flow|geometry|features]
                                      [--fft-sizes 1024x1024,...] [--gpucv target/release/gpucv]

Runs `gpucv bench --json` (GPU timestamps) and then the same operations through OpenCV on the
CPU (wall time, median of the runs, OpenCV's own thread count), and prints the time ratio
gpucv / OpenCV per workload: below 1 means gpucv is faster. The FFT workloads (2D complex
forward and real-to-complex) are also run through numpy.fft (fft2 / rfft2), and gpucv's own
rustfft figure (one CPU thread, from the same gpucv run) is shown beside them. The machines are noisy: compare
ratios within one run, not absolute times across runs.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np


def median_ms(fn, iters):
    fn()  # warm-up
    times = []
    for _ in range(iters):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return times[len(times) // 2]


def workloads(w, h):
    """The same inputs as gpucv bench (src/bench.rs): a textured pattern on the 0..255 scale."""
    i = np.arange(w * h, dtype=np.uint64)
    x = (i % w).astype(np.float32)
    y = (i // w).astype(np.float32)
    g = (127.5 + 60.0 * np.sin(x * 0.05) * np.cos(y * 0.031) + ((i * 2654435761) % 61).astype(np.float32))
    g = g.astype(np.float32).reshape(h, w)
    c4 = np.stack([g, 255.0 - g, g * 0.5, np.full_like(g, 255.0)], axis=-1).astype(np.float32)
    c3 = np.ascontiguousarray(c4[:, :, :3])
    c8 = c4.astype(np.uint8)
    k3 = np.full((3, 3), 1 / 9, np.float32)
    k7 = np.full((7, 7), 1 / 49, np.float32)
    k15 = np.full((15, 15), 1 / 225, np.float32)
    dst4 = np.empty_like(c4)
    g8 = np.clip(np.rint(g), 0, 255).astype(np.uint8)  # Canny takes 8-bit input
    tw, th = min(64, w), min(64, h)
    y0, x0 = (h - th) // 2, (w - tw) // 2
    templ = np.ascontiguousarray(g[y0:y0 + th, x0:x0 + tw])

    def pyramid():
        level = g
        for _ in range(3):
            level = cv2.pyrDown(level)

    return {
        "copy_vec4 (roofline)": lambda: np.copyto(dst4, c4),
        "gaussian_5x5_gray": lambda: cv2.GaussianBlur(g, (5, 5), 1.0),
        "gaussian_17x17_gray": lambda: cv2.GaussianBlur(g, (0, 0), 2.0),
        "gaussian_5x5_rgba": lambda: cv2.GaussianBlur(c4, (5, 5), 1.0),
        "box_5x5_gray": lambda: cv2.boxFilter(g, -1, (5, 5)),
        "filter2d_3x3_gray": lambda: cv2.filter2D(g, -1, k3),
        "filter2d_7x7_gray": lambda: cv2.filter2D(g, -1, k7),
        "filter2d_15x15_gray": lambda: cv2.filter2D(g, -1, k15),
        "filter2d_7x7_rgba": lambda: cv2.filter2D(c4, -1, k7),
        "median_3x3_gray": lambda: cv2.medianBlur(g, 3),
        "median_5x5_gray": lambda: cv2.medianBlur(g, 5),
        "bilateral_d5_gray": lambda: cv2.bilateralFilter(g, 5, 30.0, 3.0),
        # OpenCV's bilateral filter takes 1 or 3 channels: RGB stands in for RGBA.
        "bilateral_d5_rgba": lambda: cv2.bilateralFilter(c3, 5, 30.0, 3.0),
        "pyramid_4_levels_gray": pyramid,
        "sobel_dx_dy_3x3_gray": lambda: (cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)),
        "canny_50_150_l2_gray": lambda: cv2.Canny(g8, 50, 150, L2gradient=True),
        "ncc_64x64_template_gray": lambda: cv2.matchTemplate(g, templ, cv2.TM_CCOEFF_NORMED),
        "to_gray_rec601": lambda: cv2.cvtColor(c4, cv2.COLOR_RGBA2GRAY),
        "unpack_rgba8": lambda: c8.astype(np.float32),
        "pack_rgba8": lambda: np.clip(np.rint(c4), 0, 255).astype(np.uint8),
    }


def geometry_workloads(w, h):
    """The geometry rows of gpucv bench (src/bench.rs, geometry_rows): the same pattern, matrices,
    map and camera."""
    i = np.arange(w * h, dtype=np.uint64)
    x = (i % w).astype(np.float32)
    y = (i // w).astype(np.float32)
    g = (127.5 + 60.0 * np.sin(x * 0.05) * np.cos(y * 0.031) + ((i * 2654435761) % 61).astype(np.float32))
    g = g.astype(np.float32).reshape(h, w)
    c4 = np.stack([g, 255.0 - g, g * 0.5, np.full_like(g, 255.0)], axis=-1).astype(np.float32)
    hw, hh = (w + 1) // 2, (h + 1) // 2
    half = cv2.resize(g, (hw, hh), interpolation=cv2.INTER_AREA)
    cx, cy = (w - 1) / 2, (h - 1) / 2
    a, s = np.radians(5.0), 1.1
    aff = np.array([[s * np.cos(a), -s * np.sin(a), cx - s * (np.cos(a) * cx - np.sin(a) * cy)],
                    [s * np.sin(a), s * np.cos(a), cy - s * (np.sin(a) * cx + np.cos(a) * cy)]])
    hom = np.array([[1.02, 0.05, -4.0], [-0.03, 0.97, 3.0], [2e-5, -1e-5, 1.0]])
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    mx = (xs + 3.0 * np.sin(ys / 9.0)).astype(np.float32)
    my = (ys + 2.0 * np.cos(xs / 13.0)).astype(np.float32)
    k = np.array([[0.9 * w, 0, cx], [0, 0.9 * w, cy], [0, 0, 1.0]])
    d = np.array([-0.28, 0.09, 0.001, -0.002, 0.0])
    b = cv2.BORDER_REFLECT_101
    return {
        "resize_half_area_gray": lambda: cv2.resize(g, (hw, hh), interpolation=cv2.INTER_AREA),
        "resize_half_linear_rgba": lambda: cv2.resize(c4, (hw, hh), interpolation=cv2.INTER_LINEAR),
        "resize_double_linear_gray": lambda: cv2.resize(half, (w, h), interpolation=cv2.INTER_LINEAR),
        "resize_double_cubic_gray": lambda: cv2.resize(half, (w, h), interpolation=cv2.INTER_CUBIC),
        "warp_affine_linear_gray": lambda: cv2.warpAffine(g, aff, (w, h), flags=cv2.INTER_LINEAR, borderMode=b),
        "warp_perspective_linear_gray": lambda: cv2.warpPerspective(g, hom, (w, h), flags=cv2.INTER_LINEAR, borderMode=b),
        "remap_linear_gray": lambda: cv2.remap(g, mx, my, cv2.INTER_LINEAR, borderMode=b),
        # cv2.undistort builds its maps on every call, as gpucv computes them in the kernel.
        "undistort_linear_gray": lambda: cv2.undistort(g, k, d),
    }


def fft_workloads(w, h):
    """The FFT inputs of gpucv bench (src/bench.rs): ((i * 2654435761) % 251) as floats."""
    i = np.arange(w * h, dtype=np.uint64)
    g = ((i * 2654435761) % 251).astype(np.float32).reshape(h, w)
    c2 = np.ascontiguousarray(np.stack([g, np.zeros_like(g)], axis=-1))  # OpenCV 2-channel complex
    c = g.astype(np.complex64)
    return {
        f"fft_c2c_{w}x{h}": (lambda: cv2.dft(c2), lambda: np.fft.fft2(c)),
        # OpenCV's real transform writes its packed (CCS) half spectrum: the R2C equivalent.
        f"fft_r2c_{w}x{h}": (lambda: cv2.dft(g), lambda: np.fft.rfft2(g)),
    }


def stereo_workload(name):
    """cv2.StereoSGBM on the stereo pair of gpucv bench (src/bench.rs) for a row
    `stereo_WxH_dD_pP`: MODE_SGBM for 4 paths (OpenCV's default single-pass mode), MODE_HH
    (full 8-path) for 8."""
    size, d, p = name.split("_")[1:4]
    w, h = (int(v) for v in size.split("x"))
    d, p = int(d[1:]), int(p[1:])
    x = np.arange(w + 20, dtype=np.int64)[None, :]
    y = np.arange(h, dtype=np.int64)[:, None]
    def pattern(xs):
        i = ((y * w + xs) % (1 << 30)).astype(np.uint64)
        v = 127.5 + 60.0 * np.sin(xs.astype(np.float32) * np.float32(0.05)) * np.cos(y.astype(np.float32) * np.float32(0.031))
        return np.round(v + ((i * 2654435761) % 61).astype(np.float32))
    shift = min(20, w // 4)
    left = np.clip(pattern(x[:, :w]), 0, 255).astype(np.uint8)
    right = np.clip(pattern(x[:, :w] + shift), 0, 255).astype(np.uint8)
    block = 5
    num = (min(d, w - 1) + 15) // 16 * 16
    sgbm = cv2.StereoSGBM_create(0, num, block, P1=8 * block * block, P2=32 * block * block,
                                 disp12MaxDiff=1, uniquenessRatio=10,
                                 mode=cv2.STEREO_SGBM_MODE_SGBM if p == 4 else cv2.STEREO_SGBM_MODE_HH)
    return lambda: sgbm.compute(left, right)


def flow_workloads(w, h):
    """The optical-flow rows of gpucv bench (src/bench.rs, flow_rows): the same pattern and
    the same moved by (1.5, 0.75) px, 8-bit for OpenCV's trackers."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    def pattern(x, y):
        return 127.5 + 60.0 * np.sin(x * 0.05) * np.cos(y * 0.031) + 30.0 * np.sin(x * 0.21 + y * 0.17)
    a = pattern(x, y).astype(np.float32)
    b = pattern(x - 1.5, y - 0.75).astype(np.float32)
    a8, b8 = (np.clip(np.rint(v), 0, 255).astype(np.uint8) for v in (a, b))
    i = np.arange(2000)
    pts = np.stack([32.0 + (i % 50) * (w - 64.0) / 50.0, 32.0 + (i // 50) * (h - 64.0) / 40.0], -1)
    pts = pts.astype(np.float32).reshape(-1, 1, 2)
    dis_medium = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    dis_fast = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_FAST)
    return {
        # gpucv's row is the GPU response only (the host sorts the candidates after).
        "corner_response_3x3_gray": lambda: cv2.cornerMinEigenVal(a, 3),
        "lk_sparse_2000pts_21x21_l3": lambda: cv2.calcOpticalFlowPyrLK(a8, b8, pts, None, winSize=(21, 21), maxLevel=3),
        "dense_lk_15x15_l3": lambda: cv2.calcOpticalFlowFarneback(a8, b8, None, 0.5, 3, 15, 3, 5, 1.2, 0),
        "dis_medium": lambda: dis_medium.calc(a8, b8, None),
        "dis_fast": lambda: dis_fast.calc(a8, b8, None),
    }


def features_workloads():
    """The matching and RANSAC rows of gpucv bench (src/bench.rs, features_rows) through cv2:
    2,000 x 2,000 descriptors, k = 2; SIFT-sized integer values in 0..256 (L2) and ORB-sized
    random bytes (Hamming). The data are drawn here (the same sizes and kinds, not the same
    values: brute force costs the same for any values)."""
    rng = np.random.default_rng(5)
    fq, ft = (rng.integers(0, 256, (2000, 128)).astype(np.float32) for _ in range(2))
    bq, bt = (rng.integers(0, 256, (2000, 32), dtype=np.uint8) for _ in range(2))
    l2, ham = cv2.BFMatcher(cv2.NORM_L2), cv2.BFMatcher(cv2.NORM_HAMMING)
    # RANSAC: 2,000 pairs under the bench's homography, 40 % moved by up to 100 px, with
    # OpenCV's defaults: cv2 stops adaptively after a few dozen samples here, while gpucv's row
    # solves and scores all 2,000 (cv2 takes no confidence of 1 that would make it do the same).
    src = np.column_stack([rng.integers(0, 1600, 2000), rng.integers(0, 1200, 2000)]).astype(np.float32)
    w = 6e-5 * src[:, 0] - 4e-5 * src[:, 1] + 1.0
    dst = np.column_stack([(0.92 * src[:, 0] + 0.08 * src[:, 1] + 35.0) / w,
                           (-0.05 * src[:, 0] + 1.04 * src[:, 1] - 20.0) / w]).astype(np.float32)
    moved = np.arange(2000) % 5 < 2
    dst[moved] += rng.integers(-100, 100, (int(moved.sum()), 2)).astype(np.float32)
    # SIFT at 1080p on the bench's scene (src/bench.rs, sift_scene): camera_256.png mirrored
    # into a 512x512 block, tiled and cut; cv2 detects and describes, as gpucv's row does.
    cam = cv2.imread(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                  "tests", "data", "camera_256.png"), cv2.IMREAD_GRAYSCALE)
    block = np.block([[cam, cam[:, ::-1]], [cam[::-1, :], cam[::-1, ::-1]]])
    scene = np.ascontiguousarray(np.tile(block, (3, 4))[:1080, :1920])
    # RANSAC for F as src/bench.rs builds it: two 1600x1200 views of points 4 to 12 units
    # ahead, 40 % moved away; a confidence so close to 1 that cv2 draws all 1,000 samples.
    x, y = rng.uniform(-4, 4, 2000), rng.uniform(-3, 3, 2000)
    z = rng.uniform(4, 12, 2000)
    c, s = np.cos(0.1), np.sin(0.1)
    x2, z2 = c * x + s * z - 1.0, -s * x + c * z + 0.2
    v1 = np.c_[1000 * x / z + 800, 1000 * y / z + 600].astype(np.float32)
    v2 = np.c_[1000 * x2 / z2 + 800, 1000 * y / z2 + 600].astype(np.float32)
    v2[moved] += rng.integers(-100, 100, (int(moved.sum()), 2)).astype(np.float32)
    k_views = np.array([[1000.0, 0, 800], [0, 1000, 600], [0, 0, 1]])
    # Hough lines of src/bench.rs's 1080p edge map: a 40-pixel grid, a diagonal every 97
    # pixels and 1 % of the pixels at random, the same map.
    i = np.arange(1920 * 1080, dtype=np.uint64)
    hx, hy = i % 1920, i // 1920
    on = (hx % 40 == 0) | (hy % 40 == 0) | ((hx + hy) % 97 == 0) | ((i * np.uint64(2654435761)) % 100 == 0)
    grid = np.where(on, 255, 0).astype(np.uint8).reshape(1080, 1920)
    # Hough circles of src/bench.rs's disc_scene: discs of radius 20 to 35 on a 120-pixel grid.
    dx, dy = (hx // 120 * 120 + 60).astype(np.int64), (hy // 120 * 120 + 60).astype(np.int64)
    rr = 20 + 5 * ((hx // 120 + hy // 120) % 4).astype(np.int64)
    inside = (hx.astype(np.int64) - dx) ** 2 + (hy.astype(np.int64) - dy) ** 2 <= rr * rr
    discs = (np.where(inside, 200, 60) + (i * np.uint64(2654435761)) % 31).astype(np.uint8).reshape(1080, 1920)
    # k-means of src/bench.rs's pixels: the SIFT scene v as (v, 255 - v, round(v / 2)).
    sv = scene.reshape(-1).astype(np.float32)
    pixels = np.stack([sv, 255 - sv, np.round(sv * 0.5)], axis=1).astype(np.float32)
    km_criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 10, 1.0)
    # Mean shift of src/bench.rs's 640x480 colour scene: the SIFT scene's v as
    # (v, 255 - v, round(v / 2)).
    mv = scene[:480, :640].astype(np.float32)
    ms_scene = np.dstack([mv, 255 - mv, np.round(mv * 0.5)]).astype(np.uint8)
    # Chessboard corners of opencv-doc's left01.jpg (tests/data/calib), refined in 11x11.
    view = cv2.imread(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                   "tests", "data", "calib", "left01.jpg"), cv2.IMREAD_GRAYSCALE)
    # PCA of the 16x16 blocks of the scene's 1024x1024 corner (4,096 samples of 256 values).
    corner = np.tile(block, (2, 2)).astype(np.float32)
    blocks = corner.reshape(64, 16, 64, 16).transpose(0, 2, 1, 3).reshape(4096, 256)
    # Panoramas (src/bench.rs, turning_views): four 640x480 views of rubberwhale1.png doubled
    # (1168x776, bilinear) by a camera of focal 700 px turned -0.24, -0.08, 0.08, 0.24 rad about
    # the vertical; cv2.Stitcher's PANORAMA mode (a sphere) against gpucv's sphere row. cv2's
    # Python Stitcher takes no other warper, so the cylinder row has no counterpart.
    photo = cv2.imread(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                    "tests", "data", "rubberwhale1.png"), cv2.IMREAD_GRAYSCALE)
    plane = cv2.cvtColor(cv2.resize(photo, (1168, 776), interpolation=cv2.INTER_LINEAR), cv2.COLOR_GRAY2BGR)
    pano_views = []
    for a in (-0.24, -0.08, 0.08, 0.24):
        c, s = np.cos(a), np.sin(a)
        m = np.array([[c, 0, -s * 700.0], [0, 1, 0], [s / 700.0, 0, c]])
        to_scene = np.array([[1, 0, 584.0], [0, 1, 388.0], [0, 0, 1]]) @ m @ np.array(
            [[1, 0, -320.0], [0, 1, -240.0], [0, 0, 1]])
        pano_views.append(cv2.warpPerspective(plane, to_scene, (640, 480),
                                              flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                              borderMode=cv2.BORDER_REFLECT_101))
    stitcher = cv2.Stitcher_create(cv2.Stitcher_PANORAMA)
    sift = cv2.SIFT_create()
    orb = cv2.ORB_create()
    return {
        "stitch_4x640x480_sphere_wall": lambda: stitcher.stitch(pano_views),
        "meanshift_640x480_sp10_sr20": lambda: cv2.pyrMeanShiftFiltering(ms_scene, 10, 20),
        "pca_4096x256_wall": lambda: cv2.PCACompute2(blocks, None),
        "chessboard_640x480_9x6_wall": lambda: cv2.cornerSubPix(
            view, cv2.findChessboardCorners(view, (9, 6))[1], (11, 11), (-1, -1),
            (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)),
        "kmeans_1920x1080_k8_wall": lambda: cv2.kmeans(pixels, 8, None, km_criteria, 1, cv2.KMEANS_PP_CENTERS),
        "hough_circles_1920x1080_discs": lambda: cv2.HoughCircles(discs, cv2.HOUGH_GRADIENT, 1, 20, param1=100,
                                                                  param2=15, minRadius=15, maxRadius=45),
        "hough_lines_1920x1080_grid_edges": lambda: cv2.HoughLines(grid, 1, np.pi / 180, 200),
        "sift_1920x1080": lambda: sift.detectAndCompute(scene, None),
        "orb_1920x1080": lambda: orb.detectAndCompute(scene, None),
        "knn_match_2000x2000_sift128_l2_k2": lambda: l2.knnMatch(fq, ft, k=2),
        "knn_match_2000x2000_orb32_hamming_k2": lambda: ham.knnMatch(bq, bt, k=2),
        "ransac_homography_2000pairs_2000samples":
            lambda: cv2.findHomography(src, dst, cv2.RANSAC, 3.0, maxIters=2000, confidence=0.995),
        "ransac_fundamental_2000pairs_1000samples":
            lambda: cv2.findFundamentalMat(v1, v2, cv2.FM_RANSAC, 3.0, 1 - 1e-15, 1000),
        # The same views' essential matrix, findEssentialMat's defaults (gpucv: host RANSAC).
        "essential_ransac_2000pairs_wall":
            lambda: cv2.findEssentialMat(v1, v2, k_views, cv2.RANSAC, 0.999, 1.0),
        "essential_ransac_2000pairs_gpu_wall":
            lambda: cv2.findEssentialMat(v1, v2, k_views, cv2.RANSAC, 0.999, 1.0),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--iters", type=int, default=20)
    ap.add_argument("--suite", default="all", choices=["all", "filters", "fft", "stereo", "flow", "geometry", "features"])
    ap.add_argument("--stereo", default=None, help="stereo cases WxH:D:P, comma-separated (default: gpucv's)")
    ap.add_argument("--fft-sizes", default=None, help="comma-separated WxH list (default: gpucv's)")
    ap.add_argument("--gpucv", default=None, help="gpucv binary (default: target/release, then target/debug)")
    ap.add_argument("--json", default=None, help="also write the combined results as JSON")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = args.gpucv
    if exe is None:
        for cand in ("target/release/gpucv", "target/debug/gpucv"):
            if os.path.exists(os.path.join(root, cand)):
                exe = os.path.join(root, cand)
                break
    if exe is None:
        sys.exit("opencv_compare: no gpucv binary; run `cargo build --release` first or pass --gpucv PATH")
    w, h = (int(v) for v in args.size.lower().split("x"))

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench.json")
        cmd = [exe, "bench", "--size", args.size, "--iters", str(args.iters), "--suite", args.suite, "--json", out]
        if args.fft_sizes:
            cmd += ["--fft-sizes", args.fft_sizes]
        if args.stereo:
            cmd += ["--stereo", args.stereo]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"opencv_compare: gpucv bench failed: {run.stderr.strip()}")
        gpu = json.load(open(out))

    cv_times = {}
    if args.suite not in ("fft", "stereo", "flow", "geometry", "features"):
        cv_times = {name: median_ms(fn, args.iters) for name, fn in workloads(w, h).items()}
    np_times = {}
    flow = None
    if args.suite in ("all", "geometry"):
        for name, fn in geometry_workloads(w, h).items():
            cv_times[name] = median_ms(fn, args.iters)
    if args.suite in ("all", "features"):
        for name, fn in features_workloads().items():
            cv_times[name] = median_ms(fn, min(args.iters, 5))
    for r in gpu["rows"]:
        if r["name"] in ("corner_response_3x3_gray", "lk_sparse_2000pts_21x21_l3", "dense_lk_15x15_l3",
                         "dis_medium", "dis_fast"):
            flow = flow or flow_workloads(w, h)
            cv_times[r["name"]] = median_ms(flow[r["name"]], min(args.iters, 3))
        if r["name"].startswith("stereo_"):
            cv_times[r["name"]] = median_ms(stereo_workload(r["name"]), min(args.iters, 3))
    for r in gpu["rows"]:
        name = r["name"]
        if name.startswith("fft_") and name not in cv_times:
            fw, fh = (int(v) for v in name.rsplit("_", 1)[1].split("x"))
            for key, (cv_fn, np_fn) in fft_workloads(fw, fh).items():
                cv_times[key] = median_ms(cv_fn, min(args.iters, 10))
                np_times[key] = median_ms(np_fn, min(args.iters, 10))
    print(f"gpucv: {gpu['adapter']} ({gpu['backend']})")
    print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads, CPU wall time")
    print(f"{w}x{h}, median of {args.iters} runs\n")
    print(f"{'workload':<36} {'gpucv ms':>10} {'OpenCV ms':>10} {'gpucv/OpenCV':>13} {'numpy ms':>10} {'rustfft ms':>11}")
    rows = []
    for r in gpu["rows"]:
        cv_ms = cv_times.get(r["name"])
        if cv_ms is None:
            continue
        ratio = r["gpu_ms"] / cv_ms
        np_ms = np_times.get(r["name"])
        rust_ms = r.get("cpu_ms")
        rows.append({"name": r["name"], "gpucv_ms": r["gpu_ms"], "opencv_ms": cv_ms, "ratio": ratio,
                     "numpy_ms": np_ms, "rustfft_ms": rust_ms})
        extra = ""
        if np_ms is not None:
            extra = f" {np_ms:>10.3f} {rust_ms:>11.3f}" if rust_ms else f" {np_ms:>10.3f} {'-':>11}"
        print(f"{r['name']:<36} {r['gpu_ms']:>10.3f} {cv_ms:>10.3f} {ratio:>13.2f}{extra}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"gpucv": gpu, "opencv_version": cv2.__version__, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()

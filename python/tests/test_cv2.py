"""gpucv's Python functions against cv2 on the same real images (tests/data), with the
tolerances of the Rust tests (tests/suite/opencv_refs.rs): float32 inputs compare with cv2's
float path; uint8 results, which cv2 computes in fixed point, within one level."""

import os
import threading

import cv2
import numpy as np
import pytest

import gpucv

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data")


def image(name, flags=cv2.IMREAD_GRAYSCALE):
    img = cv2.imread(os.path.join(DATA, name), flags)
    assert img is not None, name
    return img


CAMERA = image("camera_128x96.png")
COINS = image("coins_128x96.png")
ASTRO = image("astronaut_128x96.png", cv2.IMREAD_COLOR)  # BGR, as cv2 reads it


def close(got, want, tol, what):
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    assert got.dtype == want.dtype, f"{what}: dtype {got.dtype} != {want.dtype}"
    err = np.max(np.abs(got.astype(np.float64) - want.astype(np.float64)))
    assert err <= tol, f"{what}: max difference {err} > {tol}"


@pytest.mark.parametrize("src", [CAMERA.astype(np.float32), ASTRO.astype(np.float32)], ids=["grey", "bgr"])
def test_filters_match_opencv_in_float(src):
    close(gpucv.GaussianBlur(src, (5, 5), 1.0), cv2.GaussianBlur(src, (5, 5), 1.0), 1e-4, "GaussianBlur")
    close(gpucv.GaussianBlur(src, (0, 0), 2.0), cv2.GaussianBlur(src, (0, 0), 2.0), 1e-4, "GaussianBlur auto")
    for b in (cv2.BORDER_REPLICATE, cv2.BORDER_CONSTANT, cv2.BORDER_REFLECT):
        close(gpucv.GaussianBlur(src, (9, 9), 3.0, borderType=b), cv2.GaussianBlur(src, (9, 9), 3.0, borderType=b),
              1e-4, f"GaussianBlur border {b}")
    close(gpucv.blur(src, (5, 5)), cv2.blur(src, (5, 5)), 1e-4, "blur")
    close(gpucv.boxFilter(src, -1, (3, 7), normalize=False), cv2.boxFilter(src, -1, (3, 7), normalize=False),
          1e-3, "boxFilter sum")
    k = np.random.default_rng(7).uniform(-1, 1, (7, 7)).astype(np.float32)
    close(gpucv.filter2D(src, -1, k), cv2.filter2D(src, -1, k), 1e-3, "filter2D")
    close(gpucv.medianBlur(src, 5), cv2.medianBlur(src, 5), 0.0, "medianBlur")
    close(gpucv.bilateralFilter(src, 5, 30.0, 3.0), cv2.bilateralFilter(src, 5, 30.0, 3.0), 2e-3, "bilateralFilter")
    close(gpucv.pyrDown(src), cv2.pyrDown(src), 1e-5, "pyrDown")
    close(gpucv.pyrUp(src), cv2.pyrUp(src), 1e-5, "pyrUp")
    for interp in (cv2.INTER_LINEAR, cv2.INTER_AREA, cv2.INTER_NEAREST):
        close(gpucv.resize(src, (200, 150), interpolation=interp), cv2.resize(src, (200, 150), interpolation=interp),
              1e-4, f"resize {interp}")


def test_derivatives_match_opencv():
    src = CAMERA.astype(np.float32)
    for dx, dy, ks in ((1, 0, 3), (0, 1, 3), (1, 1, 3), (2, 0, 5), (0, 2, 7), (1, 0, 1)):
        close(gpucv.Sobel(src, cv2.CV_32F, dx, dy, ksize=ks), cv2.Sobel(src, cv2.CV_32F, dx, dy, ksize=ks), 1e-5,
              f"Sobel {dx}{dy} k{ks}")
    close(gpucv.Scharr(src, cv2.CV_32F, 0, 1), cv2.Scharr(src, cv2.CV_32F, 0, 1), 1e-5, "Scharr")
    close(gpucv.Laplacian(src, cv2.CV_32F, ksize=3), cv2.Laplacian(src, cv2.CV_32F, ksize=3), 1e-5, "Laplacian")
    # uint8 input, float32 output (ddepth CV_32F), as cv2.
    close(gpucv.Sobel(CAMERA, cv2.CV_32F, 1, 0), cv2.Sobel(CAMERA, cv2.CV_32F, 1, 0), 1e-5, "Sobel uint8")


def test_uint8_in_uint8_out_within_a_level():
    for src in (CAMERA, ASTRO):
        close(gpucv.GaussianBlur(src, (5, 5), 1.0), cv2.GaussianBlur(src, (5, 5), 1.0), 1, "GaussianBlur uint8")
        close(gpucv.blur(src, (3, 3)), cv2.blur(src, (3, 3)), 1, "blur uint8")
        close(gpucv.medianBlur(src, 3), cv2.medianBlur(src, 3), 0, "medianBlur uint8")
        close(gpucv.pyrDown(src), cv2.pyrDown(src), 1, "pyrDown uint8")


def test_grey_conversion_and_canny_are_bit_exact():
    close(gpucv.cvtColor(ASTRO, gpucv.COLOR_BGR2GRAY), cv2.cvtColor(ASTRO, cv2.COLOR_BGR2GRAY), 0, "cvtColor")
    rgb = np.ascontiguousarray(ASTRO[:, :, ::-1])
    close(gpucv.cvtColor(rgb, gpucv.COLOR_RGB2GRAY), cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), 0, "cvtColor RGB")
    f = ASTRO.astype(np.float32)
    close(gpucv.cvtColor(f, gpucv.COLOR_BGR2GRAY), cv2.cvtColor(f, cv2.COLOR_BGR2GRAY), 1e-4, "cvtColor float")
    for img in (CAMERA, COINS, gpucv.cvtColor(ASTRO, gpucv.COLOR_BGR2GRAY)):
        for lo, hi, ap, l2 in ((50, 150, 3, False), (100, 200, 3, True), (500, 1500, 5, False)):
            close(gpucv.Canny(img, lo, hi, apertureSize=ap, L2gradient=l2),
                  cv2.Canny(img, lo, hi, apertureSize=ap, L2gradient=l2), 0, f"Canny {lo} {hi} {ap} {l2}")


def test_non_contiguous_arrays_are_read_in_logical_order():
    view = CAMERA[::2, 1::3]
    assert not view.flags["C_CONTIGUOUS"]
    close(gpucv.GaussianBlur(view, (3, 3), 0.8), cv2.GaussianBlur(np.ascontiguousarray(view), (3, 3), 0.8), 1,
          "a strided view")


def test_bad_arrays_raise_clear_errors():
    with pytest.raises(TypeError, match="uint8 or float32"):
        gpucv.GaussianBlur(CAMERA.astype(np.float64), (3, 3), 1.0)
    with pytest.raises(TypeError, match="uint8 or float32"):
        gpucv.GaussianBlur([[1, 2], [3, 4]], (3, 3), 1.0)
    with pytest.raises(ValueError, match="C = 1, 3 or 4"):
        gpucv.GaussianBlur(np.zeros((8, 8, 2), np.uint8), (3, 3), 1.0)
    with pytest.raises(ValueError, match="odd"):
        gpucv.GaussianBlur(CAMERA, (4, 4), 1.0)
    with pytest.raises(ValueError, match="square"):
        gpucv.GaussianBlur(CAMERA, (3, 5), 1.0)
    with pytest.raises(ValueError, match="3 and 5"):
        gpucv.medianBlur(CAMERA, 7)
    with pytest.raises(ValueError, match="grey"):
        gpucv.Canny(ASTRO, 50, 150)
    with pytest.raises(ValueError, match="borderType"):
        gpucv.GaussianBlur(CAMERA, (3, 3), 1.0, borderType=16)
    with pytest.raises(ValueError, match="at least one pixel"):
        gpucv.GaussianBlur(np.zeros((0, 5), np.float32), (3, 3), 1.0)


def test_two_threads_share_the_context():
    want = cv2.GaussianBlur(CAMERA.astype(np.float32), (7, 7), 1.5)
    results, errors = [], []

    def work():
        try:
            for _ in range(10):
                results.append(gpucv.GaussianBlur(CAMERA.astype(np.float32), (7, 7), 1.5))
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert len(results) == 20
    for r in results:
        close(r, want, 1e-4, "threaded GaussianBlur")


def test_a_context_reports_its_adapter():
    g = gpucv.Gpu()
    info = g.info()
    assert info["adapter"] == g.adapter and info["max_buffer_size"] > 0
    assert info["shape"] in ("cpu", "subgroup", "workgroup")
    assert "Canny" in (gpucv.Canny.__doc__ or "")


def test_a_recording_chains_operations_into_one_submission():
    gpu = gpucv.Gpu()
    f = CAMERA.astype(np.float32)
    img = gpu.upload(f)
    assert img.shape == [96, 128]
    close(img.download(), f, 0, "upload and download")
    with gpu.record() as r:
        a = r.GaussianBlur(img, (5, 5), 1.0)
        b = r.medianBlur(a, 5)
        c = r.pyrDown(b)
        d = r.Sobel(c, 1, 0)
        e = r.GaussianBlur(d, (3, 3), 0.8)
    # Five operations in one submission give what five calls give, bit for bit.
    step = gpucv.GaussianBlur(f, (5, 5), 1.0)
    step = gpucv.medianBlur(step, 5)
    step = gpucv.pyrDown(step)
    step = gpucv.Sobel(step, gpucv.CV_32F, 1, 0)
    step = gpucv.GaussianBlur(step, (3, 3), 0.8)
    close(e.download(), step, 0, "recorded chain")
    labels = [label for label, _ in r.timings]
    if gpu.info()["timestamps"]:
        assert labels[:2] == ["gaussian_blur", "median_blur"], labels
        assert all(ms >= 0 for _, ms in r.timings)
    with pytest.raises(RuntimeError, match="submitted"):
        r.medianBlur(img, 3)
    # A grey uint8 chain ends in Canny's uint8 edges, as the module function gives them.
    g8 = gpu.upload(CAMERA)
    with gpu.record() as r:
        edges = r.Canny(r.GaussianBlur(g8, (3, 3), 0.8), 50, 150)
    want = gpucv.Canny(gpucv.GaussianBlur(CAMERA.astype(np.float32), (3, 3), 0.8), 50, 150)
    close(edges.download(), want, 0, "recorded Canny")
    other = gpucv.Gpu()
    with pytest.raises(ValueError, match="another gpucv.Gpu"):
        with other.record() as r:
            r.medianBlur(img, 3)


def test_geometry_matches_opencv():
    src = ASTRO.astype(np.float32)
    m = np.array([[0.9, 0.1, 5.0], [-0.08, 1.05, -3.0]])
    h = np.array([[1.0, 0.05, 2.0], [0.02, 0.95, 1.0], [1e-4, 2e-4, 1.0]])
    # f32 positions on both sides: within the Rust tests' per-pixel bound at the strongest
    # edges (tests/suite/geometry.rs: up to 0.015 bilinear, 0.039 bicubic on this scale).
    for flags, tol in ((cv2.INTER_LINEAR, 0.015), (cv2.INTER_CUBIC, 0.04)):
        close(gpucv.warpAffine(src, m, (120, 90), flags=flags), cv2.warpAffine(src, m, (120, 90), flags=flags),
              tol, f"warpAffine {flags}")
        close(gpucv.warpPerspective(src, h, (120, 90), flags=flags),
              cv2.warpPerspective(src, h, (120, 90), flags=flags), tol, f"warpPerspective {flags}")
    inv = cv2.WARP_INVERSE_MAP | cv2.INTER_LINEAR
    close(gpucv.warpAffine(src, m, (120, 90), flags=inv, borderMode=cv2.BORDER_REPLICATE),
          cv2.warpAffine(src, m, (120, 90), flags=inv, borderMode=cv2.BORDER_REPLICATE), 0.015, "inverse map")


def test_matching_and_corners_match_opencv():
    img = CAMERA.astype(np.float32)
    templ = np.ascontiguousarray(img[30:54, 40:64])
    for method, tol in ((cv2.TM_CCOEFF_NORMED, 1e-3), (cv2.TM_CCORR_NORMED, 1e-3)):
        close(gpucv.matchTemplate(img, templ, method), cv2.matchTemplate(img, templ, method), tol, f"method {method}")
    got, want = gpucv.matchTemplate(img, templ, cv2.TM_SQDIFF), cv2.matchTemplate(img, templ, cv2.TM_SQDIFF)
    close(got / want.max(), want / want.max(), 1e-4, "TM_SQDIFF (relative)")
    assert np.unravel_index(np.argmin(got), got.shape) == (30, 40)
    # Corners: at least 97 % of OpenCV's found at the same pixel, as tests/suite/features.rs.
    cam = image("camera_256.png")
    ours = gpucv.goodFeaturesToTrack(cam, 200, 0.01, 10)
    cv = cv2.goodFeaturesToTrack(cam, 200, 0.01, 10)
    assert ours.shape[1:] == (1, 2) and ours.dtype == np.float32
    theirs = {tuple(p) for p in cv.reshape(-1, 2).astype(int)}
    same = sum(tuple(p) in theirs for p in ours.reshape(-1, 2).astype(int))
    assert same * 100 >= len(theirs) * 97, f"{same} of {len(theirs)}"


def test_sparse_flow_matches_opencv_on_real_frames():
    a, b = image("rubberwhale1.png"), image("rubberwhale2.png")
    pts = cv2.goodFeaturesToTrack(a, 300, 0.01, 7)
    ours, st, err = gpucv.calcOpticalFlowPyrLK(a, b, pts, None)
    cv, cst, _ = cv2.calcOpticalFlowPyrLK(a, b, pts, None)
    assert ours.shape == cv.shape and st.shape == cst.shape and st.dtype == np.uint8 and err.shape == st.shape
    both = (st.ravel() == 1) & (cst.ravel() == 1)
    d = np.hypot(*(ours - cv).reshape(-1, 2)[both].T)
    # As tests/suite/flow.rs: 0.1 px on at least 95 % of the points both track.
    assert np.mean(d <= 0.1) >= 0.95, np.mean(d <= 0.1)


def test_stereo_finds_a_random_dot_stereogram():
    # Julesz: a texture and itself shifted by 9 px; every visible pixel has disparity 9.
    rng = np.random.default_rng(3)
    tex = rng.integers(0, 256, (60, 140)).astype(np.uint8)
    tex = cv2.GaussianBlur(tex, (3, 3), 0.7)
    left, right = np.ascontiguousarray(tex[:, 0:120]), np.ascontiguousarray(tex[:, 9:129])
    d = gpucv.StereoSGM(numDisparities=32, paths=8).compute(left, right)
    assert d.dtype == np.float32 and d.shape == left.shape
    visible = d[:, 32:]  # past the search range from the left edge
    assert np.mean(np.abs(visible - 9.0) <= 0.25) >= 0.99, np.mean(np.abs(visible - 9.0) <= 0.25)
    # The default is the dense map; the strict sparse output leaves most of the left edge,
    # which the right view does not see, +inf (a few small disparities agree there by chance).
    assert np.isfinite(d).all()
    sparse = gpucv.StereoSGM(numDisparities=32, paths=8, fillHoles=False, uniqueness=0.95,
                             lrCheck=1.0).compute(left, right)
    assert np.isinf(sparse[:, :9]).mean() >= 0.6, np.isinf(sparse[:, :9]).mean()  # 0.81 measured
    kept = sparse[:, 32:][np.isfinite(sparse[:, 32:])]
    assert kept.size >= 0.95 * visible.size and np.mean(np.abs(kept - 9.0) <= 0.25) >= 0.99
    with pytest.raises(ValueError, match="image sizes differ"):
        gpucv.StereoSGM().compute(left, np.ascontiguousarray(right[:, :100]))


def test_separable_pyramids_corners_and_spectra_match_references():
    src = COINS.astype(np.float32)
    rng = np.random.default_rng(2)
    kx, ky = rng.uniform(-1, 1, 5).astype(np.float32), rng.uniform(-1, 1, 3).astype(np.float32)
    close(gpucv.sepFilter2D(src, -1, kx, ky), cv2.sepFilter2D(src, -1, kx, ky), 2e-4, "sepFilter2D")
    theirs = [src]
    for _ in range(3):  # cv2's Python module has no buildPyramid: its definition, by pyrDown
        theirs.append(cv2.pyrDown(theirs[-1]))
    ours = gpucv.buildPyramid(src, 3)
    assert len(ours) == len(theirs) == 4
    # Level 1 sums integers exactly (1e-5, as the Rust tests); above it the inputs are no
    # longer integers, and 25 f32 products of values below 255 round within 25 * 2^-24 * 255.
    for k, (a, b) in enumerate(zip(ours, theirs)):
        close(a, b, 1e-5 if k < 2 else 4e-4, f"buildPyramid level {k}")
    # Corner responses: relative to the largest, as tests/suite/features.rs holds them.
    for got, want in ((gpucv.cornerMinEigenVal(src, 3), cv2.cornerMinEigenVal(src, 3)),
                      (gpucv.cornerHarris(src, 3, 3, 0.04), cv2.cornerHarris(src, 3, 3, 0.04))):
        scale = np.abs(want).max()
        close(got / scale, want / scale, 1e-4, "corner response")
    # Spectra against numpy in float64: relative to the largest magnitude.
    for got, want in ((gpucv.fft2(src), np.fft.fft2(src.astype(np.float64))),
                      (gpucv.rfft2(src), np.fft.rfft2(src.astype(np.float64)))):
        assert got.dtype == np.complex64 and got.shape == want.shape
        assert np.abs(got - want).max() / np.abs(want).max() < 1e-6


def test_homographies_match_opencv():
    rng = np.random.default_rng(5)
    h = np.array([[1.1, 0.05, 12.0], [-0.03, 0.95, -7.0], [2e-4, -1e-4, 1.0]])
    src = rng.uniform(0, 300, (40, 2))
    p = np.c_[src, np.ones(40)] @ h.T
    dst = p[:, :2] / p[:, 2:]
    got, mask = gpucv.findHomography(src, dst)
    want, _ = cv2.findHomography(src, dst)
    assert got.shape == (3, 3) and mask.shape == (40, 1) and mask.all()
    # Exact correspondences: gpucv's normalised DLT in f64 recovers h to rounding (1e-9 with a
    # wide margin); cv2's own result is 1.1e-5 from h here (its refinement stops there), so
    # the two agree within 1e-4.
    assert np.abs(got / got[2, 2] - h).max() < 1e-9
    assert np.abs(got / got[2, 2] - want / want[2, 2]).max() < 1e-4
    # A third of the pairs moved far: RANSAC finds the others and only them.
    bad = dst.copy()
    bad[::3] += rng.uniform(30, 60, bad[::3].shape)
    got, mask = gpucv.findHomography(src, bad, 8, 2.0)
    assert (mask.ravel() == 1).tolist() == [i % 3 != 0 for i in range(40)]
    assert np.abs(got / got[2, 2] - h).max() < 1e-6


def two_view_points(n, seed):
    """n points 4 to 12 units ahead seen by two 1280x960 cameras (focal 900 px) and the true F."""
    rng = np.random.default_rng(seed)
    k = np.array([[900.0, 0, 640], [0, 900, 480], [0, 0, 1]])
    rvec = np.array([0.05, 0.12, 0.03])
    r, _ = cv2.Rodrigues(rvec)
    t = np.array([-1.0, 0.15, 0.3])
    x = np.c_[rng.uniform(-4, 4, n), rng.uniform(-3, 3, n), rng.uniform(4, 12, n)]
    a = x @ k.T
    b = (x @ r.T + t) @ k.T
    p1, p2 = a[:, :2] / a[:, 2:], b[:, :2] / b[:, 2:]
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    kinv = np.linalg.inv(k)
    f = kinv.T @ tx @ r @ kinv
    return p1, p2, f / f[2, 2]


def epipolar_distance(f, p1, p2):
    """The larger distance of each pair's points to the other's epipolar line (cv2's error)."""
    h1, h2 = np.c_[p1, np.ones(len(p1))], np.c_[p2, np.ones(len(p2))]
    l2, l1 = h1 @ f.T, h2 @ f
    d2 = np.abs(np.sum(h2 * l2, 1)) / np.hypot(l2[:, 0], l2[:, 1])
    d1 = np.abs(np.sum(h1 * l1, 1)) / np.hypot(l1[:, 0], l1[:, 1])
    return np.maximum(d1, d2)


def test_fundamental_matrices_match_opencv():
    p1, p2, f_true = two_view_points(400, 3)
    # Exact pairs: the 8-point fit is the truth to rounding, as cv2's is.
    f8, mask = gpucv.findFundamentalMat(p1, p2, gpucv.FM_8POINT)
    want, _ = cv2.findFundamentalMat(p1, p2, cv2.FM_8POINT)
    assert f8.shape == (3, 3) and mask.shape == (400, 1) and mask.all()
    assert np.abs(f8 - f_true).max() < 1e-6 * np.abs(f_true).max()
    assert np.abs(f8 - want).max() < 1e-4 * np.abs(want).max()
    # Seven pairs: the 7-point solutions stacked; the truth is one of them, as in cv2's.
    f7, mask = gpucv.findFundamentalMat(p1[:7], p2[:7], gpucv.FM_7POINT)
    want7, _ = cv2.findFundamentalMat(p1[:7], p2[:7], cv2.FM_7POINT)
    assert f7.shape[1] == 3 and f7.shape[0] in (3, 6, 9) and f7.shape == want7.shape
    best = min(epipolar_distance(f7[i:i + 3], p1, p2).max() for i in range(0, len(f7), 3))
    assert best < 1e-6, best
    # Noise of up to 0.5 px and 40 % of the pairs moved 10 to 200 px: RANSAC and LMedS keep
    # the pairs that cv2's RANSAC keeps but for a few at the threshold, and fit the exact
    # pairs at least as well as cv2's (which keeps the model of its best sample).
    rng = np.random.default_rng(8)
    noisy = p2 + rng.uniform(-0.5, 0.5, p2.shape)
    out = np.arange(400) % 5 < 2
    ang, rad = rng.uniform(0, 2 * np.pi, 400), rng.uniform(10, 200, 400)
    noisy[out] += np.c_[rad * np.cos(ang), rad * np.sin(ang)][out]
    f_cv, m_cv = cv2.findFundamentalMat(p1, noisy, cv2.FM_RANSAC, 3.0, 0.99)
    truth = epipolar_distance(f_true, p1, noisy) <= 3.0
    d_cv = epipolar_distance(f_cv, p1, p2).mean()
    for method in (gpucv.FM_RANSAC, gpucv.FM_LMEDS):
        f, m = gpucv.findFundamentalMat(p1, noisy, method, 3.0, 0.99)
        m = m.ravel() == 1
        d = epipolar_distance(f, p1, p2).mean()
        assert d < 0.3 and d <= d_cv * 1.5, (method, d, d_cv)
        if method == gpucv.FM_RANSAC:
            assert (m != truth).sum() <= 4, (m != truth).sum()
            assert (m != (m_cv.ravel() == 1)).sum() <= 12, (m != (m_cv.ravel() == 1)).sum()
    # Epipolar lines as cv2 computes them.
    for which, pts in ((1, p1), (2, p2)):
        got = gpucv.computeCorrespondEpilines(pts.astype(np.float32), which, f_true)
        want = cv2.computeCorrespondEpilines(pts.astype(np.float32), which, f_true)
        assert got.shape == want.shape == (400, 1, 3) and got.dtype == want.dtype == np.float32
        assert np.abs(got - want).max() < 1e-5
    with pytest.raises(ValueError, match="at least 8"):
        gpucv.findFundamentalMat(p1[:6], p2[:6])
    with pytest.raises(ValueError, match="method 3"):
        gpucv.findFundamentalMat(p1, p2, 3)


def test_essential_matrices_and_poses_match_opencv():
    p1, p2, _ = two_view_points(300, 6)
    k = np.array([[900.0, 0, 640], [0, 900, 480], [0, 0, 1]])
    r_true, _ = cv2.Rodrigues(np.array([0.05, 0.12, 0.03]))
    t_true = np.array([-1.0, 0.15, 0.3]) / np.linalg.norm([-1.0, 0.15, 0.3])
    rng = np.random.default_rng(2)
    noisy = p2 + rng.uniform(-0.3, 0.3, p2.shape)
    out = np.arange(300) % 4 == 0
    noisy[out] += rng.uniform(20, 80, (int(out.sum()), 2))
    e, mask = gpucv.findEssentialMat(p1, noisy, k)
    e_cv, m_cv = cv2.findEssentialMat(p1, noisy, k, cv2.RANSAC, 0.999, 1.0)
    assert e.shape == (3, 3) and mask.shape == (300, 1)
    # Both keep the true inliers but for a few at the bound.
    truth = ~out
    assert ((mask.ravel() == 1) != truth).sum() <= 6
    assert ((m_cv.ravel() == 1) != truth).sum() <= 6
    n, r, t, front = gpucv.recoverPose(e, p1, noisy, k, mask=mask)
    n_cv, r_cv, t_cv, _ = cv2.recoverPose(e_cv, p1, noisy, k, mask=m_cv.copy())
    assert r.shape == (3, 3) and t.shape == (3, 1) and front.shape == (300, 1)
    assert abs(n - n_cv) <= 6, (n, n_cv)
    angle = lambda a, b: np.degrees(np.arccos(np.clip((np.trace(a @ b.T) - 1) / 2, -1, 1)))
    # gpucv's pose is the truth's within 0.05 degrees; cv2's within 0.5 (no refinement).
    assert angle(r, r_true) < 0.05 and angle(r_cv, r_true) < 0.5, (angle(r, r_true), angle(r_cv, r_true))
    assert np.degrees(np.arccos(np.clip(t.ravel() @ t_true, -1, 1))) < 0.3
    with pytest.raises(ValueError, match="at least 5"):
        gpucv.findEssentialMat(p1[:4], p2[:4], k)


def test_dense_flow_recovers_a_translation():
    base = cv2.GaussianBlur(image("camera_256.png").astype(np.float32), (0, 0), 1.5)
    prev = np.ascontiguousarray(base[20:180, 20:220])
    nxt = np.ascontiguousarray(base[19:179, 18:218])  # next(x + 2, y + 1) = prev(x, y)
    flow, conf = gpucv.denseOpticalFlow(prev, nxt)
    assert flow.shape == (160, 200, 2) and conf.shape == (160, 200) and flow.dtype == np.float32
    inner = flow[16:-16, 16:-16].reshape(-1, 2)
    # As tests/suite/flow.rs holds a whole-pixel translation: the median within 0.05 px.
    assert np.abs(np.median(inner, axis=0) - [2.0, 1.0]).max() < 0.05, np.median(inner, axis=0)


def test_dis_flow_matches_cv2():
    # The basketball crop of tests/data/dis (up to 12 px of motion): gpucv's CPU shape
    # (lavapipe) gives OpenCV's DIS up to f32 summation order (tests/suite/dis.rs: 6e-4 px
    # mean at most); the GPU shape propagates across patch rows its own way (0.4-0.7 px mean
    # from OpenCV's on this pair, as accurate on known motions).
    a = image("dis/basketball1_192x144.png")
    b = image("dis/basketball2_192x144.png")
    tol = 0.005 if gpucv.Gpu().info()["shape"] == "cpu" else 1.0
    for preset in (gpucv.DISOPTICAL_FLOW_PRESET_ULTRAFAST, gpucv.DISOPTICAL_FLOW_PRESET_FAST,
                   gpucv.DISOPTICAL_FLOW_PRESET_MEDIUM):
        dis = gpucv.DISOpticalFlow_create(preset)
        assert dis.getDamping() == (1.0 if preset == gpucv.DISOPTICAL_FLOW_PRESET_MEDIUM else 0.5)
        dis.setDamping(0.0)  # OpenCV's undamped steps
        got = dis.calc(a, b, None)
        want = cv2.DISOpticalFlow_create(preset).calc(a, b, None)
        assert got.shape == want.shape and got.dtype == np.float32
        assert np.hypot(*(got - want).transpose(2, 0, 1)).mean() < tol, preset
    dis = gpucv.DISOpticalFlow_create()
    assert dis.getPatchSize() == 8 and dis.getFinestScale() == 2
    dis.setPatchStride(8)
    with pytest.raises(ValueError, match="stride"):
        dis.calc(a, b)
    with pytest.raises(ValueError, match="preset"):
        gpucv.DISOpticalFlow_create(5)


def test_dis_damping_holds_a_flat_sky():
    # The camera image (its top quarter a flat sky) moved by (2.35, -1.6) px with OpenCV's cubic
    # resampling: gpucv's default damping keeps the sky's patches from drifting, and its mean
    # endpoint error (pixels 16 or more from the border) is below cv2's DIS medium's
    # (benches/flow_accuracy.py: 0.105 against 0.314 px).
    a = cv2.GaussianBlur(image("camera_256.png").astype(np.float32), (0, 0), 1.5)
    ys, xs = np.mgrid[0:256, 0:256].astype(np.float32)
    b = cv2.remap(a, xs - 2.35, ys + 1.6, cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    a8 = np.clip(np.rint(a), 0, 255).astype(np.uint8)
    b8 = np.clip(np.rint(b), 0, 255).astype(np.uint8)

    def epe(f):
        e = np.hypot(f[..., 0] - 2.35, f[..., 1] + 1.6)
        return e[16:-16, 16:-16].mean()

    got = epe(gpucv.DISOpticalFlow_create(gpucv.DISOPTICAL_FLOW_PRESET_MEDIUM).calc(a8, b8, None))
    want = epe(cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM).calc(a8, b8, None))
    assert got < 0.2 and got < 0.6 * want, (got, want)


def test_bfmatcher_matches_cv2_on_sift_and_orb_descriptors():
    # cv2's own detectors give the descriptors; both matchers see the same arrays.
    a, b = image("rubberwhale1.png"), image("rubberwhale2.png")
    sift = cv2.SIFT_create(nfeatures=800)
    _, da = sift.detectAndCompute(a, None)
    _, db = sift.detectAndCompute(b, None)
    got = gpucv.BFMatcher(gpucv.NORM_L2).knnMatch(da, db, k=2)
    want = cv2.BFMatcher(cv2.NORM_L2).knnMatch(da, db, k=2)
    assert len(got) == len(want) == len(da)
    for g, w in zip(got, want):
        # SIFT's values are integers, so the squared sums are exact on both sides: the same
        # trains, in the same order, and distances to f32 rounding of the root.
        assert [m.trainIdx for m in g] == [m.trainIdx for m in w]
        for m, n in zip(g, w):
            assert m.queryIdx == n.queryIdx and abs(m.distance - n.distance) <= 1e-5 * max(n.distance, 1.0)
    # Lowe's ratio test keeps the same matches; the cross-check the same pairs.
    keep = lambda ms: [(m[0].queryIdx, m[0].trainIdx) for m in ms if m[0].distance < 0.75 * m[1].distance]
    assert keep(got) == keep(want) and len(keep(got)) > 100
    cross = [(m.queryIdx, m.trainIdx) for m in gpucv.BFMatcher(gpucv.NORM_L2, crossCheck=True).match(da, db)]
    assert cross == [(m.queryIdx, m.trainIdx) for m in cv2.BFMatcher(cv2.NORM_L2, crossCheck=True).match(da, db)]
    orb = cv2.ORB_create(nfeatures=500)
    _, oa = orb.detectAndCompute(a, None)
    _, ob = orb.detectAndCompute(b, None)
    got = gpucv.BFMatcher(gpucv.NORM_HAMMING).knnMatch(oa, ob, k=2)
    want = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(oa, ob, k=2)
    # Hamming distances are integers and tie often: cv2 keeps the lower train index first too.
    assert [[(m.trainIdx, m.distance) for m in g] for g in got] == [[(m.trainIdx, m.distance) for m in w] for w in want]
    # A mask that allows nothing for the first query and everything else.
    mask = np.ones((len(oa), len(ob)), np.uint8)
    mask[0] = 0
    masked = gpucv.BFMatcher(gpucv.NORM_HAMMING).knnMatch(oa, ob, k=2, mask=mask)
    assert masked[0] == [] and [(m.trainIdx, m.distance) for m in masked[1]] == [(m.trainIdx, m.distance) for m in want[1]]
    with pytest.raises(TypeError, match="uint8"):
        gpucv.BFMatcher(gpucv.NORM_HAMMING).knnMatch(da, db, k=2)
    with pytest.raises(ValueError, match="values"):
        gpucv.BFMatcher().knnMatch(da, db[:, :64].copy(), k=2)
    with pytest.raises(ValueError, match="normType"):
        gpucv.BFMatcher(3)


def test_sift_matches_cv2_sift():
    # Colour input goes through BGR2GRAY as cv2's does; the same keypoints and descriptors.
    img = image("astronaut_256.png", cv2.IMREAD_COLOR)
    assert img.ndim == 3
    got_kp, got_d = gpucv.SIFT_create().detectAndCompute(img, None)
    want_kp, want_d = cv2.SIFT_create().detectAndCompute(img, None)
    assert len(got_kp) == len(want_kp) > 300
    # Keypoints come sorted by position on both sides (cv2's removeDuplicatedSorted).
    for g, w in zip(got_kp, want_kp):
        assert abs(g.pt[0] - w.pt[0]) < 0.01 and abs(g.pt[1] - w.pt[1]) < 0.01
        assert abs(g.size - w.size) < 1e-3 * w.size and g.octave & 0xFFFF == w.octave & 0xFFFF
        assert abs((g.angle - w.angle + 180) % 360 - 180) < 0.1
    assert got_d.dtype == np.float32 and got_d.shape == want_d.shape
    # Values are integers on both sides; the GPU sums in another order, so a value may round
    # the other way where it lies near a half.
    assert np.abs(got_d - want_d).max() <= 2
    # A mask and nfeatures, as cv2 applies them.
    mask = np.zeros(img.shape[:2], np.uint8)
    mask[40:200, 30:220] = 255
    sift = gpucv.SIFT.create(nfeatures=100)
    got = sift.detect(img, mask)
    want = cv2.SIFT_create(nfeatures=100).detect(img, mask)
    assert sorted((round(k.pt[0], 2), round(k.pt[1], 2)) for k in got) == sorted((round(k.pt[0], 2), round(k.pt[1], 2)) for k in want)
    # No keypoints: an empty list and None, as cv2.
    kp, d = sift.detectAndCompute(np.full((64, 64), 9, np.uint8), None)
    assert len(kp) == 0 and d is None
    with pytest.raises(TypeError, match="uint8"):
        sift.detect(img.astype(np.float32))
    with pytest.raises(ValueError, match="nOctaveLayers"):
        gpucv.SIFT_create(nOctaveLayers=9).detect(img)


def test_sift_compute_describes_cv2s_keypoints_as_cv2():
    # cv2's own SIFT keypoints and cv2.ORB's (octave = ORB level: a scale space from the
    # undoubled image), passed as cv2.KeyPoint: the rows of cv2.SIFT.compute, in order.
    img = image("camera_256.png")
    sift = gpucv.SIFT_create()
    for kps in (cv2.SIFT_create().detect(img, None), cv2.ORB_create().detect(img, None)):
        got_kp, got = sift.compute(img, kps)
        want_kp, want = cv2.SIFT_create().compute(img, kps)
        assert len(got_kp) == len(want_kp) == len(kps) > 200 and got.shape == want.shape
        assert [k.pt for k in got_kp] == [k.pt for k in want_kp]
        assert np.abs(got - want).max() <= 2
    kp, d = sift.compute(img, [])
    assert kp == [] and d is None
    with pytest.raises(ValueError, match="pass None"):
        sift.compute(img, kps, np.zeros((len(kps), 128), np.float32))
    with pytest.raises(TypeError, match="not a KeyPoint"):
        sift.compute(img, [(1.0, 2.0)])
    bad = cv2.KeyPoint(10.0, 10.0, 3.0, 0.0, 0.0, 254)  # octave -2
    with pytest.raises(ValueError, match="octave -2"):
        sift.compute(img, [bad])


def test_stitcher_puts_two_crops_back_together():
    img = image("astronaut_256.png", cv2.IMREAD_COLOR)
    left, right = img[:, :170].copy(), img[:, 86:].copy()
    # SCANS: the reference's plane, where a sideways shift is exact.
    status, pano = gpucv.Stitcher_create(gpucv.Stitcher_SCANS).stitch([right, left])
    assert status == gpucv.Stitcher_OK
    assert pano.dtype == np.uint8 and pano.ndim == 3 and pano.shape[2] == 3
    assert 255 <= pano.shape[1] <= 258 and 255 <= pano.shape[0] <= 258
    # The panorama is the image again where the views cover it (BGR kept), within a few
    # levels on average (bilinear resampling at the recovered offset).
    h, w = min(pano.shape[0], 256), min(pano.shape[1], 256)
    err = np.abs(pano[8:h - 8, 8:w - 8].astype(np.float32) - img[8:h - 8, 8:w - 8].astype(np.float32)).mean()
    assert err < 4.0, err
    # PANORAMA: on a sphere, as cv2's; a shift is a small turn of a long lens, so the sphere
    # holds about the same picture.
    status, sphere = gpucv.Stitcher_create().stitch([right, left])
    assert status == gpucv.Stitcher_OK and 240 <= sphere.shape[1] <= 262 and 240 <= sphere.shape[0] <= 262
    # Without the wave correction: these views turn about the vertical already, so the
    # correction only re-centres the sweep, and both panoramas hold the same picture.
    stitcher = gpucv.Stitcher_create()
    assert stitcher.waveCorrection()
    stitcher.setWaveCorrection(False)
    assert not stitcher.waveCorrection()
    status, plain = stitcher.stitch([right, left])
    assert status == gpucv.Stitcher_OK and plain.shape == sphere.shape
    assert np.abs(plain.astype(np.float32) - sphere.astype(np.float32)).mean() < 1.0
    assert gpucv.Stitcher.create(gpucv.Stitcher_SCANS).stitch([left]) == (gpucv.Stitcher_ERR_NEED_MORE_IMGS, None)
    noise = np.random.default_rng(3).integers(0, 256, (256, 160, 3), dtype=np.uint8)
    assert gpucv.Stitcher_create().stitch([left, right, noise]) == (gpucv.Stitcher_ERR_NEED_MORE_IMGS, None)
    with pytest.raises(TypeError, match="uint8"):
        gpucv.Stitcher_create().stitch([left.astype(np.float32), right])


def test_stitcher_settings_change_what_it_does():
    img = image("astronaut_256.png", cv2.IMREAD_COLOR)
    left, right = img[:, :170].copy(), img[:, 86:].copy()
    st = gpucv.Stitcher_create(gpucv.Stitcher_SCANS)
    assert st.panoConfidenceThresh() == 1.0 and st.warper() == "plane" and st.exposureCompensation()
    # Feathering and no gains still put the crops back together.
    st.setBlender("feather")
    st.setExposureCompensation(False)
    assert not st.exposureCompensation()
    status, pano = st.stitch([right, left])
    assert status == gpucv.Stitcher_OK and 255 <= pano.shape[1] <= 258
    h, w = min(pano.shape[0], 256), min(pano.shape[1], 256)
    err = np.abs(pano[8:h - 8, 8:w - 8].astype(np.float32) - img[8:h - 8, 8:w - 8].astype(np.float32)).mean()
    assert err < 4.0, err
    # ORB features relate the crops too (ORB localises less well than SIFT: a homography of
    # scale 1.0035 against SIFT's 1.0007, about a pixel off at the far edge, so only the
    # panorama's size is checked).
    orb = gpucv.Stitcher_create(gpucv.Stitcher_SCANS)
    orb.setFeaturesFinder(gpucv.ORB_create(nfeatures=1500))
    status, pano = orb.stitch([right, left])
    assert status == gpucv.Stitcher_OK and 250 <= pano.shape[1] <= 265
    # A cylinder instead of the plane: the same views, a panorama of about the same size.
    st.setWarper("cylindrical")
    assert st.warper() == "cylindrical"
    status, cyl = st.stitch([right, left])
    assert status == gpucv.Stitcher_OK and 240 <= cyl.shape[1] <= 262
    # A confidence no pair reaches: the views are taken as unrelated, as cv2 reports it.
    st.setPanoConfidenceThresh(1000.0)
    assert st.stitch([right, left]) == (gpucv.Stitcher_ERR_NEED_MORE_IMGS, None)
    with pytest.raises(ValueError, match="warper"):
        st.setWarper("fisheye")
    with pytest.raises(ValueError, match="bands"):
        st.setBlender("multiband", 40)
    with pytest.raises(TypeError, match="SIFT_create"):
        st.setFeaturesFinder(cv2.SIFT_create())
    with pytest.raises(ValueError, match="0 or more"):
        st.setPanoConfidenceThresh(-1.0)


def test_orb_finds_cv2s_keypoints_and_relates_views():
    img = image("astronaut_256.png", cv2.IMREAD_COLOR)
    got_kp, got_d = gpucv.ORB_create().detectAndCompute(img, None)
    want = cv2.ORB_create().detect(img, None)
    assert got_d.dtype == np.uint8 and got_d.shape == (len(got_kp), 32)
    assert abs(len(got_kp) - len(want)) <= 0.03 * len(want)
    found = sum(1 for w in want if any(g.octave == w.octave and abs(g.pt[0] - w.pt[0]) < 1 and abs(g.pt[1] - w.pt[1]) < 1 for g in got_kp))
    assert found >= 0.9 * len(want), (found, len(want))
    # gpucv's own descriptors match across a rotation by Hamming distance.
    rot = cv2.warpAffine(img, cv2.getRotationMatrix2D((128, 128), 25, 1.0), (256, 256))
    kb, db = gpucv.ORB.create().detectAndCompute(rot, None)
    knn = gpucv.BFMatcher(gpucv.NORM_HAMMING).knnMatch(got_d, db, k=2)
    good = [m[0] for m in knn if len(m) == 2 and m[0].distance < 0.75 * m[1].distance]
    m = cv2.getRotationMatrix2D((128, 128), 25, 1.0)
    src = np.array([got_kp[g.queryIdx].pt for g in good])
    dst = np.array([kb[g.trainIdx].pt for g in good])
    correct = np.linalg.norm(src @ m[:, :2].T + m[:, 2] - dst, axis=1) < 3
    assert len(good) >= 40 and correct.mean() > 0.8, (len(good), correct.mean())
    # A mask: cv2's keypoints under it, found as without one.
    mask = np.zeros(img.shape[:2], np.uint8)
    mask[40:200, 60:220] = 255
    got_m = gpucv.ORB_create().detect(img, mask)
    want_m = cv2.ORB_create().detect(img, mask)
    assert all(mask[int(k.pt[1]), int(k.pt[0])] for k in got_m)
    assert abs(len(got_m) - len(want_m)) <= 0.05 * len(want_m), (len(got_m), len(want_m))
    found = sum(1 for w in want_m if any(g.octave == w.octave and abs(g.pt[0] - w.pt[0]) < 1 and abs(g.pt[1] - w.pt[1]) < 1 for g in got_m))
    assert found >= 0.9 * len(want_m), (found, len(want_m))
    with pytest.raises(ValueError, match="mask has shape"):
        gpucv.ORB_create().detect(img, mask[:10])
    with pytest.raises(ValueError, match="WTA_K"):
        gpucv.ORB_create(WTA_K=3)


def test_hough_lines_and_segments_match_opencv():
    # cv2.Canny of opencv-doc's sudoku.png (tests/data/make_hough_refs.py), through both.
    edges = image("hough/sudoku_edges.png")
    theta = np.pi / 180
    for got, want in (
        (gpucv.HoughLines(edges, 1, theta, 150), cv2.HoughLines(edges, 1, theta, 150)),
        (gpucv.HoughLinesWithAccumulator(edges, 1, theta, 150, min_theta=0.5, max_theta=2.0),
         cv2.HoughLinesWithAccumulator(edges, 1, theta, 150, min_theta=0.5, max_theta=2.0)),
        (gpucv.HoughLinesP(edges, 1, theta, 80, minLineLength=30, maxLineGap=10),
         cv2.HoughLinesP(edges, 1, theta, 80, minLineLength=30, maxLineGap=10)),
    ):
        # The same detections in the same order (lavapipe; see tests/suite/hough.rs).
        assert got.dtype == want.dtype and got.shape == want.shape, (got.shape, want.shape)
        assert np.array_equal(got, want)
    blank = np.zeros((32, 32), np.uint8)
    for f in ("HoughLines", "HoughLinesWithAccumulator", "HoughLinesP"):
        got, want = getattr(gpucv, f)(blank, 1, theta, 10), getattr(cv2, f)(blank, 1, theta, 10)
        assert got.shape == want.shape and got.dtype == want.dtype, f
    with pytest.raises(ValueError, match="rho"):
        gpucv.HoughLines(edges, 0, theta, 10)
    with pytest.raises(ValueError, match="srn"):
        gpucv.HoughLines(edges, 1, theta, 10, srn=2, stn=2)


def test_hough_circles_match_opencv():
    # smarties.png's grey levels as cv2.imread reads them (tests/data/make_hough_refs.py).
    grey = image("hough/smarties_gray.png")
    for kw in (dict(param1=100, param2=30), dict(param1=100, param2=30, minRadius=10, maxRadius=40),
               dict(param1=100, param2=30, maxRadius=-1)):
        got = gpucv.HoughCircles(grey, gpucv.HOUGH_GRADIENT, 1, 20, **kw)
        want = cv2.HoughCircles(grey, cv2.HOUGH_GRADIENT, 1, 20, **kw)
        # The same circles in the same order (lavapipe; see tests/suite/hough.rs).
        assert got.dtype == want.dtype and got.shape == want.shape, (got.shape, want.shape)
        assert np.array_equal(got, want), kw
    flat = np.full((40, 40), 90, np.uint8)
    assert gpucv.HoughCircles(flat, gpucv.HOUGH_GRADIENT, 1, 20) is None
    assert cv2.HoughCircles(flat, cv2.HOUGH_GRADIENT, 1, 20) is None
    with pytest.raises(ValueError, match="HOUGH_GRADIENT"):
        gpucv.HoughCircles(grey, 4, 1, 20)
    with pytest.raises(ValueError, match="dp"):
        gpucv.HoughCircles(grey, gpucv.HOUGH_GRADIENT, 0, 20)


def test_kmeans_matches_opencv():
    # Colour quantisation as cv2's samples write it: the pixels as float32 B, G, R rows.
    z = image("astronaut_128x96.png", cv2.IMREAD_COLOR).reshape(-1, 3).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 10, 1.0)
    for flags in (cv2.KMEANS_PP_CENTERS, cv2.KMEANS_RANDOM_CENTERS):
        cv2.setRNGSeed(4)
        gpucv.setRNGSeed(4)
        # Two calls in a row: the second continues the generator's stream, as cv2's.
        for _ in range(2):
            c, labels, centres = gpucv.kmeans(z, 6, None, criteria, 2, flags)
            wc, wl, wcen = cv2.kmeans(z, 6, None, criteria, 2, flags)
            assert labels.shape == wl.shape == (len(z), 1) and labels.dtype == wl.dtype
            assert centres.shape == wcen.shape == (6, 3) and centres.dtype == wcen.dtype
            # The same labels (lavapipe), compactness to f32 summation, centres to 1e-3.
            assert (labels == wl).mean() >= 0.999
            assert abs(c - wc) <= 1e-5 * wc, (c, wc)
            assert np.abs(centres - wcen).max() <= 1e-3
    with pytest.raises(ValueError, match="clusters"):
        gpucv.kmeans(z[:3], 5, None, criteria, 1, cv2.KMEANS_PP_CENTERS)
    with pytest.raises(ValueError, match="initial labels"):
        gpucv.kmeans(z, 3, None, criteria, 1, 1)


def test_connected_components_match_opencv():
    binary = image("cluster/sudoku_binary.png")
    for conn in (4, 8):
        n, labels, stats, centroids = gpucv.connectedComponentsWithStats(binary, connectivity=conn)
        wn, wl, ws, wc = cv2.connectedComponentsWithStats(binary, connectivity=conn)
        assert n == wn and labels.shape == wl.shape and labels.dtype == wl.dtype
        assert stats.dtype == ws.dtype and centroids.dtype == wc.dtype
        # The same partition: each gpucv label covers exactly one cv2 label's pixels.
        pairs = np.unique(np.stack([labels.ravel(), wl.ravel()]), axis=1)
        assert pairs.shape[1] == n
        order = pairs[1][np.argsort(pairs[0])]
        assert np.array_equal(stats, ws[order]) and np.allclose(centroids, wc[order], rtol=0, atol=1e-9)
        m, only = gpucv.connectedComponents(binary, connectivity=conn)
        assert m == n and np.array_equal(only, labels)
    with pytest.raises(ValueError, match="4 or 8"):
        gpucv.connectedComponents(binary, connectivity=6)


def _patches(n=600, seed=4):
    """8x8 patches of a real image (samples as rows, float32 in 0..1)."""
    img = gpucv.imread(os.path.join(DATA, "camera_256.png"), 0).astype(np.float32) / 255
    rng = np.random.default_rng(seed)
    ys, xs = rng.integers(0, 248, n), rng.integers(0, 248, n)
    return np.stack([img[y:y + 8, x:x + 8].reshape(-1) for y, x in zip(ys, xs)])


def test_pca_matches_opencv_and_numpy():
    # More samples than values (covariance) and fewer (the Gram matrix), float32 and float64.
    for x in (_patches(), _patches(40).reshape(10, 256), _patches(30).astype(np.float64)):
        mean, vectors, values = gpucv.PCACompute2(x, None, maxComponents=6)
        wmean, wvectors, wvalues = cv2.PCACompute2(x, None, maxComponents=6)
        assert mean.shape == wmean.shape and mean.dtype == wmean.dtype
        assert vectors.shape == wvectors.shape and values.shape == wvalues.shape
        assert np.abs(mean - wmean).max() <= 1e-5
        x64 = x.astype(np.float64)
        c = x64 - x64.mean(0)
        cov = c.T @ c / len(x) if x.shape[1] <= len(x) else c @ c.T / len(x)
        exact = np.linalg.eigvalsh(cov)[::-1][:6]
        big = exact >= 1e-4 * exact[0]
        assert np.all(np.abs(values[:, 0] - exact)[big] <= 1e-4 * exact[big])
        # Components up to sign, where the eigenvalues stand apart.
        cos = np.abs(np.sum(vectors.astype(np.float64) * wvectors, axis=1))
        assert cos[:3].min() >= 0.9999, cos
        # The retained-variance overload keeps what cv2's does.
        for fraction in (0.5, 0.9):
            _, kept = gpucv.PCACompute(x, None, retainedVariance=fraction)
            _, wkept = cv2.PCACompute(x, None, retainedVariance=fraction)
            assert kept.shape == wkept.shape
    # Projection and back-projection against cv2's with the same subspace.
    x = _patches()
    mean, vectors = cv2.PCACompute(x, None, maxComponents=10)
    coords = gpucv.PCAProject(x, mean, vectors)
    assert np.abs(coords - cv2.PCAProject(x, mean, vectors)).max() <= 1e-4
    back = gpucv.PCABackProject(coords, mean, vectors)
    assert np.abs(back - cv2.PCABackProject(coords, mean, vectors)).max() <= 1e-4
    with pytest.raises(ValueError):
        gpucv.PCACompute(x, np.zeros((1, 3), np.float32))
    with pytest.raises(ValueError):
        gpucv.PCACompute(x, None, retainedVariance=1.5)
    with pytest.raises(ValueError):
        gpucv.PCAProject(x[:, :10], mean, vectors)


def test_pyr_mean_shift_filtering_matches_opencv():
    img = cv2.imread(os.path.join(DATA, "astronaut_128x96.png"), cv2.IMREAD_COLOR)
    for args, kw in (((8, 16), {}), ((6, 20), {"maxLevel": 0}), ((12, 24), {"maxLevel": 2}),
                     ((5.5, 12.5), {"termcrit": (cv2.TERM_CRITERIA_MAX_ITER + cv2.TERM_CRITERIA_EPS, 10, 3)})):
        got = gpucv.pyrMeanShiftFiltering(img[:95, :127], *args, **kw)
        want = cv2.pyrMeanShiftFiltering(np.ascontiguousarray(img[:95, :127]), *args, **kw)
        assert got.dtype == np.uint8 and got.shape == want.shape
        assert np.array_equal(got, want), (args, kw, int((got != want).sum()))
    with pytest.raises(ValueError):
        gpucv.pyrMeanShiftFiltering(img[:, :, 0], 8, 16)
    with pytest.raises(ValueError):
        gpucv.pyrMeanShiftFiltering(img, 8, 16, maxLevel=9)


def test_chessboard_calibration_matches_opencv():
    # opencv-doc's left/right views (tests/data/calib): the corners, each camera's calibration
    # and the rig's, against cv2's on the same input.
    calib = os.path.join(DATA, "calib")
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)
    obj = np.zeros((54, 3), np.float32)
    obj[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * 25
    points = {}
    for side in ("left", "right"):
        ours, theirs = [], []
        for v in (1, 2, 3, 5, 8, 11, 14):
            grey = cv2.imread(os.path.join(calib, f"{side}{v:02d}.jpg"), cv2.IMREAD_GRAYSCALE)
            ok, c = gpucv.findChessboardCorners(grey, (9, 6))
            wok, wc = cv2.findChessboardCorners(grey, (9, 6))
            assert ok and wok and c.shape == wc.shape == (54, 2) and c.dtype == np.float32
            refined = gpucv.cornerSubPix(grey, c, (11, 11), (-1, -1), crit)
            # In place too, as cv2.
            assert np.array_equal(refined, c)
            want = cv2.cornerSubPix(grey, wc, (11, 11), (-1, -1), crit)
            assert np.abs(refined - want).max() <= 0.1
            ours.append(refined)
            theirs.append(want)
        points[side] = theirs
        rms, k, dist, rvecs, tvecs = gpucv.calibrateCamera([obj] * len(ours), ours, (640, 480), None, None)
        wrms, wk, wdist, _, _ = cv2.calibrateCamera([obj] * len(theirs), theirs, (640, 480), None, None)
        assert abs(rms - wrms) <= 0.05 and k.shape == (3, 3) and dist.shape == (1, 5)
        assert np.all(np.abs(k - wk) <= 0.01 * np.abs(wk) + 1e-9)
        assert len(rvecs) == len(tvecs) == len(ours) and rvecs[0].shape == (3, 1)
        assert isinstance(rvecs, tuple)
    _, k1, d1, _, _ = cv2.calibrateCamera([obj] * 7, points["left"], (640, 480), None, None)
    _, k2, d2, _, _ = cv2.calibrateCamera([obj] * 7, points["right"], (640, 480), None, None)
    got = gpucv.stereoCalibrate([obj] * 7, points["left"], points["right"], k1, d1, k2, d2, (640, 480))
    want = cv2.stereoCalibrate([obj] * 7, points["left"], points["right"], k1, d1, k2, d2, (640, 480),
                               flags=cv2.CALIB_FIX_INTRINSIC)
    assert abs(got[0] - want[0]) <= 0.05
    assert np.abs(got[5] - want[5]).max() <= 1e-3
    assert got[6].shape == (3, 1) and np.abs(got[6] - want[6]).max() <= 0.01 * np.linalg.norm(want[6])
    flat = np.full((480, 640), 128, np.uint8)
    ok, c = gpucv.findChessboardCorners(flat, (9, 6))
    assert not ok and c.shape == (0, 2)
    with pytest.raises(ValueError):
        gpucv.calibrateCamera([obj] * 2, points["left"][:2], (640, 480), None, None)


def test_lo_ransac_is_as_accurate_as_opencvs_usac_default():
    # Noisy pairs (2 px, so a third of the true pairs fall outside the 3 px threshold) with
    # 20 % outliers: gpucv's LO-RANSAC (USAC_DEFAULT) maps the view's corners at least as
    # near the truth as cv2's USAC_DEFAULT on average (0.70 against 0.84 px in
    # benches/ransac_accuracy.py; asked: within 10 % of cv2's), and nearer than plain RANSAC.
    truth = np.array([[0.9, 0.1, 30.0], [-0.08, 1.05, 12.0], [3e-4, -2e-4, 1.0]])
    c = np.array([[0, 0, 1], [640, 0, 1], [640, 480, 1], [0, 480, 1]], float).T

    def corner_error(h):
        a, b = (h / h[2, 2]) @ c, truth @ c
        return np.mean(np.hypot(*(a[:2] / a[2] - b[:2] / b[2])))

    errs = {"lo": [], "plain": [], "cv2": []}
    for draw in range(10):
        rng = np.random.default_rng(draw)
        src = rng.uniform(0, [640, 480], (500, 2))
        p = np.c_[src, np.ones(500)] @ truth.T
        dst = p[:, :2] / p[:, 2:] + rng.normal(0, 2.0, (500, 2))
        out = rng.random(500) < 0.2
        dst[out] = rng.uniform(0, [640, 480], (int(out.sum()), 2))
        errs["lo"].append(corner_error(gpucv.findHomography(src, dst, gpucv.USAC_DEFAULT, 3.0)[0]))
        errs["plain"].append(corner_error(gpucv.findHomography(src, dst, gpucv.RANSAC, 3.0)[0]))
        errs["cv2"].append(corner_error(cv2.findHomography(src, dst, cv2.USAC_DEFAULT, 3.0)[0]))
    lo, plain, ref = (np.mean(errs[k]) for k in ("lo", "plain", "cv2"))
    assert lo <= 1.1 * ref, (lo, ref)
    assert lo < plain, (lo, plain)


def noisy_two_views(draw, seed):
    """two_view_points(500, seed) exact, and with 1 px of noise in both views and half of the
    second view's points anywhere in it."""
    rng = np.random.default_rng(draw)
    p1, p2, _ = two_view_points(500, seed)
    q1, q2 = p1 + rng.normal(0, 1.0, p1.shape), p2 + rng.normal(0, 1.0, p2.shape)
    out = rng.random(500) < 0.5
    q2[out] = rng.uniform(0, [1280, 960], (int(out.sum()), 2))
    return p1, p2, q1, q2


def test_lo_ransac_for_f_is_as_accurate_as_opencvs_usac_default():
    # The rig of two_view_points with 1 px of noise in both views and half of the second
    # view's points anywhere: FM_RANSAC's 7-point models fit poorly under this noise, and
    # gpucv's LO-RANSAC (USAC_DEFAULT) brings the exact pairs' mean epipolar distance to cv2's
    # USAC_DEFAULT's (0.27 against 0.31 px in benches/ransac_accuracy.py --model fundamental;
    # asked: within 10 %) and under plain RANSAC's.
    dist = {"lo": [], "plain": [], "cv2": []}
    for draw in range(10):
        p1, p2, q1, q2 = noisy_two_views(draw, 40 + draw)
        for key, f in (
            ("lo", gpucv.findFundamentalMat(q1, q2, gpucv.USAC_DEFAULT, 3.0, 0.99, 1000)[0]),
            ("plain", gpucv.findFundamentalMat(q1, q2, gpucv.FM_RANSAC, 3.0, 0.99, 1000)[0]),
            ("cv2", cv2.findFundamentalMat(q1, q2, cv2.USAC_DEFAULT, 3.0, 0.99, 1000)[0]),
        ):
            dist[key].append(np.mean(epipolar_distance(f[:3], p1, p2)))
    lo, plain, ref = (np.mean(dist[key]) for key in ("lo", "plain", "cv2"))
    assert lo <= 1.1 * ref, (lo, ref)
    assert lo < plain, (lo, plain)


def test_lo_ransac_for_e_is_as_accurate_as_opencvs_usac_default():
    # As the F test above, with K known and cv2's findEssentialMat defaults (1 px, 0.999):
    # gpucv's LO-RANSAC (USAC_DEFAULT) at or below cv2's USAC_DEFAULT's exact-pair epipolar
    # distance (0.31 against 0.48 px in benches/ransac_accuracy.py --model essential; asked:
    # within 10 %) and below plain RANSAC's.
    k = np.array([[900.0, 0, 640], [0, 900, 480], [0, 0, 1]])
    kinv = np.linalg.inv(k)
    dist = {"lo": [], "plain": [], "cv2": []}
    for draw in range(6):
        p1, p2, q1, q2 = noisy_two_views(draw, 60 + draw)
        for key, e in (
            ("lo", gpucv.findEssentialMat(q1, q2, k, gpucv.USAC_DEFAULT, 0.999, 1.0)[0]),
            ("plain", gpucv.findEssentialMat(q1, q2, k, gpucv.RANSAC, 0.999, 1.0)[0]),
            ("cv2", cv2.findEssentialMat(q1, q2, k, cv2.USAC_DEFAULT, 0.999, 1.0)[0]),
        ):
            dist[key].append(np.mean(epipolar_distance(kinv.T @ e[:3] @ kinv, p1, p2)))
    lo, plain, ref = (np.mean(dist[key]) for key in ("lo", "plain", "cv2"))
    assert lo <= 1.1 * ref, (lo, ref)
    assert lo < plain, (lo, plain)


def test_magsac_is_as_accurate_as_opencvs_usac_magsac():
    # MAGSAC++ (USAC_MAGSAC) against cv2's, on the noisy pairs of the three tests above but
    # with 1 px of noise and half the pairs outliers for H too: the homography's corner error
    # and F's exact-pair epipolar distance within 10 % of cv2.USAC_MAGSAC's on average, E's
    # within 15 % (benches/ransac_accuracy.py, 20 draws: H 0.29 against 0.30 px, F 0.26
    # against 0.33, E 0.26 against 0.26; on these six draws E is 0.21 against 0.19), and
    # below plain RANSAC's.
    truth = np.array([[0.9, 0.1, 30.0], [-0.08, 1.05, 12.0], [3e-4, -2e-4, 1.0]])
    c = np.array([[0, 0, 1], [640, 0, 1], [640, 480, 1], [0, 480, 1]], float).T
    k = np.array([[900.0, 0, 640], [0, 900, 480], [0, 0, 1]])
    kinv = np.linalg.inv(k)

    def corner_error(h):
        a, b = (h / h[2, 2]) @ c, truth @ c
        return np.mean(np.hypot(*(a[:2] / a[2] - b[:2] / b[2])))

    for model in ("H", "F", "E"):
        errs = {"magsac": [], "plain": [], "cv2": []}
        for draw in range(6):
            if model == "H":
                rng = np.random.default_rng(draw)
                src = rng.uniform(0, [640, 480], (500, 2))
                p = np.c_[src, np.ones(500)] @ truth.T
                dst = p[:, :2] / p[:, 2:] + rng.normal(0, 1.0, (500, 2))
                out = rng.random(500) < 0.5
                dst[out] = rng.uniform(0, [640, 480], (int(out.sum()), 2))
                runs = [(key, lib.findHomography(src, dst, m, 3.0)[0]) for key, lib, m in (
                    ("magsac", gpucv, gpucv.USAC_MAGSAC), ("plain", gpucv, gpucv.RANSAC),
                    ("cv2", cv2, cv2.USAC_MAGSAC))]
                for key, h in runs:
                    errs[key].append(corner_error(h))
                continue
            p1, p2, q1, q2 = noisy_two_views(draw, 80 + draw)
            for key, lib, m in (("magsac", gpucv, gpucv.USAC_MAGSAC), ("plain", gpucv, gpucv.RANSAC),
                                ("cv2", cv2, cv2.USAC_MAGSAC)):
                if model == "F":
                    f = lib.findFundamentalMat(q1, q2, m, 3.0, 0.99, 1000)[0][:3]
                else:
                    f = kinv.T @ lib.findEssentialMat(q1, q2, k, m, 0.999, 1.0)[0][:3] @ kinv
                errs[key].append(np.mean(epipolar_distance(f, p1, p2)))
        mag, plain, ref = (np.mean(errs[key]) for key in ("magsac", "plain", "cv2"))
        assert mag <= (1.15 if model == "E" else 1.1) * ref, (model, mag, ref)
        assert mag < plain, (model, mag, plain)

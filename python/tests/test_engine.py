"""The rest of gpucv's Python functions against cv2 or an exact numpy construction: dft/idft,
remap, undistort, stereoRectify, and the engine's own operations (spectra, hybrid images,
pyramid blending, depth, flow colours). Tolerances are derived in the comments."""

import inspect
import json
import math
import os

import cv2
import numpy as np
import pytest

import gpucv

HERE = os.path.dirname(__file__)
DATA = os.path.join(HERE, "..", "..", "tests", "data")
CAMERA = cv2.imread(os.path.join(DATA, "camera_128x96.png"), cv2.IMREAD_GRAYSCALE)
COINS = cv2.imread(os.path.join(DATA, "coins_128x96.png"), cv2.IMREAD_GRAYSCALE)
ASTRO = cv2.imread(os.path.join(DATA, "astronaut_128x96.png"), cv2.IMREAD_COLOR)
EPS32 = float(np.finfo(np.float32).eps)


def max_err(got, want):
    assert got.shape == want.shape, f"shape {got.shape} != {want.shape}"
    return float(np.max(np.abs(got.astype(np.float64) - want.astype(np.float64))))


def fft_tol(x, n):
    """A float32 FFT's error on one output, from the standard bound c eps log2(n) ||x||_2,
    with c = 16 covering both libraries' errors and Bluestein's three transforms."""
    return 16 * EPS32 * max(math.log2(n), 1.0) * float(np.linalg.norm(x.astype(np.float64)))


# Even and odd sides: 33 = 3 x 11 takes gpucv's Bluestein path, 45 and 48 its mixed radix.
SIZES = [(64, 48), (45, 33), (50, 33), (33, 1), (1, 48)]


@pytest.mark.parametrize("w,h", SIZES)
def test_dft_matches_opencv_in_every_layout(w, h):
    x = np.ascontiguousarray(CAMERA[:h, :w]).astype(np.float32)
    n = w * h
    tol = fft_tol(x, n)
    full = gpucv.dft(x, flags=gpucv.DFT_COMPLEX_OUTPUT)
    assert full.shape == (h, w, 2) and full.dtype == np.float32
    assert max_err(full, cv2.dft(x, flags=cv2.DFT_COMPLEX_OUTPUT)) <= tol, "complex output"
    ccs = gpucv.dft(x)
    assert ccs.shape == (h, w)
    assert max_err(ccs, cv2.dft(x)) <= tol, "CCS"
    # Rows alone: each a transform of w values.
    rows_tol = fft_tol(x, w)
    assert max_err(gpucv.dft(x, flags=gpucv.DFT_ROWS | gpucv.DFT_COMPLEX_OUTPUT),
                   cv2.dft(x, flags=cv2.DFT_ROWS | cv2.DFT_COMPLEX_OUTPUT)) <= rows_tol, "rows complex"
    assert max_err(gpucv.dft(x, flags=gpucv.DFT_ROWS), cv2.dft(x, flags=cv2.DFT_ROWS)) <= rows_tol, "rows CCS"
    # The inverse of CCS is real; with DFT_SCALE it gives x back (error of the transform of
    # the spectrum, ||X||_2 = sqrt(n) ||x||_2, divided by n).
    inv_tol = tol / math.sqrt(n) * 2
    back = gpucv.idft(ccs, flags=gpucv.DFT_SCALE)
    assert back.shape == (h, w) and max_err(back, x) <= inv_tol, "idft of CCS"
    assert max_err(back, cv2.idft(cv2.dft(x), flags=cv2.DFT_SCALE)) <= inv_tol
    # Unscaled, as cv2: n times the image.
    assert max_err(gpucv.idft(ccs) / n, x) <= inv_tol, "unscaled idft"
    # Complex in: the inverse as cv2 (complex, unscaled), and its real part.
    spec = cv2.dft(x, flags=cv2.DFT_COMPLEX_OUTPUT)
    assert max_err(gpucv.idft(spec) / n, cv2.idft(spec) / n) <= inv_tol, "complex idft"
    real = gpucv.idft(spec, flags=gpucv.DFT_SCALE | gpucv.DFT_REAL_OUTPUT)
    assert real.shape == (h, w) and max_err(real, x) <= inv_tol, "real output"
    # A forward complex transform with DFT_SCALE divides by n.
    assert max_err(gpucv.dft(spec, flags=gpucv.DFT_SCALE), cv2.dft(spec, flags=cv2.DFT_SCALE)) <= tol / math.sqrt(n)


def test_dft_refuses_what_it_does_not_do():
    x = CAMERA.astype(np.float32)
    with pytest.raises(TypeError, match="float32"):
        gpucv.dft(CAMERA)
    with pytest.raises(ValueError, match="nonzeroRows"):
        gpucv.dft(x, nonzeroRows=3)
    with pytest.raises(ValueError, match="flags"):
        gpucv.dft(x, flags=1 << 10)


def smooth_maps(w, h):
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    mx = (xs * 0.9 + 4 * np.sin(ys / 9) + 3).astype(np.float32)
    my = (ys * 1.1 - 3 * np.cos(xs / 13) - 2).astype(np.float32)
    return mx, my


def test_remap_matches_opencv_with_either_map_form():
    for src in (CAMERA.astype(np.float32), ASTRO.astype(np.float32)):
        mx, my = smooth_maps(110, 80)
        # Linear: cv2's float maps interpolate at 1/32 pixel (its INTER_TAB_SIZE), an error of
        # at most 1/64 px times the local slope (<= 255 / px): 4 levels on a step edge. Measured
        # against the same fixed-point map, agreement is that of warpAffine (0.015).
        want = cv2.remap(src, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        got = gpucv.remap(src, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        assert got.shape == want.shape
        err = np.abs(got.astype(np.float64) - want)
        assert err.max() <= 255 / 32 + 1e-3 and err.mean() <= 0.5, f"remap linear: {err.max()} {err.mean()}"
        # Nearest: a coordinate within float rounding of a half pixel may round either way in
        # the two libraries' arithmetic; all other pixels are equal (at most 0.1% differ).
        want = cv2.remap(src, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        got = gpucv.remap(src, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        assert np.mean(np.any(np.atleast_3d(got != want), axis=2)) <= 1e-3, "remap nearest"
        one = gpucv.remap(src, np.dstack([mx, my]), None, cv2.INTER_LINEAR)
        two = gpucv.remap(src, mx, my, cv2.INTER_LINEAR)
        assert max_err(one, two) == 0.0, "one H x W x 2 map is the two maps"
    with pytest.raises(ValueError, match="map1 is"):
        gpucv.remap(CAMERA, mx, my[:10], cv2.INTER_LINEAR)


K = np.array([[120.0, 0, 63.5], [0, 118.0, 47.0], [0, 0, 1]])
D = np.array([-0.28, 0.09, 0.001, -0.0008, 0.0])


def test_undistort_matches_opencv():
    src = CAMERA.astype(np.float32)
    # cv2.undistort remaps through fixed-point maps (1/32 px, as above): the bound of the
    # Rust CLI test, mean 0.25 and max 8 levels.
    for newk in (None, np.array([[100.0, 0, 60], [0, 100.0, 50], [0, 0, 1]])):
        want = cv2.undistort(src, K, D, None, newk)
        got = gpucv.undistort(src, K, D, newCameraMatrix=newk)
        err = np.abs(got - want)
        assert err.mean() <= 0.25 and err.max() <= 8.0, f"undistort: {err.mean()} {err.max()}"
    # With float maps cv2 interpolates each map value exactly, like gpucv: only the map
    # arithmetic (f32 against f64) differs, the warps' 0.015.
    r = cv2.Rodrigues(np.array([0.01, -0.02, 0.005]))[0]
    p = np.array([[110.0, 0, 60, 0], [0, 110.0, 48, 0], [0, 0, 1, 0]])
    m1, m2 = cv2.initUndistortRectifyMap(K, D, r, p, (120, 90), cv2.CV_32FC1)
    want = cv2.remap(src, m1, m2, cv2.INTER_LINEAR)
    got = gpucv.undistortRectify(src, K, D, r, p, (120, 90))
    err = np.abs(got - want)
    assert err.max() <= 255 / 32 + 1e-3 and err.mean() <= 0.25, f"undistortRectify {err.max()} {err.mean()}"


def test_stereo_rectify_matches_opencv():
    with open(os.path.join(DATA, "opencv", "manifest.json")) as f:
        rigs = json.load(f)["geometry"]["rigs"]
    for v in rigs:
        args = [np.array(v[k], dtype=np.float64) for k in ("K1", "D1", "K2", "D2")]
        size = tuple(v["size"])
        r, t = np.array(v["R"]), np.array(v["T"], dtype=np.float64).reshape(3, 1)
        got = gpucv.stereoRectify(args[0], args[1], args[2], args[3], size, r, t)
        want = cv2.stereoRectify(args[0], args[1], args[2], args[3], size, r, t, flags=cv2.CALIB_ZERO_DISPARITY,
                                 alpha=-1)
        assert len(got) == 7 and got[5] is None and got[6] is None
        # As the Rust test: rotations to f64 rounding, P and Q to the 1e-3 of OpenCV's float32
        # corner points.
        assert max_err(got[0], want[0]) < 1e-9 and max_err(got[1], want[1]) < 1e-9
        assert max_err(got[2], want[2]) < 1e-3 and max_err(got[3], want[3]) < 1e-3
        assert np.all(np.abs(got[4] - want[4]) < 1e-3 * np.maximum(np.abs(want[4]), 1.0))
    with pytest.raises(ValueError, match="defaults"):
        gpucv.stereoRectify(K, D, K, D, (128, 96), np.eye(3), np.array([1.0, 0, 0]), alpha=0.5)


def test_spectra_and_hybrids_match_numpy():
    a, b = CAMERA.astype(np.float32), COINS.astype(np.float32)
    f = np.fft.fftshift(np.fft.fft2(a.astype(np.float64)))
    tol = fft_tol(a, a.size)
    # log1p has slope <= 1, so the FFT's bound carries over.
    assert max_err(gpucv.logSpectrum(a), np.log1p(np.abs(f))) <= tol
    # The phase is defined to tol / |F| radians; compare where |F| makes that small.
    ph = gpucv.phaseSpectrum(a)
    keep = np.abs(f) > 1e3 * tol
    d = np.angle(np.exp(1j * (ph[keep] - np.angle(f)[keep])))
    assert np.max(np.abs(d)) <= 2e-3, "phase"
    # The hybrid: a under exp(-2 pi^2 s^2 |f|^2) plus b under 1 - exp(-2 pi^2 s^2 |f|^2),
    # f in cycles per pixel; the result is real, so the FFT bound of both inputs applies.
    fy = np.fft.fftfreq(a.shape[0])[:, None]
    fx = np.fft.fftfreq(a.shape[1])[None, :]
    f2 = fx**2 + fy**2
    low, high = 5.0, 2.5
    want = np.real(np.fft.ifft2(np.fft.fft2(a) * np.exp(-2 * np.pi**2 * low**2 * f2)
                                + np.fft.fft2(b) * (1 - np.exp(-2 * np.pi**2 * high**2 * f2))))
    got = gpucv.hybridImage(a, b, low, high)
    assert got.dtype == np.float32 and max_err(got, want) <= 2 * tol / math.sqrt(a.size) * 4
    with pytest.raises(ValueError, match="same size"):
        gpucv.hybridImage(a, b[:50])


def cv2_blend(a, b, m, levels):
    """The Laplacian blend through cv2's pyrDown/pyrUp in float32 (as the Rust test's
    reference, tests/data/make_opencv_refs.py)."""
    ga, gb, gm = [a], [b], [m]
    for _ in range(levels - 1):
        ga.append(cv2.pyrDown(ga[-1]))
        gb.append(cv2.pyrDown(gb[-1]))
        gm.append(cv2.pyrDown(gm[-1]))
    def lap(g, k):
        if k == len(g) - 1:
            return g[k]
        up = cv2.pyrUp(g[k + 1], dstsize=(g[k].shape[1], g[k].shape[0]))
        return g[k] - up
    mix = []
    for k in range(levels):
        mk = gm[k] if a.ndim == 2 else gm[k][..., None]
        mix.append(mk * lap(ga, k) + (1 - mk) * lap(gb, k))
    out = mix[-1]
    for k in range(levels - 2, -1, -1):
        out = cv2.pyrUp(out, dstsize=(mix[k].shape[1], mix[k].shape[0])) + mix[k]
    return out


def test_pyramid_blend_matches_the_opencv_construction():
    m = np.zeros(CAMERA.shape, np.float32)
    m[:, :64] = 1.0
    a, b = CAMERA.astype(np.float32), COINS.astype(np.float32)
    # Four levels of float32 filtering, each within 1e-4 relative: 1e-3 levels, as in Rust.
    assert max_err(gpucv.pyramidBlend(a, b, m, 4), cv2_blend(a, b, m, 4)) <= 1e-3
    # A uint8 mask is a weight over 255; uint8 images give uint8, within a level of rounding.
    got = gpucv.pyramidBlend(CAMERA, COINS, (m * 255).astype(np.uint8), 4)
    assert got.dtype == np.uint8 and max_err(got, np.clip(np.round(cv2_blend(a, b, m, 4)), 0, 255)) <= 1
    colour = ASTRO.astype(np.float32)
    other = np.ascontiguousarray(colour[::-1])
    assert max_err(gpucv.pyramidBlend(colour, other, m, 3), cv2_blend(colour, other, m, 3)) <= 1e-3
    with pytest.raises(ValueError, match="one shape"):
        gpucv.pyramidBlend(a, CAMERA, m)


def test_depth_is_focal_times_baseline_over_disparity():
    d = np.random.default_rng(3).uniform(-5, 80, (40, 50)).astype(np.float32)
    d[0, :5] = np.inf
    f, baseline, doffs = 700.0, 0.16, 2.5
    got = gpucv.disparityToDepth(d, f, baseline, doffs)
    with np.errstate(divide="ignore"):
        want = np.float32(f * baseline) / (d + np.float32(doffs))
    want[(d + doffs <= 0) | ~np.isfinite(d)] = np.inf
    fin = np.isfinite(want)
    assert np.array_equal(np.isfinite(got), fin)
    # One f32 addition and one division: 2 ulps relative.
    assert np.all(np.abs(got[fin] - want[fin]) <= 2 * EPS32 * np.abs(want[fin]))


def middlebury_wheel():
    # Baker et al.'s colour wheel: 15 red-yellow, 6 yellow-green, 4 green-cyan, 11 cyan-blue,
    # 13 blue-magenta and 6 magenta-red steps.
    cols = []
    for n, (c0, c1) in zip((15, 6, 4, 11, 13, 6), (((255, 0, 0), (255, 255, 0)), ((255, 255, 0), (0, 255, 0)),
                                                   ((0, 255, 0), (0, 255, 255)), ((0, 255, 255), (0, 0, 255)),
                                                   ((0, 0, 255), (255, 0, 255)), ((255, 0, 255), (255, 0, 0)))):
        for i in range(n):
            t = i / n  # Baker et al. floor 255 i / n to integers; gpucv keeps the ramp exact
            cols.append([c0[k] + (c1[k] - c0[k]) * t for k in range(3)])
    return np.array(cols)


def test_flow_colours_are_the_middlebury_coding():
    rng = np.random.default_rng(5)
    flow = rng.normal(0, 3, (30, 40, 2)).astype(np.float32)
    flow[0, 0] = np.nan
    got = gpucv.flowToColor(flow, maxRadius=6.0)
    assert got.shape == (30, 40, 3) and got.dtype == np.uint8
    wheel = middlebury_wheel()
    n = len(wheel)
    u, v = flow[..., 0] / 6.0, flow[..., 1] / 6.0
    ok = np.isfinite(u) & np.isfinite(v)
    u, v = np.where(ok, u, 0), np.where(ok, v, 0)
    rad = np.hypot(u, v)
    fk = (np.arctan2(-v, -u) / np.pi + 1) / 2 * (n - 1)
    k0 = np.floor(fk).astype(int) % n
    k1 = (k0 + 1) % n
    t = (fk - np.floor(fk))[..., None]
    col = ((1 - t) * wheel[k0] + t * wheel[k1]) / 255
    col = np.where((rad <= 1)[..., None], 1 - rad[..., None] * (1 - col), col * 0.75)
    want_rgb = np.round(255 * col)
    # f32 angle and interpolation against f64: within one level.
    assert np.max(np.abs(got[ok][:, ::-1].astype(np.float64) - want_rgb[ok])) <= 1
    assert got[0, 0].tolist() == [0, 0, 0]
    # The default scale is the 99th percentile of the lengths.
    r = np.sort(np.hypot(flow[..., 0], flow[..., 1])[ok])
    p99 = r[(len(r) - 1) * 99 // 100]
    assert np.array_equal(gpucv.flowToColor(flow), gpucv.flowToColor(flow, maxRadius=float(p99)))


def test_every_function_has_a_docstring_and_a_matching_stub():
    import ast
    stub = ast.parse(open(os.path.join(HERE, "..", "gpucv", "_gpucv.pyi")).read())
    stubs = {}
    methods = {}
    for node in stub.body:
        if isinstance(node, ast.ClassDef):
            methods[node.name] = {f.name: [a.arg for a in f.args.args] for f in node.body
                                  if isinstance(f, ast.FunctionDef) and not f.name.startswith("_")}
        if isinstance(node, ast.FunctionDef):
            stubs[node.name] = [a.arg for a in node.args.args]
        elif isinstance(node, ast.ClassDef):
            stubs[node.name] = None
    from gpucv import _gpucv
    public = [n for n in dir(_gpucv) if not n.startswith("_")]
    for name in public:
        obj = getattr(_gpucv, name)
        assert name in stubs, f"{name} has no stub"
        assert (obj.__doc__ or "").strip(), f"{name} has no docstring"
        if not isinstance(obj, type):
            # help(gpucv.X) names the cv2 (or numpy) call it matches, or says there is none.
            assert "cv2" in obj.__doc__ or "numpy" in obj.__doc__, f"{name}: no counterpart named"
        if callable(obj) and stubs[name] is not None:
            params = list(inspect.signature(obj).parameters)
            assert params == stubs[name], f"{name}: stub {stubs[name]} != {params}"
    assert set(stubs) <= set(public) | {"Array"}, "stubs of functions that do not exist"
    # Classes: every public method stubbed with its parameters (self first).
    for cls, stubbed in methods.items():
        obj = getattr(_gpucv, cls)
        for name in (n for n in dir(obj) if not n.startswith("_")):
            member = getattr(obj, name)
            if not callable(member):
                continue
            assert name in stubbed, f"{cls}.{name} has no stub"
            assert (member.__doc__ or "").strip(), f"{cls}.{name} has no docstring"
            params = list(inspect.signature(member).parameters)
            assert params == stubbed[name], f"{cls}.{name}: stub {stubbed[name]} != {params}"


def test_recorded_geometry_and_bilateral_equal_the_calls():
    gpu = gpucv.Gpu()
    src = ASTRO.astype(np.float32)
    m = np.array([[0.9, 0.1, 3.0], [-0.1, 0.95, 2.0]])
    x = gpu.upload(src)
    with gpu.record() as r:
        out = r.warpAffine(r.resize(r.pyrUp(r.bilateralFilter(x, 5, 30.0, 3.0)), (150, 110)), m, (140, 100))
    assert [name for name, _ in r.timings][:1] and all(ms >= 0 for _, ms in r.timings)
    step = gpucv.bilateralFilter(src, 5, 30.0, 3.0)
    step = gpucv.warpAffine(gpucv.resize(gpucv.pyrUp(step), (150, 110)), m, (140, 100))
    # One implementation either way: the same kernels on the same inputs, bit for bit.
    assert max_err(out.download(), step) == 0.0

#!/usr/bin/env python3
"""Make the small OpenCV reference outputs that the Rust tests compare against.

Run once (needs opencv-python-headless and numpy; the tests themselves need no Python):

    python3 tests/data/make_opencv_refs.py /path/to/skimage/data

It writes the cropped test images (PNG) to tests/data/ and OpenCV's float32 results
(PFM, little-endian, rows bottom to top) to tests/data/opencv/, plus manifest.json that
records every call and its parameters.
"""
import json
import os
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "opencv")


def write_pfm(path, img):
    img = np.asarray(img, dtype="<f4")
    if img.ndim == 2:
        header = "Pf"
    else:
        header = "PF"
        img = img[:, :, :3]
    h, w = img.shape[:2]
    with open(path, "wb") as f:
        f.write(f"{header}\n{w} {h}\n-1.0\n".encode("ascii"))
        f.write(np.ascontiguousarray(img[::-1]).tobytes())


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else "skimage/data"
    os.makedirs(OUT, exist_ok=True)
    # Small crops keep lavapipe tests fast; chosen for texture and edges.
    camera = cv2.imread(os.path.join(src, "camera.png"), cv2.IMREAD_GRAYSCALE)[60:156, 200:328]
    coins = cv2.imread(os.path.join(src, "coins.png"), cv2.IMREAD_GRAYSCALE)[100:196, 40:168]
    astro_bgr = cv2.imread(os.path.join(src, "astronaut.png"), cv2.IMREAD_COLOR)
    astro_bgr = cv2.resize(astro_bgr, (256, 256), interpolation=cv2.INTER_AREA)
    astro_small = astro_bgr[40:136, 64:192]
    cv2.imwrite(os.path.join(HERE, "camera_128x96.png"), camera)
    cv2.imwrite(os.path.join(HERE, "coins_128x96.png"), coins)
    cv2.imwrite(os.path.join(HERE, "astronaut_128x96.png"), astro_small)
    # The demo's samples, embedded in the binary.
    full_camera = cv2.imread(os.path.join(src, "camera.png"), cv2.IMREAD_GRAYSCALE)
    cv2.imwrite(os.path.join(HERE, "camera_256.png"), cv2.resize(full_camera, (256, 256), interpolation=cv2.INTER_AREA))
    cv2.imwrite(os.path.join(HERE, "astronaut_256.png"), astro_bgr)

    rng = np.random.default_rng(7)
    k7 = rng.uniform(-1, 1, (7, 7)).astype(np.float32)
    k3x5 = rng.uniform(-1, 1, (5, 3)).astype(np.float32)  # 3 wide, 5 tall
    kx5 = rng.uniform(-1, 1, 5).astype(np.float32)
    ky3 = rng.uniform(-1, 1, 3).astype(np.float32)

    borders = {"reflect101": cv2.BORDER_REFLECT_101, "replicate": cv2.BORDER_REPLICATE,
               "constant": cv2.BORDER_CONSTANT}
    manifest = {"kernels": {"k7": k7.tolist(), "k3x5": k3x5.tolist(), "kx5": kx5.tolist(), "ky3": ky3.tolist()},
                "outputs": []}

    def emit(name, img, op, **params):
        write_pfm(os.path.join(OUT, name + ".pfm"), img)
        manifest["outputs"].append({"file": name + ".pfm", "op": op, **params})

    for iname, img8 in (("camera", camera), ("coins", coins)):
        f = img8.astype(np.float32)
        emit(f"{iname}_gauss5_s1", cv2.GaussianBlur(f, (5, 5), 1.0), "gaussian", input=iname, ksize=5, sigma=1.0, border="reflect101")
        emit(f"{iname}_gauss_auto_s2", cv2.GaussianBlur(f, (0, 0), 2.0), "gaussian", input=iname, ksize=0, sigma=2.0, border="reflect101")
        emit(f"{iname}_gauss7_s0", cv2.GaussianBlur(f, (7, 7), 0), "gaussian", input=iname, ksize=7, sigma=0.0, border="reflect101")
        for bname, b in borders.items():
            emit(f"{iname}_filter2d_k7_{bname}", cv2.filter2D(f, -1, k7, borderType=b), "filter2d", input=iname, kernel="k7", border=bname)
            emit(f"{iname}_gauss9_s3_{bname}", cv2.GaussianBlur(f, (9, 9), 3.0, borderType=b), "gaussian", input=iname, ksize=9, sigma=3.0, border=bname)
        emit(f"{iname}_filter2d_k3x5", cv2.filter2D(f, -1, k3x5), "filter2d", input=iname, kernel="k3x5", border="reflect101")
        emit(f"{iname}_sep_kx5_ky3", cv2.sepFilter2D(f, -1, kx5, ky3), "separable", input=iname, kx="kx5", ky="ky3", border="reflect101")
        emit(f"{iname}_box5", cv2.boxFilter(f, -1, (5, 5)), "box", input=iname, ksize=5, normalize=True, border="reflect101")
        emit(f"{iname}_box3x7_sum", cv2.boxFilter(f, -1, (3, 7), normalize=False), "box", input=iname, kw=3, kh=7, normalize=False, border="reflect101")
        emit(f"{iname}_median3", cv2.medianBlur(f, 3), "median", input=iname, ksize=3)
        emit(f"{iname}_median5", cv2.medianBlur(f, 5), "median", input=iname, ksize=5)
        emit(f"{iname}_bilateral_d5", cv2.bilateralFilter(f, 5, 30.0, 3.0), "bilateral", input=iname, d=5, sigma_color=30.0, sigma_space=3.0)
        # Derivatives: every order cv2.Sobel allows at apertures 1, 3, 5, 7 (a selection), Scharr, Laplacian.
        for dx, dy, ks in ((1, 0, 3), (0, 1, 3), (1, 1, 3), (2, 0, 3), (0, 2, 3), (1, 0, 1), (0, 2, 1),
                           (1, 0, 5), (0, 1, 5), (2, 1, 5), (3, 0, 5), (0, 4, 5), (1, 0, 7), (2, 2, 7)):
            emit(f"{iname}_sobel_{dx}{dy}_k{ks}", cv2.Sobel(f, cv2.CV_32F, dx, dy, ksize=ks), "sobel", input=iname,
                 dx=dx, dy=dy, ksize=ks, scale=1.0, border="reflect101")
        emit(f"{iname}_sobel_10_k3_replicate_s05", cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3, scale=0.5, borderType=cv2.BORDER_REPLICATE),
             "sobel", input=iname, dx=1, dy=0, ksize=3, scale=0.5, border="replicate")
        emit(f"{iname}_scharr_10", cv2.Scharr(f, cv2.CV_32F, 1, 0), "sobel", input=iname, dx=1, dy=0, ksize=-1, scale=1.0, border="reflect101")
        emit(f"{iname}_scharr_01", cv2.Scharr(f, cv2.CV_32F, 0, 1), "sobel", input=iname, dx=0, dy=1, ksize=-1, scale=1.0, border="reflect101")
        # Pyramids, on the image and on an odd-sized crop (127x95).
        odd = np.ascontiguousarray(f[:95, :127])
        emit(f"{iname}_pyrdown", cv2.pyrDown(f), "pyr_down", input=iname, crop=[128, 96], border="reflect101")
        emit(f"{iname}_pyrdown_odd", cv2.pyrDown(odd), "pyr_down", input=iname, crop=[127, 95], border="reflect101")
        emit(f"{iname}_pyrdown_odd_replicate", cv2.pyrDown(odd, borderType=cv2.BORDER_REPLICATE), "pyr_down", input=iname, crop=[127, 95], border="replicate")
        emit(f"{iname}_pyrup", cv2.pyrUp(f), "pyr_up", input=iname, crop=[128, 96], size=[256, 192])
        emit(f"{iname}_pyrup_odd", cv2.pyrUp(odd, dstsize=(253, 189)), "pyr_up", input=iname, crop=[127, 95], size=[253, 189])
        # Laplacian pyramid level 0: the image minus pyrUp(pyrDown(image)).
        emit(f"{iname}_laplevel0", f - cv2.pyrUp(cv2.pyrDown(f), dstsize=(128, 96)), "laplacian_level", input=iname)
        for ks in (1, 3, 5, 7):
            emit(f"{iname}_laplacian_k{ks}", cv2.Laplacian(f, cv2.CV_32F, ksize=ks), "laplacian", input=iname, ksize=ks, scale=1.0, border="reflect101")

    # Pyramid blending (Burt-Adelson) of camera (left) and coins (right) under a hard vertical
    # mask, 4 levels, with cv2.pyrDown / cv2.pyrUp in float32.
    def lap_pyr(img, n):
        g = [img]
        for _ in range(n - 1):
            g.append(cv2.pyrDown(g[-1]))
        return [g[i] - cv2.pyrUp(g[i + 1], dstsize=g[i].shape[::-1]) for i in range(n - 1)] + [g[-1]], g
    mask = np.zeros((96, 128), np.float32)
    mask[:, :64] = 1.0
    la, _ = lap_pyr(camera.astype(np.float32), 4)
    lb, _ = lap_pyr(coins.astype(np.float32), 4)
    _, gm = lap_pyr(mask, 4)
    mixed = [m * a + (1 - m) * b for a, b, m in zip(la, lb, gm)]
    out = mixed[-1]
    for lvl in reversed(mixed[:-1]):
        out = cv2.pyrUp(out, dstsize=lvl.shape[::-1]) + lvl
    emit("camera_coins_blend4", out, "pyramid_blend", a="camera", b="coins", mask="left half", levels=4)

    rgb = cv2.cvtColor(astro_small, cv2.COLOR_BGR2RGB).astype(np.float32)
    emit("astronaut_gray601", cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), "gray", input="astronaut")
    emit("astronaut_gauss5_s1", cv2.GaussianBlur(rgb, (5, 5), 1.0), "gaussian", input="astronaut", ksize=5, sigma=1.0, border="reflect101")
    emit("astronaut_median5", cv2.medianBlur(rgb, 5), "median", input="astronaut", ksize=5)
    emit("astronaut_bilateral_d5", cv2.bilateralFilter(rgb, 5, 30.0, 3.0), "bilateral", input="astronaut", d=5, sigma_color=30.0, sigma_space=3.0)
    emit("astronaut_filter2d_k7", cv2.filter2D(rgb, -1, k7), "filter2d", input="astronaut", kernel="k7", border="reflect101")
    emit("astronaut_pyrdown", cv2.pyrDown(rgb), "pyr_down", input="astronaut", crop=[128, 96], border="reflect101")
    emit("astronaut_pyrup", cv2.pyrUp(rgb), "pyr_up", input="astronaut", crop=[128, 96], size=[256, 192])
    # Canny on real photographs (8-bit PNG edge maps, 0/255): apertures 3, 5, 7, L1 and L2.
    astro_gray = cv2.cvtColor(astro_bgr, cv2.COLOR_BGR2GRAY)
    cv2.imwrite(os.path.join(HERE, "astronaut_256_gray.png"), astro_gray)
    canny_inputs = {"camera256": cv2.resize(full_camera, (256, 256), interpolation=cv2.INTER_AREA),
                    "astro256": astro_gray, "coins": coins}
    canny_cases = [(50, 150, 3, False), (50, 150, 3, True), (100, 200, 3, False), (100, 200, 3, True),
                   (500, 1500, 5, False), (300, 900, 5, True), (2000, 6000, 7, False), (1500, 4000, 7, True)]
    for cname, c8 in canny_inputs.items():
        for lo, hi, ap, l2 in canny_cases:
            name = f"canny_{cname}_{lo}_{hi}_k{ap}_{'l2' if l2 else 'l1'}"
            cv2.imwrite(os.path.join(OUT, name + ".png"), cv2.Canny(c8, lo, hi, apertureSize=ap, L2gradient=l2))
            manifest["outputs"].append({"file": name + ".png", "op": "canny", "input": cname, "low": lo,
                                        "high": hi, "aperture": ap, "l2": l2})
    # Template matching on float32 input, OpenCV's own CPU path (IPP off: IPP's routines round
    # differently, by up to 2e-5). Templates cut from the image: (x, y, w, h).
    cv2.ipp.setUseIPP(False)
    cf = camera.astype(np.float32)
    methods = {"sqdiff": cv2.TM_SQDIFF, "ccorr_normed": cv2.TM_CCORR_NORMED, "ccoeff_normed": cv2.TM_CCOEFF_NORMED}
    for tx, ty, tw, th in ((40, 30, 16, 16), (60, 40, 24, 20), (10, 10, 48, 32)):
        t = np.ascontiguousarray(cf[ty:ty + th, tx:tx + tw])
        for mname, m in methods.items():
            name = f"camera_match_{tw}x{th}_{mname}"
            emit(name, cv2.matchTemplate(cf, t, m), "match_template", input="camera", template=[tx, ty, tw, th], method=mname)
    cv2.ipp.setUseIPP(True)

    # Corner responses on float input, and goodFeaturesToTrack corner lists on 8-bit input.
    for block in (3, 5):
        emit(f"camera_mineigen_b{block}", cv2.cornerMinEigenVal(cf, block, 3), "corner_min_eigen", input="camera", block=block)
        emit(f"camera_harris_b{block}", cv2.cornerHarris(cf, block, 3, 0.04), "corner_harris", input="camera", block=block, k=0.04)
    cam256 = canny_inputs["camera256"]
    corners = {}
    for name, harris in (("shi_tomasi", False), ("harris", True)):
        pts = cv2.goodFeaturesToTrack(cam256, 200, 0.01, 10, blockSize=3, useHarrisDetector=harris, k=0.04)
        corners[name] = pts.reshape(-1, 2).tolist()
    manifest["good_features_camera256"] = {"max_corners": 200, "quality": 0.01, "min_distance": 10,
                                           "block": 3, "k": 0.04, "corners": corners}
    # Sparse pyramidal LK on real frame pairs from Debian's opencv-doc: Middlebury RubberWhale
    # (frames 10 and 11) and basketball, grey (tests/data/{rubberwhale,basketball}{1,2}.png),
    # with OpenCV's defaults (21x21, maxLevel 3, 30 iterations / 0.01).
    for pair in ("rubberwhale", "basketball"):
        f1 = cv2.imread(os.path.join(HERE, f"{pair}1.png"), cv2.IMREAD_GRAYSCALE)
        f2 = cv2.imread(os.path.join(HERE, f"{pair}2.png"), cv2.IMREAD_GRAYSCALE)
        p0 = cv2.goodFeaturesToTrack(f1, 500, 0.01, 7)
        p1, st, err = cv2.calcOpticalFlowPyrLK(f1, f2, p0, None)
        manifest[f"lk_{pair}"] = {"points": p0.reshape(-1, 2).tolist(), "tracked": p1.reshape(-1, 2).tolist(),
                                  "status": st.reshape(-1).tolist(), "win": 21, "max_level": 3}
    # Resizing (float32, OpenCV's pixel centres): up, down, non-integer and anisotropic.
    interps = {"nearest": cv2.INTER_NEAREST, "linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC, "area": cv2.INTER_AREA}
    for iname, img8 in (("camera", camera), ("coins", coins)):
        f = img8.astype(np.float32)
        for (w, h) in ((200, 150), (64, 48), (50, 37), (300, 61), (32, 24)):
            for mname, m in interps.items():
                emit(f"{iname}_resize_{w}x{h}_{mname}", cv2.resize(f, (w, h), interpolation=m), "resize",
                     input=iname, size=[w, h], interp=mname)
    # Warps (float32): OpenCV rounds source positions to 1/32 pixel; the Rust side bounds the
    # difference that makes.
    f = camera.astype(np.float32)
    aff = np.array([[0.9, -0.2, 12.5], [0.15, 1.05, -6.25]])
    hom = np.array([[1.02, 0.05, -4.0], [-0.03, 0.97, 3.0], [2e-4, -1e-4, 1.0]])
    geo = {"affine": aff.tolist(), "homography": hom.tolist(), "warps": []}
    for mname in ("nearest", "linear", "cubic"):
        for bname in ("constant", "replicate", "reflect101"):
            b = borders[bname] if bname in borders else cv2.BORDER_CONSTANT
            name = f"camera_warp_affine_{mname}_{bname}"
            write_pfm(os.path.join(OUT, name + ".pfm"),
                      cv2.warpAffine(f, aff, (140, 100), flags=interps[mname], borderMode=b, borderValue=7.0))
            geo["warps"].append({"file": name + ".pfm", "kind": "affine", "interp": mname, "border": bname})
            name = f"camera_warp_perspective_{mname}_{bname}"
            write_pfm(os.path.join(OUT, name + ".pfm"),
                      cv2.warpPerspective(f, hom, (140, 100), flags=interps[mname], borderMode=b, borderValue=7.0))
            geo["warps"].append({"file": name + ".pfm", "kind": "perspective", "interp": mname, "border": bname})
    # remap with an analytic map (x + 3 sin(y / 9), y + 2 cos(x / 13)), and undistortion.
    ys, xs = np.mgrid[0:96, 0:128].astype(np.float32)
    mx = (xs + 3.0 * np.sin(ys / 9.0)).astype(np.float32)
    my = (ys + 2.0 * np.cos(xs / 13.0)).astype(np.float32)
    write_pfm(os.path.join(OUT, "camera_remap_linear.pfm"), cv2.remap(f, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101))
    geo["warps"].append({"file": "camera_remap_linear.pfm", "kind": "remap", "interp": "linear", "border": "reflect101"})
    k = np.array([[110.0, 0.0, 63.0], [0.0, 105.0, 49.5], [0.0, 0.0, 1.0]])
    d = np.array([-0.28, 0.09, 0.001, -0.002, -0.01])
    write_pfm(os.path.join(OUT, "camera_undistort.pfm"), cv2.undistort(f, k, d))
    geo["warps"].append({"file": "camera_undistort.pfm", "kind": "undistort", "interp": "linear", "border": "constant"})
    geo["camera"] = {"K": k.tolist(), "dist": d.tolist()}
    pts = np.array([[[3.0, 4.0]], [[120.0, 90.0]], [[64.0, 48.0]], [[10.0, 80.0]]])
    geo["undistort_points"] = {"points": pts.reshape(-1, 2).tolist(),
                               "undistorted": cv2.undistortPoints(pts, k, d, None, k, criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-14)).reshape(-1, 2).tolist()}
    # stereoRectify (defaults: CALIB_ZERO_DISPARITY, alpha -1) on two rigs, and the rectified
    # left view of the 128x96 one through float maps.
    rigs = []
    for (w, h, t, rv) in ((640, 480, [-60.0, 0.5, 1.0], [0.01, -0.02, 0.005]),
                          (128, 96, [-8.0, -0.3, 0.2], [-0.015, 0.03, -0.01])):
        k1 = np.array([[0.95 * w, 0.0, w / 2 - 3.0], [0.0, 0.96 * w, h / 2 + 2.0], [0.0, 0.0, 1.0]])
        k2 = np.array([[0.97 * w, 0.0, w / 2 + 4.0], [0.0, 0.955 * w, h / 2 - 1.5], [0.0, 0.0, 1.0]])
        d1 = np.array([-0.21, 0.06, 0.001, -0.0008, -0.01])
        d2 = np.array([-0.18, 0.04, -0.0005, 0.0012, 0.0])
        rot, _ = cv2.Rodrigues(np.array(rv))
        tv = np.array(t).reshape(3, 1)
        r1, r2, p1, p2, q, _, _ = cv2.stereoRectify(k1, d1, k2, d2, (w, h), rot, tv)
        rig = {"size": [w, h], "K1": k1.tolist(), "D1": d1.tolist(), "K2": k2.tolist(), "D2": d2.tolist(),
               "R": rot.tolist(), "T": tv.reshape(-1).tolist(), "R1": r1.tolist(), "R2": r2.tolist(), "P1": p1.tolist(),
               "P2": p2.tolist(), "Q": q.tolist()}
        if w == 128:
            mx1, my1 = cv2.initUndistortRectifyMap(k1, d1, r1, p1, (w, h), cv2.CV_32FC1)
            write_pfm(os.path.join(OUT, "camera_rectified_left.pfm"), cv2.remap(f, mx1, my1, cv2.INTER_LINEAR))
            rig["left_image"] = "camera_rectified_left.pfm"
        rigs.append(rig)
    geo["rigs"] = rigs
    manifest["geometry"] = geo
    # A small flow field written by cv2.writeOpticalFlow: u = x - 3.5 + 0.25 y, v = 0.5 y - 1.
    ys, xs = np.mgrid[0:5, 0:7].astype(np.float32)
    field = np.stack([xs - 3.5 + 0.25 * ys, 0.5 * ys - 1.0], axis=-1).astype(np.float32)
    cv2.writeOpticalFlow(os.path.join(OUT, "field_7x5.flo"), field)
    manifest["flo_7x5"] = {"file": "field_7x5.flo", "u": "x - 3.5 + 0.25 y", "v": "0.5 y - 1"}
    # Tests of issue 15, section 6 (small crops; each entry names the test that checks it).
    # cv2.getGaussianKernel's taps (float64) for the Gaussians the Rust tests build.
    manifest["gaussian_taps"] = [{"ksize": n, "sigma": s, "taps": cv2.getGaussianKernel(n, s, ktype=cv2.CV_64F).reshape(-1).tolist()}
                                 for n, s in ((3, 0.0), (5, 1.0), (9, 2.0), (13, 1.5), (31, 3.5))]
    cam_f = camera.astype(np.float32)
    crop64 = np.ascontiguousarray(cam_f[:48, :64])
    # filter2D with large kernels (15x15, 31x31) on a 64x48 crop.
    rng_large = np.random.default_rng(1531)
    for n in (15, 31):
        kname = f"k{n}"
        manifest["kernels"][kname] = rng_large.uniform(-1, 1, (n, n)).astype(np.float32).tolist()
        emit(f"camera_filter2d_{kname}_crop64x48", cv2.filter2D(crop64, -1, np.array(manifest["kernels"][kname], np.float32)),
             "filter2d", input="camera", crop=[64, 48], kernel=kname, border="reflect101", checked_in="tests/suite/filters.rs")
    # Laplacian of Gaussian, cv2.Laplacian(cv2.GaussianBlur(x, (0, 0), 1.5), CV_32F), on the crop.
    emit("camera_log_s1.5_crop64x48", cv2.Laplacian(cv2.GaussianBlur(crop64, (0, 0), 1.5), cv2.CV_32F), "log", input="camera",
         crop=[64, 48], sigma=1.5, border="reflect101", checked_in="tests/suite/derivative.rs")
    # Laplacian pyramids built with cv2.pyrDown / cv2.pyrUp: every level of an odd-sized colour
    # crop with the replicate border, and of an odd-sized grey crop with reflect-101.
    astro_rgb = cv2.cvtColor(astro_small, cv2.COLOR_BGR2RGB).astype(np.float32)
    for iname, img, (cw, ch), bname, n in (("astronaut", astro_rgb, (75, 53), "replicate", 4),
                                           ("camera", cam_f, (63, 47), "reflect101", 4)):
        g = [np.ascontiguousarray(img[:ch, :cw])]
        for _ in range(n - 1):
            g.append(cv2.pyrDown(g[-1], borderType=borders[bname]))
        levels = [g[i] - cv2.pyrUp(g[i + 1], dstsize=(g[i].shape[1], g[i].shape[0])) for i in range(n - 1)] + [g[-1]]
        for i, lvl in enumerate(levels):
            emit(f"{iname}_{cw}x{ch}_{bname}_lap{n}_level{i}", lvl, "laplacian_pyramid", input=iname, crop=[cw, ch],
                 levels=n, level=i, border=bname, checked_in="tests/suite/pyramid.rs")
    manifest["opencv_version"] = cv2.__version__
    with open(os.path.join(OUT, "manifest.json"), "w") as fh:
        json.dump(manifest, fh, indent=1)
    print(f"wrote {len(manifest['outputs'])} references with OpenCV {cv2.__version__}")


if __name__ == "__main__":
    main()

"""The stereo pipeline on a local Ray cluster: every output equals the single-process one."""

import time

import numpy as np
import pytest
import ray

import gpucv
import gpucv.ray


def stereogram(seed, shift):
    rng = np.random.default_rng(seed)
    tex = rng.integers(0, 256, (48, 120 + shift)).astype(np.uint8)
    return np.ascontiguousarray(tex[:, :120]), np.ascontiguousarray(tex[:, shift:shift + 120])


def test_ray_stereo_equals_the_single_process_result(tmp_path):
    pairs = tmp_path / "pairs"
    pairs.mkdir()
    for k in range(12):
        left, right = stereogram(k, 4 + k)
        gpucv.imwrite(str(pairs / f"p{k:02d}_left.png"), left)
        gpucv.imwrite(str(pairs / f"p{k:02d}_right.png"), right)
    params = dict(numDisparities=32, paths=4)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        rates = {}
        for actors in (1, 2):
            out = tmp_path / f"out{actors}"
            start = time.perf_counter()
            rows = gpucv.ray.stereo(str(pairs), str(out), actors=actors, **params)
            rates[actors] = len(rows) / (time.perf_counter() - start)
            assert [r["name"] for r in rows] == [f"p{k:02d}" for k in range(12)]
            for k, r in enumerate(rows):
                want = gpucv.StereoSGM(**params).compute(
                    gpucv.imread(str(pairs / f"p{k:02d}_left.png"), 0),
                    gpucv.imread(str(pairs / f"p{k:02d}_right.png"), 0),
                )
                got = gpucv.imread(r["output"], -1)
                assert got.dtype == np.float32 and got.shape == want.shape
                assert np.array_equal(got, want), f"{r['name']} differs from the single-process result"
        print(f"pairs/s with 1 actor: {rates[1]:.2f}, with 2: {rates[2]:.2f}")
        # A filter over a folder: each output is the function's result, written as PNG.
        imgs = tmp_path / "imgs"
        imgs.mkdir()
        for k in range(3):
            gpucv.imwrite(str(imgs / f"i{k}.png"), stereogram(10 + k, 3)[0])
        rows = gpucv.ray.filter_folder(str(imgs), str(tmp_path / "blurred"), "GaussianBlur", (5, 5), 1.2)
        assert len(rows) == 3
        for r in rows:
            want = gpucv.GaussianBlur(gpucv.imread(str(r["path"]), 0), (5, 5), 1.2)
            assert np.array_equal(gpucv.imread(str(r["output"]), 0), want), r["output"]
        # Dense flow over a folder of frames: each .flo is the single-process field.
        frames = tmp_path / "frames"
        frames.mkdir()
        tex = np.random.default_rng(21).integers(0, 256, (64, 100)).astype(np.float32)
        tex = gpucv.GaussianBlur(tex, (0, 0), 1.5)
        for k in range(4):
            gpucv.imwrite(str(frames / f"f{k}.png"), np.ascontiguousarray(tex[:, 2 * k:2 * k + 80]))
        # DIS medium by default; LK with its own parameters.
        dis = gpucv.DISOpticalFlow_create(gpucv.DISOPTICAL_FLOW_PRESET_MEDIUM)
        for out, kwargs in (("flow", {}), ("flow_lk", dict(method="lk", levels=2))):
            rows = gpucv.ray.flow(str(frames), str(tmp_path / out), actors=2, colour=True, **kwargs)
            assert [r["name"] for r in rows] == ["f0", "f1", "f2"]
            for k, r in enumerate(rows):
                prev = gpucv.imread(str(frames / f"f{k}.png"), 0)
                nxt = gpucv.imread(str(frames / f"f{k + 1}.png"), 0)
                want = dis.calc(prev, nxt, None) if not kwargs else gpucv.denseOpticalFlow(prev, nxt, levels=2)[0]
                got = gpucv.readOpticalFlow(r["output"])
                assert np.array_equal(got, want), f"{out}/{r['name']} differs from the single-process flow"
                assert np.array_equal(gpucv.imread(str(tmp_path / out / f"f{k}.png")), gpucv.flowToColor(want))
                # Each frame is the previous one moved 2 px to the left.
                assert abs(float(np.median(got[..., 0])) + 2.0) < 0.1, (out, np.median(got[..., 0]))
        with pytest.raises(ValueError, match="method 'dis'"):
            gpucv.ray.flow(str(frames), str(tmp_path / "bad"), levels=2)
    finally:
        ray.shutdown()

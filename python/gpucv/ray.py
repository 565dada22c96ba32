"""gpucv pipelines over many files on a Ray cluster, through Ray Data (an existing engine;
gpucv schedules nothing itself).

Each pipeline is a Ray Data ``map_batches`` callable class: Ray starts a pool of actors, each
opens one gpucv context when it starts (the first call makes the module's default context)
and keeps it for every batch it is given. ``num_gpus`` passes through to Ray, so on a cluster
with GPUs each actor is placed on one; without (here, lavapipe) the actors are CPU processes.

    import ray, gpucv.ray
    ray.init()                                  # or ray.init(address="ray://head:10001")
    rows = gpucv.ray.stereo("pairs/", "out/", actors=4, num_gpus=1)

Pairs are ``NAME_left.EXT`` with ``NAME_right.EXT`` (or ``NAME/im0.png`` with
``NAME/im1.png``, as Middlebury ships them); the result of each is ``out/NAME.pfm``, float
disparity in pixels (+inf where invalid).

``flow(frames_dir, out_dir)`` computes the dense flow between consecutive frames of a folder
(sorted by name) as ``out/FRAME.flo`` (Middlebury .flo, cv2.readOpticalFlow reads it) and,
with ``colour=True``, ``out/FRAME.png``; ``filter_folder`` runs one function over a folder.
"""

import glob
import os

import numpy as np

import gpucv

_EXTS = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".pgm", ".ppm", ".pnm", ".bmp", ".webp", ".pfm")


def stereo_pairs(folder):
    """The stereo pairs of a folder, sorted by name: dicts with ``name``, ``left``, ``right``."""
    pairs = []
    for left in sorted(glob.glob(os.path.join(folder, "*_left.*"))):
        stem, ext = os.path.splitext(left)
        right = stem[: -len("_left")] + "_right" + ext
        if ext.lower() in _EXTS and os.path.exists(right):
            pairs.append({"name": os.path.basename(stem[: -len("_left")]), "left": left, "right": right})
    for im0 in sorted(glob.glob(os.path.join(folder, "*", "im0.png"))):
        im1 = os.path.join(os.path.dirname(im0), "im1.png")
        if os.path.exists(im1):
            pairs.append({"name": os.path.basename(os.path.dirname(im0)), "left": im0, "right": im1})
    if not pairs:
        raise ValueError(f"{folder}: no stereo pairs (NAME_left.png with NAME_right.png, or NAME/im0.png with im1.png)")
    return pairs


class Stereo:
    """Disparity of each pair of a batch, written as ``OUT_DIR/NAME.pfm``; returns the
    names, output paths and each map's share of valid pixels."""

    def __init__(self, out_dir, **params):
        os.makedirs(out_dir, exist_ok=True)
        self.out_dir = out_dir
        self.sgm = gpucv.StereoSGM(**params)

    def __call__(self, batch):
        names, outputs, valid = [], [], []
        for name, left, right in zip(batch["name"], batch["left"], batch["right"]):
            d = self.sgm.compute(gpucv.imread(str(left), 0), gpucv.imread(str(right), 0))
            path = os.path.join(self.out_dir, f"{name}.pfm")
            gpucv.imwrite(path, d)
            names.append(name)
            outputs.append(path)
            valid.append(float(np.isfinite(d).mean()))
        return {"name": np.array(names), "output": np.array(outputs), "valid": np.array(valid)}


class Filter:
    """One gpucv function (by its cv2 name) on each image of a batch, written as
    ``OUT_DIR/NAME.EXT``: ``Filter(out_dir, "GaussianBlur", (0, 0), 2.0)``."""

    def __init__(self, out_dir, function, *args, ext=".png", **kwargs):
        os.makedirs(out_dir, exist_ok=True)
        self.out_dir, self.ext = out_dir, ext
        self.fn = getattr(gpucv, function)
        self.args, self.kwargs = args, kwargs

    def __call__(self, batch):
        outputs = []
        for path in batch["path"]:
            out = self.fn(gpucv.imread(str(path)), *self.args, **self.kwargs)
            name = os.path.splitext(os.path.basename(str(path)))[0]
            dest = os.path.join(self.out_dir, name + self.ext)
            gpucv.imwrite(dest, out)
            outputs.append(dest)
        return {"path": batch["path"], "output": np.array(outputs)}


def frame_pairs(folder):
    """Consecutive frames of a folder, sorted by name: dicts with ``name`` (the first
    frame's), ``prev`` and ``next``."""
    frames = sorted(p for p in glob.glob(os.path.join(folder, "*")) if p.lower().endswith(_EXTS))
    if len(frames) < 2:
        raise ValueError(f"{folder}: flow needs at least two frames, found {len(frames)}")
    return [
        {"name": os.path.splitext(os.path.basename(a))[0], "prev": a, "next": b}
        for a, b in zip(frames, frames[1:])
    ]


def check_flow_method(method, preset, params):
    """One clear error for a method that does not exist or the other method's parameters."""
    if method not in ("dis", "lk"):
        raise ValueError(f"unknown flow method {method!r}: use 'dis' or 'lk'")
    if method == "dis" and params:
        raise ValueError(f"{', '.join(sorted(params))}: denseOpticalFlow parameters, "
                         "given with method 'dis' (pass method='lk', or a DIS preset)")
    if method == "lk" and preset is not None:
        raise ValueError("preset is a DIS parameter, given with method 'lk'")


class Flow:
    """Dense flow of each frame pair of a batch, written as ``OUT_DIR/NAME.flo`` (and its colour
    coding as ``OUT_DIR/NAME.png`` with ``colour``); returns the names, output paths and each
    field's mean length in pixels. ``method`` "dis" (the default) is
    ``gpucv.DISOpticalFlow_create(preset).calc``, "lk" ``gpucv.denseOpticalFlow(**params)``."""

    def __init__(self, out_dir, colour=False, method="dis", preset=None, **params):
        check_flow_method(method, preset, params)
        os.makedirs(out_dir, exist_ok=True)
        self.out_dir, self.colour, self.params = out_dir, colour, params
        self.dis = None
        if method == "dis":
            self.dis = gpucv.DISOpticalFlow_create(
                gpucv.DISOPTICAL_FLOW_PRESET_MEDIUM if preset is None else preset)

    def field(self, prev, nxt):
        if self.dis is not None:
            return self.dis.calc(prev, nxt, None)
        return gpucv.denseOpticalFlow(prev, nxt, **self.params)[0]

    def __call__(self, batch):
        names, outputs, mean = [], [], []
        for name, a, b in zip(batch["name"], batch["prev"], batch["next"]):
            f = self.field(gpucv.imread(str(a), 0), gpucv.imread(str(b), 0))
            path = os.path.join(self.out_dir, f"{name}.flo")
            gpucv.writeOpticalFlow(path, f)
            if self.colour:
                gpucv.imwrite(os.path.join(self.out_dir, f"{name}.png"), gpucv.flowToColor(f))
            names.append(name)
            outputs.append(path)
            mean.append(float(np.mean(np.hypot(f[..., 0], f[..., 1]))))
        return {"name": np.array(names), "output": np.array(outputs), "mean": np.array(mean)}


def flow(frames_dir, out_dir, actors=1, num_gpus=0, batch_size=1, colour=False, method="dis",
         preset=None, **params):
    """Dense flow between consecutive frames of ``frames_dir`` on the Ray cluster: DIS with
    ``preset`` (default ``gpucv.DISOPTICAL_FLOW_PRESET_MEDIUM``), or with ``method="lk"``
    ``gpucv.denseOpticalFlow``, which ``params`` go to. Returns one row per frame pair, sorted
    by name."""
    check_flow_method(method, preset, params)  # before Ray starts anything
    import ray

    ds = ray.data.from_items(frame_pairs(frames_dir))
    out = ds.map_batches(
        Flow,
        fn_constructor_kwargs=dict(out_dir=out_dir, colour=colour, method=method, preset=preset, **params),
        batch_size=batch_size,
        concurrency=actors,
        num_gpus=num_gpus,
    )
    return sorted(out.take_all(), key=lambda r: r["name"])


def stereo(pairs_dir, out_dir, actors=1, num_gpus=0, batch_size=1, **params):
    """Disparity for every pair in ``pairs_dir`` on the Ray cluster ``ray.init`` connected to:
    ``actors`` actors, each with ``num_gpus`` GPUs (0: a CPU actor, on lavapipe). ``params``
    go to ``gpucv.StereoSGM``. Returns one row per pair."""
    import ray

    ds = ray.data.from_items(stereo_pairs(pairs_dir))
    out = ds.map_batches(
        Stereo,
        fn_constructor_kwargs=dict(out_dir=out_dir, **params),
        batch_size=batch_size,
        concurrency=actors,
        num_gpus=num_gpus,
    )
    return sorted(out.take_all(), key=lambda r: r["name"])


def filter_folder(in_dir, out_dir, function, *args, actors=1, num_gpus=0, batch_size=4, **kwargs):
    """One gpucv function over every image of a folder, on the Ray cluster."""
    import ray

    paths = sorted(p for p in glob.glob(os.path.join(in_dir, "*")) if p.lower().endswith(_EXTS))
    ds = ray.data.from_items([{"path": p} for p in paths])
    out = ds.map_batches(
        Filter,
        fn_constructor_args=(out_dir, function, *args),
        fn_constructor_kwargs=kwargs,
        batch_size=batch_size,
        concurrency=actors,
        num_gpus=num_gpus,
    )
    return out.take_all()

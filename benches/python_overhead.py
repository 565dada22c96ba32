#!/usr/bin/env python3
"""What a Python call costs beyond its GPU work: the median wall time of a module function
(numpy in, conversion, upload, compute, download, numpy out) against the GPU time of the same
operation recorded on an uploaded image, at 640x480 and 1080p.

    python3 benches/python_overhead.py [--iters 20]

"host ms" is call - GPU: the conversion, the transfers and the submission, which a Rust caller
doing the same round trip also pays in part; a recording's operations cost GPU time only.
"""
import argparse
import time

import numpy as np

import gpucv


def median_ms(fn, iters):
    fn()  # warm-up: pipelines compiled, pool filled
    times = []
    for _ in range(iters):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1e3)
    return float(np.median(times))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=20)
    args = ap.parse_args()
    gpu = gpucv.Gpu()
    print(f"adapter: {gpu.adapter}")
    print(f"{'workload':<28} {'call ms':>9} {'GPU ms':>8} {'host ms':>9} {'host':>7}")
    rng = np.random.default_rng(1)
    for w, h in ((640, 480), (1920, 1080)):
        grey = rng.integers(0, 256, (h, w)).astype(np.uint8)
        for name, call, rec in (
            ("GaussianBlur 5x5", lambda a: gpucv.GaussianBlur(a, (5, 5), 1.0), lambda r, x: r.GaussianBlur(x, (5, 5), 1.0)),
            ("medianBlur 5", lambda a: gpucv.medianBlur(a, 5), lambda r, x: r.medianBlur(x, 5)),
            ("Canny 50/150", lambda a: gpucv.Canny(a, 50, 150), lambda r, x: r.Canny(x, 50, 150)),
        ):
            call_ms = median_ms(lambda: call(grey), args.iters)
            x = gpu.upload(grey)
            gpu_ms = []
            for _ in range(args.iters + 1):
                with gpu.record() as r:
                    rec(r, x)
                gpu_ms.append(sum(ms for _, ms in r.timings))
            g = float(np.median(gpu_ms[1:]))
            print(f"{name + f' {w}x{h}':<28} {call_ms:9.2f} {g:8.2f} {call_ms - g:9.2f} {100 * (call_ms - g) / call_ms:6.1f}%")

if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""What a Python call costs beyond its GPU work and beyond the same round trip in Rust: the
median wall time of a module function (numpy in, conversion, upload, compute, download, numpy
out), the GPU time of the same operation recorded on an uploaded image, and the median wall
time of the same round trip made by a Rust caller (`examples/roundtrip.rs`: u8 to float,
upload, record, submit, download, round to u8), at 640x480 and 1080p.

    cargo build --release --example roundtrip
    python3 benches/python_overhead.py [--iters 20] [--rust target/release/examples/roundtrip]

"host ms" is call - GPU: the conversion, the transfers and the submission. "binding" is
(call - Rust) / Rust: what the Python layer adds to the round trip (the issue's target is at
most 10%); a recording's operations cost GPU time only.
"""
import argparse
import os
import subprocess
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
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    ap.add_argument("--rust", default=os.path.join(root, "target", "release", "examples", "roundtrip"),
                    help="the roundtrip example's binary (cargo build --release --example roundtrip)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="Rust and Python measured in turn this many times; the lowest median of each is kept")
    args = ap.parse_args()
    have_rust = os.path.exists(args.rust)
    if not have_rust:
        print(f"({args.rust} is not built: no Rust column)")
    gpu = gpucv.Gpu()
    rng = np.random.default_rng(1)
    workloads = (
        ("GaussianBlur 5x5", lambda a: gpucv.GaussianBlur(a, (5, 5), 1.0), lambda r, x: r.GaussianBlur(x, (5, 5), 1.0)),
        ("medianBlur 5", lambda a: gpucv.medianBlur(a, 5), lambda r, x: r.medianBlur(x, 5)),
        ("Canny 50/150", lambda a: gpucv.Canny(a, 50, 150), lambda r, x: r.Canny(x, 50, 150)),
    )
    images = {(w, h): rng.integers(0, 256, (h, w)).astype(np.uint8) for w, h in ((640, 480), (1920, 1080))}
    # The machine's speed drifts: Rust and Python take turns, and each keeps its best round.
    rust, call, gpu_time = {}, {}, {}
    for _ in range(args.rounds):
        if have_rust:
            out = subprocess.run([args.rust, str(args.iters)], check=True, capture_output=True, text=True).stdout
            for line in out.splitlines():
                name, ms = line.split("\t")
                rust[name] = min(rust.get(name, float("inf")), float(ms))
        for (w, h), grey in images.items():
            for name, fn, rec in workloads:
                label = f"{name} {w}x{h}"
                call[label] = min(call.get(label, float("inf")), median_ms(lambda: fn(grey), args.iters))
                x = gpu.upload(grey)
                gpu_ms = []
                for _ in range(args.iters + 1):
                    with gpu.record() as r:
                        rec(r, x)
                    gpu_ms.append(sum(ms for _, ms in r.timings))
                gpu_time[label] = min(gpu_time.get(label, float("inf")), float(np.median(gpu_ms[1:])))
    print(f"adapter: {gpu.adapter}")
    print(f"{'workload':<28} {'call ms':>9} {'GPU ms':>8} {'host ms':>9} {'host':>7} {'Rust ms':>9} {'binding':>8}")
    for label, call_ms in call.items():
        g = gpu_time[label]
        r_ms = rust.get(label)
        tail = f" {r_ms:9.2f} {100 * (call_ms - r_ms) / r_ms:7.1f}%" if r_ms else ""
        print(f"{label:<28} {call_ms:9.2f} {g:8.2f} {call_ms - g:9.2f} {100 * (call_ms - g) / call_ms:6.1f}%{tail}")


if __name__ == "__main__":
    main()

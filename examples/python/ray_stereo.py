#!/usr/bin/env python3
"""Disparity for every stereo pair in a folder, on a Ray cluster.

    python3 examples/python/ray_stereo.py DIR_OF_PAIRS OUT_DIR [--actors N] [--num-gpus G]
        [--address ray://HEAD:10001] [--disparities 128]

Pairs are NAME_left.png with NAME_right.png (or NAME/im0.png with NAME/im1.png); each gives
OUT_DIR/NAME.pfm. Without --address a local Ray instance starts on this machine; with it, the
same script runs on that cluster (--num-gpus 1 places each actor on a GPU).
"""
import argparse
import time

import ray

import gpucv.ray


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pairs")
    ap.add_argument("out")
    ap.add_argument("--actors", type=int, default=1)
    ap.add_argument("--num-gpus", type=float, default=0)
    ap.add_argument("--address", default=None)
    ap.add_argument("--disparities", type=int, default=128)
    args = ap.parse_args()
    ray.init(address=args.address)
    start = time.perf_counter()
    rows = gpucv.ray.stereo(args.pairs, args.out, actors=args.actors, num_gpus=args.num_gpus,
                            numDisparities=args.disparities)
    secs = time.perf_counter() - start
    for r in rows:
        print(f"{r['name']}: {r['output']} ({100 * r['valid']:.1f} % valid)")
    print(f"{len(rows)} pairs in {secs:.1f} s ({len(rows) / secs:.2f} pairs/s, {args.actors} actor(s))")


if __name__ == "__main__":
    main()

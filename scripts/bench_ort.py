#!/usr/bin/env python3
"""onnxruntime peer for `lense bench-deep`: the same ONNX file, one batch of six images per
object at each input size, with 1 and 2 intra-op threads. With --tract JSON (the last line of
`lense bench-deep --json`) prints both side by side with the ratio tract / onnxruntime.

    .cache/venv/bin/python scripts/bench_ort.py models/efficientnet_lite0.onnx \
        --sizes 100,224 --objects 40 [--tract tract.json]
"""

import argparse
import json
import time

import numpy as np
import onnxruntime as ort


def per_object_ms(path, size, threads, objects):
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
    rng = np.random.default_rng(0)
    x = ((rng.integers(0, 256, (6, 3, size, size)).astype(np.float32) - 127.0) / 128.0)
    sess.run(["features"], {"input": x})
    start = time.perf_counter()
    for _ in range(objects):
        sess.run(["features"], {"input": x})
    return (time.perf_counter() - start) * 1e3 / objects


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("--sizes", default="100,224")
    ap.add_argument("--objects", type=int, default=40)
    ap.add_argument("--tract", help="JSON line printed by lense bench-deep --json")
    args = ap.parse_args()
    tract = {}
    if args.tract:
        with open(args.tract) as f:
            line = [l for l in f if l.startswith("{")][-1]
        for row in json.loads(line)["embed"]:
            tract[(row["size"], row["threads"])] = row["ms_per_object"]
    print(f"onnxruntime {ort.__version__}: ms per object (six images in one batch)")
    print("size threads  onnxruntime  tract  tract/ort")
    for size in [int(s) for s in args.sizes.split(",")]:
        for threads in (1, 2):
            ms = per_object_ms(args.model, size, threads, args.objects)
            t = tract.get((size, threads))
            extra = f"{t:6.2f}  {t / ms:8.2f}" if t is not None else ""
            print(f"{size:4} {threads:7} {ms:12.2f}  {extra}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""onnxruntime peer for `lense bench-deep`: the same ONNX file, one batch of six images per
object at each input size, with 1 and 2 intra-op threads. Reports ms per object as process CPU
time (all of onnxruntime's threads) and wall time. With --tract JSON (the last line of
`lense bench-deep --json`) prints tract's inference-only numbers beside them: one thread
against one thread by CPU time, tract's two objects on two threads against onnxruntime's two
intra-op threads by wall time.

    .cache/venv/bin/python scripts/bench_ort.py models/efficientnet_lite0.onnx \
        --sizes 100,224 --objects 40 [--tract tract.json]
"""

import argparse
import json
import time

import numpy as np
import onnxruntime as ort


def per_object_ms(path, size, threads, objects, batch):
    """(CPU ms, wall ms) per object (six images) over runs of `batch` size x size images."""
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    sess = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
    rng = np.random.default_rng(0)
    x = (rng.integers(0, 256, (batch, 3, size, size)).astype(np.float32) - 127.0) / 128.0
    sess.run(["features"], {"input": x})
    runs = max(1, objects * 6 // batch)
    cpu, wall = time.process_time(), time.perf_counter()
    for _ in range(runs):
        sess.run(["features"], {"input": x})
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    per_object = 6 / (runs * batch)
    return cpu * 1e3 * per_object, wall * 1e3 * per_object


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("--sizes", default="100,224")
    ap.add_argument("--objects", type=int, default=40)
    ap.add_argument("--batch", type=int, default=6, help="images per run (6 = one object)")
    ap.add_argument("--tract", help="JSON line printed by lense bench-deep --json")
    args = ap.parse_args()
    tract = {}
    if args.tract:
        with open(args.tract) as f:
            line = [l for l in f if l.startswith("{")][-1]
        for row in json.loads(line)["embed"]:
            tract[(row["size"], 1)] = (row["infer_1t_cpu_ms"], row["infer_1t_wall_ms"])
            tract[(row["size"], 2)] = (row["infer_2t_cpu_ms"], row["infer_2t_wall_ms"])
    print(f"onnxruntime {ort.__version__}: ms per object (six images), {args.batch} images per run, inference only")
    print("size threads  ort CPU  ort wall  tract CPU  tract wall  tract/ort (CPU, 1 thread | wall, 2)")
    for size in [int(s) for s in args.sizes.split(",")]:
        for threads in (1, 2):
            cpu, wall = per_object_ms(args.model, size, threads, args.objects, args.batch)
            line = f"{size:4} {threads:7} {cpu:8.2f} {wall:9.2f}"
            if (size, threads) in tract:
                t_cpu, t_wall = tract[(size, threads)]
                ratio = t_cpu / cpu if threads == 1 else t_wall / wall
                line += f" {t_cpu:10.2f} {t_wall:11.2f} {ratio:9.2f}"
            print(line)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes tests/fixtures/<name>_golden.json for each EfficientNet-Lite that
scripts/fetch_model.py converts: onnxruntime's `features` (and top logits) of
models/<name>.onnx for two fixed synthetic RGB images at the network's native input size and
at 100, batched together. tests/tests/deep_model.rs checks that tract agrees within 1e-4.
Run once after scripts/setup-model.sh:

    .cache/venv/bin/python scripts/golden.py [efficientnet_lite0 ...]   # default: all three
"""

import json
import pathlib
import sys

import numpy as np
import onnxruntime as ort

from fetch_model import NETWORKS

ROOT = pathlib.Path(__file__).resolve().parent.parent


def image(size, k):
    """RGB u8 image [size, size, 3], the formula tests/tests/deep_model.rs repeats:
    pixel (x, y, c) = (x * (7 + k) + y * 13 + c * 50 + x * y * k) mod 256."""
    x = np.arange(size)[None, :, None]
    y = np.arange(size)[:, None, None]
    c = np.arange(3)[None, None, :]
    return ((x * (7 + k) + y * 13 + c * 50 + x * y * k) % 256).astype(np.uint8)


def golden(net):
    model = ROOT / "models" / f"{net.name}.onnx"
    sess = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    out = {"model": f"models/{net.name}.onnx", "onnxruntime": ort.__version__, "cases": []}
    for size in (net.size, 100):
        batch = np.stack([image(size, k) for k in (0, 1)])
        x = ((batch.astype(np.float32) - 127.0) / 128.0).transpose(0, 3, 1, 2).copy()
        features, logits = sess.run(["features", "logits"], {"input": x})
        out["cases"].append({
            "size": size,
            "k": [0, 1],
            "features": [[float(f"{v:.7g}") for v in row] for row in features],
            "top5": [np.argsort(-row)[:5].tolist() for row in logits],
        })
    dst = ROOT / "tests" / "fixtures" / f"{net.name}_golden.json"
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text(json.dumps(out, separators=(",", ":")) + "\n")
    print(f"wrote {dst}")


def main():
    for name in sys.argv[1:] or list(NETWORKS):
        if name not in NETWORKS:
            sys.exit(f"unknown network {name}: one of {', '.join(NETWORKS)}")
        golden(NETWORKS[name])


if __name__ == "__main__":
    main()

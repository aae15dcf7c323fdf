#!/usr/bin/env python3
"""Writes tests/fixtures/efficientnet_lite0_golden.json: onnxruntime's `features` (and top
logits) of models/efficientnet_lite0.onnx for two fixed synthetic RGB images at input sizes
224 and 100, batched together. tests/tests/deep_model.rs checks that tract agrees within
1e-4. Run once after scripts/setup-model.sh:

    .cache/venv/bin/python scripts/golden.py
"""

import json
import pathlib

import numpy as np
import onnxruntime as ort

ROOT = pathlib.Path(__file__).resolve().parent.parent


def image(size, k):
    """RGB u8 image [size, size, 3], the formula tests/tests/deep_model.rs repeats:
    pixel (x, y, c) = (x * (7 + k) + y * 13 + c * 50 + x * y * k) mod 256."""
    x = np.arange(size)[None, :, None]
    y = np.arange(size)[:, None, None]
    c = np.arange(3)[None, None, :]
    return ((x * (7 + k) + y * 13 + c * 50 + x * y * k) % 256).astype(np.uint8)


def main():
    model = ROOT / "models" / "efficientnet_lite0.onnx"
    sess = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    out = {"model": "models/efficientnet_lite0.onnx", "onnxruntime": ort.__version__, "cases": []}
    for size in (224, 100):
        batch = np.stack([image(size, k) for k in (0, 1)])
        x = ((batch.astype(np.float32) - 127.0) / 128.0).transpose(0, 3, 1, 2).copy()
        features, logits = sess.run(["features", "logits"], {"input": x})
        out["cases"].append({
            "size": size,
            "k": [0, 1],
            "features": [[float(f"{v:.7g}") for v in row] for row in features],
            "top5": [np.argsort(-row)[:5].tolist() for row in logits],
        })
    dst = ROOT / "tests" / "fixtures" / "efficientnet_lite0_golden.json"
    dst.parent.mkdir(parents=True, exist_ok=True)
    dst.write_text(json.dumps(out, separators=(",", ":")) + "\n")
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()

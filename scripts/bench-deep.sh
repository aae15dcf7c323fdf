#!/usr/bin/env bash
# Deep-representation benchmark: lense (tract-onnx, release build) beside onnxruntime on the
# same model file and input sizes, in one run. Needs scripts/setup-model.sh and ../shared.
#
#   bash scripts/bench-deep.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
shared="${LENSE_SHARED:-$root/../shared}"
cd "$root"
cargo build --release -p lense --bin lense
out="$(mktemp)"
"${CARGO_TARGET_DIR:-target}"/release/lense bench-deep --model models/efficientnet_lite0.toml --json \
    "$shared"/fixtures/clouds/{bun0.pcd,good_bottle.pcd,good_vase.pcd,coffee_cup.ply} | tee "$out"
.cache/venv/bin/python scripts/bench_ort.py models/efficientnet_lite0.onnx --tract "$out"
rm -f "$out"

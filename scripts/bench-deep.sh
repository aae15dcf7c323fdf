#!/usr/bin/env bash
# Deep-representation benchmark: lense (tract-onnx, release build) beside onnxruntime on the
# same model file and input sizes, in one run, for each network scripts/setup-model.sh
# installs (at 100 and at the network's native input size), with the machine load before
# each. Needs scripts/setup-model.sh and ../shared.
#
#   bash scripts/bench-deep.sh [efficientnet_lite0 ...]   # default: Lite0, Lite1, Lite2
#   BENCH_OBJECTS=20 bash scripts/bench-deep.sh            # objects per measurement (40)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
shared="${LENSE_SHARED:-$root/../shared}"
cd "$root"
cargo build --release -p lense --bin lense --features cnn
nets=("$@")
[ ${#nets[@]} -gt 0 ] || nets=(efficientnet_lite0 efficientnet_lite1 efficientnet_lite2)
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
for net in "${nets[@]}"; do
    native="$(sed -n 's/^input_size = \([0-9]*\)$/\1/p' "models/$net.toml")"
    echo "=== $net, sizes 100,$native; load: $(uptime)"
    "${CARGO_TARGET_DIR:-target}"/release/lense bench-deep --model "models/$net.toml" \
        --sizes "100,$native" --objects "${BENCH_OBJECTS:-40}" --json \
        "$shared"/fixtures/clouds/{bun0.pcd,good_bottle.pcd,good_vase.pcd,coffee_cup.ply} | tee "$out"
    .cache/venv/bin/python scripts/bench_ort.py "models/$net.onnx" --sizes "100,$native" \
        --objects "${BENCH_OBJECTS:-40}" --tract "$out"
done
echo "=== done; load: $(uptime)"

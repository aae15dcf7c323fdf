#!/usr/bin/env bash
# Recognition at camera rate: the four benchmarks of BENCHMARKS.md's "Camera rate" section in
# one run, each beside its peer measured in the same run:
#   1. ESF against PCL 1.13 (shared/peer/pcl_descriptors) on the fixtures and on 20 views of the
#      simulated restaurant set (view 0 of every category);
#   2. the handcrafted ensemble ESF + GOOD + VFH end to end (normals at VFH's radius, the three
#      descriptors, the three k-NN searches and the vote) on the fixture objects of 4 000 to
#      14 000 points, each member alone beside it;
#   3. the k-NN scan over 100 to 100 000 stored instances against the streaming read bandwidth
#      of a buffer of the same size;
#   4. the CNN member, tract against onnxruntime (scripts/bench-deep.sh, EfficientNet-Lite0 at
#      100 and 224 pixels), unless BENCH_DEEP=0.
# Needs a release build (`cargo build --release -p lense`), the PCL peer
# (`../shared/peer/pcl_descriptors/build.sh .cache/pcl_descriptors`, needs libpcl-dev) and, for
# part 4, scripts/setup-model.sh. Writes every table under OUT (default /tmp/lense-camera-rate).
#
#   bash scripts/bench-camera-rate.sh [OUT]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
shared="${LENSE_SHARED:-$root/../shared}"
lense="${LENSE_BIN:-${CARGO_TARGET_DIR:-$root/target}/release/lense}"
out="${1:-/tmp/lense-camera-rate}"
dataset="$shared/datasets/restaurant"
fixtures="$shared/fixtures/clouds"
[ -x "$lense" ] || { echo "no release build at $lense (cargo build --release -p lense)" >&2; exit 2; }
rm -rf "$out"
mkdir -p "$out/views" "$out/objects"
for archive in "$dataset"/*.tar.xz; do
    category="$(basename "$archive" .tar.xz)"
    tar -xJf "$archive" -C "$out/views" "$category/${category}_0.pcd"
done
for object in good_bottle good_plate good_vase good_bowl milk; do
    mkdir -p "$out/objects/$object"
    cp "$fixtures/$object.pcd" "$out/objects/$object/${object}_0.pcd"
done
cd "$root"

echo "=== 1. ESF against PCL 1.13; load: $(uptime)"
"$lense" bench descriptors --reps 10 --only esf \
    "$fixtures"/{milk,good_vase,good_bottle,good_plate,bun0}.pcd "$out"/views/*/*.pcd |
    tee "$out/esf.txt"

echo "=== 2. ESF + GOOD + VFH end to end, one thread; load: $(uptime)"
RAYON_NUM_THREADS=1 "$lense" bench-recognition "$out/objects" \
    --method esf,good,vfh,ensemble:esf+good+vfh --memory 100,1000 --queries 5 |
    tee "$out/end_to_end.md"

echo "=== 3. the k-NN scan against the streaming bandwidth; load: $(uptime)"
RAYON_NUM_THREADS=1 "$lense" bench-recognition "$dataset" --views-per-category 10 \
    --method esf,good,vfh,ensemble:esf+good+vfh --quantize off,u8 \
    --memory 100,1000,10000,100000 --queries 10 | tee "$out/scan.md"

if [ "${BENCH_DEEP:-1}" != 0 ]; then
    echo "=== 4. the CNN member, tract against onnxruntime; load: $(uptime)"
    bash "$root/scripts/bench-deep.sh" efficientnet_lite0 | tee "$out/deep.txt"
fi
echo "=== done; load: $(uptime); tables in $out"

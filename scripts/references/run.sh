#!/bin/sh
# Rebuilds and runs every generator of an outside-program test reference (README.md) and
# prints what each produced. Usage: scripts/references/run.sh [SHARED_FOLDER] [BUILD_DIR]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
shared=${1:-${LENSE_SHARED:-$here/../../../shared}}
build=${2:-${TMPDIR:-/tmp}/lense-references}
mkdir -p "$build"
echo "== glibc rand() ($(ldd --version | head -1))"
gcc -O2 -o "$build/glibc_rand" "$here/glibc_rand.c"
"$build/glibc_rand"
echo "== Eigen $(pkg-config --modversion eigen3) SelfAdjointEigenSolver<Matrix3f> ($(g++ -dumpfullversion) -O2)"
g++ -O2 -std=c++17 $(pkg-config --cflags eigen3) -o "$build/eigen3" "$here/eigen3.cpp"
"$build/eigen3"
echo "== PCL $(pkg-config --modversion pcl_filters) VoxelGrid<PointXYZRGBA>"
g++ -O2 -std=c++17 -w -o "$build/pcl_voxel_grid" "$here/pcl_voxel_grid.cpp" \
    $(pkg-config --cflags --libs pcl_io pcl_filters pcl_common)
for case in "good_bottle.pcd 0.005" "milk_color.pcd 0.01" "good_vase.pcd 0.002"; do
    set -- $case
    echo "-- $1, leaf $2 m"
    "$build/pcl_voxel_grid" "$shared/fixtures/clouds/$1" "$2"
done
echo "== NumPy $(/usr/bin/python3 -c 'import numpy; print(numpy.__version__)') fixture reader"
/usr/bin/python3 "$here/numpy_means.py" "$shared"

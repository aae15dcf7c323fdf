// The PCL VoxelGrid numbers of tests/tests/perturb.rs (test
// `voxel_downsampling_matches_pcl_voxel_grid`): PCL 1.13's VoxelGrid<PointXYZRGBA> on a PCD
// file with a cubic leaf; prints the output size, Σx Σy Σz (double sums of the float
// coordinates), Σr Σg Σb and the first three points with their colours.
// Usage: pcl_voxel_grid FILE.pcd LEAF_METRES. Build and run: see README.md.
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s FILE.pcd LEAF_METRES\n", argv[0]);
        return 2;
    }
    pcl::PointCloud<pcl::PointXYZRGBA>::Ptr in(new pcl::PointCloud<pcl::PointXYZRGBA>);
    if (pcl::io::loadPCDFile(argv[1], *in) != 0) return 1;
    const float leaf = std::strtof(argv[2], nullptr);
    pcl::VoxelGrid<pcl::PointXYZRGBA> grid;
    grid.setInputCloud(in);
    grid.setLeafSize(leaf, leaf, leaf);
    pcl::PointCloud<pcl::PointXYZRGBA> out;
    grid.filter(out);
    double sx = 0, sy = 0, sz = 0;
    unsigned long long sr = 0, sg = 0, sb = 0;
    for (const auto& p : out.points) {
        sx += p.x; sy += p.y; sz += p.z;
        sr += p.r; sg += p.g; sb += p.b;
    }
    std::printf("size %zu\nxyz_sum %.9g %.9g %.9g\nrgb_sum %llu %llu %llu\n", out.size(), sx,
                sy, sz, sr, sg, sb);
    for (size_t i = 0; i < 3 && i < out.size(); i++) {
        const auto& p = out.points[i];
        std::printf("point %zu %.9g %.9g %.9g rgb %u %u %u\n", i, p.x, p.y, p.z, p.r, p.g, p.b);
    }
    return 0;
}

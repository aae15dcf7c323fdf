// The Eigen bit patterns of core/src/eigen.rs (test `bit_identical_to_eigen`): Eigen 3.4's
// SelfAdjointEigenSolver<Matrix3f>::compute on three symmetric matrices given by the bit
// patterns of their lower triangles (m00 m10 m20 m11 m21 m22); prints the eigenvalues, then
// eigenvector columns 0, 1, 2, as f32 bit patterns. Build and run: see README.md.
#include <Eigen/Dense>
#include <cstdint>
#include <cstdio>
#include <cstring>

static float from_bits(uint32_t b) { float f; std::memcpy(&f, &b, 4); return f; }
static uint32_t to_bits(float f) { uint32_t b; std::memcpy(&b, &f, 4); return b; }

int main() {
    const uint32_t lower[3][6] = {
        {0x40000000, 0xbf800000, 0x00000000, 0x40000000, 0xbf800000, 0x40400000},
        {0x39d1b717, 0x38d1b717, 0xb7a7c5ac, 0x399d4952, 0x3851b717, 0x38d1b717},
        {0xbfc00000, 0x3e800000, 0x3f400000, 0x3f000000, 0xbe000000, 0x40000000},
    };
    for (const auto& l : lower) {
        Eigen::Matrix3f m;
        // Only the lower triangle is read by the solver; fill both for clarity.
        m << from_bits(l[0]), from_bits(l[1]), from_bits(l[2]),
             from_bits(l[1]), from_bits(l[3]), from_bits(l[4]),
             from_bits(l[2]), from_bits(l[4]), from_bits(l[5]);
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es(m);
        std::printf("values");
        for (int i = 0; i < 3; i++) std::printf(" 0x%08x", to_bits(es.eigenvalues()(i)));
        std::printf(" vectors");
        for (int c = 0; c < 3; c++)
            for (int r = 0; r < 3; r++)
                std::printf(" 0x%08x", to_bits(es.eigenvectors()(r, c)));
        std::printf("\n");
    }
    return 0;
}

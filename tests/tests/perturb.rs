//! Perturbations on the shared fixture clouds: voxel downsampling against PCL 1.13's
//! `VoxelGrid<PointXYZRGBA>` (numbers printed by `scripts/references/pcl_voxel_grid.cpp`
//! over Debian's PCL 1.13; `scripts/references/run.sh` regenerates them: output size,
//! Σx Σy Σz, Σr Σg Σb, and the first three points), and Gaussian noise's statistics on a
//! real view.
#![allow(clippy::excessive_precision)] // reference values exactly as the PCL program prints them

use lense::io::{PointCloud, read_cloud};
use lense::perturb::{gaussian_noise, voxel_downsample};
use lense_tests::shared_dir;

fn fixture(name: &str) -> PointCloud {
    read_cloud(&shared_dir().join("fixtures/clouds").join(name)).unwrap()
}

struct PclVoxelGrid {
    file: &'static str,
    leaf: f32,
    size: usize,
    xyz_sum: [f64; 3],
    rgb_sum: [u64; 3],
    first: [[f32; 3]; 3],
    first_rgb: [[u8; 3]; 3],
}

const PCL: [PclVoxelGrid; 3] = [
    PclVoxelGrid {
        file: "good_bottle.pcd",
        leaf: 0.005,
        size: 1192,
        xyz_sum: [226.265226, -318.818843, 1298.16376],
        rgb_sum: [216028, 191018, 222190],
        first: [
            [0.19485715, -0.395559996, 1.023],
            [0.196805716, -0.395559996, 1.023],
            [0.200702861, -0.395559996, 1.023],
        ],
        first_rgb: [[101, 85, 44], [134, 91, 74], [128, 95, 67]],
    },
    PclVoxelGrid {
        file: "milk_color.pcd",
        leaf: 0.01,
        size: 739,
        xyz_sum: [-44.8937411, -94.3381615, 579.005921],
        rgb_sum: [64308, 64453, 64032],
        first: [
            [-0.0825746059, -0.193281919, 0.718133271],
            [-0.0751590505, -0.192824721, 0.717058659],
            [-0.0686131492, -0.1921442, 0.718999982],
        ],
        first_rgb: [[131, 120, 147], [192, 212, 225], [128, 168, 251]],
    },
    PclVoxelGrid {
        file: "good_vase.pcd",
        leaf: 0.002,
        size: 3963,
        xyz_sum: [1397.8311, -47.3530823, 3294.50082],
        rgb_sum: [350668, 417958, 498205],
        first: [
            [0.377813339, -0.0791466683, 0.784000039],
            [0.379306704, -0.0791466683, 0.784000039],
            [0.373333365, -0.0769066662, 0.784000039],
        ],
        first_rgb: [[233, 233, 243], [231, 233, 243], [226, 235, 248]],
    },
];

#[test]
#[ignore = "needs ../shared"]
fn voxel_downsampling_matches_pcl_voxel_grid() {
    for case in &PCL {
        let out = voxel_downsample(&fixture(case.file), case.leaf).unwrap();
        assert_eq!(out.points.len(), case.size, "{}", case.file);
        let sum = out.points.iter().fold([0f64; 3], |s, p| {
            [
                s[0] + f64::from(p.x),
                s[1] + f64::from(p.y),
                s[2] + f64::from(p.z),
            ]
        });
        for (got, want) in sum.iter().zip(case.xyz_sum) {
            assert!(
                (got - want).abs() < 1e-4,
                "{}: Σ {sum:?} vs PCL {:?}",
                case.file,
                case.xyz_sum
            );
        }
        let rgb = out.points.iter().fold([0u64; 3], |s, p| {
            [
                s[0] + u64::from(p.r),
                s[1] + u64::from(p.g),
                s[2] + u64::from(p.b),
            ]
        });
        assert_eq!(rgb, case.rgb_sum, "{}", case.file);
        for ((p, want), want_rgb) in out.points.iter().zip(case.first).zip(case.first_rgb) {
            for (got, want) in p.position().iter().zip(want) {
                assert!(
                    (got - want).abs() < 1e-6,
                    "{}: {p:?} vs PCL {want:?}",
                    case.file
                );
            }
            assert_eq!([p.r, p.g, p.b], want_rgb, "{}", case.file);
        }
    }
}

#[test]
#[ignore = "needs ../shared"]
fn noise_on_a_real_view_has_the_asked_sigma() {
    let cloud = fixture("milk_color.pcd");
    for sigma in [0.001f32, 0.005, 0.01] {
        let noisy = gaussian_noise(&cloud, sigma, 42).unwrap();
        assert_eq!(noisy.points.len(), cloud.points.len());
        let d: Vec<f64> = noisy
            .points
            .iter()
            .zip(&cloud.points)
            .flat_map(|(p, q)| [p.x - q.x, p.y - q.y, p.z - q.z].map(f64::from))
            .collect();
        let sd = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        assert!(
            (sd / f64::from(sigma) - 1.0).abs() < 0.02,
            "σ {sigma}: measured {sd}"
        );
        let colours_kept = noisy
            .points
            .iter()
            .zip(&cloud.points)
            .all(|(p, q)| (p.r, p.g, p.b) == (q.r, q.g, q.b));
        assert!(colours_kept);
    }
}

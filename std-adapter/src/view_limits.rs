//! What a view must be to be described, and the bound on what describing it costs.
//!
//! * **Cost.** The descriptors' time grows with density: normals (VFH, GRSD) search a 3 cm
//!   ball around every point, so a dense 10⁶-point cloud takes minutes, and even 50 000
//!   points inside one ball take a minute. A view is therefore voxel-downsampled, as a robot
//!   pipeline would do, when it has more than [`DEFAULT_MAX_POINTS`] points or more than
//!   [`MAX_PER_CELL`] points in some 3 cm cube ([`CELL_M`], the normal radius), with the
//!   smallest grid (from [`MIN_LEAF_M`], doubling) after which both hold; the caller
//!   reports it ([`Downsampled`]'s `Display`). Both bounds are twice the densest real views
//!   lense has seen (the shared fixtures: 13 704 points, 486 per 3 cm cube; restaurant
//!   views: at most 5 071 and 201), so real views are described as they are. Within the
//!   bounds each point has at most 27 × [`MAX_PER_CELL`] neighbours, so the time is bounded:
//!   `RELIABILITY.md` has the figures on 10⁶ and 10⁷ points. The voxel grid is PCL's
//!   `VoxelGrid` ([`crate::perturb::voxel_downsample`]).
//! * **Diagnosis.** When a view cannot be described, [`diagnose`] says how many points it
//!   has, how many were dropped as NaN, how large it is, and what looks wrong (too few
//!   points, a size that suggests millimetres or another unit instead of metres).

use crate::io::PointCloud;
use crate::perturb::{PerturbError, voxel_downsample};
use std::collections::HashMap;
use std::fmt;

/// Views with more points than this are downsampled before they are described.
pub const DEFAULT_MAX_POINTS: usize = 30_000;

/// Side of the cubes in which density is bounded, metres: the default normal radius.
pub const CELL_M: f32 = 0.03;

/// Views with more points than this in one [`CELL_M`] cube are downsampled.
pub const MAX_PER_CELL: usize = 1_000;

/// The first voxel leaf tried, in metres (1 mm; then 2, 4, 8 ... mm).
pub const MIN_LEAF_M: f32 = 0.001;

/// A view that was downsampled to bound the descriptors' cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Downsampled {
    /// Points before.
    pub before: usize,
    /// Points in the densest [`CELL_M`] cube before.
    pub densest: usize,
    /// Points after.
    pub after: usize,
    /// The voxel leaf used, metres.
    pub leaf_m: f32,
    /// The bound on points.
    pub max_points: usize,
}

impl fmt::Display for Downsampled {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} points, {} in the densest 3 cm cube: above the bound on a view's description \
             cost ({} points, {MAX_PER_CELL} per 3 cm cube), so voxel-downsampled with a {} mm \
             grid to {} points",
            self.before,
            self.densest,
            self.max_points,
            self.leaf_m * 1000.0,
            self.after
        )
    }
}

/// Points in the densest cube of side [`CELL_M`] (cells ⌊coord / CELL_M⌋).
pub fn densest_cell(cloud: &PointCloud) -> usize {
    let mut counts: HashMap<[i64; 3], usize> = HashMap::new();
    let mut densest = 0;
    for p in &cloud.points {
        let cell = p.position().map(|v| (v / CELL_M).floor() as i64);
        let c = counts.entry(cell).or_insert(0);
        *c += 1;
        densest = densest.max(*c);
    }
    densest
}

/// `cloud` itself when it has at most `max_points` points and at most [`MAX_PER_CELL`] in
/// every [`CELL_M`] cube; otherwise its voxel downsampling with the smallest leaf
/// `MIN_LEAF_M · 2ᵏ` after which both hold, and what was done. `max_points == 0` means no
/// bound at all.
pub fn bound_density(
    cloud: PointCloud,
    max_points: usize,
) -> Result<(PointCloud, Option<Downsampled>), PerturbError> {
    let before = cloud.points.len();
    if max_points == 0 {
        return Ok((cloud, None));
    }
    let densest = densest_cell(&cloud);
    if before <= max_points && densest <= MAX_PER_CELL {
        return Ok((cloud, None));
    }
    // A surface of extent E sampled at leaf L keeps about (E / L)² points: start near the
    // leaf that gives `max_points`, rounded down to MIN_LEAF · 2ᵏ, then double.
    let extent = extent_m(&cloud).unwrap_or(0.0);
    let mut leaf = MIN_LEAF_M;
    let estimate = extent / (max_points as f32).sqrt();
    while leaf * 2.0 <= estimate {
        leaf *= 2.0;
    }
    loop {
        let reduced = match voxel_downsample(&cloud, leaf) {
            Ok(reduced) => Some(reduced),
            // A leaf too small for the cloud's extent (grid index overflow): try larger.
            Err(PerturbError::Voxel { .. }) if leaf < 1.0e3 => None,
            Err(e) => return Err(e),
        };
        if let Some(reduced) = reduced
            && reduced.points.len() <= max_points
            && densest_cell(&reduced) <= MAX_PER_CELL
        {
            let after = reduced.points.len();
            return Ok((
                reduced,
                Some(Downsampled {
                    before,
                    densest,
                    after,
                    leaf_m: leaf,
                    max_points,
                }),
            ));
        }
        leaf *= 2.0;
    }
}

/// The largest side of the cloud's bounding box, metres (`None` without points).
pub fn extent_m(cloud: &PointCloud) -> Option<f32> {
    let first = cloud.points.first()?.position();
    let (lo, hi) = cloud.points.iter().fold((first, first), |(lo, hi), p| {
        let q = p.position();
        (
            [lo[0].min(q[0]), lo[1].min(q[1]), lo[2].min(q[2])],
            [hi[0].max(q[0]), hi[1].max(q[1]), hi[2].max(q[2])],
        )
    });
    Some((0..3).map(|i| hi[i] - lo[i]).fold(0.0, f32::max))
}

/// Fewer points than this make most descriptors fail or meaningless.
pub const FEW_POINTS: usize = 10;
/// Objects smaller than this (5 mm) are below every descriptor radius (centimetres).
pub const TINY_M: f32 = 0.005;
/// Objects larger than this (20 m) are not table-top objects in metres.
pub const HUGE_M: f32 = 20.0;

/// One sentence on the view for an error message: its points, the NaN points dropped, its
/// size, and what looks wrong with it.
pub fn diagnose(cloud: &PointCloud) -> String {
    let n = cloud.points.len();
    let mut text = format!(
        "the view has {n} {}",
        if n == 1 { "point" } else { "points" }
    );
    if cloud.dropped_non_finite > 0 {
        text += &format!(
            " ({} more dropped for a NaN or infinite coordinate)",
            cloud.dropped_non_finite
        );
    }
    match extent_m(cloud) {
        None => text += ": there is nothing to describe",
        Some(e) => {
            text += &format!(", spanning {}", length(e));
            if n < FEW_POINTS {
                text += &format!(": too few points (descriptors need at least {FEW_POINTS})");
            } else if e < TINY_M {
                text += ": smaller than the descriptors' radii (normals 3 cm, GRSD 5 cm); lense \
                         expects coordinates in metres";
            } else if e > HUGE_M {
                text += ": too large for a table-top object; lense expects coordinates in \
                         metres (millimetres would be 1000× too large)";
            }
        }
    }
    text
}

fn length(m: f32) -> String {
    if m < 0.01 {
        format!("{:.2} mm", m * 1000.0)
    } else if m < 10.0 {
        format!("{:.1} cm", m * 100.0)
    } else {
        format!("{m:.1} m")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lense_core::Point;

    fn grid(n: usize, spacing: f32) -> PointCloud {
        let side = (n as f32).sqrt().ceil() as usize;
        PointCloud::from_points(
            (0..n)
                .map(|i| {
                    let (u, v) = ((i % side) as f32, (i / side) as f32);
                    Point::xyz(u * spacing, v * spacing, 0.8)
                })
                .collect(),
        )
    }

    #[test]
    fn small_views_pass_untouched() {
        let cloud = grid(1000, 0.001);
        let (out, report) = bound_density(cloud.clone(), 1000).unwrap();
        assert_eq!(out, cloud);
        assert_eq!(report, None);
        let (out, report) = bound_density(grid(5000, 0.0001), 0).unwrap();
        assert_eq!((out.points.len(), report), (5000, None));
    }

    #[test]
    fn views_dense_in_one_cube_are_downsampled_below_the_count_bound() {
        // 4 900 points 0.2 mm apart: few points, but all in one 3 cm cube.
        let dense = grid(4900, 0.0002);
        assert_eq!(densest_cell(&dense), 4900);
        let (out, report) = bound_density(dense, DEFAULT_MAX_POINTS).unwrap();
        let report = report.unwrap();
        assert!(densest_cell(&out) <= MAX_PER_CELL);
        assert_eq!((report.before, report.densest), (4900, 4900));
        assert_eq!(report.leaf_m, MIN_LEAF_M, "14 × 14 cells of 1 mm");
    }

    #[test]
    fn dense_views_are_downsampled_to_the_bound_and_reported() {
        // 40 000 points 0.1 mm apart: a 2 cm square far denser than any sensor.
        let (out, report) = bound_density(grid(40_000, 0.0001), 1000).unwrap();
        let report = report.unwrap();
        assert!(out.points.len() <= 1000, "{}", out.points.len());
        assert_eq!((report.before, report.after), (40_000, out.points.len()));
        // The smallest leaf of the doubling sequence that reaches the bound.
        let half = voxel_downsample(&grid(40_000, 0.0001), report.leaf_m / 2.0).unwrap();
        assert!(half.points.len() > 1000, "{}", half.points.len());
        let text = report.to_string();
        assert!(
            text.contains("40000 points, 40000 in the densest 3 cm cube")
                && text.contains("(1000 points, 1000 per 3 cm cube)"),
            "{text}"
        );
    }

    #[test]
    fn diagnosis_names_counts_sizes_and_units() {
        let three = PointCloud {
            dropped_non_finite: 4,
            ..PointCloud::from_points(vec![
                Point::xyz(0.0, 0.0, 0.8),
                Point::xyz(0.1, 0.0, 0.8),
                Point::xyz(0.0, 0.1, 0.8),
            ])
        };
        let text = diagnose(&three);
        assert!(
            text.starts_with("the view has 3 points (4 more dropped for a NaN")
                && text.contains("10.0 cm")
                && text.contains("too few points"),
            "{text}"
        );
        let tiny = diagnose(&grid(400, 0.0001));
        assert!(
            tiny.contains("1.90 mm") && tiny.contains("metres"),
            "{tiny}"
        );
        let huge = diagnose(&grid(400, 10.0));
        assert!(huge.contains("millimetres"), "{huge}");
        assert!(diagnose(&PointCloud::default()).contains("has 0 points: there is nothing"));
        let fine = diagnose(&grid(400, 0.005));
        assert_eq!(fine, "the view has 400 points, spanning 9.5 cm");
    }
}

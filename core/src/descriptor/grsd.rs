//! GRSD — Global Radius-based Surface Descriptor (Marton et al.; paper §3.1), as PCL 1.13
//! `GRSDEstimation` computes it (`../shared/spec/descriptors.md` §4), with a choice of RSD reference
//! neighbour ([`NeighbourOrder`]).
//!
//! 1. Voxel grid of leaf r (PCL `VoxelGrid` indexing, see [`crate::geometry::spatial`]); one cell
//!    centroid per occupied voxel (f32 sums in point order, divided by the count).
//! 2. RSD of every centroid q against the full cloud within r: one neighbour's normal is the
//!    reference — by default ([`describe`]) that of the surface point **nearest to q**
//!    (ties: lowest index), the reference harness's `GRSD_SORTED`; with
//!    [`describe_pcl_stock`] that of the first point FLANN's unsorted radius search returns,
//!    as stock PCL (§4.3), through the kd-tree port in [`crate::geometry::flann_kdtree`]. Every other
//!    neighbour contributes the angle between its normal and the reference normal (folded to
//!    [0, π/2]) at its distance to q, in 5 distance bins keeping min and max angle; the fits
//!    dist = radius·angle through the origin of the per-bin minima and maxima, clamped to the
//!    plane radius 0.2 m and corrected ×1.1 / ×0.9, give r_min ≤ r_max (both 0 with fewer
//!    than 2 neighbours).
//! 3. Class per cell: 1 plane if r_min > 0.100; 2 cylinder if r_max > 0.175; 0 noise if
//!    r_min < 0.015; 3 sphere if r_max − r_min < 0.050; else 4 edge; 5 = empty cell.
//! 4. For every cell and each of its 26 neighbours T[class][neighbour class] += 1; output
//!    T\[i\]\[j\] + T\[j\]\[i\] for i ≤ j in row order (21 values, raw counts; the [`Grsd`]
//!    representation normalises them with [`normalize_l1`] for k-NN).
//!
//! Why two orders: nearest-first is the default because the spec recommends it — it is what
//! RSD means (RSD of a point measures the other normals against the point's own), and it
//! depends only on the surface, not on kd-tree internals (PCL's leaf size, FLANN's split
//! rule). The stock order exists to reproduce PCL's own numbers bit for bit (PCL's GRSD unit
//! test, and any GRSD signature computed with stock PCL `GRSDEstimation`); the two differ by L1/sum 0.00–0.12 on the object fixtures and 0.32 on bun0.
//!
//! Points with an invalid normal are left out of every neighbourhood (PCL's result would be
//! NaN-poisoned); they still count in the voxel grid and the kd-tree.

use super::{SurfaceScratch, fixed_out, normalize_l1};
use crate::geometry::flann_kdtree::{Frame, KdTree};
use crate::geometry::normals::{Normal, NormalParams, radius_sq_f32};
use crate::geometry::spatial::{Cell, Grid, Hit, Slot};
use crate::representation::Representation;
use crate::{Cloud, Error, Point};

/// Length of a GRSD signature.
pub const LEN: usize = 21;
/// Surface classes 0..=4 plus "empty".
const EMPTY: usize = 5;
/// RSD distance subdivisions (PCL default).
const SUBDIV: usize = 5;
/// RSD plane radius, metres (PCL `RSDEstimation` default).
const PLANE_RADIUS: f64 = 0.2;

/// GRSD parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrsdParams {
    /// Voxel leaf size and RSD radius, metres (PCL ties them; a double like PCL's
    /// `setRadiusSearch`).
    pub radius_m: f64,
}

impl Default for GrsdParams {
    /// 0.05 m, the authors' experiments (spec §1.11, §4.1).
    fn default() -> Self {
        GrsdParams { radius_m: 0.05 }
    }
}

/// Length of each of the two scratch slices ([`Slot`]s and [`Cell`]s) [`describe`] needs
/// for a cloud of `n_points` points, and of each [`SurfaceScratch`] slice of [`Grsd`].
pub const fn scratch_len(n_points: usize) -> usize {
    SurfaceScratch::len(n_points)
}

/// Which surface point's normal is each cell's RSD reference (`../shared/spec/descriptors.md` §4.3).
///
/// PCL's RSD takes the normal of the *first* neighbour its radius search returns as the
/// reference and measures every other normal against it. Stock PCL GRSD runs that search
/// unsorted, so the first neighbour is whatever FLANN's kd-tree traversal reaches first, an
/// artefact of the tree layout rather than of the surface; the spec therefore recommends the
/// nearest point (what RSD means, and what a sorted search returns first) and the reference
/// harness prints both (`GRSD_SORTED`, `GRSD`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NeighbourOrder {
    /// The surface point nearest to the cell centroid (ties: lowest index), as the harness's
    /// `GRSD_SORTED`: [`describe`]. The default.
    #[default]
    NearestFirst,
    /// The first point of FLANN's unsorted radius search, as stock PCL 1.13
    /// `GRSDEstimation` (and so PCL's own GRSD unit test): [`describe_pcl_stock`].
    PclStock,
}

/// Computes the GRSD of `cloud` with per-point `normals` (same length) into `out`, with the
/// [`NeighbourOrder::NearestFirst`] reference, using `slots` and `cells` (each
/// [`scratch_len`]`(n)` long). Fails on mismatched lengths, a non-positive radius, a radius
/// so small that the voxel count exceeds PCL's `i32` limit, or too small buffers.
pub fn describe(
    cloud: &Cloud<'_>,
    normals: &[Normal],
    params: &GrsdParams,
    slots: &mut [Slot],
    cells: &mut [Cell],
    out: &mut [f32; LEN],
) -> Result<(), Error> {
    transitions(
        cloud,
        normals,
        params,
        slots,
        cells,
        out,
        |grid, q, radius_sq| {
            let valid = |i: u32| normals.get(i as usize).is_some_and(Normal::is_valid);
            let Some((_, reference)) = grid.nearest_within(q, radius_sq, valid) else {
                return Ok((0.0, 0.0));
            };
            let mut rsd = Rsd::new(normals, params.radius_m, Some(reference));
            grid.for_each_within(q, radius_sq, false, |hit| {
                if let Hit::Point { index, sq_dist, .. } = hit {
                    rsd.add(index, sq_dist);
                }
            });
            Ok(rsd.radii())
        },
    )
}

/// Computes the GRSD exactly as stock PCL 1.13 `GRSDEstimation` does, with the
/// [`NeighbourOrder::PclStock`] reference: every cell's RSD neighbours come from `tree`'s
/// FLANN-order radius search over the cloud the tree was built on (see
/// [`crate::geometry::flann_kdtree`]), using `stack` (at least [`KdTree::depth`] frames) besides
/// `slots` and `cells`. Points with an invalid normal are skipped in that order, so the
/// reference is the first *valid* one. Fails as [`describe`] does, or on a too short stack.
pub fn describe_pcl_stock(
    tree: &KdTree<'_>,
    normals: &[Normal],
    params: &GrsdParams,
    slots: &mut [Slot],
    cells: &mut [Cell],
    stack: &mut [Frame],
    out: &mut [f32; LEN],
) -> Result<(), Error> {
    transitions(
        &tree.cloud(),
        normals,
        params,
        slots,
        cells,
        out,
        |_, q, radius_sq| {
            let mut rsd = Rsd::new(normals, params.radius_m, None);
            tree.radius_search(q, radius_sq, stack, |index, sq_dist| {
                rsd.add(index, sq_dist);
            })?;
            Ok(rsd.radii())
        },
    )
}

/// The GRSD pipeline around the RSD (steps 1, 3 and 4 of the module docs): `rsd_at(grid,
/// centroid, r²)` gives each cell's (r_min, r_max).
fn transitions(
    cloud: &Cloud<'_>,
    normals: &[Normal],
    params: &GrsdParams,
    slots: &mut [Slot],
    cells: &mut [Cell],
    out: &mut [f32; LEN],
    mut rsd_at: impl FnMut(&Grid<'_>, [f32; 3], f32) -> Result<(f32, f32), Error>,
) -> Result<(), Error> {
    if normals.len() != cloud.len() {
        return Err(Error::DimensionMismatch {
            expected: cloud.len(),
            got: normals.len(),
        });
    }
    let radius_sq = radius_sq_f32(params.radius_m)?;
    let mut grid = Grid::build(cloud.points(), params.radius_m as f32, slots, cells)?;
    check_voxel_count(&grid)?;
    for i in 0..grid.cells().len() {
        let Some(cell) = grid.cells().get(i) else {
            break;
        };
        let q = centroid(&grid, cell);
        let (r_min, r_max) = rsd_at(&grid, q, radius_sq)?;
        grid.set_label(i, simple_type(r_min, r_max));
    }
    let mut t = [[0u32; EMPTY + 1]; EMPTY + 1];
    for cell in grid.cells() {
        let q = centroid(&grid, cell);
        let from = usize::from(cell.label());
        let ijk = grid.cell_of(q);
        for off in NEIGHBOURS {
            let to = ijk
                .map(|c| [c[0] + off[0], c[1] + off[1], c[2] + off[2]])
                .and_then(|c| grid.find_cell(c))
                .and_then(|at| grid.cells().get(at))
                .map_or(EMPTY, |n| usize::from(n.label()));
            if let Some(v) = t.get_mut(from).and_then(|row| row.get_mut(to)) {
                *v += 1;
            }
        }
    }
    let pairs = (0..=EMPTY).flat_map(|i| (i..=EMPTY).map(move |j| (i, j)));
    for (o, (i, j)) in out.iter_mut().zip(pairs) {
        let (ij, ji) = (
            t.get(i).and_then(|r| r.get(j)),
            t.get(j).and_then(|r| r.get(i)),
        );
        *o = (ij.copied().unwrap_or(0) + ji.copied().unwrap_or(0)) as f32;
    }
    Ok(())
}

/// The 26 neighbour offsets of a cell (PCL `getAllNeighborCellIndices`; order irrelevant).
const NEIGHBOURS: [[i64; 3]; 26] = {
    let mut n = [[0i64; 3]; 26];
    let mut at = 0;
    let mut code = 0;
    while code < 27 {
        let d = [code % 3 - 1, (code / 3) % 3 - 1, code / 9 - 1];
        if !(d[0] == 0 && d[1] == 0 && d[2] == 0) {
            n[at] = d;
            at += 1;
        }
        code += 1;
    }
    n
};

/// PCL `VoxelGrid` refuses grids of more than `i32::MAX` voxels.
fn check_voxel_count(grid: &Grid<'_>) -> Result<(), Error> {
    if grid.voxel_count() > i32::MAX as u64 {
        return Err(Error::InvalidParameter(
            "grsd radius too small for the cloud extent",
        ));
    }
    Ok(())
}

/// PCL `CentroidPoint`: f32 sums of the cell's points in order, divided by the count.
fn centroid(grid: &Grid<'_>, cell: &Cell) -> [f32; 3] {
    let mut s = [0.0f32; 3];
    for slot in grid.points_of(cell) {
        let p = slot.pos();
        for a in 0..3 {
            s[a] += p[a];
        }
    }
    let n = cell.len() as f32;
    s.map(|v| v / n)
}

/// PCL `computeRSD` (squared-distance overload), fed one neighbour at a time in search
/// order. The reference is either given (nearest-first) or the first neighbour added with a
/// valid normal (FLANN order); it is left out of the statistics.
struct Rsd<'n> {
    normals: &'n [Normal],
    max_dist: f64,
    reference: Option<(u32, [f32; 3])>,
    others: usize,
    extremes: [CosineExtremes; SUBDIV],
}

impl<'n> Rsd<'n> {
    fn new(normals: &'n [Normal], max_dist: f64, reference: Option<u32>) -> Self {
        let reference = reference.and_then(|i| Some((i, Self::normal(normals, i)?)));
        Rsd {
            normals,
            max_dist,
            reference,
            others: 0,
            extremes: [CosineExtremes::EMPTY; SUBDIV],
        }
    }

    fn normal(normals: &[Normal], index: u32) -> Option<[f32; 3]> {
        normals
            .get(index as usize)
            .filter(|n| n.is_valid())
            .map(|n| n.n)
    }

    /// One neighbour at squared distance `sq_dist` from the centroid.
    fn add(&mut self, index: u32, sq_dist: f32) {
        let Some(nb) = Self::normal(self.normals, index) else {
            return;
        };
        let n_ref = match self.reference {
            None => {
                self.reference = Some((index, nb));
                return;
            }
            Some((r, _)) if r == index => return,
            Some((_, n_ref)) => n_ref,
        };
        self.others += 1;
        let dist = libm::sqrt(f64::from(sq_dist));
        if dist > self.max_dist {
            return;
        }
        // dist ≥ 0, so truncation is PCL's floor.
        let bin = (SUBDIV as f64 * dist / self.max_dist) as usize;
        let cosine = f64::from(nb[0] * n_ref[0] + nb[1] * n_ref[1] + nb[2] * n_ref[2]);
        if let Some(e) = self.extremes.get_mut(bin) {
            e.add(cosine.clamp(-1.0, 1.0));
        }
    }

    /// (r_min, r_max); both 0 with fewer than 2 neighbours.
    fn radii(&self) -> (f32, f32) {
        if self.others == 0 {
            return (0.0, 0.0);
        }
        let mut min_max = [(f64::MAX, -f64::MAX); SUBDIV];
        min_max[0] = (0.0, 0.0);
        for (mm, e) in min_max.iter_mut().zip(&self.extremes) {
            for angle in e.candidate_angles().into_iter().flatten() {
                mm.0 = angle.min(mm.0);
                mm.1 = angle.max(mm.1);
            }
        }
        let (mut amin_sq, mut amin_d, mut amax_sq, mut amax_d) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (di, (p_min, p_max)) in min_max.iter().enumerate() {
            if *p_max >= 0.0 {
                let f = (di as f64 + 0.5) * self.max_dist / SUBDIV as f64;
                amin_sq += p_min * p_min;
                amin_d += p_min * f;
                amax_sq += p_max * p_max;
                amax_d += p_max * f;
            }
        }
        let fit = |num: f64, den: f64| {
            if den == 0.0 {
                PLANE_RADIUS as f32
            } else {
                (num / den).min(PLANE_RADIUS) as f32
            }
        };
        let min_radius = fit(amin_d, amin_sq) * 1.1;
        let max_radius = fit(amax_d, amax_sq) * 0.9;
        if min_radius < max_radius {
            (min_radius, max_radius)
        } else {
            (max_radius, min_radius)
        }
    }
}

/// The cosines that can give a distance bin's smallest and largest folded angle.
///
/// PCL folds each angle acos(c) to [0, π/2] by π − acos(c) when it exceeds π/2, i.e. for
/// c < 0; the folded angle falls as c grows on c ≥ 0 and rises as c grows on c < 0. So
/// the bin's extreme angles come from the extreme cosines of each sign, and only those
/// (at most 4 per bin) need an `acos`, evaluated exactly as PCL evaluates every one.
#[derive(Debug, Clone, Copy)]
struct CosineExtremes {
    pos: Option<(f64, f64)>,
    neg: Option<(f64, f64)>,
}

impl CosineExtremes {
    const EMPTY: Self = CosineExtremes {
        pos: None,
        neg: None,
    };

    fn add(&mut self, c: f64) {
        let side = if c >= 0.0 {
            &mut self.pos
        } else {
            &mut self.neg
        };
        *side = Some(side.map_or((c, c), |(lo, hi)| (lo.min(c), hi.max(c))));
    }

    fn candidate_angles(&self) -> [Option<f64>; 4] {
        let folded = |c: f64| {
            let angle = libm::acos(c);
            if angle > core::f64::consts::FRAC_PI_2 {
                core::f64::consts::PI - angle
            } else {
                angle
            }
        };
        [
            self.pos.map(|(lo, _)| folded(lo)),
            self.pos.map(|(_, hi)| folded(hi)),
            self.neg.map(|(lo, _)| folded(lo)),
            self.neg.map(|(_, hi)| folded(hi)),
        ]
    }
}

/// PCL `GRSDEstimation::getSimpleType` with its default thresholds (f32 radii promoted to
/// f64 for the comparisons, the difference taken in f32).
fn simple_type(r_min: f32, r_max: f32) -> u8 {
    if f64::from(r_min) > 0.100 {
        1
    } else if f64::from(r_max) > 0.175 {
        2
    } else if f64::from(r_min) < 0.015 {
        0
    } else if f64::from(r_max - r_min) < 0.050 {
        3
    } else {
        4
    }
}

/// GRSD as a representation (paper §3.1): normals estimated with `normals` in the caller's
/// [`SurfaceScratch`] (whose grid buffers [`describe`] then reuses), the nearest-first RSD
/// reference ([`NeighbourOrder::NearestFirst`]), and [`normalize_l1`] so that views of any
/// size compare under k-NN.
#[derive(Debug)]
pub struct Grsd<'s> {
    normals: NormalParams,
    params: GrsdParams,
    scratch: SurfaceScratch<'s>,
}

impl<'s> Grsd<'s> {
    /// GRSD of voxel/RSD radius `params.radius_m` over normals of radius `normals.radius_m`,
    /// for views of up to [`SurfaceScratch::capacity`] points. Fails on a radius that is not
    /// finite and positive.
    pub fn new(
        normals: NormalParams,
        params: GrsdParams,
        scratch: SurfaceScratch<'s>,
    ) -> Result<Self, Error> {
        radius_sq_f32(normals.radius_m)?;
        radius_sq_f32(params.radius_m)?;
        Ok(Grsd {
            normals,
            params,
            scratch,
        })
    }

    /// The normal estimation settings.
    pub fn normals(&self) -> &NormalParams {
        &self.normals
    }

    /// The GRSD settings.
    pub fn params(&self) -> &GrsdParams {
        &self.params
    }
}

impl Representation<[Point]> for Grsd<'_> {
    type Error = Error;
    fn name(&self) -> &str {
        "grsd"
    }
    fn dim(&self) -> usize {
        LEN
    }
    fn describe(&mut self, view: &[Point], out: &mut [f32]) -> Result<(), Error> {
        let out = fixed_out::<LEN>(out)?;
        let cloud = Cloud::new(view)?;
        let s = self.scratch.normals_of(&cloud, &self.normals)?;
        describe(&cloud, s.normals, &self.params, s.slots, s.cells, out)?;
        normalize_l1(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Point;

    fn run(pts: &[Point], nrm: &[Normal], r: f64) -> Result<[f32; LEN], Error> {
        let cloud = Cloud::new(pts)?;
        let mut slots = [Slot::default(); 400];
        let mut cells = [Cell::default(); 400];
        let mut out = [0.0; LEN];
        describe(
            &cloud,
            nrm,
            &GrsdParams { radius_m: r },
            &mut slots,
            &mut cells,
            &mut out,
        )?;
        Ok(out)
    }

    fn run_stock(pts: &[Point], nrm: &[Normal], r: f64, stack: usize) -> Result<[f32; LEN], Error> {
        use crate::geometry::flann_kdtree::{Node, node_scratch_len};
        let cloud = Cloud::new(pts)?;
        let mut index = [0u32; 400];
        let mut nodes = [Node::default(); node_scratch_len(400)];
        let tree = KdTree::build(&cloud, &mut index[..pts.len()], &mut nodes)?;
        let mut frames = [Frame::default(); 16];
        let mut slots = [Slot::default(); 400];
        let mut cells = [Cell::default(); 400];
        let mut out = [0.0; LEN];
        describe_pcl_stock(
            &tree,
            nrm,
            &GrsdParams { radius_m: r },
            &mut slots,
            &mut cells,
            &mut frames[..stack],
            &mut out,
        )?;
        Ok(out)
    }

    /// One voxel of 5 points in z = 1 around the centroid (0.026, 0.025): point 0 is 14 mm
    /// away with its normal tilted 1 rad from −z, point 1 is 1 mm away, points 2–4 are
    /// 10–11 mm away; all but point 0 have normal −z.
    fn tilted_first() -> ([Point; 5], [Normal; 5]) {
        let pts = [
            Point::xyz(0.040, 0.025, 1.0),
            Point::xyz(0.025, 0.025, 1.0),
            Point::xyz(0.015, 0.025, 1.0),
            Point::xyz(0.025, 0.015, 1.0),
            Point::xyz(0.025, 0.035, 1.0),
        ];
        let down = Normal {
            n: [0.0, 0.0, -1.0],
            curvature: 0.0,
        };
        let tilted = Normal {
            n: [libm::sinf(1.0), 0.0, -libm::cosf(1.0)],
            curvature: 0.0,
        };
        (pts, [tilted, down, down, down, down])
    }

    #[test]
    fn nearest_first_and_stock_order_pick_different_references() {
        let (pts, nrm) = tilted_first();
        // Nearest-first: reference point 1 (−z). Distance bin 1 holds angles 0 (points 2–4)
        // and 1 rad (point 0): the min fit has Σp² = 0 → 0.2·1.1 = 0.22, the max fit
        // 0.015/1·0.9 = 0.0135, so r_max = 0.22 > 0.175: cylinder (class 2).
        let mut expected = [0.0; LEN];
        expected[14] = 26.0; // (cylinder, empty)
        assert_eq!(run(&pts, &nrm, 0.05).unwrap(), expected);
        // Stock: 5 points are one FLANN leaf, searched in cloud order, so point 0 (tilted)
        // is the reference and every other angle is 1 rad: min fit 0.015·1.1 = 0.0165, max
        // fit 0.01·0.9 = 0.009, r_min = 0.009 < 0.015: noise (class 0).
        let mut expected = [0.0; LEN];
        expected[5] = 26.0; // (noise, empty)
        assert_eq!(run_stock(&pts, &nrm, 0.05, 0).unwrap(), expected);
    }

    #[test]
    fn stock_order_skips_invalid_normals_for_the_reference() {
        // With point 0's normal invalid, the first valid point in FLANN order is point 1 —
        // also the nearest — so both orders agree.
        let (pts, mut nrm) = tilted_first();
        nrm[0] = Normal::INVALID;
        assert_eq!(
            run_stock(&pts, &nrm, 0.05, 0).unwrap(),
            run(&pts, &nrm, 0.05).unwrap()
        );
    }

    #[test]
    fn stock_order_on_a_flat_sheet_and_its_stack_check() {
        // Equal normals make the reference irrelevant: the same 84 plane→plane and 332
        // plane→empty transitions as nearest-first. 400 points need a tree of depth ≥ 1.
        let (pts, nrm) = sheet();
        let out = run_stock(&pts, &nrm, 0.05, 16).unwrap();
        assert_eq!((out[6], out[10]), (168.0, 332.0));
        assert!(matches!(
            run_stock(&pts, &nrm, 0.05, 0),
            Err(Error::BufferTooSmall { got: 0, .. })
        ));
        assert_eq!(
            run_stock(&pts, &nrm[..399], 0.05, 16).err(),
            Some(Error::DimensionMismatch {
                expected: 400,
                got: 399
            })
        );
    }

    /// 20 × 20 points, 1 cm apart, in z = 1 with normals along −z.
    fn sheet() -> ([Point; 400], [Normal; 400]) {
        let pts: [Point; 400] = core::array::from_fn(|i| {
            Point::xyz(
                0.005 + (i % 20) as f32 * 0.01,
                0.005 + (i / 20) as f32 * 0.01,
                1.0,
            )
        });
        let nrm = [Normal {
            n: [0.0, 0.0, -1.0],
            curvature: 0.0,
        }; 400];
        (pts, nrm)
    }

    #[test]
    fn one_point_is_one_noise_cell_surrounded_by_empty_cells() {
        let out = run(
            &[Point::xyz(0.0, 0.0, 1.0)],
            &[Normal {
                n: [0.0, 0.0, -1.0],
                curvature: 0.0,
            }],
            0.05,
        )
        .unwrap();
        let mut expected = [0.0; LEN];
        expected[5] = 26.0; // (noise, empty)
        assert_eq!(out, expected);
    }

    #[test]
    fn a_flat_sheet_is_plane_cells() {
        // Every RSD angle is 0, so both fits hit the plane radius and every cell is class 1
        // (plane).
        let (pts, nrm) = sheet();
        let out = run(&pts, &nrm, 0.05).unwrap();
        // 4 × 4 cells in one layer: 12 + 12 horizontal/vertical and 18 diagonal neighbour
        // pairs, 84 ordered plane→plane transitions (bin (1,1) doubles them); the other
        // 16·26 − 84 = 332 go to empty cells (bin (1,5)).
        let mut expected = [0.0; LEN];
        expected[6] = 168.0;
        expected[10] = 332.0;
        assert_eq!(out, expected);
    }

    #[test]
    fn simple_type_thresholds_in_order() {
        assert_eq!(simple_type(0.11, 0.2), 1);
        assert_eq!(simple_type(0.05, 0.18), 2);
        assert_eq!(simple_type(0.01, 0.1), 0);
        assert_eq!(simple_type(0.05, 0.09), 3);
        assert_eq!(simple_type(0.05, 0.11), 4);
    }

    #[test]
    fn errors_on_bad_input() {
        let pts = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(1.0, 0.0, 0.0)];
        let nrm = [Normal::INVALID; 2];
        assert_eq!(
            run(&pts, &nrm[..1], 0.05).err(),
            Some(Error::DimensionMismatch {
                expected: 2,
                got: 1
            })
        );
        assert!(run(&pts, &nrm, 0.0).is_err());
        // 1 km across with 1 µm voxels: more voxels than PCL's i32 limit.
        let far = [
            Point::xyz(0.0, 0.0, 0.0),
            Point::xyz(1000.0, 1000.0, 1000.0),
        ];
        assert!(matches!(
            run(&far, &nrm, 1e-3),
            Err(Error::InvalidParameter(_))
        ));
    }
}

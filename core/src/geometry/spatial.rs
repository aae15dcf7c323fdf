//! A heap-free uniform grid over a point cloud for radius queries (`../shared/spec/descriptors.md`
//! §4.1 step 2 and §5).
//!
//! Points are bucketed into cubic cells of side `cell_m` with PCL `VoxelGrid`'s indexing:
//! per axis the cell is ⌊coord · (1/cell)⌋, the reciprocal computed in f32 and applied by a
//! multiplication; cells are numbered `i + dx·(j + dy·k)` relative to the smallest occupied
//! cell, exactly as PCL numbers voxels. The caller provides two scratch slices: one
//! [`Slot`] per point (the points sorted by cell, then by original index) and one [`Cell`]
//! per occupied cell (its point range, bounding box and moments), both
//! [`scratch_len`]`(n)` long. A radius query visits only the cells that
//! meet the query ball's bounding box, one binary search per row of cells along x.
//!
//! Squared distances are computed as FLANN's `L2_Simple<float>` does, (q−p)ₓ² + (q−p)ᵧ² +
//! (q−p)₂² in f32 from left to right, and a point is inside when that value is strictly
//! less than the squared radius, so neighbour sets equal PCL's kd-tree radius search.

use crate::{Error, Point};
use core::ops::ControlFlow;

/// One point in grid order: its cell key, position and index in the original cloud.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    key: u64,
    pos: [f32; 3],
    index: u32,
}

impl Default for Slot {
    fn default() -> Self {
        Slot::EMPTY
    }
}

impl Slot {
    /// An unused slot (the default), usable in a `static` scratch's initialiser.
    pub const EMPTY: Slot = Slot {
        key: 0,
        pos: [0.0; 3],
        index: 0,
    };

    /// Index of this point in the cloud the grid was built from.
    pub fn index(&self) -> u32 {
        self.index
    }

    /// Position, metres.
    pub fn pos(&self) -> [f32; 3] {
        self.pos
    }
}

/// One occupied cell: the range of its points in the slot order, their bounding box and
/// their first and second moments about the cell's first point (f64).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    key: u64,
    start: u32,
    len: u32,
    lo: [f32; 3],
    hi: [f32; 3],
    origin: [f32; 3],
    sum: [f64; 3],
    sq: [f64; 6],
    label: u8,
}

impl Default for Cell {
    fn default() -> Self {
        Cell::EMPTY
    }
}

impl Cell {
    /// An unused cell (the default), usable in a `static` scratch's initialiser.
    pub const EMPTY: Cell = Cell {
        key: 0,
        start: 0,
        len: 0,
        lo: [0.0; 3],
        hi: [0.0; 3],
        origin: [0.0; 3],
        sum: [0.0; 3],
        sq: [0.0; 6],
        label: 0,
    };

    /// Number of points in the cell (at least 1).
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Always false: only occupied cells are stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The reference point the moments are taken about (the cell's first point).
    pub fn origin(&self) -> [f32; 3] {
        self.origin
    }

    /// Σ (p − origin) over the cell's points.
    pub fn sum(&self) -> [f64; 3] {
        self.sum
    }

    /// Σ (p − origin)(p − origin)ᵀ as xx, xy, xz, yy, yz, zz.
    pub fn second_moments(&self) -> [f64; 6] {
        self.sq
    }

    /// A caller-defined label (0 until set with [`Grid::set_label`]).
    pub fn label(&self) -> u8 {
        self.label
    }
}

/// Length of each of the two scratch slices (slots and cells) that a grid over
/// `n_points` points needs: one slot per point, and in the worst case (every point in its
/// own cell) one cell per point.
pub const fn scratch_len(n_points: usize) -> usize {
    n_points
}

/// Cell coordinates beyond this magnitude are refused: the cell size is too small for the
/// coordinates (PCL stores voxel coordinates in `int`).
const MAX_CELL_COORD: f32 = 1.0e9;

/// The grid: read access to the sorted points and the occupied cells.
#[derive(Debug)]
pub struct Grid<'s> {
    slots: &'s [Slot],
    cells: &'s mut [Cell],
    inv: f32,
    min: [i64; 3],
    max: [i64; 3],
    dims: [u64; 3],
}

/// What a radius query hands its visitor.
#[derive(Debug, Clone, Copy)]
pub enum Hit<'g> {
    /// One point strictly inside the radius.
    Point {
        /// Index in the original cloud.
        index: u32,
        /// Position, metres.
        pos: [f32; 3],
        /// Squared distance to the query in f32 (FLANN's rounding), m².
        sq_dist: f32,
    },
    /// A whole cell whose every point is inside the radius (only with `whole_cells`).
    Cell(&'g Cell),
}

impl<'s> Grid<'s> {
    /// Buckets `points` into cells of side `cell_m` metres, using `slots` (at least
    /// `points.len()`) and `cells` (at least the number of occupied cells; [`scratch_len`] is
    /// always enough). Fails on an empty input, a non-finite or non-positive cell size, a
    /// cell size so small that cell coordinates or keys overflow, more than `u32::MAX`
    /// points, or too small buffers.
    pub fn build(
        points: &[Point],
        cell_m: f32,
        slots: &'s mut [Slot],
        cells: &'s mut [Cell],
    ) -> Result<Self, Error> {
        if points.is_empty() {
            return Err(Error::EmptyCloud);
        }
        if !(cell_m.is_finite() && cell_m > 0.0) {
            return Err(Error::InvalidParameter(
                "cell size must be finite and positive",
            ));
        }
        if u32::try_from(points.len()).is_err() {
            return Err(Error::CapacityExceeded {
                capacity: u32::MAX as usize,
            });
        }
        if slots.len() < points.len() {
            return Err(Error::BufferTooSmall {
                needed: points.len(),
                got: slots.len(),
            });
        }
        let inv = 1.0f32 / cell_m;
        // ⌊x·inv⌋ is monotone in x, so the extreme cells are those of the extreme coordinates.
        let mut lo_p = [f32::INFINITY; 3];
        let mut hi_p = [f32::NEG_INFINITY; 3];
        for p in points {
            for (a, v) in p.position().into_iter().enumerate() {
                lo_p[a] = lo_p[a].min(v);
                hi_p[a] = hi_p[a].max(v);
            }
        }
        let min = cell_coords(inv, lo_p)?;
        let max = cell_coords(inv, hi_p)?;
        let mut dims = [0u64; 3];
        for a in 0..3 {
            dims[a] = u64::try_from(max[a] - min[a] + 1)
                .map_err(|_| Error::InvalidParameter("cell size too small for the cloud"))?;
        }
        dims[0]
            .checked_mul(dims[1])
            .and_then(|v| v.checked_mul(dims[2]))
            .ok_or(Error::InvalidParameter(
                "cell size too small for the cloud extent",
            ))?;
        let grid_keys = GridKeys { min, dims };
        let slots = &mut slots[..points.len()];
        for ((slot, p), index) in slots.iter_mut().zip(points).zip(0u32..) {
            let c = cell_coords(inv, p.position())?;
            let key = grid_keys
                .key(c)
                .ok_or(Error::InvalidParameter("cell outside the grid"))?;
            *slot = Slot {
                key,
                pos: p.position(),
                index,
            };
        }
        slots.sort_unstable_by_key(|s| (s.key, s.index));
        let n_cells = count_runs(slots);
        if cells.len() < n_cells {
            return Err(Error::BufferTooSmall {
                needed: n_cells,
                got: cells.len(),
            });
        }
        let cells = &mut cells[..n_cells];
        fill_cells(slots, cells);
        Ok(Grid {
            slots,
            cells,
            inv,
            min,
            max,
            dims,
        })
    }

    /// Number of cells in the grid's bounding box, occupied or not (PCL's voxel count).
    pub fn voxel_count(&self) -> u64 {
        self.dims[0]
            .saturating_mul(self.dims[1])
            .saturating_mul(self.dims[2])
    }

    /// The points in grid order.
    pub fn slots(&self) -> &[Slot] {
        self.slots
    }

    /// The occupied cells in key order.
    pub fn cells(&self) -> &[Cell] {
        self.cells
    }

    /// The points of one cell, in original-index order.
    pub fn points_of(&self, cell: &Cell) -> &[Slot] {
        let start = cell.start as usize;
        self.slots
            .get(start..start + cell.len as usize)
            .unwrap_or(&[])
    }

    /// Sets the label of cell number `cell` (index into [`Grid::cells`]); out-of-range
    /// indices are ignored and reported as `false`.
    pub fn set_label(&mut self, cell: usize, label: u8) -> bool {
        match self.cells.get_mut(cell) {
            Some(c) => {
                c.label = label;
                true
            }
            None => false,
        }
    }

    /// Absolute cell coordinates ⌊p · (1/cell)⌋ of a position (PCL voxel indexing), or
    /// `None` if they overflow.
    pub fn cell_of(&self, p: [f32; 3]) -> Option<[i64; 3]> {
        cell_coords(self.inv, p).ok()
    }

    /// Index into [`Grid::cells`] of the occupied cell at absolute coordinates `c`, or
    /// `None` if it is empty or outside the grid's bounds.
    pub fn find_cell(&self, c: [i64; 3]) -> Option<usize> {
        let key = self.keys().key(c)?;
        let at = self.cells.partition_point(|cell| cell.key < key);
        match self.cells.get(at) {
            Some(cell) if cell.key == key => Some(at),
            _ => None,
        }
    }

    /// Calls `visit` for every point whose f32 squared distance to `q` is strictly below
    /// `radius_sq`. With `whole_cells`, a cell whose bounding box lies safely inside the
    /// ball is reported once as [`Hit::Cell`] instead of point by point. Many queries near
    /// each other are cheaper through one [`Grid::queries`] run (the same hits).
    pub fn for_each_within(
        &self,
        q: [f32; 3],
        radius_sq: f32,
        whole_cells: bool,
        visit: impl FnMut(Hit<'_>),
    ) {
        let mut rows = [None; REMEMBERED_ROWS];
        self.visit_cells_near(q, radius_sq, whole_cells, &mut rows, visit);
    }

    /// [`Grid::for_each_within`] cell by cell, with the row searches of `rows`.
    fn visit_cells_near(
        &self,
        q: [f32; 3],
        radius_sq: f32,
        whole_cells: bool,
        rows: &mut RowStarts,
        mut visit: impl FnMut(Hit<'_>),
    ) {
        self.for_each_cell_near(q, radius_sq, rows, |_, cell, _, far| {
            if whole_cells && far < f64::from(radius_sq) * 0.9999 {
                visit(Hit::Cell(cell));
                return;
            }
            for s in self.points_of(cell) {
                let sq_dist = sq_dist_f32(q, s.pos);
                if sq_dist < radius_sq {
                    visit(Hit::Point {
                        index: s.index,
                        pos: s.pos,
                        sq_dist,
                    });
                }
            }
        });
    }

    /// A run of radius queries on this grid that shares their row searches (see
    /// [`Queries`]).
    pub fn queries(&self) -> Queries<'_, 's> {
        Queries {
            grid: self,
            rows: [None; REMEMBERED_ROWS],
            gathered: Gathered::EMPTY,
        }
    }

    /// The point nearest to `q` among those strictly within `radius_sq` that `accept`s,
    /// as (f32 squared distance, index); exact ties go to the lower index (the order of
    /// PCL's distance-sorted search). Scans the query's own cell first and then skips
    /// every cell that cannot hold anything nearer.
    pub fn nearest_within(
        &self,
        q: [f32; 3],
        radius_sq: f32,
        accept: impl Fn(u32) -> bool,
    ) -> Option<(f32, u32)> {
        let mut best: Option<(f32, u32)> = None;
        let scan = |cell: &Cell, best: &mut Option<(f32, u32)>| {
            for s in self.points_of(cell) {
                let d = sq_dist_f32(q, s.pos);
                if d < radius_sq && best.is_none_or(|b| (d, s.index) < b) && accept(s.index) {
                    *best = Some((d, s.index));
                }
            }
        };
        let own = self.cell_of(q).and_then(|c| self.find_cell(c));
        if let Some(cell) = own.and_then(|i| self.cells.get(i)) {
            scan(cell, &mut best);
        }
        let mut rows = [None; REMEMBERED_ROWS];
        self.for_each_cell_near(q, radius_sq, &mut rows, |at, cell, near, _| {
            let beaten = best.is_some_and(|(d, _)| near > f64::from(d) * 1.0001);
            if Some(at) != own && !beaten {
                scan(cell, &mut best);
            }
        });
        best
    }

    /// Calls `visit(index, cell, near, far)` for every occupied cell whose bounding box
    /// comes within (a hair over) `radius_sq` of `q`; near and far are the smallest and
    /// largest f64 squared distances from `q` to the box. Each row starts at
    /// [`Grid::row_start`] with `rows`.
    fn for_each_cell_near(
        &self,
        q: [f32; 3],
        radius_sq: f32,
        rows: &mut RowStarts,
        mut visit: impl FnMut(usize, &Cell, f64, f64),
    ) {
        if !q.iter().all(|v| v.is_finite()) {
            return;
        }
        self.for_each_cell_in_reach([q, q], radius_sq, rows, |at, cell| {
            let (near, far) = box_sq_dists(q, cell.lo, cell.hi);
            if near <= f64::from(radius_sq) * 1.0001 {
                visit(at, cell, near, far);
            }
            ControlFlow::Continue(())
        });
    }

    /// Calls `visit(index, cell)`, in key order row by row, for every occupied cell of the
    /// rows (y, z) and x range that the box `[lo, hi]` widened by the radius (and slightly
    /// more, so that f32 rounding can never hide a neighbour) covers, until `visit` breaks.
    /// Each row starts at [`Grid::row_start`] with `rows`. Returns whether every such cell
    /// was visited: false after a break, and when the widened box's cell coordinates
    /// overflow (nothing visited). Nothing is visited, and true returned, for a non-finite or
    /// non-positive radius or a box that does not meet the grid.
    fn for_each_cell_in_reach(
        &self,
        [lo_p, hi_p]: [[f32; 3]; 2],
        radius_sq: f32,
        rows: &mut RowStarts,
        mut visit: impl FnMut(usize, &Cell) -> ControlFlow<()>,
    ) -> bool {
        if !radius_sq.is_finite() || radius_sq <= 0.0 {
            return true;
        }
        let reach = libm::sqrtf(radius_sq) * 1.0001 + f32::MIN_POSITIVE;
        let mut lo = [0i64; 3];
        let mut hi = [0i64; 3];
        for a in 0..3 {
            let (Ok(l), Ok(h)) = (
                axis_coord(self.inv, lo_p[a] - reach),
                axis_coord(self.inv, hi_p[a] + reach),
            ) else {
                return false;
            };
            lo[a] = l.max(self.min[a]);
            hi[a] = h.min(self.max[a]);
            if lo[a] > hi[a] {
                return true;
            }
        }
        let keys = self.keys();
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                let (Some(key_lo), Some(key_hi)) =
                    (keys.key([lo[0], j, k]), keys.key([hi[0], j, k]))
                else {
                    continue;
                };
                let first = self.row_start(rows, [j, k], key_lo);
                let row = self.cells.get(first..).unwrap_or(&[]);
                for (at, cell) in (first..).zip(row.iter().take_while(|c| c.key <= key_hi)) {
                    if visit(at, cell).is_break() {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// The index of the first cell whose key is at least `key_lo`, the start of row (y, z)
    /// `[j, k]` of a query: searched outwards from the start kept in the entry of `rows`
    /// that row maps to (for neighbouring queries a few cells away, and those in cache),
    /// else by a binary search over all cells; kept there.
    fn row_start(&self, rows: &mut RowStarts, [j, k]: [i64; 2], key_lo: u64) -> usize {
        let slot = (j.rem_euclid(3) + 3 * k.rem_euclid(3)) as usize;
        let Some(entry) = rows.get_mut(slot) else {
            return self.cells.partition_point(|c| c.key < key_lo);
        };
        // The kept start splits the cells at its key: all before it are below, all from it
        // on at or above; so the new start is after it or before it.
        let first = match *entry {
            Some((key, first)) if key <= key_lo => first_at_least(self.cells, first, key_lo),
            Some((_, first)) => last_run_at_least(self.cells, first, key_lo),
            None => self.cells.partition_point(|c| c.key < key_lo),
        };
        *entry = Some((key_lo, first));
        first
    }

    fn keys(&self) -> GridKeys {
        GridKeys {
            min: self.min,
            dims: self.dims,
        }
    }
}

/// How many rows of cells a [`Queries`] run remembers the start of: the 3 × 3 rows of a
/// query whose radius is the cell size (normal estimation's grid), each row (y, z) in
/// entry (y mod 3) + 3 (z mod 3), so the queries of neighbouring cells find their rows.
const REMEMBERED_ROWS: usize = 9;

/// For each remembered row of cells: the lowest key a query looked for in it and the
/// index of the first cell at or after that key in the cell order.
type RowStarts = [Option<(u64, usize)>; REMEMBERED_ROWS];

/// The index of the first of `cells` (in key order) whose key is at least `key`, when
/// none before `from` is: an exponential search from `from`, its cost growing with the
/// distance.
fn first_at_least(cells: &[Cell], from: usize, key: u64) -> usize {
    let mut lo = from;
    let mut step = 1usize;
    loop {
        let probe = lo.saturating_add(step - 1);
        match cells.get(probe) {
            Some(c) if c.key < key => {
                lo = probe + 1;
                step = step.saturating_mul(2);
            }
            _ => {
                let hi = probe.min(cells.len());
                let window = cells.get(lo..hi).unwrap_or(&[]);
                return lo + window.partition_point(|c| c.key < key);
            }
        }
    }
}

/// [`first_at_least`] when every cell from `to` on has a key at least `key`: an
/// exponential search down from `to`.
fn last_run_at_least(cells: &[Cell], to: usize, key: u64) -> usize {
    let mut hi = to.min(cells.len());
    let mut step = 1usize;
    while hi > 0 {
        let probe = hi.saturating_sub(step);
        match cells.get(probe) {
            Some(c) if c.key >= key => {
                hi = probe;
                step = step.saturating_mul(2);
            }
            _ => {
                let window = cells.get(probe + 1..hi).unwrap_or(&[]);
                return probe + 1 + window.partition_point(|c| c.key < key);
            }
        }
    }
    0
}

/// Radius queries on one grid that share their work. Every query gives the same hits in
/// the same order as [`Grid::for_each_within`]; queries from the grid's own points in
/// grid order ([`Grid::slots`]), as normal estimation makes them, are the cheap case:
///
/// - The points of the cells that can meet the ball of any point of the query's cell are
///   gathered once per cell into f32 lanes; each query then tests them all
///   in one branch-free pass (the same f32 arithmetic as the point-by-point test) and
///   visits the hits cell by cell in key order, the order of the row-by-row search.
/// - Otherwise (a cell whose neighbourhood does not fit, a query outside its cell's points'
///   box) the rows of cells are searched from where the previous query's same row started
///   when that is at most a few keys before, else by a binary search.
///
/// The per-query box tests and binary searches over the cells had been most of normal
/// estimation's time at VFH's radius (2–4 points per cell, 27 cells per query).
#[derive(Debug)]
pub struct Queries<'g, 's> {
    grid: &'g Grid<'s>,
    rows: RowStarts,
    gathered: Gathered,
}

impl Queries<'_, '_> {
    /// [`Grid::for_each_within`], sharing the gathered points and row searches with this
    /// run's other queries.
    pub fn for_each_within(
        &mut self,
        q: [f32; 3],
        radius_sq: f32,
        whole_cells: bool,
        visit: impl FnMut(Hit<'_>),
    ) {
        if self.gather_around(q, radius_sq) {
            self.gathered
                .visit(self.grid, q, radius_sq, whole_cells, visit);
        } else {
            self.grid
                .visit_cells_near(q, radius_sq, whole_cells, &mut self.rows, visit);
        }
    }

    /// Whether the gathered points serve a query from `q`, gathering those around `q`'s
    /// cell first when they are another cell's (the next cell is tried before a search).
    fn gather_around(&mut self, q: [f32; 3], radius_sq: f32) -> bool {
        let grid = self.grid;
        let in_box = |at: usize| {
            grid.cells
                .get(at)
                .is_some_and(|c| (0..3).all(|a| c.lo[a] <= q[a] && q[a] <= c.hi[a]))
        };
        let bits = radius_sq.to_bits();
        if let Some((at, r)) = self.gathered.around
            && r == bits
            && in_box(at)
        {
            return self.gathered.fits;
        }
        let next = self.gathered.around.map(|(at, _)| at + 1);
        let own = match next {
            Some(at) if in_box(at) => Some(at),
            _ => grid
                .cell_of(q)
                .and_then(|c| grid.find_cell(c))
                .filter(|&at| in_box(at)),
        };
        match own {
            Some(at) => {
                self.gathered.gather(grid, at, radius_sq, &mut self.rows);
                self.gathered.fits
            }
            None => false,
        }
    }
}

/// How many points [`Gathered`] holds: the neighbourhood of a cell at VFH's radius has
/// about 130 (27 cells of 2–4 points, 5–6 in dense views).
const GATHERED_POINTS: usize = 256;

/// How many cells [`Gathered`] holds (27 when the radius is the cell size).
const GATHERED_CELLS: usize = 32;

/// The points of every cell that can meet the ball of radius² `around.1` around any point
/// in the box of cell `around.0`'s points, in key order, as f32 lanes.
#[derive(Debug)]
struct Gathered {
    /// The cell (index into the grid's cells) and the radius² (bits) gathered for.
    around: Option<(usize, u32)>,
    /// False when the neighbourhood has more cells or points than fit.
    fits: bool,
    /// The gathered cells in key order.
    cells: heapless::Vec<GatheredCell, GATHERED_CELLS>,
    len: usize,
    x: [f32; GATHERED_POINTS],
    y: [f32; GATHERED_POINTS],
    z: [f32; GATHERED_POINTS],
}

/// One cell of a [`Gathered`] neighbourhood: its index in the grid's cells, where its
/// points begin in the lanes, and whether a query in the box may find it whole.
#[derive(Debug, Clone, Copy)]
struct GatheredCell {
    index: u32,
    start: u16,
    maybe_whole: bool,
}

impl Gathered {
    const EMPTY: Gathered = Gathered {
        around: None,
        fits: false,
        cells: heapless::Vec::new(),
        len: 0,
        x: [0.0; GATHERED_POINTS],
        y: [0.0; GATHERED_POINTS],
        z: [0.0; GATHERED_POINTS],
    };

    /// Gathers the cells near cell `at` of `grid` for radius² `radius_sq`: those that
    /// [`Grid::for_each_cell_in_reach`] visits for the cell's box, which cover the rows
    /// [`Grid::for_each_cell_near`] searches for any point of the box (⌊·⌋ and the f32
    /// subtraction are monotone, so the box's ends bound every query's rows), and whose box
    /// comes within the same hair over the radius of the cell's box (a
    /// lower bound of its distance to every query in the box).
    #[inline(never)]
    fn gather(&mut self, grid: &Grid<'_>, at: usize, radius_sq: f32, rows: &mut RowStarts) {
        self.around = Some((at, radius_sq.to_bits()));
        self.fits = false;
        self.cells.clear();
        self.len = 0;
        let Some(own) = grid.cells.get(at) else {
            return;
        };
        if !radius_sq.is_finite() || radius_sq <= 0.0 {
            return;
        }
        let near_enough = f64::from(radius_sq) * 1.0001;
        let maybe_whole = f64::from(radius_sq) * 0.9999 * (1.0 + 1e-6);
        self.fits =
            grid.for_each_cell_in_reach([own.lo, own.hi], radius_sq, rows, |index, cell| {
                let (near, least_far) = box_box_sq_dists(own, cell);
                if near > near_enough {
                    return ControlFlow::Continue(());
                }
                let start = self.len;
                let points = grid.points_of(cell);
                let (Ok(index), Ok(start16)) = (u32::try_from(index), u16::try_from(start)) else {
                    return ControlFlow::Break(());
                };
                let gathered = GatheredCell {
                    index,
                    start: start16,
                    maybe_whole: least_far < maybe_whole,
                };
                if start + points.len() > GATHERED_POINTS || self.cells.push(gathered).is_err() {
                    return ControlFlow::Break(());
                }
                for (offset, s) in points.iter().enumerate() {
                    self.x[start + offset] = s.pos[0];
                    self.y[start + offset] = s.pos[1];
                    self.z[start + offset] = s.pos[2];
                }
                self.len = start + points.len();
                ControlFlow::Continue(())
            });
    }

    /// The hits of a query from `q` (in the box gathered around): every gathered point
    /// tested at once, then the cells in key order, whole ones as [`Hit::Cell`].
    fn visit(
        &self,
        grid: &Grid<'_>,
        q: [f32; 3],
        radius_sq: f32,
        whole_cells: bool,
        mut visit: impl FnMut(Hit<'_>),
    ) {
        // One f32 lane per gathered point: a loop the compiler vectorises.
        let mut inside = [false; GATHERED_POINTS];
        let n = self.len.min(GATHERED_POINTS);
        let lanes = self.x[..n].iter().zip(&self.y[..n]).zip(&self.z[..n]);
        for (flag, ((&x, &y), &z)) in inside[..n].iter_mut().zip(lanes) {
            *flag = sq_dist_f32(q, [x, y, z]) < radius_sq;
        }
        let is_inside = |k: usize| inside.get(k).copied().unwrap_or(false);
        for gathered in &self.cells {
            let Some(cell) = grid.cells.get(gathered.index as usize) else {
                continue;
            };
            if whole_cells && gathered.maybe_whole {
                let (_, far) = box_sq_dists(q, cell.lo, cell.hi);
                if far < f64::from(radius_sq) * 0.9999 {
                    visit(Hit::Cell(cell));
                    continue;
                }
            }
            for (k, s) in (usize::from(gathered.start)..).zip(grid.points_of(cell)) {
                if is_inside(k) {
                    visit(Hit::Point {
                        index: s.index,
                        pos: s.pos,
                        sq_dist: sq_dist_f32(q, s.pos),
                    });
                }
            }
        }
    }
}

/// FLANN `L2_Simple<float>` squared distance: differences query − point, squares summed
/// x, y, z in f32.
pub fn sq_dist_f32(q: [f32; 3], p: [f32; 3]) -> f32 {
    let dx = q[0] - p[0];
    let dy = q[1] - p[1];
    let dz = q[2] - p[2];
    dx * dx + dy * dy + dz * dz
}

/// Linear cell numbering relative to the grid's minimum cell, PCL's `divb_mul` order.
#[derive(Debug, Clone, Copy)]
struct GridKeys {
    min: [i64; 3],
    dims: [u64; 3],
}

impl GridKeys {
    fn key(&self, c: [i64; 3]) -> Option<u64> {
        let rel = |a: usize| -> Option<u64> {
            let r = u64::try_from(c[a].checked_sub(self.min[a])?).ok()?;
            (r < self.dims[a]).then_some(r)
        };
        let (i, j, k) = (rel(0)?, rel(1)?, rel(2)?);
        i.checked_add(self.dims[0].checked_mul(j.checked_add(self.dims[1].checked_mul(k)?)?)?)
    }
}

/// ⌊v · inv⌋ as an integer (truncation corrected downwards for negative fractions, which
/// equals `floorf` for every finite f32 within the coordinate limit).
fn axis_coord(inv: f32, v: f32) -> Result<i64, Error> {
    let c = v * inv;
    if c.is_finite() && c.abs() <= MAX_CELL_COORD {
        let t = c as i64;
        Ok(if (t as f32) > c { t - 1 } else { t })
    } else {
        Err(Error::InvalidParameter(
            "cell size too small for the coordinates",
        ))
    }
}

fn cell_coords(inv: f32, p: [f32; 3]) -> Result<[i64; 3], Error> {
    Ok([
        axis_coord(inv, p[0])?,
        axis_coord(inv, p[1])?,
        axis_coord(inv, p[2])?,
    ])
}

fn count_runs(slots: &[Slot]) -> usize {
    let mut runs = 0;
    let mut last = None;
    for s in slots {
        if last != Some(s.key) {
            runs += 1;
            last = Some(s.key);
        }
    }
    runs
}

fn fill_cells(slots: &[Slot], cells: &mut [Cell]) {
    let mut cell_iter = cells.iter_mut();
    let mut current: Option<&mut Cell> = None;
    for (s, at) in slots.iter().zip(0u32..) {
        let same = current.as_ref().is_some_and(|c| c.key == s.key);
        if !same {
            current = cell_iter.next();
            if let Some(c) = current.as_deref_mut() {
                *c = Cell {
                    key: s.key,
                    start: at,
                    len: 0,
                    lo: s.pos,
                    hi: s.pos,
                    origin: s.pos,
                    ..Cell::default()
                };
            }
        }
        if let Some(c) = current.as_deref_mut() {
            c.len += 1;
            let d: [f64; 3] =
                core::array::from_fn(|a| f64::from(s.pos[a]) - f64::from(c.origin[a]));
            for (a, &da) in d.iter().enumerate() {
                c.lo[a] = c.lo[a].min(s.pos[a]);
                c.hi[a] = c.hi[a].max(s.pos[a]);
                c.sum[a] += da;
            }
            for (acc, v) in c.sq.iter_mut().zip(upper_outer(d)) {
                *acc += v;
            }
        }
    }
}

/// Smallest and largest squared distance (f64) from `q` to the box [lo, hi].
fn box_sq_dists(q: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> (f64, f64) {
    let mut near = 0.0;
    let mut far = 0.0;
    for a in 0..3 {
        let (q, lo, hi) = (f64::from(q[a]), f64::from(lo[a]), f64::from(hi[a]));
        let n = if q < lo {
            lo - q
        } else if q > hi {
            q - hi
        } else {
            0.0
        };
        let f = (q - lo).abs().max((hi - q).abs());
        near += n * n;
        far += f * f;
    }
    (near, far)
}

/// Between the boxes of two cells' points: the smallest squared distance (f64) from a
/// point of `a`'s box to `b`'s box, and the smallest, over the points of `a`'s box, of the
/// largest squared distance to `b`'s box (per axis at the point nearest `b`'s middle).
fn box_box_sq_dists(a: &Cell, b: &Cell) -> (f64, f64) {
    let mut near = 0.0;
    let mut least_far = 0.0;
    for axis in 0..3 {
        let (a_lo, a_hi) = (f64::from(a.lo[axis]), f64::from(a.hi[axis]));
        let (b_lo, b_hi) = (f64::from(b.lo[axis]), f64::from(b.hi[axis]));
        let gap = (b_lo - a_hi).max(a_lo - b_hi).max(0.0);
        near += gap * gap;
        // max then min, not `clamp`, which panics on an empty range.
        let m = (0.5 * (b_lo + b_hi)).max(a_lo).min(a_hi);
        let f = (m - b_lo).abs().max((b_hi - m).abs());
        least_far += f * f;
    }
    (near, least_far)
}

/// The six distinct products of d·dᵀ (xx, xy, xz, yy, yz, zz), the order the moment sums
/// of the grid cells and of normal estimation keep.
pub(crate) fn upper_outer(d: [f64; 3]) -> [f64; 6] {
    [
        d[0] * d[0],
        d[0] * d[1],
        d[0] * d[2],
        d[1] * d[1],
        d[1] * d[2],
        d[2] * d[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_points(n: usize, seed: u64, extent: f32) -> [Point; 300] {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * extent
        };
        let mut pts = [Point::default(); 300];
        for p in pts.iter_mut().take(n) {
            *p = Point::xyz(next() - 0.5 * extent, next(), next() + 0.7);
        }
        pts
    }

    #[test]
    fn radius_query_equals_brute_force() {
        let pts = lcg_points(300, 7, 0.2);
        let mut slots = [Slot::default(); 300];
        let mut cells = [Cell::default(); 300];
        let grid = Grid::build(&pts, 0.03, &mut slots, &mut cells).unwrap();
        for (qi, q) in pts.iter().enumerate().step_by(7) {
            for whole in [false, true] {
                let mut found = [false; 300];
                let mut count = 0usize;
                grid.for_each_within(q.position(), 0.03 * 0.03, whole, |hit| match hit {
                    Hit::Point { index, sq_dist, .. } => {
                        assert!(sq_dist < 0.0009);
                        found[index as usize] = true;
                        count += 1;
                    }
                    Hit::Cell(c) => {
                        for s in grid.points_of(c) {
                            found[s.index as usize] = true;
                            count += 1;
                        }
                    }
                });
                let expected: usize = pts
                    .iter()
                    .enumerate()
                    .filter(|(i, p)| {
                        let inside = sq_dist_f32(q.position(), p.position()) < 0.0009;
                        assert_eq!(inside, found[*i], "query {qi} point {i}");
                        inside
                    })
                    .count();
                assert_eq!(count, expected);
            }
        }
    }

    /// Every hit of a query, in order, as (index or cell start, squared distance bits).
    fn hits_of(run: impl FnOnce(&mut dyn FnMut(Hit<'_>))) -> heapless::Vec<(u32, u32), 300> {
        let mut hits = heapless::Vec::new();
        run(&mut |hit| {
            let entry = match hit {
                Hit::Point { index, sq_dist, .. } => (index, sq_dist.to_bits()),
                Hit::Cell(c) => (u32::MAX - c.start, 0),
            };
            hits.push(entry).expect("at most 300 hits");
        });
        hits
    }

    /// Queries of one run against fresh ones, hit for hit, for `queries` at each radius.
    fn check_run(grid: &Grid<'_>, queries: &[[f32; 3]], radii: &[f32]) -> [usize; 2] {
        let mut kinds = [0usize; 2];
        for &radius in radii {
            let mut run = grid.queries();
            for &q in queries {
                for whole in [true, false] {
                    let shared = hits_of(|v| run.for_each_within(q, radius * radius, whole, v));
                    let fresh = hits_of(|v| grid.for_each_within(q, radius * radius, whole, v));
                    assert_eq!(shared, fresh, "query {q:?} radius {radius} whole {whole}");
                    for &(entry, _) in &shared {
                        kinds[usize::from(entry > 300)] += 1;
                    }
                }
            }
        }
        kinds
    }

    #[test]
    fn a_run_of_queries_gives_each_query_the_hits_of_a_fresh_one() {
        let pts = lcg_points(300, 11, 0.15);
        let mut slots = [Slot::default(); 300];
        let mut cells = [Cell::default(); 300];
        let grid = Grid::build(&pts, 0.03, &mut slots, &mut cells).unwrap();
        // Grid order (gathered once per cell), cloud order (gathered again and again), and
        // points off the grid's (outside their cell's box: the row-by-row search), with
        // the radius at, above and below the cell size.
        let grid_order: heapless::Vec<[f32; 3], 300> =
            grid.slots().iter().map(|s| s.pos()).collect();
        let cloud_order: heapless::Vec<[f32; 3], 300> = pts.iter().map(|p| p.position()).collect();
        let off_grid: heapless::Vec<[f32; 3], 300> = cloud_order
            .iter()
            .map(|q| [q[0] + 0.004, q[1] - 0.011, q[2]])
            .collect();
        for queries in [&grid_order, &cloud_order, &off_grid] {
            let [points, whole] = check_run(&grid, queries, &[0.03, 0.05, 0.012]);
            assert!(points > 1000, "{points} point hits");
            assert!(whole > 0, "{whole} whole cells");
        }
        // A cell of more points than are gathered (identical points: one whole cell).
        let mut dense = [Point::xyz(0.01, 0.02, 0.7); 300];
        dense[..40].copy_from_slice(&pts[..40]);
        let grid = Grid::build(&dense, 0.03, &mut slots, &mut cells).unwrap();
        let queries: heapless::Vec<[f32; 3], 300> = grid.slots().iter().map(|s| s.pos()).collect();
        let [points, whole] = check_run(&grid, &queries, &[0.03, 0.05]);
        assert!(
            points > 0 && whole > 0,
            "{points} point hits, {whole} whole cells"
        );
    }

    #[test]
    fn row_starts_searched_outwards_equal_a_binary_search() {
        let pts = lcg_points(300, 5, 0.3);
        let mut slots = [Slot::default(); 300];
        let mut cells = [Cell::default(); 300];
        let grid = Grid::build(&pts, 0.02, &mut slots, &mut cells).unwrap();
        let cells = grid.cells();
        assert!(cells.len() > 100, "{} cells", cells.len());
        let last = cells.last().map_or(0, |c| c.key);
        for key in (0..=last + 2).step_by(7) {
            let expected = cells.partition_point(|c| c.key < key);
            for from in 0..=cells.len() {
                if from <= expected {
                    assert_eq!(
                        first_at_least(cells, from, key),
                        expected,
                        "{key} from {from}"
                    );
                } else {
                    assert_eq!(
                        last_run_at_least(cells, from, key),
                        expected,
                        "{key} to {from}"
                    );
                }
            }
        }
    }

    #[test]
    fn nearest_within_equals_brute_force_with_index_ties() {
        let mut pts = lcg_points(300, 11, 0.2);
        pts[40] = pts[7]; // an exact tie: the lower index must win
        let mut slots = [Slot::default(); 300];
        let mut cells = [Cell::default(); 300];
        let grid = Grid::build(&pts, 0.05, &mut slots, &mut cells).unwrap();
        for (qi, q) in pts.iter().enumerate().step_by(3) {
            let q = [q.x + 0.003, q.y - 0.002, q.z];
            let skip_odd = |i: u32| i.is_multiple_of(2) || qi.is_multiple_of(2);
            let expected = pts
                .iter()
                .zip(0u32..)
                .map(|(p, i)| (sq_dist_f32(q, p.position()), i))
                .filter(|&(d, i)| d < 0.0025 && skip_odd(i))
                .min_by(|a, b| a.partial_cmp(b).unwrap());
            assert_eq!(
                grid.nearest_within(q, 0.0025, skip_odd),
                expected,
                "query {qi}"
            );
        }
        let q = pts[40].position();
        assert_eq!(grid.nearest_within(q, 0.0025, |_| true), Some((0.0, 7)));
        assert_eq!(grid.nearest_within([9.0, 9.0, 9.0], 0.0025, |_| true), None);
    }

    #[test]
    fn cells_follow_pcl_voxel_indexing() {
        let pts = [
            Point::xyz(0.0, 0.0, 0.0),
            Point::xyz(0.049, 0.0, 0.0),
            Point::xyz(0.051, 0.0, 0.0),
            Point::xyz(-0.001, 0.1, 0.0),
        ];
        let mut slots = [Slot::default(); 4];
        let mut cells = [Cell::default(); 4];
        let grid = Grid::build(&pts, 0.05, &mut slots, &mut cells).unwrap();
        assert_eq!(grid.cells().len(), 3);
        assert_eq!(grid.cell_of([-0.001, 0.1, 0.0]), Some([-1, 2, 0]));
        let first = grid.find_cell([0, 0, 0]).unwrap();
        let idx: [u32; 2] = core::array::from_fn(|i| grid.points_of(&grid.cells()[first])[i].index);
        assert_eq!(idx, [0, 1]);
        assert_eq!(grid.cells()[first].len(), 2);
        assert!(grid.find_cell([0, 1, 0]).is_none());
        assert!(grid.find_cell([5, 0, 0]).is_none());
        // Moments about the first point: x offsets 0 and 0.049.
        let m = grid.cells()[first].second_moments();
        assert!((m[0] - 0.049f64 * 0.049).abs() < 1e-9);
    }

    #[test]
    fn axis_coord_is_floor() {
        for v in [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999_8,
            -2.999_999_8,
            1.0e8,
            -1.0e8 - 4.0,
        ] {
            assert_eq!(axis_coord(1.0, v), Ok(libm::floorf(v) as i64), "{v}");
        }
        assert!(axis_coord(1.0, f32::NAN).is_err());
        assert!(axis_coord(1.0, 2.0e9).is_err());
    }

    #[test]
    fn bad_parameters_and_buffers_are_errors() {
        let pts = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(1.0e30, 0.0, 0.0)];
        let mut slots = [Slot::default(); 2];
        let mut cells = [Cell::default(); 2];
        assert!(Grid::build(&pts, 0.01, &mut slots, &mut cells).is_err());
        assert!(Grid::build(&pts[..1], 0.0, &mut slots, &mut cells).is_err());
        assert!(Grid::build(&pts[..1], f32::NAN, &mut slots, &mut cells).is_err());
        assert_eq!(
            Grid::build(&[], 0.1, &mut slots, &mut cells).err(),
            Some(Error::EmptyCloud)
        );
        let mut one = [Slot::default(); 1];
        let two = [Point::xyz(0.0, 0.0, 0.0), Point::xyz(1.0, 0.0, 0.0)];
        assert_eq!(
            Grid::build(&two, 0.1, &mut one, &mut cells).err(),
            Some(Error::BufferTooSmall { needed: 2, got: 1 })
        );
        let mut no_cells = [Cell::default(); 1];
        assert_eq!(
            Grid::build(&two, 0.1, &mut slots, &mut no_cells).err(),
            Some(Error::BufferTooSmall { needed: 2, got: 1 })
        );
    }
}

//! Fixed-size, mergeable summaries of a map that grow with neither the grid nor the
//! number of shards: fixed-bin histograms of the per-pose measures and a raster of at
//! most `max_cells` x `max_cells` cells for the heatmaps (the worst value of the poses
//! that fall in each cell), per-axis marginals and the small multiples of an N-D grid.
//! Merging two summaries of disjoint poses gives the summary of their union, exactly and
//! in any order: counts are integers, minima and maxima are order independent, and the
//! sums behind the histogram means are [`ExactSum`]s (fixed point, no rounding), so a map
//! merged from parts in any order has the statistics of a single run to the last bit.

pub use super::exact_sum::ExactSum;
pub use super::histogram::Histogram;
use super::histogram::{RunCounts, RunHist};
use super::{grid::PoseCursor, Grid, PoseGrid, PoseResult};

/// A raster of at most `max_cells` x `max_cells` cells over the grid: grid point
/// (ix, iy) falls in cell (ix * cx / nx, iy * cy / ny); each cell keeps the smallest value
/// of its reachable poses, NaN when it has none.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    /// Cells along x.
    pub cx: usize,
    /// Cells along y.
    pub cy: usize,
    nx: usize,
    ny: usize,
    /// Row-major values, row 0 at the smallest y.
    pub values: Vec<f32>,
}

impl Raster {
    /// An empty raster over `grid` with at most `max_cells` cells per axis.
    pub fn new(grid: &Grid, max_cells: usize) -> Self {
        let cx = grid.x.n.min(max_cells.max(1));
        let cy = grid.y.n.min(max_cells.max(1));
        Raster {
            cx,
            cy,
            nx: grid.x.n,
            ny: grid.y.n,
            values: vec![f32::NAN; cx * cy],
        }
    }

    /// Keeps `v` in the cell of grid point (ix, iy) when it is below what is there.
    pub fn add(&mut self, ix: usize, iy: usize, v: f64) {
        self.add_cell(self.cell(ix, iy), v);
    }

    /// The index in [`Raster::values`] of the cell of grid point (ix, iy) (no division
    /// along an axis with one cell per grid point).
    #[inline]
    fn cell(&self, ix: usize, iy: usize) -> usize {
        let row = if self.cy == self.ny {
            iy
        } else {
            iy * self.cy / self.ny
        };
        let col = if self.cx == self.nx {
            ix
        } else {
            ix * self.cx / self.nx
        };
        row * self.cx + col
    }

    /// Whether `o` has the cells of this raster (then [`Raster::cell`] is the same).
    fn same_cells(&self, o: &Raster) -> bool {
        (self.cx, self.cy, self.nx, self.ny) == (o.cx, o.cy, o.nx, o.ny)
    }

    /// [`Raster::add`] into the cell of index `i`.
    #[inline]
    fn add_cell(&mut self, i: usize, v: f64) {
        if let Some(c) = self.values.get_mut(i) {
            let v = v as f32;
            if c.is_nan() || v < *c || (v == *c && v.is_sign_negative()) {
                *c = v;
            }
        }
    }

    /// The cell-wise minimum of two rasters of the same grid.
    pub fn merge(&mut self, o: &Raster) {
        for (a, b) in self.values.iter_mut().zip(&o.values) {
            if a.is_nan() || *b < *a || (*b == *a && b.is_sign_negative()) {
                *a = *b;
            }
        }
    }

    /// Value of cell (i, j) (NaN: no reachable pose in it).
    pub fn get(&self, i: usize, j: usize) -> f32 {
        self.values
            .get(j * self.cx + i)
            .copied()
            .unwrap_or(f32::NAN)
    }
}

/// Most panels of the small multiples ([`Panels`]): beyond that many points of the panel
/// axis, that many evenly spaced points.
pub const MAX_PANELS: usize = 12;
/// Most cells per axis of a panel of the small multiples (memory: 12 x 100 x 100 x 24
/// bytes at most).
pub const PANEL_CELLS: usize = 100;

/// The small multiples of an N-D map: for up to [`MAX_PANELS`] points of its panel axis
/// (the slowest varying axis other than x and y), an x-y raster of at most
/// [`PANEL_CELLS`] x [`PANEL_CELLS`] cells counting, over every other axis, the poses,
/// the reachable ones and those fault tolerant to any single failure that fall in each
/// cell. Integer counts: parts merge exactly, in any order.
#[derive(Clone, Debug, PartialEq)]
pub struct Panels {
    /// The panel axis: its index in [`PoseGrid::axes`].
    pub axis: usize,
    /// The indices along the panel axis drawn, increasing: every point when the axis has
    /// at most [`MAX_PANELS`], else [`MAX_PANELS`] evenly spaced from first to last.
    pub points: Vec<usize>,
    /// Cells along x.
    pub cx: usize,
    /// Cells along y.
    pub cy: usize,
    nx: usize,
    ny: usize,
    /// Per panel, row-major cells (row 0 at the smallest y): `[poses, reachable, single
    /// fault tolerant]`.
    pub counts: Vec<[u64; 3]>,
}

impl Panels {
    /// The small multiples of `grid`, when it varies x, y and at least one more axis;
    /// `None` otherwise.
    pub fn new(grid: &PoseGrid) -> Option<Self> {
        let axes = grid.axes();
        let nx = grid.axis_of(0).map_or(1, |a| a.n);
        let ny = grid.axis_of(1).map_or(1, |a| a.n);
        if nx < 2 || ny < 2 {
            return None;
        }
        let axis = axes.iter().rposition(|a| a.coord > 1 && a.axis.n > 1)?;
        let n = axes[axis].axis.n;
        let points: Vec<usize> = if n <= MAX_PANELS {
            (0..n).collect()
        } else {
            // round(k (n - 1) / (P - 1)): distinct and increasing since n > P
            (0..MAX_PANELS)
                .map(|k| (k * (n - 1) + (MAX_PANELS - 1) / 2) / (MAX_PANELS - 1))
                .collect()
        };
        let (cx, cy) = (nx.min(PANEL_CELLS), ny.min(PANEL_CELLS));
        Some(Panels {
            axis,
            counts: vec![[0; 3]; points.len() * cx * cy],
            points,
            cx,
            cy,
            nx,
            ny,
        })
    }

    /// Counts the result `r` of the pose at grid point (ix, iy) and index `i` of the panel
    /// axis (nothing when `i` is not a drawn point).
    fn add(&mut self, ix: usize, iy: usize, i: usize, r: &PoseResult) {
        let Ok(k) = self.points.binary_search(&i) else {
            return;
        };
        let cell = (iy * self.cy / self.ny) * self.cx + ix * self.cx / self.nx;
        if let Some(c) = self.counts.get_mut(k * self.cx * self.cy + cell) {
            tally(c, r);
        }
    }

    /// `[poses, reachable, single fault tolerant]` of cell (i, j) of panel `k`.
    pub fn get(&self, k: usize, i: usize, j: usize) -> [u64; 3] {
        self.counts
            .get((k * self.cy + j) * self.cx + i)
            .copied()
            .unwrap_or([0; 3])
    }

    fn encode(&self, w: &mut Vec<u64>) {
        w.extend([self.axis, self.points.len()].map(|v| v as u64));
        w.extend(self.points.iter().map(|&v| v as u64));
        w.extend([self.cx, self.cy, self.nx, self.ny].map(|v| v as u64));
        for c in &self.counts {
            w.extend_from_slice(c);
        }
    }

    fn decode(w: &mut Words<'_>) -> Option<Self> {
        let axis = w.len(64)?;
        let np = w.len(MAX_PANELS)?;
        let points = (0..np)
            .map(|_| w.len(usize::MAX))
            .collect::<Option<Vec<_>>>()?;
        let (cx, cy) = (w.len(PANEL_CELLS)?, w.len(PANEL_CELLS)?);
        let (nx, ny) = (w.len(usize::MAX)?, w.len(usize::MAX)?);
        if nx == 0 || ny == 0 {
            return None;
        }
        let counts = (0..np * cx * cy)
            .map(|_| Some([w.next()?, w.next()?, w.next()?]))
            .collect::<Option<Vec<_>>>()?;
        Some(Panels {
            axis,
            points,
            cx,
            cy,
            nx,
            ny,
            counts,
        })
    }
}

/// Counts pose result `r` into `[poses, reachable, reachable and single fault tolerant]`
/// (the marginals and the small multiples).
fn tally(c: &mut [u64; 3], r: &PoseResult) {
    c[0] += 1;
    c[1] += r.reachable as u64;
    c[2] += (r.reachable && r.all_single_full) as u64;
}

/// Most axes of a grid whose indices [`MapStats::add_run`] steps itself (past that, by
/// the cursor per pose).
const RUN_AXES: usize = 8;

/// Everything a map keeps besides its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct MapStats {
    /// Poses seen.
    pub poses: u64,
    /// Reachable poses.
    pub reachable: u64,
    /// Reachable poses where every single-joint failure is fully recovered.
    pub single_fault_tolerant: u64,
    /// `worst_sigma_min` of reachable poses (log10 bins, 1e-6 .. 1e2).
    pub sigma_min: Histogram,
    /// `min_relative_manipulability` of reachable poses (linear bins, 0 .. 1).
    pub relative_manipulability: Histogram,
    /// `n_full` of reachable poses (one bin per count, 0 ..= sets per pose).
    pub n_full: Histogram,
    /// With limits: reachable poses where every single failure is fully recovered within
    /// the joint velocity limits.
    pub single_fault_tolerant_limited: u64,
    /// With limits: `n_full_limited` of reachable poses (one bin per count).
    pub n_full_limited: Histogram,
    /// With limits: `min_scale` of reachable poses that have one (linear bins, 0 .. 1).
    pub min_scale: Histogram,
    /// Raster of `worst_sigma_min`.
    pub sigma_raster: Raster,
    /// Raster of `n_full`.
    pub n_full_raster: Raster,
    /// Per-axis marginals of an N-D grid ([`MapStats::with_axes`]; empty otherwise): per
    /// axis (first fastest) and per point of it, `[poses, reachable, single fault
    /// tolerant]` over the poses with that value.
    pub marginals: Vec<Vec<[u64; 3]>>,
    /// The small multiples of an N-D grid ([`MapStats::keep_panels`]; `None` otherwise).
    pub panels: Option<Panels>,
}

impl MapStats {
    /// Empty statistics of a grid with `sets` failure sets per pose.
    pub fn new(grid: &Grid, sets: usize, max_cells: usize) -> Self {
        MapStats {
            poses: 0,
            reachable: 0,
            single_fault_tolerant: 0,
            sigma_min: Histogram::new(-6.0, 2.0, 80, true),
            relative_manipulability: Histogram::new(0.0, 1.0, 50, false),
            n_full: Histogram::new(-0.5, sets as f64 + 0.5, sets + 1, false),
            single_fault_tolerant_limited: 0,
            n_full_limited: Histogram::new(-0.5, sets as f64 + 0.5, sets + 1, false),
            min_scale: Histogram::new(0.0, 1.0 + 1e-12, 50, false),
            sigma_raster: Raster::new(grid, max_cells),
            n_full_raster: Raster::new(grid, max_cells),
            marginals: Vec::new(),
            panels: None,
        }
    }

    /// Empty statistics that also keep the per-axis marginals of `grid` (the heatmap
    /// rasters over its x-y plane `plane`).
    pub fn with_axes(grid: &PoseGrid, plane: &Grid, sets: usize, max_cells: usize) -> Self {
        MapStats {
            marginals: grid.axes().iter().map(|a| vec![[0; 3]; a.axis.n]).collect(),
            ..MapStats::new(plane, sets, max_cells)
        }
    }

    /// Also keeps the small multiples of `grid` ([`Panels::new`]; none when it does not
    /// vary x, y and a third axis). `grid` must be the grid the poses are added with.
    pub fn keep_panels(&mut self, grid: &PoseGrid) {
        self.panels = Panels::new(grid);
    }

    /// Adds result `r` of pose index `p` of `grid` to the marginals (nothing when they
    /// are not kept).
    pub fn add_marginals(&mut self, grid: &PoseGrid, p: usize, r: &PoseResult) {
        let mut q = p;
        for (a, m) in grid.axes().iter().zip(self.marginals.iter_mut()) {
            let i = q % a.axis.n;
            q /= a.axis.n;
            if let Some(c) = m.get_mut(i) {
                tally(c, r);
            }
        }
    }

    /// Adds result `r` of pose index `p` of `grid`: to the statistics at its x-y grid
    /// point ([`PoseGrid::plane_indices`]) and to the marginals.
    pub fn add_pose(&mut self, grid: &PoseGrid, p: usize, r: &PoseResult) {
        let (ix, iy) = grid.plane_indices(p);
        self.add(ix, iy, r);
        self.add_marginals(grid, p, r);
        if let Some(pn) = self.panels.as_mut() {
            let i = grid.index(p, pn.axis);
            pn.add(ix, iy, i, r);
        }
    }

    /// [`MapStats::add_pose`] of the pose the cursor `at` is at (its indices, no
    /// division per pose; the same statistics to the last bit).
    pub fn add_pose_at(&mut self, at: &PoseCursor, r: &PoseResult) {
        let (ix, iy) = at.plane_indices();
        self.add(ix, iy, r);
        for (k, m) in self.marginals.iter_mut().enumerate() {
            if let Some(c) = m.get_mut(at.index(k)) {
                tally(c, r);
            }
        }
        if let Some(pn) = self.panels.as_mut() {
            pn.add(ix, iy, at.index(pn.axis), r);
        }
    }

    /// [`MapStats::add_pose_at`] of the results `rs` of the consecutive poses of `grid`
    /// from the cursor `at` (of `grid`) on, which it moves past them: the same statistics
    /// to the last bit, with the counts, minima and maxima of the run folded in registers
    /// and the `n_full` histograms counted as integers (`RunCounts`, `RunExtremes`),
    /// the grid indices stepped here (no coordinate values) and the cursor made once at
    /// the end. The results are read in passes (the grid's: counters, marginals, small
    /// multiples, rasters and limits; then one per histogram of the reachable poses,
    /// `RunHist`), each with few values live: every statistic is added to in the order
    /// of the poses as before, so each is the same.
    pub fn add_run<'a, I>(&mut self, grid: &PoseGrid, at: &mut PoseCursor, rs: I)
    where
        I: IntoIterator<Item = &'a PoseResult>,
        I::IntoIter: Clone,
    {
        let rs = rs.into_iter();
        let axes = grid.axes();
        if axes.len() > RUN_AXES {
            for r in rs {
                self.add_pose_at(at, r);
                at.advance();
            }
            return;
        }
        // per axis its index and length; slot RUN_AXES stays 0 (a plane axis not in the
        // grid: index 0, as `PoseCursor::plane_indices`)
        let (mut idx, mut len) = ([0usize; RUN_AXES + 1], [1usize; RUN_AXES + 1]);
        for (k, a) in axes.iter().enumerate() {
            idx[k] = at.index(k);
            len[k] = a.axis.n;
        }
        let na = axes.len();
        let kx = axes.iter().rposition(|a| a.coord == 0).unwrap_or(RUN_AXES);
        let ky = axes.iter().rposition(|a| a.coord == 1).unwrap_or(RUN_AXES);
        let mut p = at.pose();
        let int_full = self.n_full.integer_bins();
        let int_lim = self.n_full_limited.integer_bins();
        let same_cells = self.n_full_raster.same_cells(&self.sigma_raster);
        let mut lim = RunCounts::new();
        let (mut poses, mut reachable, mut sft, mut sft_lim) = (0u64, 0u64, 0u64, 0u64);
        // the marginals: axis 0's per pose, those of every slower axis k summed in
        // `acc[k]` while its index stays and added at its cell when it moves on (and at
        // the end), its sum then carried to `acc[k + 1]`: the same counts
        let (mut m0, m_rest) = match self.marginals.split_first_mut() {
            Some((m0, rest)) => (Some(m0), rest),
            None => (None, &mut [][..]),
        };
        let mut acc = [[0u64; 3]; RUN_AXES];
        // adds `acc[k]` to axis k's marginal at `idx[k]` and carries it to `acc[k + 1]`
        let flush =
            |k: usize, idx: usize, acc: &mut [[u64; 3]; RUN_AXES], m: &mut [Vec<[u64; 3]>]| {
                let a = std::mem::take(&mut acc[k]);
                if let Some(c) = m.get_mut(k - 1).and_then(|m| m.get_mut(idx)) {
                    for (c, a) in c.iter_mut().zip(a) {
                        *c += a;
                    }
                }
                if let Some(next) = acc.get_mut(k + 1) {
                    for (n, a) in next.iter_mut().zip(a) {
                        *n += a;
                    }
                }
            };
        let (sigma_raster, n_full_raster) = (&mut self.sigma_raster, &mut self.n_full_raster);
        // axis 1's sum `acc[1]` is the counters' growth since its index last moved
        let mut mark = [0u64; 3];
        // the raster cells without a division or a test per pose where there is one cell
        // per grid point and both rasters have the same cells (as `Raster::cell`)
        let direct =
            same_cells && sigma_raster.cx == sigma_raster.nx && sigma_raster.cy == sigma_raster.ny;
        // the grid's pass: counters, marginals, small multiples, rasters, limits
        for r in rs.clone() {
            let (ix, iy) = (idx[kx], idx[ky]);
            let t = [
                1,
                r.reachable as u64,
                (r.reachable && r.all_single_full) as u64,
            ];
            poses += 1;
            reachable += t[1];
            sft += t[2];
            if let Some(m0) = m0.as_deref_mut() {
                if let Some(c) = m0.get_mut(idx[0]) {
                    for (c, t) in c.iter_mut().zip(t) {
                        *c += t;
                    }
                }
            }
            if let Some(pn) = self.panels.as_mut() {
                pn.add(ix, iy, idx.get(pn.axis).copied().unwrap_or(0), r);
            }
            // the next pose: the first axis fastest
            p = p.wrapping_add(1);
            if na > 0 {
                idx[0] += 1;
                if idx[0] >= len[0] {
                    idx[0] = 0;
                    let now = [poses, reachable, sft];
                    for ((a, n), m) in acc[1].iter_mut().zip(now).zip(&mut mark) {
                        *a = n - *m;
                        *m = n;
                    }
                    for k in 1..na {
                        flush(k, idx[k], &mut acc, m_rest);
                        idx[k] += 1;
                        if idx[k] < len[k] {
                            break;
                        }
                        idx[k] = 0;
                    }
                }
            }
            if !r.reachable {
                continue;
            }
            if !int_full {
                self.n_full.add(r.n_full as f64);
            }
            if let Some(n) = r.n_full_limited {
                if int_lim {
                    lim.add(n, &mut self.n_full_limited);
                } else {
                    self.n_full_limited.add(n as f64);
                }
            }
            if let Some(x) = r.min_scale {
                self.min_scale.add(x);
            }
            sft_lim += (r.all_single_full_limited == Some(true)) as u64;
            let (i, j) = if direct {
                let i = iy * sigma_raster.cx + ix;
                (i, i)
            } else {
                let i = sigma_raster.cell(ix, iy);
                let j = if same_cells {
                    i
                } else {
                    n_full_raster.cell(ix, iy)
                };
                (i, j)
            };
            sigma_raster.add_cell(i, r.worst_sigma_min);
            n_full_raster.add_cell(j, r.n_full as f64);
        }
        let now = [poses, reachable, sft];
        for ((a, n), m) in acc[1].iter_mut().zip(now).zip(&mark) {
            *a = n - *m;
        }
        for (k, &i) in idx.iter().enumerate().take(na).skip(1) {
            flush(k, i, &mut acc, m_rest);
        }
        if poses > 0 {
            *at = grid.cursor(p);
        }
        self.poses += poses;
        self.reachable += reachable;
        self.single_fault_tolerant += sft;
        self.single_fault_tolerant_limited += sft_lim;
        lim.finish(&mut self.n_full_limited);
        if reachable == 0 {
            return;
        }
        // a pass per histogram of every reachable pose: few values live, in registers
        RunHist::new(&mut self.sigma_min).add_reachable(rs.clone(), |r| r.worst_sigma_min);
        RunHist::new(&mut self.relative_manipulability)
            .add_reachable(rs.clone(), |r| r.min_relative_manipulability);
        if int_full {
            let mut full = RunCounts::new();
            for r in rs.filter(|r| r.reachable) {
                full.add(r.n_full, &mut self.n_full);
            }
            full.finish(&mut self.n_full);
        }
    }

    /// Adds the result of grid point (ix, iy).
    pub fn add(&mut self, ix: usize, iy: usize, r: &PoseResult) {
        self.poses += 1;
        if !r.reachable {
            return;
        }
        self.reachable += 1;
        self.single_fault_tolerant += r.all_single_full as u64;
        self.sigma_min.add(r.worst_sigma_min);
        self.relative_manipulability
            .add(r.min_relative_manipulability);
        self.n_full.add(r.n_full as f64);
        if let Some(n) = r.n_full_limited {
            self.n_full_limited.add(n as f64);
        }
        if let Some(x) = r.min_scale {
            self.min_scale.add(x);
        }
        self.single_fault_tolerant_limited += (r.all_single_full_limited == Some(true)) as u64;
        // the two rasters have the same cells (both from `MapStats::new`): one index
        let i = self.sigma_raster.cell(ix, iy);
        let j = if self.n_full_raster.same_cells(&self.sigma_raster) {
            i
        } else {
            self.n_full_raster.cell(ix, iy)
        };
        self.sigma_raster.add_cell(i, r.worst_sigma_min);
        self.n_full_raster.add_cell(j, r.n_full as f64);
    }

    /// Adds the statistics of disjoint poses of the same grid.
    pub fn merge(&mut self, o: &MapStats) {
        self.poses += o.poses;
        self.reachable += o.reachable;
        self.single_fault_tolerant += o.single_fault_tolerant;
        self.sigma_min.merge(&o.sigma_min);
        self.relative_manipulability
            .merge(&o.relative_manipulability);
        self.n_full.merge(&o.n_full);
        self.single_fault_tolerant_limited += o.single_fault_tolerant_limited;
        self.n_full_limited.merge(&o.n_full_limited);
        self.min_scale.merge(&o.min_scale);
        self.sigma_raster.merge(&o.sigma_raster);
        self.n_full_raster.merge(&o.n_full_raster);
        for (m, om) in self.marginals.iter_mut().zip(&o.marginals) {
            for (c, oc) in m.iter_mut().zip(om) {
                for k in 0..3 {
                    c[k] += oc[k];
                }
            }
        }
        if let (Some(a), Some(b)) = (self.panels.as_mut(), o.panels.as_ref()) {
            if a.points == b.points && a.counts.len() == b.counts.len() {
                for (c, oc) in a.counts.iter_mut().zip(&b.counts) {
                    for k in 0..3 {
                        c[k] += oc[k];
                    }
                }
            }
        }
    }

    /// Fraction of the reachable poses that are fault tolerant to any single failure
    /// (`None` when no pose is reachable).
    pub fn fault_tolerant_fraction(&self) -> Option<f64> {
        (self.reachable > 0).then(|| self.single_fault_tolerant as f64 / self.reachable as f64)
    }
}

/// The first word of [`MapStats::encode`]: the layout of the words (2: exact sums and
/// small multiples), so that statistics written by another version are refused.
const STATS_VERSION: u64 = 2;

/// Little word stream of [`MapStats::encode`] / [`MapStats::decode`].
pub(super) struct Words<'a>(pub(super) &'a [u64]);

impl Words<'_> {
    pub(super) fn next(&mut self) -> Option<u64> {
        let (&w, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(w)
    }
    pub(super) fn f(&mut self) -> Option<f64> {
        self.next().map(f64::from_bits)
    }
    pub(super) fn len(&mut self, most: usize) -> Option<usize> {
        usize::try_from(self.next()?).ok().filter(|&n| n <= most)
    }
}

impl Raster {
    fn encode(&self, w: &mut Vec<u64>) {
        w.extend([self.cx, self.cy, self.nx, self.ny].map(|v| v as u64));
        w.extend(self.values.iter().map(|v| u64::from(v.to_bits())));
    }
    fn decode(w: &mut Words<'_>) -> Option<Self> {
        let (cx, cy) = (w.len(1 << 16)?, w.len(1 << 16)?);
        let (nx, ny) = (w.len(usize::MAX)?, w.len(usize::MAX)?);
        let values = (0..cx.checked_mul(cy)?)
            .map(|_| {
                w.next()
                    .and_then(|b| u32::try_from(b).ok())
                    .map(f32::from_bits)
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Raster {
            cx,
            cy,
            nx,
            ny,
            values,
        })
    }
}

impl MapStats {
    /// The statistics as words (floats by their bits), exactly: the form in which the
    /// parts of a dataset carry their statistics to the merge ([`MapStats::decode`]).
    pub fn encode(&self) -> Vec<u64> {
        let mut w = vec![
            STATS_VERSION,
            self.poses,
            self.reachable,
            self.single_fault_tolerant,
        ];
        for h in [&self.sigma_min, &self.relative_manipulability, &self.n_full] {
            h.encode(&mut w);
        }
        w.push(self.single_fault_tolerant_limited);
        self.n_full_limited.encode(&mut w);
        self.min_scale.encode(&mut w);
        self.sigma_raster.encode(&mut w);
        self.n_full_raster.encode(&mut w);
        w.push(self.marginals.len() as u64);
        for m in &self.marginals {
            w.push(m.len() as u64);
            for c in m {
                w.extend_from_slice(c);
            }
        }
        match &self.panels {
            None => w.push(0),
            Some(p) => {
                w.push(1);
                p.encode(&mut w);
            }
        }
        w
    }

    /// The statistics of [`MapStats::encode`]; `None` when `words` are not such.
    pub fn decode(words: &[u64]) -> Option<Self> {
        let mut w = Words(words);
        if w.next()? != STATS_VERSION {
            return None;
        }
        let (poses, reachable, single_fault_tolerant) = (w.next()?, w.next()?, w.next()?);
        let sigma_min = Histogram::decode(&mut w)?;
        let relative_manipulability = Histogram::decode(&mut w)?;
        let n_full = Histogram::decode(&mut w)?;
        let single_fault_tolerant_limited = w.next()?;
        let n_full_limited = Histogram::decode(&mut w)?;
        let min_scale = Histogram::decode(&mut w)?;
        let sigma_raster = Raster::decode(&mut w)?;
        let n_full_raster = Raster::decode(&mut w)?;
        let axes = w.len(64)?;
        let mut marginals = Vec::with_capacity(axes);
        for _ in 0..axes {
            let n = w.len(words.len())?;
            marginals.push(
                (0..n)
                    .map(|_| Some([w.next()?, w.next()?, w.next()?]))
                    .collect::<Option<Vec<_>>>()?,
            );
        }
        let panels = match w.next()? {
            0 => None,
            1 => Some(Panels::decode(&mut w)?),
            _ => return None,
        };
        if w.next().is_some() {
            return None;
        }
        Some(MapStats {
            poses,
            reachable,
            single_fault_tolerant,
            sigma_min,
            relative_manipulability,
            n_full,
            single_fault_tolerant_limited,
            n_full_limited,
            min_scale,
            sigma_raster,
            n_full_raster,
            marginals,
            panels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::exact_sum::tests::{adversarial, values};
    use super::*;

    #[test]
    fn statistics_merge_in_any_order_to_the_same_words() {
        let grid = Grid {
            x: super::super::Axis::new(0.0, 1.0, 4).unwrap(),
            y: super::super::Axis::new(0.0, 1.0, 3).unwrap(),
        };
        let pg = PoseGrid::from(grid);
        let xs = values(48, 7);
        let mut parts: Vec<MapStats> = (0..4).map(|_| MapStats::new(&grid, 5, 800)).collect();
        let mut single = MapStats::new(&grid, 5, 800);
        for (p, &x) in xs.iter().enumerate() {
            let r = PoseResult {
                reachable: p % 5 != 0,
                worst_sigma_min: x.abs(),
                min_relative_manipulability: (x.abs() / 1e9).min(1.0),
                n_full: (p % 6) as u32,
                all_single_full: p % 3 == 0,
                ..PoseResult::default()
            };
            parts[p % 4].add_pose(&pg, p % 12, &r);
            single.add_pose(&pg, p % 12, &r);
        }
        let want = single.encode();
        let orders = [[0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1], [1, 3, 0, 2]];
        for o in orders {
            let mut m = parts[o[0]].clone();
            for &k in &o[1..] {
                m.merge(&parts[k]);
            }
            assert_eq!(m.encode(), want);
        }
        assert_eq!(MapStats::decode(&want), Some(single));
        let mut other = want.clone();
        other[0] = 1; // another layout version
        assert_eq!(MapStats::decode(&other), None);
    }

    #[test]
    fn statistics_by_cursor_equal_those_by_pose_index() {
        let ax = |coord, n| super::super::GridAxis {
            coord,
            axis: super::super::Axis::new(-1.0, 1.0, n).unwrap(),
        };
        // x-y grids with fewer and more points than raster cells, and an N-D grid with
        // marginals and small multiples
        let grids = [
            PoseGrid::new(vec![ax(0, 7), ax(1, 5)], 3).unwrap(),
            PoseGrid::new(vec![ax(0, 13), ax(1, 9)], 3).unwrap(),
            PoseGrid::new(vec![ax(0, 5), ax(2, 3), ax(1, 4), ax(3, 2)], 6).unwrap(),
            // more values than an exact sum holds pending (2,048): carries within runs
            PoseGrid::new(vec![ax(0, 90), ax(1, 60)], 3).unwrap(),
            // an axis of one point, y fastest
            PoseGrid::new(vec![ax(1, 3), ax(2, 1), ax(0, 4)], 6).unwrap(),
        ];
        for g in &grids {
            let xs = values(g.len(), 11);
            let fresh = || {
                let mut s = MapStats::with_axes(g, &g.plane(&[]), 9, 6);
                s.keep_panels(g);
                s
            };
            let (mut by_index, mut by_cursor) = (fresh(), fresh());
            let mut at = g.cursor(0);
            for (p, &x) in xs.iter().enumerate() {
                let r = PoseResult {
                    reachable: p % 7 != 3,
                    worst_sigma_min: x.abs(),
                    min_relative_manipulability: (x.abs() / 1e9).min(1.0),
                    n_full: (p % 10) as u32,
                    all_single_full: p % 3 == 0,
                    ..PoseResult::default()
                };
                by_index.add_pose(g, p, &r);
                by_cursor.add_pose_at(&at, &r);
                at.advance();
            }
            // the words hold every count, sum and raster cell by its bits (NaN cells
            // included, which `==` on the struct would not call equal)
            assert_eq!(by_cursor.encode(), by_index.encode());
            assert_eq!(by_cursor.poses, g.len() as u64);
        }
    }

    /// Pose results of every kind from the values `xs`: unreachable ones, signed zeros,
    /// NaN and infinite measures, `n_full` in, at the end of and past the bins of `sets`.
    fn results(xs: &[f64], sets: u32, limits: bool, seed: u64) -> Vec<PoseResult> {
        let mut s = seed;
        xs.iter()
            .enumerate()
            .map(|(p, &x)| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let special = [f64::NAN, -0.0, 0.0, f64::INFINITY, -f64::INFINITY, 1e-300];
                let pick = |k: u64| match (s >> k) % 16 {
                    0 => special[((s >> (k + 4)) % 6) as usize],
                    1..=5 => x.abs(),
                    6..=10 => (x.abs() / 1e9).min(1.0),
                    _ => x,
                };
                let n_full = match s % 9 {
                    0 => sets,
                    1 => sets + 1 + (s >> 40) as u32 % 3,
                    2 => u32::MAX - (s >> 50) as u32 % 2,
                    _ => (s >> 8) as u32 % (sets + 1),
                };
                let lim = (s >> 20) as u32 % (sets + 2);
                PoseResult {
                    reachable: p % 7 != 3,
                    worst_sigma_min: pick(1),
                    min_relative_manipulability: pick(9),
                    n_full,
                    all_single_full: s & 1 << 30 != 0,
                    n_full_limited: (limits && s & 1 << 31 != 0).then_some(lim),
                    min_scale: (limits && s & 1 << 32 != 0).then_some(pick(33)),
                    all_single_full_limited: (limits && s & 1 << 34 != 0)
                        .then_some(s & 1 << 35 != 0),
                    ..PoseResult::default()
                }
            })
            .collect()
    }

    #[test]
    fn statistics_of_runs_equal_those_pose_by_pose() {
        let ax = |coord, n| super::super::GridAxis {
            coord,
            axis: super::super::Axis::new(-1.0, 1.0, n).unwrap(),
        };
        let grids = [
            PoseGrid::new(vec![ax(0, 7), ax(1, 5)], 3).unwrap(),
            PoseGrid::new(vec![ax(0, 40), ax(1, 31)], 3).unwrap(),
            PoseGrid::new(vec![ax(0, 5), ax(2, 3), ax(1, 4), ax(3, 2)], 6).unwrap(),
            // more values than an exact sum holds pending (2,048): carries within runs
            PoseGrid::new(vec![ax(0, 90), ax(1, 60)], 3).unwrap(),
            // an axis of one point, y fastest
            PoseGrid::new(vec![ax(1, 3), ax(2, 1), ax(0, 4)], 6).unwrap(),
        ];
        for (gi, g) in grids.iter().enumerate() {
            for (vi, xs) in [values(g.len(), 5 + gi as u64), adversarial(g.len(), 17)]
                .iter()
                .enumerate()
            {
                for (limits, general) in [(false, 0), (true, 0), (true, 1), (false, 2), (true, 3)] {
                    let sets = 9;
                    let rs = results(xs, sets, limits, 31 + vi as u64);
                    let fresh = || {
                        let mut s = MapStats::with_axes(g, &g.plane(&[]), sets as usize, 6);
                        s.keep_panels(g);
                        if general == 1 {
                            // bins that are not one per integer: the general path
                            s.n_full = Histogram::new(-0.25, 9.75, 10, false);
                            s.n_full_limited = Histogram::new(0.0, 10.0, 7, false);
                            // log bins whose edges are not those of the bins: log10
                            s.sigma_min.hi = 1.5;
                        }
                        if general == 2 {
                            // linear sigma_min bins, log bins by a table for the other
                            s.sigma_min = Histogram::new(0.0, 2.0, 13, false);
                            s.relative_manipulability = Histogram::new(-3.0, 0.0, 30, true);
                        }
                        if general == 3 {
                            // log bins by the edges without a table (> 252 bins), linear
                            // bins with hi < lo (negative positions) and an infinite lo
                            s.sigma_min = Histogram::new(-6.0, 2.0, 300, true);
                            s.relative_manipulability = Histogram::new(1.0, 0.0, 5, false);
                            s.min_scale = Histogram::new(f64::NEG_INFINITY, 1.0, 4, false);
                        }
                        s
                    };
                    let (mut by_pose, mut by_run) = (fresh(), fresh());
                    let mut at = g.cursor(0);
                    for r in &rs {
                        by_pose.add_pose_at(&at, r);
                        at.advance();
                    }
                    // runs of 0, 1, ... poses (empty runs included)
                    let mut at = g.cursor(0);
                    let (mut p, mut len) = (0, 0);
                    while p < rs.len() {
                        let end = (p + len).min(rs.len());
                        by_run.add_run(g, &mut at, &rs[p..end]);
                        assert_eq!(at.pose(), end);
                        p = end;
                        len = if gi == 3 && p < 3000 {
                            2500 + p
                        } else {
                            (len * 7 + 3) % 50
                        };
                    }
                    let what = format!("grid {gi}, values {vi}, limits {limits}, {general}");
                    assert_eq!(by_run.encode(), by_pose.encode(), "{what}");
                    // the sums are equal as integers, not only as their rounded value
                    for (a, b) in [
                        (&by_run.n_full, &by_pose.n_full),
                        (&by_run.n_full_limited, &by_pose.n_full_limited),
                        (&by_run.sigma_min, &by_pose.sigma_min),
                        (
                            &by_run.relative_manipulability,
                            &by_pose.relative_manipulability,
                        ),
                    ] {
                        assert_eq!(a.sum, b.sum, "{what}");
                        assert_eq!(a.n, b.n);
                    }
                    assert!(by_pose.n_full.over > 0 && by_pose.n_full.n > 0, "{what}");
                }
            }
        }
    }

    #[test]
    fn small_multiples_take_the_slowest_other_axis_at_most_twelve_points() {
        let ax = |coord, n| super::super::GridAxis {
            coord,
            axis: super::super::Axis::new(0.0, 1.0, n).unwrap(),
        };
        let g = PoseGrid::new(vec![ax(0, 3), ax(2, 4), ax(1, 2), ax(5, 30), ax(4, 1)], 6).unwrap();
        let p = Panels::new(&g).unwrap();
        assert_eq!(p.axis, 3);
        assert_eq!(p.points.len(), MAX_PANELS);
        assert_eq!((p.points[0], p.points[11]), (0, 29));
        assert!(p.points.windows(2).all(|w| w[0] < w[1]));
        let small = PoseGrid::new(vec![ax(0, 3), ax(1, 2), ax(2, 4)], 6).unwrap();
        assert_eq!(Panels::new(&small).unwrap().points, vec![0, 1, 2, 3]);
        // no third varying axis, or x or y fixed: no small multiples
        assert!(
            Panels::new(&PoseGrid::new(vec![ax(0, 3), ax(1, 2), ax(2, 1)], 6).unwrap()).is_none()
        );
        assert!(
            Panels::new(&PoseGrid::new(vec![ax(0, 3), ax(2, 2), ax(3, 2)], 6).unwrap()).is_none()
        );
        // every pose of a drawn point is counted once, in its x-y cell
        let mut s = MapStats::with_axes(&small, &small.plane(&[]), 1, 800);
        s.keep_panels(&small);
        for q in 0..small.len() {
            let r = PoseResult {
                reachable: true,
                all_single_full: q % 2 == 0,
                ..PoseResult::default()
            };
            s.add_pose(&small, q, &r);
        }
        let pn = s.panels.as_ref().unwrap();
        for k in 0..4 {
            for i in 0..3 {
                for j in 0..2 {
                    let q = i + 3 * (j + 2 * k);
                    assert_eq!(pn.get(k, i, j), [1, 1, (q % 2 == 0) as u64]);
                }
            }
        }
        assert_eq!(MapStats::decode(&s.encode()).as_ref(), Some(&s));
    }
}

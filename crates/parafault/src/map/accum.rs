//! Fixed-size, mergeable summaries of a map that grow with neither the grid nor the
//! number of shards: fixed-bin histograms of the per-pose measures and a raster of at
//! most `max_cells` x `max_cells` cells for the heatmaps (the worst value of the poses
//! that fall in each cell). Merging two summaries of disjoint poses gives the summary of
//! their union.

use serde::Serialize;

use super::{Grid, PoseGrid, PoseResult};

/// A fixed-bin histogram over `[lo, hi)`, linear or in log10, with under- and overflow
/// counts and the exact count, sum, minimum and maximum of what was added.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Histogram {
    /// Lower edge of the first bin (in log10 when `log`).
    pub lo: f64,
    /// Upper edge of the last bin (in log10 when `log`).
    pub hi: f64,
    /// Whether the bins are in log10 of the value.
    pub log: bool,
    /// Counts per bin.
    pub counts: Vec<u64>,
    /// Values below `lo` (and, for log bins, zeros).
    pub under: u64,
    /// Values at or above `hi`.
    pub over: u64,
    /// Number of values added.
    pub n: u64,
    /// Sum of the values.
    pub sum: f64,
    /// Smallest value (`+inf` when empty).
    pub min: f64,
    /// Largest value (`-inf` when empty).
    pub max: f64,
}

impl Histogram {
    /// `bins` equal bins from `lo` to `hi` (log10 of the value when `log`).
    pub fn new(lo: f64, hi: f64, bins: usize, log: bool) -> Self {
        Histogram {
            lo,
            hi,
            log,
            counts: vec![0; bins.max(1)],
            under: 0,
            over: 0,
            n: 0,
            sum: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        let t = if self.log {
            if x > 0.0 {
                x.log10()
            } else {
                f64::NEG_INFINITY
            }
        } else {
            x
        };
        if t < self.lo || t.is_nan() {
            self.under += 1;
        } else if t >= self.hi {
            self.over += 1;
        } else {
            let b = ((t - self.lo) / (self.hi - self.lo) * self.counts.len() as f64) as usize;
            let b = b.min(self.counts.len() - 1);
            self.counts[b] += 1;
        }
    }

    /// Adds the counts of another histogram with the same bins.
    pub fn merge(&mut self, o: &Histogram) {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
        self.under += o.under;
        self.over += o.over;
        self.n += o.n;
        self.sum += o.sum;
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }

    /// Mean of the values, `None` when empty.
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
}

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
        let i = (iy * self.cy / self.ny) * self.cx + ix * self.cx / self.nx;
        if let Some(c) = self.values.get_mut(i) {
            let v = v as f32;
            if c.is_nan() || v < *c {
                *c = v;
            }
        }
    }

    /// The cell-wise minimum of two rasters of the same grid.
    pub fn merge(&mut self, o: &Raster) {
        for (a, b) in self.values.iter_mut().zip(&o.values) {
            if a.is_nan() || *b < *a {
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

    /// Adds result `r` of pose index `p` of `grid` to the marginals (nothing when they
    /// are not kept).
    pub fn add_marginals(&mut self, grid: &PoseGrid, p: usize, r: &PoseResult) {
        let mut q = p;
        for (a, m) in grid.axes().iter().zip(self.marginals.iter_mut()) {
            let i = q % a.axis.n;
            q /= a.axis.n;
            if let Some(c) = m.get_mut(i) {
                c[0] += 1;
                c[1] += r.reachable as u64;
                c[2] += (r.reachable && r.all_single_full) as u64;
            }
        }
    }

    /// Adds result `r` of pose index `p` of `grid`: to the statistics at its x-y grid
    /// point ([`PoseGrid::plane_indices`]) and to the marginals.
    pub fn add_pose(&mut self, grid: &PoseGrid, p: usize, r: &PoseResult) {
        let (ix, iy) = grid.plane_indices(p);
        self.add(ix, iy, r);
        self.add_marginals(grid, p, r);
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
        self.sigma_raster.add(ix, iy, r.worst_sigma_min);
        self.n_full_raster.add(ix, iy, r.n_full as f64);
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
    }

    /// Fraction of the reachable poses that are fault tolerant to any single failure
    /// (`None` when no pose is reachable).
    pub fn fault_tolerant_fraction(&self) -> Option<f64> {
        (self.reachable > 0).then(|| self.single_fault_tolerant as f64 / self.reachable as f64)
    }
}

/// Little word stream of [`MapStats::encode`] / [`MapStats::decode`].
struct Words<'a>(&'a [u64]);

impl Words<'_> {
    fn next(&mut self) -> Option<u64> {
        let (&w, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(w)
    }
    fn f(&mut self) -> Option<f64> {
        self.next().map(f64::from_bits)
    }
    fn len(&mut self, most: usize) -> Option<usize> {
        usize::try_from(self.next()?).ok().filter(|&n| n <= most)
    }
}

impl Histogram {
    fn encode(&self, w: &mut Vec<u64>) {
        w.extend([self.lo.to_bits(), self.hi.to_bits(), self.log as u64]);
        w.push(self.counts.len() as u64);
        w.extend_from_slice(&self.counts);
        w.extend([
            self.under,
            self.over,
            self.n,
            self.sum.to_bits(),
            self.min.to_bits(),
            self.max.to_bits(),
        ]);
    }
    fn decode(w: &mut Words<'_>) -> Option<Self> {
        let (lo, hi, log) = (w.f()?, w.f()?, w.next()? != 0);
        let n = w.len(1 << 24)?;
        let counts = (0..n).map(|_| w.next()).collect::<Option<Vec<_>>>()?;
        Some(Histogram {
            lo,
            hi,
            log,
            counts,
            under: w.next()?,
            over: w.next()?,
            n: w.next()?,
            sum: w.f()?,
            min: w.f()?,
            max: w.f()?,
        })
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
        let mut w = vec![self.poses, self.reachable, self.single_fault_tolerant];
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
        w
    }

    /// The statistics of [`MapStats::encode`]; `None` when `words` are not such.
    pub fn decode(words: &[u64]) -> Option<Self> {
        let mut w = Words(words);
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
        })
    }
}

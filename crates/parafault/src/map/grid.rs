//! The pose grid of a workspace map: axes `MIN:MAX:N` (N points from MIN to MAX
//! inclusive, spaced as `numpy.linspace`) over any task coordinates of the model
//! ([`crate::screw::pose_from_coords`]: planar `x, y, phi`; spatial
//! `x, y, z, roll, pitch, yaw`), the first axis running fastest (pose index
//! `p = i_0 + n_0 (i_1 + n_1 (i_2 + ...))`, for the x-y [`Grid`] `p = iy * nx + ix`), and
//! contiguous shards `I/N` of that index range.

use super::MapError;

/// One grid axis: `n` points from `min` to `max` inclusive (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// First value (m).
    pub min: f64,
    /// Last value (m); equal to `min` when `n = 1`.
    pub max: f64,
    /// Number of points, at least 1.
    pub n: usize,
}

impl Axis {
    /// Checks the axis: finite ends and a finite span `max - min` (`-1e308:1e308` would
    /// overflow to inf and give NaN points), `min <= max`, `n >= 1`, `min = max` only when
    /// `n = 1`.
    ///
    /// # Errors
    ///
    /// [`MapError::BadAxis`] when any of these fails.
    pub fn new(min: f64, max: f64, n: usize) -> Result<Self, MapError> {
        let ok = min.is_finite()
            && max.is_finite()
            && (max - min).is_finite()
            && n >= 1
            && min <= max
            && (n == 1 || min < max);
        if !ok {
            return Err(MapError::BadAxis { min, max, n });
        }
        Ok(Axis { min, max, n })
    }

    /// The i-th value, `min + i (max - min) / (n - 1)`, the last one exactly `max` (the
    /// same arithmetic as `numpy.linspace`, so grids agree bit for bit).
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 {
            return self.min;
        }
        if i + 1 == self.n {
            return self.max;
        }
        let step = (self.max - self.min) / (self.n - 1) as f64;
        self.value_at_step(i, i as f64, step)
    }

    /// [`Axis::value`] of `i` (`i_f` = `i as f64`, exact) for an axis of more than one
    /// point with its `step` = `(max - min) / (n - 1)` computed once (the pose cursor's
    /// form: no division per pose).
    #[inline(always)]
    pub(crate) fn value_at_step(&self, i: usize, i_f: f64, step: f64) -> f64 {
        if i + 1 == self.n {
            self.max
        } else {
            i_f * step + self.min
        }
    }
}

/// The x-y grid of a map, x running fastest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// The x axis (m).
    pub x: Axis,
    /// The y axis (m).
    pub y: Axis,
}

/// Most poses a map handles: 2^40 (about 10^12), far past any grid a machine sweeps and
/// low enough that every pose index and count fits a `u64` and an `f64` exactly.
pub const MAX_POSES: u64 = 1 << 40;

impl Grid {
    /// Number of poses `nx * ny`, saturating (a grid past [`MAX_POSES`] is refused by
    /// [`Grid::checked_len`] and by `Sweep::new`).
    pub fn len(&self) -> usize {
        self.x.n.saturating_mul(self.y.n)
    }

    /// Number of poses `nx * ny`, checked against overflow and [`MAX_POSES`].
    ///
    /// # Errors
    ///
    /// [`MapError::TooManyPoses`] when the product overflows or passes the limit.
    pub fn checked_len(&self) -> Result<usize, MapError> {
        self.x
            .n
            .checked_mul(self.y.n)
            .filter(|&n| n as u64 <= MAX_POSES)
            .ok_or(MapError::TooManyPoses {
                nx: self.x.n,
                ny: self.y.n,
                max: MAX_POSES,
            })
    }

    /// Whether the grid is empty (never, for checked axes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(ix, iy)` of pose index `p` (x fastest).
    pub fn indices(&self, p: usize) -> (usize, usize) {
        (p % self.x.n, p / self.x.n)
    }

    /// `(x, y)` of pose index `p` (m).
    pub fn point(&self, p: usize) -> (f64, f64) {
        let (ix, iy) = self.indices(p);
        (self.x.value(ix), self.y.value(iy))
    }
}

/// The task coordinates of a planar pose, in order (m, m, rad).
pub const PLANAR_COORDINATES: [&str; 3] = ["x", "y", "phi"];
/// The task coordinates of a spatial pose, in order (m, m, m, rad, rad, rad; fixed-axis
/// X-Y-Z angles, [`crate::screw::pose_from_coords`]).
pub const SPATIAL_COORDINATES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The names of the task coordinates of dimension `dim` (3 planar, 6 spatial; none
/// otherwise).
pub fn coordinate_names(dim: usize) -> &'static [&'static str] {
    match dim {
        3 => &PLANAR_COORDINATES,
        6 => &SPATIAL_COORDINATES,
        _ => &[],
    }
}

/// Whether task coordinate `coord` of dimension `dim` is an angle (rad; degrees on the
/// CLI): planar phi, spatial roll, pitch and yaw.
pub fn is_angle(dim: usize, coord: usize) -> bool {
    (dim == 3 && coord == 2) || (dim == 6 && coord >= 3)
}

/// One axis of a [`PoseGrid`]: the task coordinate it varies (index into the task
/// coordinates of [`crate::screw::pose_from_coords`], m or rad) and its points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridAxis {
    /// Task coordinate index: planar 0 = x, 1 = y, 2 = phi; spatial 0 = x, 1 = y, 2 = z,
    /// 3 = roll, 4 = pitch, 5 = yaw.
    pub coord: usize,
    /// Its points (m for positions, rad for angles).
    pub axis: Axis,
}

/// An N-D pose grid: axes over distinct task coordinates, the first axis fastest; the
/// coordinates no axis varies keep the fixed values of the map
/// ([`super::MapOptions::fixed`]). `From<Grid>` gives the x-y grid of today, with the
/// same pose order.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseGrid {
    axes: Vec<GridAxis>,
    /// The task dimension the coordinates index, 0 when unknown (a grid made from a
    /// [`Grid`]).
    dim: usize,
}

impl From<Grid> for PoseGrid {
    fn from(g: Grid) -> Self {
        PoseGrid {
            axes: vec![
                GridAxis {
                    coord: 0,
                    axis: g.x,
                },
                GridAxis {
                    coord: 1,
                    axis: g.y,
                },
            ],
            dim: 0,
        }
    }
}

impl From<&PoseGrid> for PoseGrid {
    fn from(g: &PoseGrid) -> Self {
        g.clone()
    }
}

impl PoseGrid {
    /// Checks the axes of a grid over task coordinates `0..dim`: at least one axis, each
    /// coordinate below `dim` and at most once, the number of poses (the product of the
    /// axis lengths, checked) at most [`MAX_POSES`].
    ///
    /// # Errors
    ///
    /// [`MapError::BadCoordinate`], [`MapError::DuplicateCoordinate`],
    /// [`MapError::TooManyGridPoses`].
    pub fn new(axes: Vec<GridAxis>, dim: usize) -> Result<Self, MapError> {
        if axes.is_empty() {
            return Err(MapError::BadCoordinate { coord: 0, dim });
        }
        for (i, a) in axes.iter().enumerate() {
            if a.coord >= dim {
                return Err(MapError::BadCoordinate {
                    coord: a.coord,
                    dim,
                });
            }
            if axes[..i].iter().any(|b| b.coord == a.coord) {
                return Err(MapError::DuplicateCoordinate(a.coord));
            }
        }
        let g = PoseGrid { axes, dim };
        g.checked_len()?;
        Ok(g)
    }

    /// The axes, the first fastest.
    pub fn axes(&self) -> &[GridAxis] {
        &self.axes
    }

    /// The task dimension given to [`PoseGrid::new`] (0 for a grid made from a [`Grid`]).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Whether this is an x-y grid: exactly the axes x then y (the grid of `--x --y`).
    pub fn is_plane(&self) -> bool {
        matches!(self.axes.as_slice(), [a, b] if a.coord == 0 && b.coord == 1)
    }

    /// Whether an axis varies task coordinate `coord` (more than one point).
    pub fn varies(&self, coord: usize) -> bool {
        self.axes.iter().any(|a| a.coord == coord && a.axis.n > 1)
    }

    /// The axis over task coordinate `coord`, if any.
    pub fn axis_of(&self, coord: usize) -> Option<&Axis> {
        self.axes.iter().find(|a| a.coord == coord).map(|a| &a.axis)
    }

    /// Number of poses (product of the axis lengths), saturating.
    pub fn len(&self) -> usize {
        self.axes
            .iter()
            .fold(1usize, |n, a| n.saturating_mul(a.axis.n))
    }

    /// Whether the grid is empty (never, for checked axes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of poses, checked against overflow and [`MAX_POSES`].
    ///
    /// # Errors
    ///
    /// [`MapError::TooManyGridPoses`] when the product overflows or passes the limit.
    pub fn checked_len(&self) -> Result<usize, MapError> {
        self.axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.axis.n))
            .filter(|&n| n as u64 <= MAX_POSES)
            .ok_or_else(|| MapError::TooManyGridPoses {
                points: self.axes.iter().map(|a| a.axis.n).collect(),
                max: MAX_POSES,
            })
    }

    /// A [`PoseCursor`] at pose index `p`.
    pub fn cursor(&self, p: usize) -> PoseCursor {
        PoseCursor::new(self, p)
    }

    /// Writes the coordinates of pose index `p` into `c` (the axes' coordinates only; the
    /// others are left as they are). No allocation.
    pub fn fill(&self, p: usize, c: &mut [f64]) {
        let mut q = p;
        for a in &self.axes {
            let i = q % a.axis.n;
            q /= a.axis.n;
            if let Some(slot) = c.get_mut(a.coord) {
                *slot = a.axis.value(i);
            }
        }
    }

    /// The index along axis `k` (in [`PoseGrid::axes`] order) of pose index `p`.
    pub fn index(&self, p: usize, k: usize) -> usize {
        let mut q = p;
        for a in &self.axes[..k.min(self.axes.len())] {
            q /= a.axis.n;
        }
        self.axes.get(k).map_or(0, |a| q % a.axis.n)
    }

    /// `(ix, iy)` of pose index `p` on the x and y axes (0 for a coordinate no axis
    /// varies): the cell of the x-y heatmaps.
    pub fn plane_indices(&self, p: usize) -> (usize, usize) {
        let mut q = p;
        let (mut ix, mut iy) = (0, 0);
        for a in &self.axes {
            let i = q % a.axis.n;
            q /= a.axis.n;
            match a.coord {
                0 => ix = i,
                1 => iy = i,
                _ => {}
            }
        }
        (ix, iy)
    }

    /// The x-y grid of the heatmaps: the x and y axes, a coordinate no axis varies as the
    /// one point `fixed[k]` (m).
    pub fn plane(&self, fixed: &[f64]) -> Grid {
        let one = |k: usize| {
            let v = fixed.get(k).copied().unwrap_or(0.0);
            Axis {
                min: v,
                max: v,
                n: 1,
            }
        };
        Grid {
            x: self.axis_of(0).copied().unwrap_or_else(|| one(0)),
            y: self.axis_of(1).copied().unwrap_or_else(|| one(1)),
        }
    }
}

/// The text form of an N-D grid, as `parafault map --grid` and `Robot.map(grid=...)` take
/// it: comma-separated `NAME=MIN:MAX:N` (an axis) or `NAME=VALUE` (a fixed coordinate),
/// `NAME` one of [`coordinate_names`], positions in m, angles in degrees; the axes in the
/// order given, the first fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct GridSpec {
    /// The axes (m, rad), first fastest.
    pub axes: Vec<GridAxis>,
    /// The fixed coordinates `(index, value)` (m, rad).
    pub fixed: Vec<(usize, f64)>,
}

impl GridSpec {
    /// Parses `text` for a model of task dimension `dim` (3 or 6).
    ///
    /// # Errors
    ///
    /// [`MapError::BadGrid`] (the message names the item) for an item that is not
    /// `NAME=...`, an unknown coordinate, one given twice, a value that is not a finite
    /// number, an invalid axis (N = 0, MIN > MAX, ...), no axis at all.
    pub fn parse(text: &str, dim: usize) -> Result<Self, MapError> {
        let names = coordinate_names(dim);
        let mut spec = GridSpec {
            axes: Vec::new(),
            fixed: Vec::new(),
        };
        let bad = |m: String| MapError::BadGrid(m);
        for item in text.split(',') {
            let item = item.trim();
            let (name, value) = item.split_once('=').ok_or_else(|| {
                bad(format!(
                    "expected NAME=MIN:MAX:N or NAME=VALUE, got '{item}'"
                ))
            })?;
            let name = name.trim();
            let coord = names.iter().position(|n| *n == name).ok_or_else(|| {
                bad(format!(
                    "unknown coordinate '{name}' (this model has {})",
                    names.join(", ")
                ))
            })?;
            if spec.axes.iter().any(|a| a.coord == coord) || spec.fixed.iter().any(|f| f.0 == coord)
            {
                return Err(bad(format!("coordinate '{name}' given twice")));
            }
            let angle = is_angle(dim, coord);
            let unit = |x: f64| if angle { x.to_radians() } else { x };
            let num = |t: &str| -> Result<f64, MapError> {
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        bad(format!(
                            "{name}: '{t}' is not a finite number ({})",
                            if angle { "degrees" } else { "m" }
                        ))
                    })
            };
            let parts: Vec<&str> = value.split(':').collect();
            match parts.as_slice() {
                [v] => spec.fixed.push((coord, unit(num(v)?))),
                [lo, hi, n] => {
                    let n: usize = n.trim().parse().map_err(|_| {
                        bad(format!(
                            "{name}: N must be a whole number, got '{}'",
                            n.trim()
                        ))
                    })?;
                    let (lo, hi) = (num(lo)?, num(hi)?);
                    let axis = Axis::new(unit(lo), unit(hi), n).map_err(|_| {
                        bad(format!(
                            "{name}={lo}:{hi}:{n}: an axis needs N >= 2 and MIN < MAX, or N = 1"
                        ))
                    })?;
                    spec.axes.push(GridAxis { coord, axis });
                }
                _ => {
                    return Err(bad(format!(
                        "{name}: expected MIN:MAX:N or VALUE, got '{value}'"
                    )))
                }
            }
        }
        if spec.axes.is_empty() {
            return Err(bad("no axis NAME=MIN:MAX:N given".into()));
        }
        Ok(spec)
    }

    /// The pose grid of the axes, over task coordinates `0..dim`.
    ///
    /// # Errors
    ///
    /// As [`PoseGrid::new`].
    pub fn grid(&self, dim: usize) -> Result<PoseGrid, MapError> {
        PoseGrid::new(self.axes.clone(), dim)
    }
}

/// Part `index` (from 1) of `count` contiguous parts of the pose index range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which part, from 1.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// Checks `1 <= index <= count`.
    ///
    /// # Errors
    ///
    /// [`MapError`] for an empty, reversed, non-finite or oversized range or shard.
    pub fn new(index: usize, count: usize) -> Result<Self, MapError> {
        if index == 0 || index > count {
            return Err(MapError::BadShard { index, count });
        }
        Ok(Shard { index, count })
    }

    /// The whole grid as one part.
    pub fn whole() -> Self {
        Shard { index: 1, count: 1 }
    }

    /// The pose indices `start..end` of this part of `poses` poses: `floor(poses (I-1) / N)`
    /// to `floor(poses I / N)`, so the parts are contiguous, disjoint and cover every pose.
    pub fn range(&self, poses: usize) -> std::ops::Range<usize> {
        let at = |k: usize| ((poses as u128 * k as u128) / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

/// Walks consecutive pose indices of a [`PoseGrid`] without dividing per pose: the index
/// along each axis is kept as an odometer (the first axis fastest, every axis wrapping as
/// `p % n` does) and the coordinate of each axis is recomputed only when its index
/// changes. At every position it gives what [`PoseGrid::fill`], [`PoseGrid::index`] and
/// [`PoseGrid::plane_indices`] give for its pose index, bit for bit (the same
/// [`Axis::value`]); the map pipeline uses it for runs of consecutive poses.
#[derive(Clone, Debug)]
pub struct PoseCursor {
    /// The axes of the grid walked.
    axes: Vec<GridAxis>,
    p: usize,
    /// Per axis: its index at `p`.
    idx: Vec<usize>,
    /// Per axis: its coordinate value at `p` (m or rad).
    val: Vec<f64>,
    /// Per axis: its step `(max - min) / (n - 1)` ([`Axis::value`]'s, computed once).
    step: Vec<f64>,
}

impl PoseCursor {
    /// The cursor at pose index `p` (one division per axis here, none per step).
    pub fn new(grid: &PoseGrid, p: usize) -> Self {
        let mut q = p;
        let mut idx = Vec::with_capacity(grid.axes.len());
        let mut val = Vec::with_capacity(grid.axes.len());
        for a in &grid.axes {
            let i = q % a.axis.n;
            q /= a.axis.n;
            idx.push(i);
            val.push(a.axis.value(i));
        }
        let step = grid
            .axes
            .iter()
            .map(|a| (a.axis.max - a.axis.min) / (a.axis.n.max(2) - 1) as f64)
            .collect();
        PoseCursor {
            axes: grid.axes.clone(),
            p,
            idx,
            val,
            step,
        }
    }

    /// The pose index the cursor is at.
    pub fn pose(&self) -> usize {
        self.p
    }

    /// Moves to pose index `pose() + 1` (the values of [`Axis::value`], bit for bit,
    /// with its step computed once instead of a division per step).
    #[inline]
    pub fn advance(&mut self) {
        self.p = self.p.wrapping_add(1);
        let it = self.axes.iter().zip(&self.step);
        for ((a, &step), (i, v)) in it.zip(self.idx.iter_mut().zip(&mut self.val)) {
            let ax = &a.axis;
            *i += 1;
            if *i < ax.n {
                // Axis::value(i) for 0 < i < n
                *v = ax.value_at_step(*i, *i as f64, step);
                return;
            }
            *i = 0;
            *v = ax.value(0);
        }
    }

    /// The platform positions of the next `N` poses, advancing past them: `(px[l],
    /// py[l])` are coordinates 0 and 1 (x, y) of what [`PoseCursor::fill`] writes over
    /// `fixed` at pose `pose() + l` (`fixed[0]`, `fixed[1]` where no axis sets them; 0
    /// past `fixed`'s length), then [`PoseCursor::advance`] `N` times; the same values bit
    /// for bit. Where the first (fastest) axis is x and does not wrap within the `N`
    /// poses, only its index moves: `N` values of [`Axis::value`]'s arithmetic (with the
    /// step computed once) and no per-pose loop over the axes.
    #[inline(always)]
    pub fn take_xy<const N: usize>(&mut self, fixed: &[f64], px: &mut [f64; N], py: &mut [f64; N]) {
        let fx = fixed.first().copied().unwrap_or(0.0);
        let fy = fixed.get(1).copied().unwrap_or(0.0);
        if let (Some(a0), Some(&i0), Some(&step)) =
            (self.axes.first(), self.idx.first(), self.step.first())
        {
            let ax = &a0.axis;
            if a0.coord == 0 && i0 + N < ax.n {
                // y: the axis of coordinate 1 (at most one), constant over the N poses
                let mut y = fy;
                for k in 1..self.axes.len().min(self.val.len()) {
                    if self.axes[k].coord == 1 {
                        y = self.val[k];
                    }
                }
                // Axis::value(j) for 0 < j < n, as `advance` computes it (`jf = j as f64`,
                // exact: `i0 as f64 + l` is the integer `i0 + l` below 2^53)
                let value = |j: usize, jf: f64| ax.value_at_step(j, jf, step);
                let f0 = i0 as f64;
                for (l, (x, yl)) in px.iter_mut().zip(py.iter_mut()).enumerate() {
                    *x = if l == 0 {
                        self.val[0]
                    } else {
                        value(i0 + l, f0 + l as f64)
                    };
                    *yl = y;
                }
                self.idx[0] = i0 + N;
                self.val[0] = value(i0 + N, f0 + N as f64);
                self.p = self.p.wrapping_add(N);
                return;
            }
        }
        let mut c = [fx, fy];
        for (x, y) in px.iter_mut().zip(py.iter_mut()) {
            (c[0], c[1]) = (fx, fy);
            self.fill(&mut c);
            self.advance();
            (*x, *y) = (c[0], c[1]);
        }
    }

    /// [`PoseGrid::fill`] at the cursor's pose index.
    #[inline]
    pub fn fill(&self, c: &mut [f64]) {
        for (a, &v) in self.axes.iter().zip(&self.val) {
            if let Some(slot) = c.get_mut(a.coord) {
                *slot = v;
            }
        }
    }

    /// [`PoseGrid::index`] at the cursor's pose index: the index along axis `k`.
    #[inline]
    pub fn index(&self, k: usize) -> usize {
        self.idx.get(k).copied().unwrap_or(0)
    }

    /// [`PoseGrid::plane_indices`] at the cursor's pose index.
    #[inline]
    pub fn plane_indices(&self) -> (usize, usize) {
        let (mut ix, mut iy) = (0, 0);
        for (a, &i) in self.axes.iter().zip(&self.idx) {
            match a.coord {
                0 => ix = i,
                1 => iy = i,
                _ => {}
            }
        }
        (ix, iy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The axis of pose coordinate `coord`: `n` points from `min` to `max`.
    fn ax(coord: usize, min: f64, max: f64, n: usize) -> GridAxis {
        GridAxis {
            coord,
            axis: Axis::new(min, max, n).unwrap(),
        }
    }

    #[test]
    fn cursor_walks_as_fill_index_and_plane_indices() {
        let grids = [
            PoseGrid::new(vec![ax(0, -1.5, 1.5, 7), ax(1, -1.2, 1.2, 5)], 3).unwrap(),
            PoseGrid::new(
                vec![
                    ax(2, 0.9, 1.1, 3),
                    ax(0, -0.2, 0.3, 4),
                    ax(5, -0.4, 0.4, 1),
                    ax(1, 0.0, 1.0, 6),
                ],
                6,
            )
            .unwrap(),
        ];
        for g in &grids {
            let n = g.len();
            for start in [0, 1, 5, n - 1] {
                let mut cur = g.cursor(start);
                // past the end too: every axis wraps as p % n does
                for p in start..start + 2 * n + 3 {
                    assert_eq!(cur.pose(), p);
                    let mut a = [7.0; 6];
                    let mut b = [7.0; 6];
                    g.fill(p, &mut a);
                    cur.fill(&mut b);
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "pose {p}");
                    assert_eq!(cur.plane_indices(), g.plane_indices(p));
                    for k in 0..=g.axes().len() {
                        assert_eq!(cur.index(k), g.index(p, k), "pose {p} axis {k}");
                    }
                    cur.advance();
                }
            }
        }
    }

    #[test]
    fn take_xy_equals_fill_and_advance() {
        // Batches of 4 poses by take_xy (fast where x is the first axis and does not
        // wrap) against fill + advance pose by pose, bit for bit, on grids with x first
        // (7 and 9 points: batches that end at, straddle and skip the row end), x not
        // first, no x axis, a single x point, and y before x.
        let grids = [
            PoseGrid::new(vec![ax(0, -1.5, 1.5, 7), ax(1, -1.2, 1.2, 5)], 3).unwrap(),
            PoseGrid::new(
                vec![ax(0, -0.0, 1.0, 9), ax(2, 0.1, 0.2, 2), ax(1, -1.0, 1.0, 3)],
                3,
            )
            .unwrap(),
            PoseGrid::new(
                vec![ax(2, 0.9, 1.1, 3), ax(0, -0.2, 0.3, 4), ax(1, 0.0, 1.0, 6)],
                3,
            )
            .unwrap(),
            PoseGrid::new(vec![ax(1, -1.2, 1.2, 11)], 3).unwrap(),
            PoseGrid::new(vec![ax(0, 0.5, 0.5, 1), ax(1, -1.2, 1.2, 11)], 3).unwrap(),
            PoseGrid::new(vec![ax(1, -1.2, 1.2, 3), ax(0, -1.5, 1.5, 10)], 3).unwrap(),
        ];
        let fixed = [0.25, -0.75, 0.3];
        let mut fast = 0;
        for g in &grids {
            let n = g.len();
            for start in [0, 1, 2, 3, 5, n - 1] {
                let mut cur = g.cursor(start);
                let mut one = g.cursor(start);
                for _ in 0..(2 * n + 3).div_ceil(4) {
                    let before = cur.index(0);
                    let (mut px, mut py) = ([9.0; 4], [9.0; 4]);
                    cur.take_xy(&fixed, &mut px, &mut py);
                    fast += usize::from(cur.index(0) == before + 4);
                    for l in 0..4 {
                        let mut c = fixed;
                        one.fill(&mut c);
                        one.advance();
                        assert_eq!(
                            (px[l].to_bits(), py[l].to_bits()),
                            (c[0].to_bits(), c[1].to_bits()),
                            "pose {} lane {l}",
                            one.pose() - 1
                        );
                    }
                    assert_eq!(cur.pose(), one.pose());
                    let (mut a, mut b) = ([7.0; 3], [7.0; 3]);
                    cur.fill(&mut a);
                    one.fill(&mut b);
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
                    assert_eq!(cur.plane_indices(), one.plane_indices());
                }
            }
        }
        assert!(fast > 20, "{fast} fast batches");
    }

    #[test]
    fn linspace_ends_are_exact() {
        let a = Axis::new(-1.5, 1.5, 100).unwrap();
        assert_eq!(a.value(0), -1.5);
        assert_eq!(a.value(99), 1.5);
        assert_eq!(a.value(1), -1.4696969696969697);
        assert_eq!(Axis::new(2.0, 2.0, 1).unwrap().value(0), 2.0);
        assert!(Axis::new(1.0, 0.0, 3).is_err());
        assert!(Axis::new(0.0, 0.0, 3).is_err());
        assert!(Axis::new(0.0, 1.0, 0).is_err());
    }

    #[test]
    fn an_axis_whose_span_overflows_is_refused() {
        // Regression: -1e308:1e308 made the step inf, the points NaN and the heatmap's
        // tick computation loop forever.
        assert!(Axis::new(-1e308, 1e308, 2).is_err());
        assert!(Axis::new(-f64::MAX, f64::MAX, 3).is_err());
        assert!(Axis::new(-1e307, 1e307, 3).is_ok());
    }

    #[test]
    fn an_nd_grid_runs_first_axis_fastest() {
        let g = PoseGrid::new(
            vec![ax(2, 0.8, 1.2, 3), ax(0, -1.0, 1.0, 2), ax(5, 0.0, 0.5, 2)],
            6,
        )
        .unwrap();
        assert_eq!(g.len(), 12);
        let mut c = [9.0; 6];
        g.fill(7, &mut c); // 7 = 1 + 3 * (0 + 2 * 1)
        assert_eq!(c, [-1.0, 9.0, 1.0, 9.0, 9.0, 0.5]);
        assert_eq!((g.index(7, 0), g.index(7, 1), g.index(7, 2)), (1, 0, 1));
        assert_eq!(g.plane_indices(7), (0, 0));
        assert!(!g.is_plane());
        assert!(g.varies(5) && !g.varies(1));
        assert!(matches!(
            PoseGrid::new(vec![ax(0, 0.0, 1.0, 2), ax(0, 0.0, 1.0, 2)], 3),
            Err(MapError::DuplicateCoordinate(0))
        ));
        assert!(PoseGrid::new(vec![ax(3, 0.0, 1.0, 2)], 3).is_err());
        let big = ax(0, 0.0, 1.0, 1 << 21);
        let big2 = ax(1, 0.0, 1.0, 1 << 21);
        assert!(matches!(
            PoseGrid::new(vec![big, big2], 3),
            Err(MapError::TooManyGridPoses { .. })
        ));
        // the x-y grid: the same order as Grid::indices
        let xy = Grid {
            x: Axis::new(0.0, 1.0, 3).unwrap(),
            y: Axis::new(0.0, 1.0, 4).unwrap(),
        };
        let pg = PoseGrid::from(xy);
        assert!(pg.is_plane());
        for p in 0..xy.len() {
            assert_eq!(pg.plane_indices(p), xy.indices(p));
            let mut c = [0.0; 3];
            pg.fill(p, &mut c);
            assert_eq!((c[0], c[1]), xy.point(p));
        }
    }

    #[test]
    fn grid_text_parses_in_degrees_and_refuses_bad_items() {
        let g = GridSpec::parse("x=-0.2:0.2:41, y=-0.2:0.2:3,z=1.0,yaw=-15:15:7", 6).unwrap();
        assert_eq!(g.axes.len(), 3);
        assert_eq!(g.axes[2].coord, 5);
        assert_eq!(g.axes[2].axis.max, 15f64.to_radians());
        assert_eq!(g.fixed, vec![(2, 1.0)]);
        assert_eq!(g.grid(6).unwrap().len(), 41 * 3 * 7);
        let p = GridSpec::parse("x=0:1:2,phi=-30", 3).unwrap();
        assert_eq!(p.fixed, vec![(2, (-30f64).to_radians())]);
        for bad in [
            "x=0:1:0",
            "x=1:0:3",
            "q=0:1:2",
            "x=0:1:2,x=0.5",
            "yaw=0:1:2",
            "x",
            "x=0:1",
            "x=a:1:2",
            "z=1.0",
        ] {
            assert!(
                matches!(GridSpec::parse(bad, 3), Err(MapError::BadGrid(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn shards_cover_the_range_once() {
        for poses in [0usize, 1, 7, 100, 1001] {
            for count in 1..6 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard::new(index, count).unwrap().range(poses);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, poses);
            }
        }
        assert!(Shard::new(0, 2).is_err());
        assert!(Shard::new(3, 2).is_err());
    }
}

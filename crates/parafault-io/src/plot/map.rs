//! Heatmaps of a map (`sigma_min.png`, `recoverable.png`, `recoverable_<mode>.png`): the
//! fixed-size raster of [`MapStats`] (or the per-pose counts of a `--modes` column) drawn
//! over the x-y plane in metres, the title with the fixed orientation and the twist, the
//! convex hull of the base attachment points A_i and the points themselves drawn in, and a
//! colour bar with the measure and its unit. Counts (`n_full`, a mode's full single
//! failures) share one discrete heatmap ([`count_heatmap`]): one colour per integer.

use std::path::Path;

use parafault::map::accum::{MapStats, Raster};
use parafault::map::Grid;
use plotters::prelude::*;

use super::fonts::init_fonts;
use super::{png_file, PlotError};
use crate::map::{MapMeta, ModeColumn, WrenchColumns, WrenchMeta};

type Result<T, E = PlotError> = std::result::Result<T, E>;

/// Draws every PNG of a finished map into `dir`, the files `parafault map --out` and
/// `map-merge --out` write beside `summary.json`: [`heatmaps`] (`sigma_min.png`,
/// `recoverable.png`, on two threads when `threads` is at least 2), per `--modes` column
/// of `modes` [`mode_heatmap`] (`recoverable_<mode>.png`), with the `--wrench` tallies
/// `wrench` of an x-y map (`meta.grid.axes` none) [`wrench_heatmaps`], and the N-D plots
/// of `grid` ([`super::map_nd::nd_plots`], only when more than two axes vary). `meta`:
/// the map's metadata (titles, base points A_i, sets per pose); `range`: the pose
/// indices the map holds (a shard's part); `plane`: the x-y grid of the heatmaps (m);
/// `stats`, `modes` and `wrench`: the accumulators of the map's rows.
///
/// # Errors
///
/// A file that cannot be drawn or written ([`PlotError`]).
#[allow(clippy::too_many_arguments)]
pub fn map_plots(
    dir: &Path,
    meta: &MapMeta,
    range: std::ops::Range<usize>,
    stats: &MapStats,
    modes: &[ModeColumn],
    wrench: Option<&WrenchColumns>,
    plane: &Grid,
    grid: &parafault::map::PoseGrid,
    threads: usize,
) -> Result<()> {
    let context = plot_context(meta);
    heatmaps(
        dir,
        stats,
        plane,
        &meta.base_points,
        meta.sets_per_pose,
        threads,
        &context,
    )?;
    for m in modes {
        mode_heatmap(
            &dir.join(format!("recoverable_{}.png", m.name)),
            m,
            plane,
            &meta.base_points,
            range.start,
            &context,
        )?;
    }
    // Drawn for x-y maps only: the per-pose values of an N-D map are not one plane (the
    // N-D plots have no wrench panels so far).
    if let (Some(wc), Some(wm), None) = (wrench, &meta.wrench, &meta.grid.axes) {
        wrench_heatmaps(
            dir,
            wc,
            plane,
            &meta.base_points,
            range.start,
            &wrench_context(meta, wm),
        )?;
    }
    super::map_nd::nd_plots(dir, stats, grid, meta.fixed_coordinates.len())
}

/// `x` with at most `decimals` decimals, trailing zeros dropped, no sign on a zero.
fn short(x: f64, decimals: usize) -> String {
    super::unsigned_zero(
        format!("{x:.decimals$}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string(),
    )
}

/// The second title line of the heatmaps: the fixed pose coordinates (planar phi; spatial
/// z, roll, pitch, yaw) in m and degrees, and the required twist or the rank rule.
pub fn plot_context(meta: &MapMeta) -> String {
    let pose = pose_text(meta);
    let twist = match &meta.twist {
        Some(v) => format!(
            "twist V = [{}] (m/s, rad/s)",
            v.iter()
                .map(|&x| short(x, 4))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => "every twist (rank J_f = m)".to_string(),
    };
    format!("{pose}, {twist}")
}

/// The fixed pose coordinates of the heatmaps' titles (planar phi; spatial z, roll,
/// pitch, yaw) in m and degrees.
fn pose_text(meta: &MapMeta) -> String {
    let g = |x: f64| short(x, 4);
    let f = &meta.fixed_coordinates;
    if f.len() == 6 {
        format!(
            "z = {} m, roll = {} deg, pitch = {} deg, yaw = {} deg",
            g(f[2]),
            g(f[3].to_degrees()),
            g(f[4].to_degrees()),
            g(f[5].to_degrees())
        )
    } else {
        format!("phi = {} deg", g(meta.phi_rad.to_degrees()))
    }
}

/// The second title line of the wrench heatmaps: the model, the fixed pose coordinates,
/// the wrench W (N, N m) and the failures in force.
pub fn wrench_context(meta: &MapMeta, w: &WrenchMeta) -> String {
    let pose = pose_text(meta);
    let units = if w.wrench.len() == 3 {
        "N, N, N m"
    } else {
        "N and N m"
    };
    let fail = if w.failures.is_empty() {
        String::new()
    } else {
        format!(", with {}", w.failures.join(", "))
    };
    format!(
        "{}: {pose}, W = [{}] ({units}){fail}",
        meta.model,
        w.wrench
            .iter()
            .map(|&x| short(x, 3))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// A viridis-like colour for `t` in [0, 1] (non-finite `t`: the colour of 0), the
/// scale of every heatmap here.
pub fn colour(t: f64) -> RGBColor {
    ramp(t).1
}

/// The five stops of the scale of [`colour`], at t = 0, 1/4, 1/2, 3/4 and 1 (RGB, 0-255).
const STOPS: [(f64, f64, f64); 5] = [
    (68.0, 1.0, 84.0),
    (59.0, 82.0, 139.0),
    (33.0, 145.0, 140.0),
    (94.0, 201.0, 98.0),
    (253.0, 231.0, 37.0),
];

/// [`colour`] of `t` and the segment of the scale it falls in (0 to 3: between stops i and
/// i + 1). Within one segment every channel is a monotone function of `t` (a linear
/// interpolation, rounded), which [`LogColours`] relies on.
fn ramp(t: f64) -> (usize, RGBColor) {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * 4.0;
    // t is in [0, 4] (finite, not negative): truncation is its floor
    let i = (t as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let m = |x: f64, y: f64| round_u8(x + (y - x) * f);
    (i, RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2)))
}

/// `v.round() as u8` (round half away from zero, then the saturating cast) without a call
/// of libm's `round` (the default x86-64 target has no rounding instruction): for `v` in
/// [0, 2^52) the truncation `k = v as u64` is the floor and `v - k` is exact (`k <= v <
/// k + 1 <= 2k` for k >= 1, Sterbenz; `v` itself for k = 0), so the rounding is `k + 1`
/// when that remainder is at least 0.5 and `k` otherwise; every other `v` (negative,
/// NaN, large, infinite) goes to `f64::round`.
fn round_u8(v: f64) -> u8 {
    if (0.0..4_503_599_627_370_496.0).contains(&v) {
        let k = v as u64;
        let k = k + u64::from(v - k as f64 >= 0.5);
        k.min(255) as u8
    } else {
        v.round() as u8
    }
}

/// The position on the colour scale of the sigma_min heatmap of a raster value `v`: log10
/// of `v` (non-positive values at `lo`) from `lo` (0) to `hi` (1), 0.5 when `hi <= lo`;
/// `None` for NaN (no pose in the cell).
fn log_scale(v: f32, (lo, hi): (f64, f64)) -> Option<f64> {
    let v = f64::from(v);
    if v.is_nan() {
        return None;
    }
    let t = if v > 0.0 { v.log10() } else { lo };
    Some(if hi > lo { (t - lo) / (hi - lo) } else { 0.5 })
}

/// The colours of the sigma_min heatmap, `colour(log_scale(v))` per raster value `v`
/// (an `f32`), looked up in a table of buckets of consecutive positive finite `f32`s (the
/// values with the same bits above `shift`) instead of a `log10` per grid point. A bucket
/// is classified on first use from its two ends `a <= b`: when both are on the scale
/// (finite), in the same segment of the ramp ([`ramp`]) and of the same colour, every
/// value between has that colour, because the colour is a monotone function of `v` per
/// channel within a segment: `log10` of `f32` inputs is strictly increasing in `v` (two
/// consecutive `f32`s differ by at least 2^-24 relatively, so their log10 by more than
/// 2.5e-8, far more than the 2 ulp (< 2e-14 for |log10 v| < 46) error bound of glibc's
/// `log10`), the subtraction of `lo`, the division by `hi - lo > 0`, the clamp and the
/// interpolation of a segment are monotone, and the rounding too. Any other bucket
/// (mixed), and every value that is not positive and finite, takes the formula itself:
/// the colours are the formula's, bit for bit.
struct LogColours<'a> {
    /// The scale's ends (log10 of sigma_min).
    range: (f64, f64),
    /// Bits of an `f32` below the bucket index.
    shift: u32,
    /// Per bucket: [`UNKNOWN`], [`MIXED`] or [`UNIFORM`] | 0xRRGGBB.
    buckets: &'a [std::cell::Cell<u32>],
}

/// A bucket of [`LogColours`] not classified yet.
const UNKNOWN: u32 = 0;
/// A bucket of [`LogColours`] with more than one colour (or off the scale at an end).
const MIXED: u32 = 1;
/// The flag of a bucket of [`LogColours`] of one colour (the low 24 bits).
const UNIFORM: u32 = 1 << 24;
/// The bits of the largest finite `f32`.
const MAX_FINITE_BITS: u32 = 0x7F7F_FFFF;

impl<'a> LogColours<'a> {
    /// The bucket width (`shift`) for the scale `(lo, hi)`: about an eighth of the log10
    /// distance between two colour steps (about 650 steps from 0 to 1), 2^12 to 2^20
    /// `f32`s (a relative width of 2^-11 to 2^-3).
    fn shift_for((lo, hi): (f64, f64)) -> u32 {
        let step = if hi > lo { (hi - lo) / 650.0 } else { 1.0 };
        // a bucket of 2^shift f32s spans at most 2^(shift - 23) relatively, that is
        // 2^(shift - 23) / ln 10 in log10
        let s = (step * std::f64::consts::LN_10 / 8.0).log2().floor() + 23.0;
        if s.is_nan() {
            12
        } else {
            s.clamp(12.0, 20.0) as u32
        }
    }

    /// The number of buckets of `shift` (every positive finite `f32`).
    fn len(shift: u32) -> usize {
        (MAX_FINITE_BITS >> shift) as usize + 1
    }

    /// The table over `buckets` (all [`UNKNOWN`], [`LogColours::len`] of them).
    fn new(range: (f64, f64), shift: u32, buckets: &'a [std::cell::Cell<u32>]) -> Self {
        LogColours {
            range,
            shift,
            buckets,
        }
    }

    /// The colour of `v` by the formula (`None`: NaN, grey).
    fn exact(&self, v: f32) -> Option<RGBColor> {
        log_scale(v, self.range).map(colour)
    }

    /// The class of bucket `k` ([`MIXED`] or [`UNIFORM`] | colour) from its two ends.
    fn classify(&self, k: u32) -> u32 {
        let a = (k << self.shift).max(1);
        let b = ((k << self.shift) | ((1 << self.shift) - 1)).min(MAX_FINITE_BITS);
        let end = |bits: u32| {
            log_scale(f32::from_bits(bits), self.range)
                .filter(|t| t.is_finite())
                .map(ramp)
        };
        match (end(a), end(b)) {
            (Some(x), Some(y)) if x == y => {
                let RGBColor(r, g, b) = x.1;
                UNIFORM | (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b)
            }
            _ => MIXED,
        }
    }

    /// The colour of raster value `v` (`None`: NaN), equal to [`LogColours::exact`].
    fn get(&self, v: f32) -> Option<RGBColor> {
        let bits = v.to_bits();
        // positive and finite: bits 1 to MAX_FINITE_BITS
        if bits.wrapping_sub(1) < MAX_FINITE_BITS {
            if let Some(cell) = self.buckets.get((bits >> self.shift) as usize) {
                let mut e = cell.get();
                if e == UNKNOWN {
                    e = self.classify(bits >> self.shift);
                    cell.set(e);
                }
                if e != MIXED {
                    return Some(RGBColor((e >> 16) as u8, (e >> 8) as u8, e as u8));
                }
            }
        }
        self.exact(v)
    }
}

/// Writes both heatmaps into `dir`, on two threads when `threads` is at least 2;
/// `context` (the fixed orientation and the twist) is the second title line.
pub fn heatmaps(
    dir: &Path,
    s: &MapStats,
    grid: &Grid,
    base: &[[f64; 2]],
    sets: usize,
    threads: usize,
    context: &str,
) -> Result<()> {
    let (lo, hi) = if s.sigma_min.n > 0 && s.sigma_min.min > 0.0 {
        (s.sigma_min.min.log10(), s.sigma_min.max.log10())
    } else {
        (-6.0, 0.0)
    };
    let sigma = || {
        heatmap(
            &dir.join("sigma_min.png"),
            &s.sigma_raster,
            grid,
            base,
            &format!("worst sigma_min of J_f over single joint failures\n{context}"),
            &format!("log10 sigma_min (J entries in m and 1; sigma_min = 0 drawn at {lo:.1})"),
            (lo, hi),
        )
    };
    let counts = Mapped(
        RasterValues {
            raster: &s.n_full_raster,
            grid,
        },
        |v: f32| Some(v.max(0.0) as u32),
    );
    let recoverable = || {
        labelled_heatmap(
            &dir.join("recoverable.png"),
            grid,
            base,
            &format!("fully recoverable failure sets per pose\n{context}"),
            &format!("failure sets fully recovered (of {sets})"),
            u32::try_from(sets).unwrap_or(u32::MAX),
            &counts,
            None,
        )
    };
    if threads < 2 {
        sigma()?;
        return recoverable();
    }
    // The two images are independent: drawn on two threads.
    std::thread::scope(|scope| {
        let other = scope.spawn(sigma);
        let r = recoverable();
        other.join().map_err(|_| PlotError::Panicked)?.and(r)
    })
}

/// `recoverable_<mode>.png` of `map --modes`: per pose the number of single failures of
/// the mode whose platform verdict is full, on the discrete scale of [`count_heatmap`];
/// grey where no leg configuration reaches the pose or outside the shard (`start`: first
/// pose index).
pub fn mode_heatmap(
    path: &Path,
    m: &ModeColumn,
    grid: &Grid,
    base: &[[f64; 2]],
    start: usize,
    context: &str,
) -> Result<()> {
    let counts = PoseValues {
        values: &m.counts,
        nx: grid.x.n,
        start,
        none: u32::MAX,
    };
    labelled_heatmap(
        path,
        grid,
        base,
        &format!(
            "single '{}' failures with the platform fully recovered\n{context}",
            m.name
        ),
        &format!("single '{}' failures full (of {})", m.name, m.singles),
        m.singles,
        &counts,
        None,
    )
}

/// Tick text: at most 3 decimals, trailing zeros dropped, no sign on a zero (`-0.0`
/// reads `0`).
fn tick(v: &f64) -> String {
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.').to_string();
    super::unsigned_zero(t)
}

/// The convex hull of `pts` (Andrew's monotone chain), counter-clockwise, closed (the
/// first point repeated at the end) when it has 3 or more corners.
fn hull(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = pts.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    if let Some(&f) = h.first() {
        h.push(f);
    }
    h
}

/// The values of a heatmap's grid points for [`plane`], read through a key of the grid
/// column and one of the grid row, each found once (per pixel column, per pixel row)
/// instead of once per pixel.
trait GridValues {
    /// What the value of a point needs of its grid column.
    type Col: Copy;
    /// What the value of a point needs of its grid row.
    type Row: Copy;
    /// The value of a grid point.
    type Value;
    /// The key of grid column `ix`.
    fn col(&self, ix: usize) -> Self::Col;
    /// The key of grid row `iy`.
    fn row(&self, iy: usize) -> Self::Row;
    /// The value of the grid point of `row` and `col` (`None`: none, drawn grey).
    fn at(&self, row: Self::Row, col: Self::Col) -> Option<Self::Value>;
}

/// The cells of a [`Raster`] over `grid`: grid point (ix, iy) reads cell
/// (ix cx / nx, iy cy / ny); NaN (no pose in the cell) is no value.
struct RasterValues<'a> {
    raster: &'a Raster,
    grid: &'a Grid,
}

impl GridValues for RasterValues<'_> {
    type Col = usize;
    type Row = usize;
    type Value = f32;
    fn col(&self, ix: usize) -> usize {
        ix * self.raster.cx / self.grid.x.n
    }
    fn row(&self, iy: usize) -> usize {
        iy * self.raster.cy / self.grid.y.n * self.raster.cx
    }
    fn at(&self, row: usize, col: usize) -> Option<f32> {
        let v = self
            .raster
            .values
            .get(row + col)
            .copied()
            .unwrap_or(f32::NAN);
        (!v.is_nan()).then_some(v)
    }
}

/// Per-pose values of a map (or of a shard's part of it, from pose index `start`):
/// grid point (ix, iy) is pose iy nx + ix; `none` marks a pose without a value.
struct PoseValues<'a, T> {
    values: &'a [T],
    nx: usize,
    start: usize,
    none: T,
}

impl<T: Copy + PartialEq> GridValues for PoseValues<'_, T> {
    type Col = usize;
    type Row = usize;
    type Value = T;
    fn col(&self, ix: usize) -> usize {
        ix
    }
    fn row(&self, iy: usize) -> usize {
        iy * self.nx
    }
    fn at(&self, row: usize, col: usize) -> Option<T> {
        (row + col)
            .checked_sub(self.start)
            .and_then(|k| self.values.get(k))
            .copied()
            .filter(|&v| v != self.none)
    }
}

/// The values of a function of (ix, iy).
struct FnValues<'a>(&'a dyn Fn(usize, usize) -> Option<u32>);

impl GridValues for FnValues<'_> {
    type Col = usize;
    type Row = usize;
    type Value = u32;
    fn col(&self, ix: usize) -> usize {
        ix
    }
    fn row(&self, iy: usize) -> usize {
        iy
    }
    fn at(&self, iy: usize, ix: usize) -> Option<u32> {
        (self.0)(ix, iy)
    }
}

/// The values of `G` mapped by `F` (`None`: no value).
struct Mapped<G, F>(G, F);

impl<G: GridValues, U, F: Fn(G::Value) -> Option<U>> GridValues for Mapped<G, F> {
    type Col = G::Col;
    type Row = G::Row;
    type Value = U;
    fn col(&self, ix: usize) -> G::Col {
        self.0.col(ix)
    }
    fn row(&self, iy: usize) -> G::Row {
        self.0.row(iy)
    }
    fn at(&self, row: G::Row, col: G::Col) -> Option<U> {
        self.0.at(row, col).and_then(&self.1)
    }
}

/// The axes of a heatmap's plane on `root` (in m: the grid and the base points with a
/// margin; `title`'s first line above, its second as the caption), then `pixels` (the
/// grid's colours, drawn on `root` inside the chart's plotting area), then on top the
/// convex hull of the base points and the points A_i.
fn plane_frame<DB: DrawingBackend>(
    path: &Path,
    root: &DrawingArea<DB, plotters::coord::Shift>,
    grid: &Grid,
    base: &[[f64; 2]],
    title: &str,
    pixels: impl FnOnce(&PlaneChart<'_, DB>) -> Result<()>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = PlotError::draw(path);
    let mut xs = vec![grid.x.min, grid.x.max];
    let mut ys = vec![grid.y.min, grid.y.max];
    for b in base {
        xs.push(b[0]);
        ys.push(b[1]);
    }
    let lohi = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let ((x0, x1), (y0, y1)) = (lohi(&xs), lohi(&ys));
    let margin = 0.05 * ((x1 - x0).max(y1 - y0)).max(1e-3);
    let (title, sub) = title.split_once('\n').unwrap_or((title, ""));
    let (top, body) = root.split_vertically(34);
    top.titled(title, ("sans-serif", 22)).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&body)
        .caption(sub, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - margin)..(x1 + margin), (y0 - margin)..(y1 + margin))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))?;
    pixels(&chart)?;
    // The base: the convex hull of the attachment points A_i (their leg order need not go
    // round it), then the points.
    let pts: Vec<(f64, f64)> = base.iter().map(|b| (b[0], b[1])).collect();
    chart
        .draw_series(std::iter::once(PathElement::new(
            hull(&pts),
            BLACK.stroke_width(2),
        )))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(base.iter().enumerate().map(|(i, b)| {
            EmptyElement::at((b[0], b[1]))
                + TriangleMarker::new((0, 0), 8, BLACK.filled())
                + Text::new(format!("A{}", i + 1), (8, -18), ("sans-serif", 16))
        }))
        .map_err(|e| err(&e))?;
    Ok(())
}

/// The chart of [`plane_frame`] (axes in m).
type PlaneChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Which grid point each pixel of a plane's plotting area shows (`None`: outside the
/// plotting area or the grid): the Cartesian coordinates unmap x and y apart, so the grid
/// column of each pixel column and the grid row of each pixel row are found once, not
/// once per pixel.
struct PixelCells {
    /// The plotting area's pixel columns and rows.
    xr: std::ops::Range<i32>,
    yr: std::ops::Range<i32>,
    /// Per pixel column of `xr`, the grid column it shows.
    cols: Vec<Option<usize>>,
    /// Per pixel row of `yr`, the grid row it shows.
    rows: Vec<Option<usize>>,
}

impl PixelCells {
    /// The pixels of `chart`'s plotting area on `grid` (its x and y axes, the grid points
    /// at the centres of their cells); `None` when no pixel unmaps into the chart.
    fn of<DB: DrawingBackend>(chart: &PlaneChart<'_, DB>, grid: &Grid) -> Option<Self> {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let spec = chart.as_coord_spec().clone();
        let span = |a: &parafault::map::Axis| {
            if a.n > 1 {
                (a.max - a.min) / (a.n - 1) as f64
            } else {
                1.0
            }
        };
        let (dx, dy) = (span(&grid.x), span(&grid.y));
        let rt = |i: i32, j: i32| {
            plotters::coord::ReverseCoordTranslate::reverse_translate(&spec, (i, j))
        };
        let cell = |f: f64, n: usize| {
            (f >= -0.5 && f <= n as f64 - 0.5).then(|| (f.round().max(0.0) as usize).min(n - 1))
        };
        let j0 = (yr.start..yr.end).find(|&j| (xr.start..xr.end).any(|i| rt(i, j).is_some()))?;
        let i0 = (xr.start..xr.end)
            .find(|&i| rt(i, j0).is_some())
            .unwrap_or(xr.start);
        let cols = (xr.start..xr.end)
            .map(|i| rt(i, j0).and_then(|(x, _)| cell((x - grid.x.min) / dx, grid.x.n)))
            .collect();
        let rows = (yr.start..yr.end)
            .map(|j| rt(i0, j).and_then(|(_, y)| cell((y - grid.y.min) / dy, grid.y.n)))
            .collect();
        Some(PixelCells { xr, yr, cols, rows })
    }
}

/// Draws the plane of a heatmap on the left 820 pixels of `root`: the axes in m (the grid
/// and the base points with a margin), one pixel colour per grid point, `colour` of its
/// value in `values` (no value or `None`: grey), the convex hull of the base points and
/// the points A_i.
fn plane<DB: DrawingBackend, G: GridValues>(
    path: &Path,
    root: &DrawingArea<DB, plotters::coord::Shift>,
    grid: &Grid,
    base: &[[f64; 2]],
    title: &str,
    values: &G,
    colour: impl Fn(G::Value) -> Option<RGBColor>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    plane_frame(path, root, grid, base, title, |chart| {
        let err = PlotError::draw(path);
        let grey = RGBColor(200, 200, 200);
        if let Some(cells) = PixelCells::of(chart, grid) {
            let PixelCells { xr, yr, cols, rows } = cells;
            // the runs of consecutive pixel columns inside the grid, (first, end) indices
            // into `cols` (one run unless the unmapping is not monotone)
            let mut runs: Vec<(usize, usize)> = Vec::new();
            for (k, ix) in cols.iter().enumerate() {
                match (ix, runs.last_mut()) {
                    (None, _) => {}
                    (Some(_), Some((_, e))) if *e == k => *e = k + 1,
                    (Some(_), _) => runs.push((k, k + 1)),
                }
            }
            // the colours (RGB bytes) of the pixel row of grid row `iy`: neighbouring pixels,
            // and neighbouring pixel rows, mostly show the same grid point, whose colour is
            // then asked once; the row is copied into the picture run by run (a bitmap blit:
            // each pixel written once, as a pixel of full opacity would be)
            // the spans of consecutive pixel columns of one grid column within the runs,
            // (column key, first, end)
            let mut spans: Vec<(G::Col, usize, usize, usize)> = Vec::new();
            for &(s, e) in &runs {
                for (k, ix) in cols.iter().enumerate().take(e).skip(s) {
                    let Some(ix) = *ix else { continue };
                    match spans.last_mut() {
                        Some((_, last, _, end)) if *last == ix && *end == k => *end = k + 1,
                        _ => spans.push((values.col(ix), ix, k, k + 1)),
                    }
                }
            }
            let mut row: Vec<u8> = vec![0; 3 * cols.len()];
            let mut row_of: Option<usize> = None;
            for (j, iy) in (yr.start..yr.end).zip(&rows) {
                let Some(iy) = *iy else { continue };
                if row_of != Some(iy) {
                    let r = values.row(iy);
                    for &(c, _, s, e) in &spans {
                        let RGBColor(cr, cg, cb) =
                            values.at(r, c).and_then(&colour).unwrap_or(grey);
                        for px in row[3 * s..3 * e].chunks_exact_mut(3) {
                            px.copy_from_slice(&[cr, cg, cb]);
                        }
                    }
                    row_of = Some(iy);
                }
                for &(s, e) in &runs {
                    let at = (xr.start + s as i32, j);
                    let size = ((e - s) as u32, 1);
                    let bitmap =
                        BitMapElement::<(i32, i32)>::with_ref(at, size, &row[3 * s..3 * e])
                            .ok_or_else(|| err(&"pixel row shorter than its run"))?;
                    root.draw(&bitmap).map_err(|e| err(&e))?;
                }
            }
        }
        Ok(())
    })
}

/// A heatmap of a continuous measure: `raster` values, log10 (non-positive values at
/// `lo`), on the viridis scale from `lo` to `hi`, with a colour bar labelled `bar`.
fn heatmap(
    path: &Path,
    raster: &Raster,
    grid: &Grid,
    base: &[[f64; 2]],
    title: &str,
    bar: &str,
    (lo, hi): (f64, f64),
) -> Result<()> {
    init_fonts();
    let err = PlotError::draw(path);
    // the picture starts white (`png_file`): no fill
    png_file(path, (960, 760), |root| {
        let (left, right) = root.split_horizontally(820);
        let shift = LogColours::shift_for((lo, hi));
        let mut buckets = vec![0u32; LogColours::len(shift)];
        let colours = LogColours::new(
            (lo, hi),
            shift,
            std::cell::Cell::from_mut(buckets.as_mut_slice()).as_slice_of_cells(),
        );
        let cells = RasterValues { raster, grid };
        plane(path, &left, grid, base, title, &cells, |v| colours.get(v))?;
        let (blo, bhi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, lo + 0.5)
        };
        let mut cb = ChartBuilder::on(&right)
            .margin_top(84)
            .margin_bottom(57)
            .margin_right(8)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, blo..bhi)
            .map_err(|e| err(&e))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(bar)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
        let steps = 200;
        cb.draw_series((0..steps).map(|k| {
            let a = blo + (bhi - blo) * k as f64 / steps as f64;
            let b = blo + (bhi - blo) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour((a - blo) / (bhi - blo)).filled(),
            )
        }))
        .map_err(|e| err(&e))?;
        Ok(())
    })
}

/// A heatmap of a count from 0 to `max`: one colour per integer (`count_at`; `None`
/// grey), the colour bar one block per count labelled with the counts (at most about 20
/// labels; past 256 counts the blocks blend into a gradient).
pub fn count_heatmap(
    path: &Path,
    grid: &Grid,
    base: &[[f64; 2]],
    title: &str,
    bar: &str,
    max: u32,
    count_at: &dyn Fn(usize, usize) -> Option<u32>,
) -> Result<()> {
    labelled_heatmap(path, grid, base, title, bar, max, &FnValues(count_at), None)
}

/// The heatmaps of `map --wrench`: `wrench_feasible.png` (where W is held within the
/// bounds: yes / no) and per `--modes` mode `tolerant_wrench_<mode>.png` (per pose the
/// single failures of the mode after which W is still held, on the discrete scale of
/// [`count_heatmap`]: the tolerant part is the top colour), grey where the pose has no
/// result (unreachable) or lies outside the shard (`start`: first pose index). `context`:
/// the second title line (model, pose, W).
pub fn wrench_heatmaps(
    dir: &Path,
    w: &WrenchColumns,
    grid: &Grid,
    base: &[[f64; 2]],
    start: usize,
    context: &str,
) -> Result<()> {
    let held = Mapped(
        PoseValues {
            values: &w.held,
            nx: grid.x.n,
            start,
            none: WrenchColumns::NONE,
        },
        |v: u8| Some(u32::from(v)),
    );
    let yes_no: &[&str] = &["no", "yes"];
    labelled_heatmap(
        &dir.join("wrench_feasible.png"),
        grid,
        base,
        &format!("wrench-feasible workspace: W held within the effort/tension bounds\n{context}"),
        "W held within the bounds",
        1,
        &held,
        Some(yes_no),
    )?;
    for m in &w.modes {
        // The count per pose: the tolerant part (every single failure survived) is the
        // top colour, the rest shows how many of them are.
        let counts = PoseValues {
            values: &m.counts,
            nx: grid.x.n,
            start,
            none: u32::MAX,
        };
        labelled_heatmap(
            &dir.join(format!("tolerant_wrench_{}.png", m.name)),
            grid,
            base,
            &format!(
                "single '{}' failures after which W is still held (tolerant: all {})\n{context}",
                m.name, m.singles
            ),
            &format!(
                "single '{}' failures with W held (of {})",
                m.name, m.singles
            ),
            m.singles,
            &counts,
            None,
        )?;
    }
    Ok(())
}

/// [`count_heatmap`], the colour bar's blocks labelled `labels[k]` instead of the counts
/// when given (one label per count from 0 to `max`).
#[allow(clippy::too_many_arguments)]
fn labelled_heatmap<G: GridValues<Value = u32>>(
    path: &Path,
    grid: &Grid,
    base: &[[f64; 2]],
    title: &str,
    bar: &str,
    max: u32,
    counts: &G,
    labels: Option<&[&str]>,
) -> Result<()> {
    init_fonts();
    let err = PlotError::draw(path);
    // the picture starts white (`png_file`): no fill
    png_file(path, (960, 760), |root| {
        let (left, right) = root.split_horizontally(820);
        let n = max.max(1) as f64;
        let discrete = |k: u32| colour(k as f64 / n);
        // the colour of every count up to `max` (at most 4096 of them), computed once
        let table: Vec<RGBColor> = (0..=max.min(4096)).map(discrete).collect();
        let at = |k: u32| {
            Some(match table.get(k as usize) {
                Some(&c) => c,
                None => discrete(k),
            })
        };
        plane(path, &left, grid, base, title, counts, at)?;
        let top = max as f64 + 0.5;
        let every = (max / 20).max(1);
        let mut cb = ChartBuilder::on(&right)
            .margin_top(84)
            .margin_bottom(57)
            .margin_right(8)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, -0.5..top)
            .map_err(|e| err(&e))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels((max / every) as usize + 2)
            .y_label_formatter(&|v| {
                let k = v.round();
                if (v - k).abs() < 1e-9 && k >= 0.0 && (k as u32).is_multiple_of(every) {
                    match labels.and_then(|l| l.get(k as usize)) {
                        Some(t) => t.to_string(),
                        None => format!("{}", k as u64),
                    }
                } else {
                    String::new()
                }
            })
            .y_desc(bar)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
        let blocks = max.min(4096);
        let step = if max > blocks {
            max as f64 / blocks as f64
        } else {
            1.0
        };
        cb.draw_series((0..=blocks).map(|b| {
            let at = b as f64 * step;
            let k = (at.round() as u32).min(max);
            Rectangle::new(
                [(0.0, at - 0.5), (1.0, (at - 0.5 + step).min(top))],
                discrete(k).filled(),
            )
        }))
        .map_err(|e| err(&e))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `colour` as it was written before (libm `floor` and `round`): the reference.
    fn colour_reference(t: f64) -> RGBColor {
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        } * 4.0;
        let i = (t.floor() as usize).min(3);
        let f = t - i as f64;
        let (a, b) = (STOPS[i], STOPS[i + 1]);
        let m = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
        RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
    }

    /// The sigma_min colour of raster value `v` as `heatmap` computed it before.
    fn sigma_reference(v: f32, (lo, hi): (f64, f64)) -> Option<RGBColor> {
        let v = v as f64;
        if v.is_nan() {
            return None;
        }
        let t = if v > 0.0 { v.log10() } else { lo };
        Some(colour_reference(if hi > lo {
            (t - lo) / (hi - lo)
        } else {
            0.5
        }))
    }

    use crate::test_rng::Rng;

    #[test]
    fn round_u8_is_round_then_the_saturating_cast_on_every_value_class() {
        let mut xs: Vec<f64> = vec![
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0,
            -f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            4_503_599_627_370_496.0,
            4_503_599_627_370_495.5,
            4_503_599_627_370_497.0,
            9_007_199_254_740_993.0,
            1e300,
            255.0,
            255.49999999999997,
            255.5,
            256.0,
            1e3,
            -0.5,
            -0.49999999999999994,
            -1.5,
            -255.5,
            0.49999999999999994,
        ];
        // every half, integer and their neighbours up to 300
        for k in 0..=600 {
            let h = k as f64 * 0.5;
            xs.extend([
                h,
                h.next_up(),
                h.next_down(),
                -h,
                (-h).next_up(),
                (-h).next_down(),
            ]);
        }
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for _ in 0..200_000 {
            xs.push(rng.unit() * 300.0 - 20.0);
            xs.push(f64::from_bits(rng.next()));
        }
        for &x in &xs {
            assert_eq!(
                round_u8(x),
                x.round() as u8,
                "x = {x:e} ({:#x})",
                x.to_bits()
            );
        }
    }

    #[test]
    fn colour_without_libm_is_the_colour_of_the_reference_formula() {
        let mut ts: Vec<f64> = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            -1e-300,
            1.0,
            1.0 + f64::EPSILON,
            2.0,
            -3.0,
            f64::MAX,
            f64::MIN_POSITIVE,
        ];
        for q in 0..=4 {
            let b = q as f64 / 4.0;
            ts.extend([b, b.next_up(), b.next_down()]);
        }
        // dense: every 1/4096 step and its neighbours, then random points
        for k in 0..=4096 {
            let t = k as f64 / 4096.0;
            ts.extend([t, t.next_up(), t.next_down()]);
        }
        let mut rng = Rng(7);
        for _ in 0..200_000 {
            ts.push(rng.unit() * 1.2 - 0.1);
        }
        for &t in &ts {
            assert_eq!(colour(t), colour_reference(t), "t = {t:e}");
            let (i, c) = ramp(t);
            assert_eq!(c, colour_reference(t));
            assert!(i <= 3);
        }
    }

    /// `LogColours::get` of `v` over the scale `range` equals the formula.
    fn check_log_colours(range: (f64, f64), values: &[f32]) {
        let shift = LogColours::shift_for(range);
        let mut raw = vec![0u32; LogColours::len(shift)];
        let t = LogColours::new(
            range,
            shift,
            std::cell::Cell::from_mut(raw.as_mut_slice()).as_slice_of_cells(),
        );
        for &v in values {
            // twice: the first classifies the bucket, the second reads the table
            for _ in 0..2 {
                assert_eq!(
                    t.get(v),
                    sigma_reference(v, range),
                    "v = {v:e} ({:#x}), range {range:?}, shift {shift}",
                    v.to_bits()
                );
            }
        }
        assert!(
            raw.iter().any(|&e| e & UNIFORM != 0),
            "some bucket of {range:?} is of one colour"
        );
    }

    #[test]
    fn log_colour_table_is_the_formula_on_every_value_class() {
        let ranges: [(f64, f64); 6] = [
            // W1's sigma_min range, a narrow one, an empty one (hi = lo), the default
            // (-6, 0), a very wide one and one with lo > hi
            (-3.313_592_754_938_124, 0.104_853_299_384_215_88),
            (-0.2, -0.19),
            (-1.0, -1.0),
            (-6.0, 0.0),
            (-44.0, 38.0),
            (1.0, -1.0),
        ];
        let mut vs: Vec<f32> = vec![
            0.0,
            -0.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(0x007F_FFFF),
            f32::MAX,
            f32::MIN,
            -1.0,
            -1e-30,
            1.0,
        ];
        // every 3,001st bit pattern of each sign (more than 1.4 million values: subnormal,
        // normal, infinite, NaN)
        let mut b = 0u32;
        while let Some(next) = b.checked_add(3001) {
            vs.push(f32::from_bits(b));
            b = next;
        }
        let mut rng = Rng(11);
        for &(lo, hi) in &ranges {
            let mut more = vs.clone();
            // every f32 near the colour steps of the range: the values of the scale's
            // 4096 quantiles and their neighbours, and random values over the range
            // (with a margin)
            let (a, z) = (lo.min(hi) - 0.5, lo.max(hi) + 0.5);
            for k in 0..=4096 {
                let v = 10f64.powf(a + (z - a) * k as f64 / 4096.0) as f32;
                let bits = v.to_bits();
                more.extend((bits.saturating_sub(3)..=bits.saturating_add(3)).map(f32::from_bits));
            }
            for _ in 0..100_000 {
                more.push(10f64.powf(a + (z - a) * rng.unit()) as f32);
            }
            check_log_colours((lo, hi), &more);
        }
    }

    #[test]
    fn every_f32_of_a_bucket_has_the_colour_of_its_class() {
        // every value of a few thousand buckets across W1's range, each bucket whole
        let range = (-3.313_592_754_938_124, 0.104_853_299_384_215_88);
        let shift = LogColours::shift_for(range);
        let start = (10f32.powf(-3.4).to_bits()) >> shift;
        let mut values = Vec::new();
        for k in (start..start + 3000).step_by(7) {
            values.extend((k << shift..(k + 1) << shift).map(f32::from_bits));
        }
        check_log_colours(range, &values);
    }

    /// `plane`'s pixels as they were drawn before: one `draw_pixel` per pixel, one
    /// `colour_at` per run (in the same frame, [`plane_frame`]).
    fn plane_reference<DB: DrawingBackend>(
        path: &Path,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        grid: &Grid,
        base: &[[f64; 2]],
        title: &str,
        colour_at: &dyn Fn(usize, usize) -> Option<RGBColor>,
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        plane_frame(path, root, grid, base, title, |chart| {
            let err = PlotError::draw(path);
            let grey = RGBColor(200, 200, 200);
            if let Some(cells) = PixelCells::of(chart, grid) {
                let PixelCells { xr, yr, cols, rows } = cells;
                // the colours of the pixel row of grid row `iy`: neighbouring pixels, and
                // neighbouring pixel rows, mostly show the same grid point, whose colour is then
                // asked once
                let mut row: Vec<RGBColor> = vec![grey; cols.len()];
                let mut row_of: Option<usize> = None;
                for (j, iy) in (yr.start..yr.end).zip(&rows) {
                    let Some(iy) = *iy else { continue };
                    if row_of != Some(iy) {
                        let mut last: Option<(usize, RGBColor)> = None;
                        for (c, ix) in row.iter_mut().zip(&cols) {
                            let Some(ix) = *ix else { continue };
                            *c = match last {
                                Some((k, c)) if k == ix => c,
                                _ => {
                                    let c = colour_at(ix, iy).unwrap_or(grey);
                                    last = Some((ix, c));
                                    c
                                }
                            };
                        }
                        row_of = Some(iy);
                    }
                    for ((i, ix), c) in (xr.start..xr.end).zip(&cols).zip(&row) {
                        if ix.is_some() {
                            root.draw_pixel((i, j), c).map_err(|e| err(&e))?;
                        }
                    }
                }
            }
            Ok(())
        })
    }

    /// `plane` drawn into a 960 x 760 picture (left part, as the heatmaps do).
    fn picture(
        draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>),
    ) -> Vec<u8> {
        init_fonts();
        let mut px = vec![0u8; 960 * 760 * 3];
        {
            let root = BitMapBackend::with_buffer(&mut px, (960, 760)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let (left, _) = root.split_horizontally(820);
            draw(&left);
            root.present().unwrap();
        }
        px
    }

    #[test]
    fn plane_pixels_are_those_of_the_per_pixel_reference() {
        let path = Path::new("test.png");
        let base = [[-1.0, 0.5], [1.2, 0.4], [0.1, -1.1]];
        let title = "title\nsub";
        let mut rng = Rng(3);
        for &(nx, ny, x0, x1, y0, y1) in &[
            (1000, 1000, -1.5, 1.5, -1.2, 1.2),
            (200, 150, -1.5, 1.5, -1.2, 1.2),
            (7, 5, -1.5, 1.5, -1.2, 1.2),
            (1, 300, 0.3, 0.3, -1.2, 1.2),
            (300, 1, -1.5, 1.5, 0.1, 0.1),
            (1, 1, 0.3, 0.3, 0.1, 0.1),
            (2000, 3, -0.2, 0.2, -0.2, 0.2),
        ] {
            let grid = Grid {
                x: parafault::map::Axis::new(x0, x1, nx).unwrap(),
                y: parafault::map::Axis::new(y0, y1, ny).unwrap(),
            };
            // a smooth field over six decades, with empty cells, zeros, negatives and
            // infinities
            let mut raster = Raster::new(&grid, 800);
            let (cx, cy) = (raster.cx, raster.cy);
            for j in 0..cy {
                for i in 0..cx {
                    let (u, w) = (i as f64 / cx as f64, j as f64 / cy as f64);
                    let r = rng.unit();
                    raster.values[j * cx + i] = if r < 0.02 {
                        f32::NAN
                    } else if r < 0.03 {
                        0.0
                    } else if r < 0.035 {
                        -1.0
                    } else if r < 0.037 {
                        f32::INFINITY
                    } else {
                        10f64.powf(-5.0 + 6.0 * (u * u + w * 0.7 + 0.1 * (9.0 * u).sin())) as f32
                    };
                }
            }
            let range = (-4.6, 0.8);
            let shift = LogColours::shift_for(range);
            let mut raw = vec![0u32; LogColours::len(shift)];
            let colours = LogColours::new(
                range,
                shift,
                std::cell::Cell::from_mut(raw.as_mut_slice()).as_slice_of_cells(),
            );
            let new = picture(|a| {
                let cells = RasterValues {
                    raster: &raster,
                    grid: &grid,
                };
                plane(path, a, &grid, &base, title, &cells, |v| colours.get(v)).unwrap();
            });
            let old = picture(|a| {
                let at = |ix: usize, iy: usize| {
                    sigma_reference(
                        raster.get(ix * raster.cx / grid.x.n, iy * raster.cy / grid.y.n),
                        range,
                    )
                };
                plane_reference(path, a, &grid, &base, title, &at).unwrap();
            });
            assert!(new == old, "sigma pixels of the {nx} x {ny} grid");
            // a count per pose of a shard starting at pose 5, with poses without a count
            let counts: Vec<u32> = (0..nx * ny)
                .map(|_| match rng.next() % 40 {
                    0 => u32::MAX,
                    k => (k % 31) as u32,
                })
                .collect();
            let max = 30u32;
            let table: Vec<RGBColor> = (0..=max).map(|k| colour(k as f64 / 30.0)).collect();
            let new = picture(|a| {
                let v = PoseValues {
                    values: &counts,
                    nx,
                    start: 5,
                    none: u32::MAX,
                };
                plane(path, a, &grid, &base, title, &v, |k| {
                    table.get(k as usize).copied()
                })
                .unwrap();
            });
            let old = picture(|a| {
                let at = |ix: usize, iy: usize| match (iy * nx + ix)
                    .checked_sub(5)
                    .and_then(|k| counts.get(k))
                {
                    Some(&k) if k != u32::MAX => Some(colour_reference(k as f64 / 30.0)),
                    _ => None,
                };
                plane_reference(path, a, &grid, &base, title, &at).unwrap();
            });
            assert!(new == old, "count pixels of the {nx} x {ny} grid");
            assert!(
                new.chunks_exact(3).any(|p| p == [200, 200, 200]),
                "some grey"
            );
        }
    }
}

//! Plots of maps over N-D grids (`map --grid` with more than two varying axes):
//! `fault_tolerant_by_axis.png`, one panel per varying axis with the fraction of the
//! poses at each value of the axis that are reachable and fault tolerant to any single
//! jam (the `workspace.marginals` of summary.json), and `heatmaps_by_<axis>.png`, the
//! small multiples: per point of the slowest varying axis other than x and y (at most
//! [`MAX_PANELS`](parafault::map::accum::MAX_PANELS) = 12, evenly spaced beyond that, as
//! the title says) an x-y heatmap of the fraction of the poses in each cell, over every
//! other axis, that are fault tolerant to any single jam (grey: no reachable pose), all
//! on one colour scale from 0 to 1 ([`parafault::map::accum::Panels`]).

use std::path::Path;

use parafault::map::accum::{MapStats, Panels};
use parafault::map::grid::{coordinate_names, is_angle};
use parafault::map::PoseGrid;
use plotters::prelude::*;

use super::fonts::init_fonts;
use super::map::colour;
use super::{png_file, PlotError};

type Result<T, E = PlotError> = std::result::Result<T, E>;

/// Most panels of `fault_tolerant_by_axis.png` (a grid has at most 6 axes).
pub const MAX_PANELS: usize = 6;

/// Draws the plots of an N-D map into `dir`: [`marginal_plot`] and [`small_multiples`]
/// (each only when the grid has what it shows).
///
/// # Errors
///
/// A file that cannot be drawn or written ([`PlotError::Draw`]).
pub fn nd_plots(dir: &Path, s: &MapStats, grid: &PoseGrid, dim: usize) -> Result<()> {
    marginal_plot(dir, s, grid, dim)?;
    if let Some(p) = &s.panels {
        small_multiples(dir, p, grid, dim)?;
    }
    Ok(())
}

/// Columns of the small multiples.
const PANEL_COLUMNS: usize = 4;

/// A value of coordinate `coord` as text, in degrees for angles.
fn value_text(dim: usize, coord: usize, v: f64) -> String {
    let (v, unit) = if is_angle(dim, coord) {
        (v.to_degrees(), "deg")
    } else {
        (v, "m")
    };
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    let t = if t == "-0" { "0" } else { t };
    format!("{t} {unit}")
}

/// The file name of the small multiples over the panel axis named `name`.
pub fn small_multiples_name(name: &str) -> String {
    format!("heatmaps_by_{name}.png")
}

/// Draws `heatmaps_by_<axis>.png` into `dir` from the small multiples `p` of `grid`
/// (task dimension `dim`): one x-y panel per drawn point of the panel axis, each cell
/// coloured by its single-fault-tolerant fraction (0 to 1, the same scale in every panel,
/// a colour bar at the right), grey where no pose is reachable.
///
/// # Errors
///
/// A file that cannot be drawn or written ([`PlotError::Draw`]).
pub fn small_multiples(dir: &Path, p: &Panels, grid: &PoseGrid, dim: usize) -> Result<()> {
    let (Some(ax), Some(gx), Some(gy)) =
        (grid.axes().get(p.axis), grid.axis_of(0), grid.axis_of(1))
    else {
        return Ok(());
    };
    let names = coordinate_names(dim);
    let name = names.get(ax.coord).copied().unwrap_or("axis");
    init_fonts();
    let path = dir.join(small_multiples_name(name));
    let err = PlotError::draw(&path);
    let n = p.points.len();
    let cols = n.clamp(1, PANEL_COLUMNS);
    let rows = n.div_ceil(cols);
    let (pw, ph) = (300u32, 280u32);
    png_file(
        &path,
        (pw * cols as u32 + 90, ph * rows as u32 + 60),
        |root| {
            root.fill(&WHITE).map_err(|e| err(&e))?;
            let subset = if n < ax.axis.n {
                format!("{n} of the {} values of {name}, evenly spaced", ax.axis.n)
            } else {
                format!("each value of {name}")
            };
            let root = root
        .titled(
            &format!(
                "fraction of the poses fault tolerant to any single failure (over the other axes), {subset}"
            ),
            ("sans-serif", 17),
        )
        .map_err(|e| err(&e))?;
            let (body, bar) = root.split_horizontally(pw * cols as u32);
            let panels = body.split_evenly((rows, cols));
            let grey = RGBColor(200, 200, 200);
            // the plane from half a grid step before the first point to half after the last,
            // split into the cells of the panels
            let half = |a: &parafault::map::Axis| (a.max - a.min) / (a.n - 1).max(1) as f64 / 2.0;
            let (x0, x1) = (gx.min - half(gx), gx.max + half(gx));
            let (y0, y1) = (gy.min - half(gy), gy.max + half(gy));
            let (dx, dy) = ((x1 - x0) / p.cx as f64, (y1 - y0) / p.cy as f64);
            for (k, (panel, &i)) in panels.iter().zip(&p.points).enumerate() {
                let mut chart = ChartBuilder::on(panel)
                    .caption(
                        format!("{name} = {}", value_text(dim, ax.coord, ax.axis.value(i))),
                        ("sans-serif", 15),
                    )
                    .margin(8)
                    .x_label_area_size(32)
                    .y_label_area_size(44)
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(|e| err(&e))?;
                chart
                    .configure_mesh()
                    .disable_mesh()
                    .x_desc("x (m)")
                    .y_desc("y (m)")
                    .x_labels(4)
                    .y_labels(4)
                    .label_style(("sans-serif", 11))
                    .draw()
                    .map_err(|e| err(&e))?;
                let cells = (0..p.cy).flat_map(|j| (0..p.cx).map(move |c| (c, j)));
                chart
                    .draw_series(cells.map(|(c, j)| {
                        let [_, reach, sft] = p.get(k, c, j);
                        let colour = if reach == 0 {
                            grey
                        } else {
                            let [poses, _, _] = p.get(k, c, j);
                            colour(sft as f64 / poses as f64)
                        };
                        let (a, b) = (x0 + c as f64 * dx, y0 + j as f64 * dy);
                        Rectangle::new([(a, b), (a + dx, b + dy)], colour.filled())
                    }))
                    .map_err(|e| err(&e))?;
            }
            // the shared colour scale
            let mut cb = ChartBuilder::on(&bar)
                .margin_top(40)
                .margin_bottom(40)
                .margin_right(8)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(|e| err(&e))?;
            cb.configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_desc("fraction")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(|e| err(&e))?;
            let steps = 100;
            cb.draw_series((0..steps).map(|k| {
                let a = k as f64 / steps as f64;
                let b = (k + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, a), (1.0, b)], colour(a).filled())
            }))
            .map_err(|e| err(&e))?;
            Ok(())
        },
    )
}

/// Draws `fault_tolerant_by_axis.png` into `dir` from the marginals of `s` over `grid`
/// (task dimension `dim`) when more than two axes vary; nothing otherwise.
///
/// # Errors
///
/// A file that cannot be drawn or written ([`PlotError::Draw`]).
pub fn marginal_plot(dir: &Path, s: &MapStats, grid: &PoseGrid, dim: usize) -> Result<()> {
    let varying: Vec<usize> = (0..grid.axes().len())
        .filter(|&k| grid.axes()[k].axis.n > 1)
        .take(MAX_PANELS)
        .collect();
    if varying.len() <= 2 || s.marginals.len() != grid.axes().len() {
        return Ok(());
    }
    init_fonts();
    let path = dir.join("fault_tolerant_by_axis.png");
    let err = PlotError::draw(&path);
    let cols = varying.len().min(3);
    let rows = varying.len().div_ceil(cols);
    png_file(&path, (380 * cols as u32, 300 * rows as u32 + 40), |root| {
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(
                "fraction of the poses at each axis value (over the other axes)",
                ("sans-serif", 20),
            )
            .map_err(|e| err(&e))?;
        let panels = root.split_evenly((rows, cols));
        let names = coordinate_names(dim);
        for (panel, &k) in panels.iter().zip(&varying) {
            let a = &grid.axes()[k];
            let angle = is_angle(dim, a.coord);
            let unit = |v: f64| if angle { v.to_degrees() } else { v };
            let (lo, hi) = (unit(a.axis.min), unit(a.axis.max));
            let name = names.get(a.coord).copied().unwrap_or("?");
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(45)
                .build_cartesian_2d(lo..hi, 0.0..1.05)
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc(format!("{name} ({})", if angle { "deg" } else { "m" }))
                .y_desc("fraction")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| err(&e))?;
            let m = &s.marginals[k];
            let point = |i: usize, c: &[u64; 3], j: usize| {
                let f = if c[0] > 0 {
                    c[j] as f64 / c[0] as f64
                } else {
                    0.0
                };
                (unit(a.axis.value(i)), f)
            };
            for (j, colour, label) in [(1, BLUE, "reachable"), (2, RED, "single fault tolerant")] {
                chart
                    .draw_series(LineSeries::new(
                        m.iter().enumerate().map(|(i, c)| point(i, c, j)),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| err(&e))?
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(|e| err(&e))?;
        }
        Ok(())
    })
}

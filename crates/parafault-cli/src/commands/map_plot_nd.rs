//! Plots of maps over N-D grids (`map --grid` with more than two varying axes):
//! `fault_tolerant_by_axis.png`, one panel per varying axis with the fraction of the
//! poses at each value of the axis that are reachable and fault tolerant to any single
//! jam (the `workspace.marginals` of summary.json). The small multiples of x-y heatmaps
//! per value of the slowest axis are not drawn yet (see the README).

use std::path::Path;

use anyhow::{anyhow, Result};
use parafault::map::accum::MapStats;
use parafault::map::grid::{coordinate_names, is_angle};
use parafault::map::PoseGrid;
use plotters::prelude::*;

use crate::plot::init_fonts;

/// Most panels of `fault_tolerant_by_axis.png` (a grid has at most 6 axes).
pub const MAX_PANELS: usize = 6;

/// Draws `fault_tolerant_by_axis.png` into `dir` from the marginals of `s` over `grid`
/// (task dimension `dim`) when more than two axes vary; nothing otherwise.
///
/// # Errors
///
/// A file that cannot be drawn.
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
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw {}: {e}", path.display());
    let cols = varying.len().min(3);
    let rows = varying.len().div_ceil(cols);
    let root =
        BitMapBackend::new(&path, (380 * cols as u32, 300 * rows as u32 + 40)).into_drawing_area();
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
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

//! Heatmaps of a map (`sigma_min.png`, `recoverable.png`): the fixed-size raster of
//! [`MapStats`] drawn over the x-y plane in metres, the base attachment points A_i of the
//! legs drawn in, and a colour bar with the measure and its unit.

use std::path::Path;

use anyhow::{anyhow, Result};
use parafault::map::accum::{MapStats, Raster};
use parafault::map::Grid;
use plotters::prelude::*;

use crate::plot::init_fonts;

/// A viridis-like colour for `t` in [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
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

/// Writes both heatmaps into `dir`, on two threads when `threads` is at least 2.
pub fn heatmaps(
    dir: &Path,
    s: &MapStats,
    grid: &Grid,
    base: &[[f64; 2]],
    sets: usize,
    threads: usize,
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
            "worst sigma_min of J_f over single joint failures",
            "log10 sigma_min (J entries in m and 1)",
            (lo, hi),
            true,
        )
    };
    let recoverable = || {
        heatmap(
            &dir.join("recoverable.png"),
            &s.n_full_raster,
            grid,
            base,
            "fully recoverable failure sets per pose",
            &format!("failure sets fully recovered (of {sets})"),
            (0.0, sets as f64),
            false,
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
        other
            .join()
            .map_err(|_| anyhow!("the drawing thread panicked"))?
            .and(r)
    })
}

#[allow(clippy::too_many_arguments)]
fn heatmap(
    path: &Path,
    raster: &Raster,
    grid: &Grid,
    base: &[[f64; 2]],
    title: &str,
    bar: &str,
    (lo, hi): (f64, f64),
    log: bool,
) -> Result<()> {
    init_fonts();
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw {}: {e}", path.display());
    let root = BitMapBackend::new(path, (960, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (left, right) = root.split_horizontally(820);
    // Plot range: the grid and the base points, with a margin.
    let mut xs = vec![grid.x.min, grid.x.max];
    let mut ys = vec![grid.y.min, grid.y.max];
    for b in base {
        xs.push(b[0]);
        ys.push(b[1]);
    }
    let (x0, x1) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (y0, y1) = ys
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let m = 0.05 * ((x1 - x0).max(y1 - y0)).max(1e-3);
    let mut chart = ChartBuilder::on(&left)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - m)..(x1 + m), (y0 - m)..(y1 + m))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))?;
    let area = chart.plotting_area();
    let (xr, yr) = area.get_pixel_range();
    let (px0, px1, py0, py1) = (xr.start, xr.end, yr.start, yr.end);
    let spec = chart.as_coord_spec().clone();
    let span = |a: &parafault::map::Axis| {
        if a.n > 1 {
            (a.max - a.min) / (a.n - 1) as f64
        } else {
            1.0
        }
    };
    let (dx, dy) = (span(&grid.x), span(&grid.y));
    let grey = RGBColor(200, 200, 200);
    for i in px0..px1 {
        for j in py0..py1 {
            let Some((x, y)) =
                plotters::coord::ReverseCoordTranslate::reverse_translate(&spec, (i, j))
            else {
                continue;
            };
            let fx = (x - grid.x.min) / dx;
            let fy = (y - grid.y.min) / dy;
            if fx < -0.5 || fy < -0.5 || fx > grid.x.n as f64 - 0.5 || fy > grid.y.n as f64 - 0.5 {
                continue;
            }
            let ix = (fx.round().max(0.0) as usize).min(grid.x.n - 1);
            let iy = (fy.round().max(0.0) as usize).min(grid.y.n - 1);
            let v = raster.get(ix * raster.cx / grid.x.n, iy * raster.cy / grid.y.n) as f64;
            let c = if v.is_nan() {
                grey
            } else {
                let t = if log {
                    if v > 0.0 {
                        v.log10()
                    } else {
                        lo
                    }
                } else {
                    v
                };
                colour(if hi > lo { (t - lo) / (hi - lo) } else { 0.5 })
            };
            root.draw_pixel((i, j), &c).map_err(|e| err(&e))?;
        }
    }
    // The base: attachment points A_i joined in leg order.
    let mut pts: Vec<(f64, f64)> = base.iter().map(|b| (b[0], b[1])).collect();
    if pts.len() > 2 {
        pts.push(pts[0]);
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            pts.clone(),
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
    // Colour bar.
    let (blo, bhi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let mut cb = ChartBuilder::on(&right)
        .margin_top(50)
        .margin_bottom(57)
        .margin_right(8)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, blo..bhi)
        .map_err(|e| err(&e))?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(bar)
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
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// `recoverable_<mode>.png` of `map --modes`: per pose the number of single failures of
/// the mode whose platform verdict is full, on a discrete colour scale (one colour per
/// integer count 0..=singles, the colour bar labelled with the counts); grey where no
/// leg configuration reaches the pose or outside the shard (`start`: first pose index).
pub fn mode_heatmap(
    path: &Path,
    m: &parafault_io::map::ModeColumn,
    grid: &Grid,
    base: &[[f64; 2]],
    start: usize,
) -> Result<()> {
    init_fonts();
    let err = |e: &dyn std::fmt::Display| anyhow!("cannot draw {}: {e}", path.display());
    let root = BitMapBackend::new(path, (960, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (left, right) = root.split_horizontally(820);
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
    let mut chart = ChartBuilder::on(&left)
        .caption(
            format!(
                "single '{}' failures with the platform fully recovered",
                m.name
            ),
            ("sans-serif", 22),
        )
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
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))?;
    let n = m.singles.max(1) as f64;
    let discrete = |k: u32| colour(k as f64 / n);
    let area = chart.plotting_area();
    let (xr, yr) = area.get_pixel_range();
    let spec = chart.as_coord_spec().clone();
    let span = |a: &parafault::map::Axis| {
        if a.n > 1 {
            (a.max - a.min) / (a.n - 1) as f64
        } else {
            1.0
        }
    };
    let (dx, dy) = (span(&grid.x), span(&grid.y));
    let grey = RGBColor(200, 200, 200);
    for i in xr.start..xr.end {
        for j in yr.start..yr.end {
            let Some((x, y)) =
                plotters::coord::ReverseCoordTranslate::reverse_translate(&spec, (i, j))
            else {
                continue;
            };
            let fx = (x - grid.x.min) / dx;
            let fy = (y - grid.y.min) / dy;
            if fx < -0.5 || fy < -0.5 || fx > grid.x.n as f64 - 0.5 || fy > grid.y.n as f64 - 0.5 {
                continue;
            }
            let ix = (fx.round().max(0.0) as usize).min(grid.x.n - 1);
            let iy = (fy.round().max(0.0) as usize).min(grid.y.n - 1);
            let p = iy * grid.x.n + ix;
            let c = match p.checked_sub(start).and_then(|k| m.counts.get(k)) {
                Some(&k) if k != u32::MAX => discrete(k),
                _ => grey,
            };
            root.draw_pixel((i, j), &c).map_err(|e| err(&e))?;
        }
    }
    chart
        .draw_series(base.iter().enumerate().map(|(i, b)| {
            EmptyElement::at((b[0], b[1]))
                + TriangleMarker::new((0, 0), 8, BLACK.filled())
                + Text::new(format!("A{}", i + 1), (8, -18), ("sans-serif", 16))
        }))
        .map_err(|e| err(&e))?;
    // Discrete colour bar: one block per count.
    let top = m.singles as f64 + 0.5;
    let mut cb = ChartBuilder::on(&right)
        .margin_top(50)
        .margin_bottom(57)
        .margin_right(8)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, -0.5..top)
        .map_err(|e| err(&e))?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(m.singles as usize + 2)
        .y_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-9 && *v >= 0.0 {
                format!("{}", v.round() as i64)
            } else {
                String::new()
            }
        })
        .y_desc(format!(
            "single '{}' failures full (of {})",
            m.name, m.singles
        ))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| err(&e))?;
    cb.draw_series((0..=m.singles).map(|k| {
        Rectangle::new(
            [(0.0, k as f64 - 0.5), (1.0, k as f64 + 0.5)],
            discrete(k).filled(),
        )
    }))
    .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

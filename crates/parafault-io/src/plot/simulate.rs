//! Plots of `parafault simulate` (plotters): `path.svg` and `path.png` (desired and
//! actual paths of the platform point P in the base X-Y plane, m, the manipulator at the
//! failure and at the end), `errors.png` (position error in mm and orientation error in
//! deg over time in s, log scale), `joints.png` (joint velocities in m/s or rad/s over
//! time against their limits). [`simulate_plots`] draws all four from the runs kept by
//! [`PlotSamples`].

use std::path::Path as FsPath;

use parafault::joint::JointKind;
use parafault::manipulator::Manipulator;
use parafault::nalgebra::DVector;
use parafault::sim::{Controller, FailureEvent, Path, Sample, Trajectory, TIME_SLACK};
use plotters::prelude::*;

use super::fonts::init_fonts;
use super::{png_file, PlotError};

type Result<T, E = PlotError> = std::result::Result<T, E>;

/// The legend box every plot here uses: white, framed, at `position`, text of `size` px.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    size: u32,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", size))
        .draw()
        .map_err(pe)
}

fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Simulate(e.to_string())
}

/// Colour of a controller's curves.
fn color(c: Controller) -> RGBColor {
    match c {
        Controller::None => RGBColor(214, 39, 40),
        Controller::Paper => RGBColor(31, 119, 180),
        Controller::Optimal => RGBColor(44, 160, 44),
    }
}

fn label(c: Controller) -> &'static str {
    match c {
        Controller::None => "actual, no recovery",
        Controller::Paper => "actual, paper's recovery (sec. 3)",
        Controller::Optimal => "actual, optimal recovery",
    }
}

fn ran<const M: usize>(
    outcomes: &[(Controller, Trajectory<M>)],
) -> Vec<(Controller, &Trajectory<M>)> {
    outcomes.iter().map(|(c, t)| (*c, t)).collect()
}

/// Chain points (x, y) of every leg at joint values `q`.
fn legs_xy<const M: usize>(robot: &Manipulator<M>, q: &[DVector<f64>]) -> Vec<Vec<(f64, f64)>> {
    robot
        .legs()
        .iter()
        .zip(q)
        .map(|(l, qi)| l.points(qi.as_slice()).iter().map(|p| (p.x, p.y)).collect())
        .collect()
}

type XyChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws the legs (when `legs`) and the platform polygon (points B_i) at joint values `q`.
fn draw_manipulator<DB: DrawingBackend, const M: usize>(
    chart: &mut XyChart<'_, DB>,
    robot: &Manipulator<M>,
    q: &[DVector<f64>],
    style: ShapeStyle,
    name: Option<String>,
    legs: bool,
) -> Result<()> {
    let chains = legs_xy(robot, q);
    let mut platform: Vec<(f64, f64)> = chains.iter().filter_map(|p| p.last().copied()).collect();
    if let Some(&p0) = platform.first() {
        platform.push(p0);
    }
    let s = chart
        .draw_series(std::iter::once(PathElement::new(
            platform,
            style.stroke_width(style.stroke_width + 1),
        )))
        .map_err(pe)?;
    if let Some(name) = name {
        s.label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    if legs {
        for pts in &chains {
            chart
                .draw_series(std::iter::once(PathElement::new(pts.clone(), style)))
                .map_err(pe)?;
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, style.filled())))
                .map_err(pe)?;
        }
    }
    Ok(())
}

/// Square ranges around the points, with a margin.
fn square(xs: &[f64], ys: &[f64], margin: f64) -> (f64, f64, f64, f64) {
    let lo = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1, y0, y1) = (lo(xs), hi(xs), lo(ys), hi(ys));
    let span = ((x1 - x0).max(y1 - y0) * (1.0 + margin)).max(1e-3);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    (
        cx - span / 2.0,
        cx + span / 2.0,
        cy - span / 2.0,
        cy + span / 2.0,
    )
}

/// `path.svg` and the same drawing as `path.png` (1600 x 850 px): the base X-Y plane in m
/// (spatial models: the projection on it), equal axis scales; left the whole manipulator
/// (at the failure and at the end of each run), right a close-up of the path; the desired
/// path dashed, each controller's actual path in its colour.
///
/// # Errors
///
/// No run in `outcomes`, a run without samples, or a file that cannot be drawn or
/// written.
pub fn path_plots<const M: usize>(
    svg: &FsPath,
    png: &FsPath,
    robot: &Manipulator<M>,
    path: &Path<M>,
    outcomes: &[(Controller, Trajectory<M>)],
) -> Result<()> {
    init_fonts();
    draw_path(
        SVGBackend::new(svg, (1600, 850)).into_drawing_area(),
        robot,
        path,
        outcomes,
    )?;
    png_file(png, (1600, 850), |root| {
        draw_path(root.clone(), robot, path, outcomes)
    })
}

fn draw_path<DB: DrawingBackend, const M: usize>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    robot: &Manipulator<M>,
    path: &Path<M>,
    outcomes: &[(Controller, Trajectory<M>)],
) -> Result<()> {
    let runs = ran(outcomes);
    let Some((_, first)) = runs.first() else {
        return Err(PlotError::NoRuns);
    };
    let duration = first.samples.last().map_or(0.0, |s| s.t);
    // Desired path, finely sampled from the path itself.
    let desired: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let (c, _) = path.coords(duration * k as f64 / 400.0);
            (c[0], c[1])
        })
        .collect();
    let fail = first.fail_sample();
    // The manipulator shown "before": at the failure, or at the start without failures.
    let (before, before_name) = match fail {
        Some(s) => (s, format!("at the failure (t = {:.2} s)", s.t)),
        None => match first.samples.first() {
            Some(s) => (s, "at the start".to_string()),
            None => return Err(PlotError::EmptyRun),
        },
    };
    let end_name = |c: Controller| match c {
        Controller::None => "at the end, no recovery",
        Controller::Paper => "at the end, paper's recovery",
        Controller::Optimal => "at the end, optimal recovery",
    };
    root.fill(&WHITE).map_err(pe)?;
    let root = root
        .titled(
            &format!(
                "{}: path of the platform point P{}",
                robot.name(),
                if M == 3 {
                    ""
                } else {
                    " (projection on the base X-Y plane)"
                }
            ),
            ("sans-serif", 26),
        )
        .map_err(pe)?;
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let grey = RGBColor(120, 120, 120);
    for (panel, area) in [(0, &left), (1, &right)] {
        let whole = panel == 0;
        let mut xs: Vec<f64> = desired.iter().map(|p| p.0).collect();
        let mut ys: Vec<f64> = desired.iter().map(|p| p.1).collect();
        for (_, t) in &runs {
            xs.extend(t.samples.iter().map(|s| s.actual[0]));
            ys.extend(t.samples.iter().map(|s| s.actual[1]));
        }
        let mut shown: Vec<&[DVector<f64>]> = vec![before.q.as_slice()];
        shown.extend(
            runs.iter()
                .filter_map(|(_, t)| t.samples.last().map(|s| s.q.as_slice())),
        );
        for q in &shown {
            for leg in legs_xy(robot, q) {
                let pts: Vec<(f64, f64)> = if whole {
                    leg
                } else {
                    leg.last().copied().into_iter().collect()
                };
                xs.extend(pts.iter().map(|p| p.0));
                ys.extend(pts.iter().map(|p| p.1));
            }
        }
        let (mut x0, mut x1, y0, mut y1) = square(&xs, &ys, if whole { 0.08 } else { 0.15 });
        if whole {
            // Room at the top for the legend, keeping the axes square.
            let extra = 0.35 * (y1 - y0);
            y1 += extra;
            x0 -= extra / 2.0;
            x1 += extra / 2.0;
        }
        let title = if whole {
            "whole manipulator"
        } else {
            "close-up of the path (platform: the polygon of its joints B_i)"
        };
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(65)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(pe)?;
        draw_manipulator(
            &mut chart,
            robot,
            &before.q,
            grey.stroke_width(2),
            Some(before_name.clone()),
            whole,
        )?;
        for (c, t) in &runs {
            if let Some(s) = t.samples.last() {
                let col = color(*c).mix(0.6);
                draw_manipulator(
                    &mut chart,
                    robot,
                    &s.q,
                    col.stroke_width(1),
                    Some(end_name(*c).into()),
                    whole,
                )?;
            }
        }
        for (c, t) in &runs {
            let col = color(*c);
            chart
                .draw_series(LineSeries::new(
                    t.samples.iter().map(|s| (s.actual[0], s.actual[1])),
                    // The paper's path is drawn wider, below the optimum's: where the two
                    // coincide (no limit reached) both stay visible.
                    col.stroke_width(if *c == Controller::Paper { 7 } else { 3 }),
                ))
                .map_err(pe)?
                .label(label(*c))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3))
                });
        }
        for (c, t) in &runs {
            if let Some(s) = t.samples.last() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (s.actual[0], s.actual[1]),
                        6,
                        color(*c).filled(),
                    )))
                    .map_err(pe)?;
            }
        }
        chart
            .draw_series(DashedLineSeries::new(
                desired.iter().copied(),
                8,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(pe)?
            .label("desired path")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        if let Some(s) = fail {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (s.desired[0], s.desired[1]),
                    8,
                    BLACK.stroke_width(2),
                )))
                .map_err(pe)?
                .label("P at the failure (filled dots: P at the end)")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
        }
        if whole {
            legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        }
    }
    root.present().map_err(pe)?;
    Ok(())
}

/// `errors.png` (1100 x 800 px): position error |p_d - p| (mm, top) and orientation error
/// (deg, bottom) of each controller over time (s), on log scales (zeros drawn at the
/// floor), the failure time dashed.
///
/// # Errors
///
/// No run in `outcomes`, or a file that cannot be drawn or written.
pub fn errors_png<const M: usize>(
    file: &FsPath,
    robot: &Manipulator<M>,
    outcomes: &[(Controller, Trajectory<M>)],
) -> Result<()> {
    init_fonts();
    let runs = ran(outcomes);
    let Some((_, first)) = runs.first() else {
        return Err(PlotError::NoRuns);
    };
    let t1 = first.samples.last().map_or(1.0, |s| s.t).max(1e-9);
    let ft = first.fail_time();
    png_file(file, (1100, 800), |root| {
        root.fill(&WHITE).map_err(pe)?;
        let (top, bottom) = root.split_vertically(400);
        let position_title = format!("{}: tracking error of the platform point P", robot.name());
        type Get<const M: usize> = fn(&Sample<M>) -> f64;
        let panels: [(&_, &str, &str, Get<M>); 2] = [
            (
                &top,
                &position_title,
                "position error |p_d - p| (mm)",
                |s| s.position_error * 1e3,
            ),
            (
                &bottom,
                "Orientation error",
                "orientation error (deg)",
                |s| s.orientation_error.to_degrees(),
            ),
        ];
        for (area, title, ydesc, get) in panels {
            // A log axis: the recovered errors (about 1e-9 m) would sit flat at zero on a
            // linear one. Values below the floor (exact zeros among them) are drawn on it.
            let values = || runs.iter().flat_map(|(_, t)| t.samples.iter().map(get));
            let ymax = values().fold(0.0, f64::max);
            let ymax = if ymax > 0.0 { ymax * 2.0 } else { 1.0 };
            let ymin = values().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min);
            let floor = if ymin.is_finite() {
                ymin * 0.5
            } else {
                ymax * 1e-12
            }
            .max(ymax * 1e-15);
            let at = |v: f64| v.max(floor);
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 22))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..t1, (floor..ymax).log_scale())
                .map_err(pe)?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(format!("{ydesc}, log scale (0 at the bottom)"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .draw()
                .map_err(pe)?;
            if let Some(ft) = ft {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(ft, floor), (ft, ymax)],
                        6,
                        4,
                        BLACK.stroke_width(1),
                    ))
                    .map_err(pe)?
                    .label(format!("failure at t = {ft:.2} s"))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            }
            let mut order: Vec<_> = runs.iter().collect();
            order.sort_by_key(|(c, _)| *c == Controller::Paper);
            for (c, t) in order {
                let col = color(*c);
                let name = match c {
                    Controller::None => "no recovery",
                    Controller::Paper => "paper's recovery (sec. 3), dashed",
                    Controller::Optimal => "optimal recovery",
                };
                let points = t.samples.iter().map(|s| (s.t, at(get(s))));
                // The paper's line is dashed and drawn last: where it equals the optimum it
                // still shows through.
                let series = if *c == Controller::Paper {
                    chart.draw_series(DashedLineSeries::new(points, 10, 6, col.stroke_width(3)))
                } else {
                    chart.draw_series(LineSeries::new(points, col.stroke_width(3)))
                };
                series.map_err(pe)?.label(name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3))
                });
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        }
        Ok(())
    })
}

const JOINT_COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// `joints.png`: one panel per leg (rows) and controller (columns): every joint's velocity
/// (m/s for prismatic, rad/s for revolute joints, one sub-panel per kind) over time (s),
/// velocity limits dashed in the joint's colour, the failed joints marked in the key.
///
/// # Errors
///
/// No run in `outcomes`, or a file that cannot be drawn or written.
pub fn joints_png<const M: usize>(
    file: &FsPath,
    robot: &Manipulator<M>,
    outcomes: &[(Controller, Trajectory<M>)],
) -> Result<()> {
    init_fonts();
    let runs = ran(outcomes);
    if runs.is_empty() {
        return Err(PlotError::NoRuns);
    }
    let legs = robot.legs();
    let (cols, rows) = (runs.len(), legs.len());
    png_file(file, (780 * cols as u32, 420 * rows as u32 + 50), |root| {
        root.fill(&WHITE).map_err(pe)?;
        let root = root
            .titled(
                &format!(
                    "{}: joint velocities ({})",
                    robot.name(),
                    if legs
                        .iter()
                        .flat_map(|l| &l.joints)
                        .any(|j| j.velocity_limit.is_some())
                    {
                        "dashed: velocity limits"
                    } else {
                        "the model gives no velocity limits"
                    }
                ),
                ("sans-serif", 24),
            )
            .map_err(pe)?;
        let areas = root.split_evenly((rows, cols));
        for (li, leg) in legs.iter().enumerate() {
            for (ci, (c, t)) in runs.iter().enumerate() {
                let area = &areas[li * cols + ci];
                let ctrl = match c {
                    Controller::None => "no recovery",
                    Controller::Paper => "paper's recovery",
                    Controller::Optimal => "optimal recovery",
                };
                // m/s and rad/s never share an axis: one panel per joint kind the leg has.
                let kinds: Vec<JointKind> = [JointKind::Prismatic, JointKind::Revolute]
                    .into_iter()
                    .filter(|k| leg.joints.iter().any(|j| j.kind == *k))
                    .collect();
                let title = format!("leg {} ({}), {ctrl}", li + 1, leg.layout());
                let (head, body) = area.split_vertically(26);
                head.titled(&title, ("sans-serif", 18)).map_err(pe)?;
                let panels = body.split_evenly((kinds.len().max(1), 1));
                for (kind, panel) in kinds.iter().zip(panels.iter()) {
                    joint_panel(panel, leg, li, t, *kind)?;
                }
            }
        }
        Ok(())
    })
}

/// One panel of `joints.png`: the velocities of the joints of `leg` (index `li`) of kind
/// `kind` (m/s for prismatic, rad/s for revolute joints) over the run `t`, their velocity
/// limits dashed, and the legend beside the plot (never over the curves).
fn joint_panel<const M: usize, DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    leg: &parafault::leg::Leg,
    li: usize,
    t: &Trajectory<M>,
    kind: JointKind,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let (plot, key) = area.split_horizontally(w.saturating_sub(190));
    let joints: Vec<usize> = (0..leg.joints.len())
        .filter(|&k| leg.joints[k].kind == kind)
        .collect();
    let t1 = t.samples.last().map_or(1.0, |s| s.t).max(1e-9);
    let mut lo = 0.0f64;
    let mut hi = 0.0f64;
    for s in &t.samples {
        for &k in &joints {
            let x = s.q_dot[li][k];
            if x.is_finite() {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
    }
    for &k in &joints {
        if let Some(l) = leg.joints[k].velocity_limit {
            // Show a limit only if it is within reach of the plotted range.
            if l.max.is_finite() && l.max < 4.0 * (hi - lo).max(1e-3) + hi {
                hi = hi.max(l.max);
            }
            if l.min.is_finite() && l.min > lo - 4.0 * (hi - lo).max(1e-3) {
                lo = lo.min(l.min);
            }
        }
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    let (lo, hi) = (lo - pad, hi + pad);
    let unit = kind.velocity_unit();
    let what = match kind {
        JointKind::Prismatic => "prismatic",
        JointKind::Revolute => "revolute",
    };
    let mut chart = ChartBuilder::on(&plot)
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, lo..hi)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(format!("{what} joints ({unit})"))
        .y_label_formatter(&|v| {
            let s = format!("{v:.2}");
            super::unsigned_zero(s)
        })
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(pe)?;
    for (row, &k) in joints.iter().enumerate() {
        let j = &leg.joints[k];
        let col = JOINT_COLORS[k % JOINT_COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                t.samples.iter().map(|s| (s.t, s.q_dot[li][k])),
                col.stroke_width(2),
            ))
            .map_err(pe)?;
        if let Some(l) = j.velocity_limit {
            for v in [l.min, l.max] {
                if v >= lo && v <= hi {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(0.0, v), (t1, v)],
                            6,
                            4,
                            col.stroke_width(1),
                        ))
                        .map_err(pe)?;
                }
            }
        }
        let failed = t.events.iter().any(|e| e.leg == li && e.joint == k);
        let state = if j.actuation.is_active() {
            "active"
        } else {
            "passive"
        };
        let y = 14 + 22 * row as i32;
        key.draw(&PathElement::new(
            vec![(4, y), (24, y)],
            col.stroke_width(3),
        ))
        .map_err(pe)?;
        key.draw(&Text::new(
            format!(
                "{}, {state}{}",
                j.name,
                if failed { ", FAILED" } else { "" }
            ),
            (30, y - 7),
            ("sans-serif", 13),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

/// Draws the plots of `parafault simulate --out DIR` into `dir`: [`path_plots`]
/// (`path.svg`, `path.png`), [`errors_png`] (`errors.png`) and [`joints_png`]
/// (`joints.png`) of the runs `kept` (one per controller, in the order run; their samples
/// those of [`PlotSamples`]) of `robot` along `path`.
///
/// # Errors
///
/// No run in `kept`, a run without samples, or a file that cannot be drawn or written.
pub fn simulate_plots<const M: usize>(
    dir: &FsPath,
    robot: &Manipulator<M>,
    path: &Path<M>,
    kept: &[(Controller, Trajectory<M>)],
) -> Result<()> {
    path_plots(
        &dir.join("path.svg"),
        &dir.join("path.png"),
        robot,
        path,
        kept,
    )?;
    errors_png(&dir.join("errors.png"), robot, kept)?;
    joints_png(&dir.join("joints.png"), robot, kept)
}

/// Most samples per controller kept in memory for the plots; `timeseries.csv` and
/// `summary.json` are written from every sample as the run goes.
pub const MAX_PLOT_SAMPLES: usize = 20_000;

/// The stride of [`PlotSamples`] for a run of `samples` samples (t = 0, dt, ...,
/// duration): 1 up to [`MAX_PLOT_SAMPLES`], so that at most about that many are kept.
pub fn plot_stride(samples: usize) -> usize {
    samples.div_ceil(MAX_PLOT_SAMPLES).max(1)
}

/// The samples a plot draws: every `stride`-th sample of a run, the first sample at or
/// after each failure time (the failure markers) and the last one, so that memory stays
/// bounded however many steps the run takes. Offer every sample of a run in order
/// ([`PlotSamples::offer`]), then take the [`Trajectory`] to draw
/// ([`PlotSamples::into_trajectory`]).
pub struct PlotSamples<const M: usize> {
    stride: usize,
    n: usize,
    slack: f64,
    fail_times: Vec<f64>,
    prev_t: f64,
    samples: Vec<Sample<M>>,
    last: Option<Sample<M>>,
}

impl<const M: usize> PlotSamples<M> {
    /// Keeps every `stride`-th sample (and the failure and last samples) of a run with time
    /// step `dt` (s) and failures `events`.
    pub fn new(stride: usize, dt: f64, events: &[FailureEvent]) -> Self {
        PlotSamples {
            stride: stride.max(1),
            n: 0,
            slack: TIME_SLACK * dt,
            fail_times: events.iter().map(|e| e.time).collect(),
            prev_t: f64::NEG_INFINITY,
            samples: Vec::new(),
            last: None,
        }
    }

    /// Offers the next sample of the run.
    pub fn offer(&mut self, s: Sample<M>) {
        let first_after_failure = self
            .fail_times
            .iter()
            .any(|&f| self.prev_t < f - self.slack && f - self.slack <= s.t);
        self.prev_t = s.t;
        let keep = self.n.is_multiple_of(self.stride) || first_after_failure;
        self.n += 1;
        if keep {
            self.samples.push(s);
            self.last = None;
        } else {
            self.last = Some(s);
        }
    }

    /// The kept samples (the last one included) as the trajectory of controller `c` with
    /// failures `events`.
    pub fn into_trajectory(mut self, c: Controller, events: &[FailureEvent]) -> Trajectory<M> {
        self.samples.extend(self.last);
        Trajectory {
            controller: c,
            samples: self.samples,
            events: events.to_vec(),
        }
    }
}

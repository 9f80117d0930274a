//! The PNG (and SVG) plots of parafault, behind the cargo feature `plot` (default on;
//! it pulls in plotters, which the core crate `parafault` never depends on). The CLI and
//! the Python package draw the same files from the same accumulators, byte for byte:
//!
//! - [`map`]: the x-y heatmaps of `parafault map` / `map-merge` (`sigma_min.png`,
//!   `recoverable.png`, `recoverable_<mode>.png`, `wrench_feasible.png`,
//!   `tolerant_wrench_<mode>.png`), axes x and y in m, drawn from
//!   [`MapStats`](parafault::map::accum::MapStats) and the `--modes` / `--wrench`
//!   tallies; [`map::map_plots`] draws every one of them (and the N-D plots) for a map.
//! - [`map_nd`]: the plots of maps over N-D grids (`fault_tolerant_by_axis.png`,
//!   `heatmaps_by_<axis>.png`).
//! - [`simulate`]: the plots of `parafault simulate` (`path.svg`, `path.png`,
//!   `errors.png`, `joints.png`) and [`simulate::PlotSamples`], the bounded subset of
//!   samples they draw.
//!
//! Text is drawn with the DejaVu Sans font shipped in the crate ([`fonts`]).

pub mod fonts;
pub mod map;
pub mod map_nd;
pub mod simulate;

use std::path::{Path, PathBuf};

/// What can go wrong while drawing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A map plot could not be drawn or written (plotters' message).
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The file being drawn.
        path: PathBuf,
        /// The cause, as plotters gives it.
        message: String,
    },
    /// A simulate plot could not be drawn or written (plotters' message).
    #[error("plotting failed: {0}")]
    Simulate(String),
    /// A simulate plot was asked for without any run.
    #[error("no controller ran: nothing to plot")]
    NoRuns,
    /// A simulate plot was asked for a run without samples.
    #[error("empty run: nothing to plot")]
    EmptyRun,
    /// The second drawing thread of [`map::heatmaps`] panicked.
    #[error("the drawing thread panicked")]
    Panicked,
}

/// Draws a `w` x `h` picture with `draw` on a white-initialised RGB buffer and writes it
/// to `path` as an 8-bit RGB PNG with one fixed row filter (Sub) and fast deflate. The
/// encoder `BitMapBackend::new` uses tries all five filters on every row (adaptive), which
/// was four fifths of the time a map spends on its heatmaps; plots are long runs of one
/// colour, which Sub turns into zeros as well. The pixels are plotters' either way.
///
/// # Errors
///
/// [`PlotError::Draw`] naming `path` when `draw` fails or the file cannot be written.
pub(crate) fn png_file(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(
        &plotters::drawing::DrawingArea<
            plotters::backend::BitMapBackend<'_>,
            plotters::coord::Shift,
        >,
    ) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let err = PlotError::draw(path);
    // white (every byte 255), what `fill(&WHITE)` of the whole picture writes
    let mut pixels = vec![255u8; w as usize * h as usize * 3];
    {
        let root = plotters::drawing::IntoDrawingArea::into_drawing_area(
            plotters::backend::BitMapBackend::with_buffer(&mut pixels, (w, h)),
        );
        draw(&root)?;
        root.present().map_err(|e| err(&e))?;
    }
    let file = std::fs::File::create(path).map_err(|e| err(&e))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    enc.set_filter(png::FilterType::Sub);
    enc.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
    let mut out = enc.write_header().map_err(|e| err(&e))?;
    out.write_image_data(&pixels).map_err(|e| err(&e))?;
    out.finish().map_err(|e| err(&e))
}

impl PlotError {
    /// The [`PlotError::Draw`] of file `path`, as a closure over plotters' error.
    pub(crate) fn draw(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> PlotError + '_ {
        move |e| PlotError::Draw {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}

pub(crate) use crate::report::cells::unsigned_zero;

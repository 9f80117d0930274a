//! File formats of parafault, apart from the core so that `parafault` builds without
//! parquet: the map outputs of `parafault map` (`map.csv`, `map.parquet`, `sets.csv`,
//! `summary.json`) and the in-order parallel pipeline that streams them
//! ([`map::run`]), the reader `parafault map-merge` uses ([`map::parse_row`]), and the
//! `timeseries.csv` and `summary.json` of `parafault simulate` ([`simulate`]), and,
//! behind the default cargo feature `plot` (plotters), the PNG/SVG plots both commands
//! draw ([`plot`]).
//!
//! Frames, units and equations are the core's: the rows hold the measures of
//! [`parafault::map::PoseResult`] (eq. 14-15 verdicts, sec. 4 measures) at grid points in
//! the base frame (m) with orientations in rad.
#![deny(missing_docs)]

pub mod dataset;
pub mod map;
pub mod merge;
pub mod outdir;
#[cfg(feature = "plot")]
pub mod plot;
pub mod report;
pub mod simulate;
pub mod size;
pub mod store;
#[cfg(test)]
mod test_rng;
mod text;

/// What can go wrong while writing the files.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be created, written or flushed.
    #[error("{what}: {source}")]
    File {
        /// The file and the operation, e.g. `cannot create map.csv`.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing `map.parquet` failed.
    #[error("map.parquet: {0}")]
    Parquet(#[from] parquet::errors::ParquetError),
    /// A pose of the map could not be evaluated.
    #[error(transparent)]
    Map(#[from] parafault::map::MapError),
    /// The thread pool of the pipeline could not be started.
    #[error("--threads: cannot start the threads: {0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// A summary could not be serialised.
    #[error("summary.json: {0}")]
    Json(#[from] serde_json::Error),
    /// The `summary.json` of a map part cannot be read.
    #[error("{path}: {source} (not the output of `parafault map`?)")]
    NotAMap {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The `summary.json` of a map part is not the summary of a map.
    #[error("{path}: {source}")]
    Summary {
        /// The file.
        path: String,
        /// The cause.
        source: serde_json::Error,
    },
    /// A column of the column list that the parquet writer has no data for (a bug).
    #[error("map.parquet: no data for column {0}")]
    UnknownColumn(String),
    /// The batch size of this many threads overflows.
    #[error("--threads: {0} threads are too many")]
    TooManyThreads(usize),
    /// The parts of a dataset do not make one map.
    #[error("dataset parts: {0}")]
    Parts(String),
    /// The pipeline was stopped by its progress callback (an interrupt).
    #[error("interrupted")]
    Interrupted,
    /// The writer thread of the pipeline panicked.
    #[error("the writer thread panicked")]
    WriterPanicked,
    /// A plot could not be drawn.
    #[cfg(feature = "plot")]
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
}

impl Error {
    /// The [`Error::File`] of an I/O error, described by `what`.
    pub fn file(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Error {
        let what = what.into();
        move |source| Error::File { what, source }
    }
}

/// The result type of the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

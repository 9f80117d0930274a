//! `--out DIR` written whole or not at all: [`parafault_io::outdir`] (temporary directory
//! beside the target, lock, atomic exchange, stale directories of dead processes
//! removed), plus what only a program may do: the SIGINT/SIGTERM handler that removes
//! the temporary directories before exiting with code 130, and exit code 2 for a target
//! that cannot be a directory.

use std::path::Path;

use anyhow::Result;
use parafault_io::outdir::{self, OutDirError};

use crate::input::bad;

/// Installs the SIGINT/SIGTERM handler once: it removes every active temporary directory
/// and exits with code 130.
fn install_signal_cleanup() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A second handler cannot be installed only if another one exists already; the
        // cleanup after SIGKILL (stale directories) still covers that case.
        let _ = ctrlc::set_handler(|| {
            outdir::remove_active();
            eprintln!("error: interrupted; the output directory was left as it was");
            std::process::exit(130);
        });
    });
}

/// An error of the output directory as the CLI reports it: bad input (exit 2) or a file
/// system error (exit 1).
struct CliError(anyhow::Error);

impl From<OutDirError> for CliError {
    fn from(e: OutDirError) -> Self {
        CliError(match e {
            OutDirError::Bad { .. } => bad(e.to_string()),
            OutDirError::Io { .. } => anyhow::Error::new(e),
        })
    }
}

/// Runs `write` on a fresh temporary directory next to `out`, then puts it in `out`'s
/// place ([`outdir::write_dir`] with the argument named `--out`). On error, SIGINT or
/// SIGTERM the temporary directory is removed and `out` is left as it was.
pub fn write_dir<T>(out: &Path, write: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
    install_signal_cleanup();
    outdir::write_dir(out, "--out", |dir| write(dir).map_err(CliError)).map_err(|e| e.0)
}

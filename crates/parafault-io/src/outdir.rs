//! Output directories written whole or not at all (`parafault map/simulate/map-merge
//! --out`, Python's `MapResult.write`): the files go to a temporary directory beside the
//! target, which takes the target's place only when every file is written. An
//! interrupted run leaves the previous output (or nothing), never half a set of files.
//!
//! - The target must name a directory to create or replace: `.`, `/`, `..`, an existing
//!   regular file, a symbolic link (dangling, looping or not) are refused
//!   ([`OutDirError::Bad`]) before anything is touched.
//! - Writers of the same target take turns: an exclusive `flock` on a lock file in the
//!   system's temporary directory, named by a hash of the target's canonical path.
//! - The new directory replaces the old one in one atomic exchange (`renameat2` with
//!   `RENAME_EXCHANGE`, Linux 3.15+); where the file system refuses it the fallback is two
//!   renames (old -> `.NAME.old-PID`, new -> NAME) with a short window in which NAME does
//!   not exist.
//! - The temporary directories being written are listed ([`remove_active`]) so that a
//!   front end's SIGINT/SIGTERM handler can remove them before the process exits (the CLI
//!   installs one; a library must not); after a SIGKILL the next write of the same target
//!   removes the temporary directories left by processes that no longer exist.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use thiserror::Error;

/// Why an output directory could not be written. `what` names the argument that gave the
/// target (`--out` on the command line, `dir` in Python).
#[derive(Debug, Error)]
pub enum OutDirError {
    /// The target cannot be a directory to create or replace (bad input: nothing was
    /// touched).
    #[error("{what}: {message}")]
    Bad {
        /// The argument.
        what: String,
        /// What is wrong and what to do.
        message: String,
    },
    /// A file system operation failed.
    #[error("{what}: {context}: {source}")]
    Io {
        /// The argument.
        what: String,
        /// The operation, e.g. `cannot create directory results`.
        context: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// The temporary directories being written now ([`remove_active`]).
static ACTIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every temporary directory being written now: for a front end's signal handler
/// that then exits the process.
pub fn remove_active() {
    let dirs = ACTIVE.lock().map(|d| d.clone()).unwrap_or_default();
    for d in &dirs {
        remove_tree(d);
    }
}

/// Removes a temporary directory, retrying while workers may still be adding files.
fn remove_tree(dir: &Path) {
    for _ in 0..20 {
        if std::fs::remove_dir_all(dir).is_ok() || !dir.exists() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Whether the process `pid` still exists (signal 0 probes without sending anything).
fn alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: kill with signal 0 only checks for the process' existence.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Removes `.NAME.tmp-PID-*` and `.NAME.old-PID` left in `parent` by processes that no
/// longer exist (a run killed with SIGKILL, a power cut).
fn remove_stale(parent: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let tmp = format!(".{name}.tmp-");
    let old = format!(".{name}.old-");
    for e in entries.flatten() {
        let file = e.file_name();
        let file = file.to_string_lossy();
        let rest = file.strip_prefix(&tmp).or_else(|| file.strip_prefix(&old));
        let Some(rest) = rest else { continue };
        let pid = rest.split('-').next().and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid {
            if pid != std::process::id() && !alive(pid) {
                remove_tree(&e.path());
            }
        }
    }
}

/// The argument `what` and the errors built from it.
struct Arg<'a>(&'a str);

impl Arg<'_> {
    fn bad(&self, message: String) -> OutDirError {
        OutDirError::Bad {
            what: self.0.to_string(),
            message,
        }
    }
    fn io(&self, context: String) -> impl FnOnce(std::io::Error) -> OutDirError + '_ {
        move |source| OutDirError::Io {
            what: self.0.to_string(),
            context,
            source,
        }
    }
}

/// Checks `out` before anything is written: returns its parent directory and file name.
fn target(out: &Path, what: &Arg<'_>) -> Result<(PathBuf, String), OutDirError> {
    // `.`, `..`, `/` and paths ending in them have no file name.
    let name = match out.file_name() {
        Some(n) => n.to_string_lossy().into_owned(),
        None => {
            return Err(what.bad(format!(
                "'{}' is not a directory parafault can create or replace; name a new or \
                 existing output directory such as {} results",
                out.display(),
                what.0
            )))
        }
    };
    if let Ok(meta) = std::fs::symlink_metadata(out) {
        if meta.file_type().is_symlink() {
            return Err(what.bad(format!(
                "{} is a symbolic link; give the directory itself (the link would be \
                 replaced by a directory)",
                out.display()
            )));
        }
        if !meta.is_dir() {
            return Err(what.bad(format!(
                "{} exists and is not a directory; choose another name (nothing was \
                 changed)",
                out.display()
            )));
        }
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// An exclusive lock for the output `parent/name`, held until the value is dropped. The
/// lock file lives in the system's temporary directory (`parafault-locks/`, named by a
/// hash of the canonical output path), so that nothing is left beside the user's output.
fn lock(parent: &Path, name: &str, what: &Arg<'_>) -> Result<File, OutDirError> {
    let canonical = parent
        .canonicalize()
        .map_err(what.io(format!("cannot resolve {}", parent.display())))?
        .join(name);
    use std::os::unix::ffi::OsStrExt as _;
    let hash = canonical
        .as_os_str()
        .as_bytes()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
    let dir = std::env::temp_dir().join("parafault-locks");
    std::fs::create_dir_all(&dir).map_err(what.io(format!(
        "cannot create the lock directory {}",
        dir.display()
    )))?;
    let path = dir.join(format!("{hash:016x}.lock"));
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(what.io(format!("cannot create the lock file {}", path.display())))?;
    use std::os::fd::AsRawFd as _;
    // SAFETY: flock on a file descriptor this function owns.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) } != 0 {
        return Err(what.io(format!("cannot lock {}", path.display()))(
            std::io::Error::last_os_error(),
        ));
    }
    Ok(file)
}

/// Swaps two paths atomically (`renameat2(RENAME_EXCHANGE)`); `Ok(false)` where the
/// system or file system does not support it.
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::os::unix::ffi::OsStrExt as _;
    let ca = std::ffi::CString::new(a.as_os_str().as_bytes())?;
    let cb = std::ffi::CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: two NUL-terminated paths relative to the current directory; the syscall
    // only reads them.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::ENOSYS) | Some(libc::EINVAL) | Some(libc::ENOTSUP) => Ok(false),
        _ => Err(e),
    }
}

/// Runs `write` on a fresh temporary directory next to `out`, then puts it in `out`'s
/// place (replacing an existing directory of that name). On error (or, with a front
/// end's handler calling [`remove_active`], SIGINT or SIGTERM) the temporary directory
/// is removed and `out` is left as it was. `what` names the argument that gave `out` in
/// the messages (`--out`, `dir`).
///
/// # Errors
///
/// [`OutDirError::Bad`] for a target that cannot be a directory (nothing touched),
/// [`OutDirError::Io`] when the file system refuses an operation, or `write`'s own error.
pub fn write_dir<T, E: From<OutDirError>>(
    out: &Path,
    what: &str,
    write: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<T, E> {
    let what = Arg(what);
    let (parent, name) = target(out, &what)?;
    std::fs::create_dir_all(&parent)
        .map_err(what.io(format!("cannot create directory {}", parent.display())))?;
    let _lock = lock(&parent, &name, &what)?;
    remove_stale(&parent, &name);
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}.tmp-{}-", std::process::id()))
        .tempdir_in(&parent)
        .map_err(what.io(format!("cannot write in {}", parent.display())))?;
    if let Ok(mut a) = ACTIVE.lock() {
        a.push(tmp.path().to_path_buf());
    }
    let result = write(tmp.path());
    if let Ok(mut a) = ACTIVE.lock() {
        a.retain(|p| p != tmp.path());
    }
    let value = result?;
    // Checked again under the lock: another process may have put something there.
    target(out, &what)?;
    let staged = tmp.keep();
    let placed = if out.exists() {
        replace(&staged, out, &parent, &name, &what)
    } else {
        std::fs::rename(&staged, out)
            .map_err(what.io(format!("cannot move output into {}", out.display())))
    };
    if placed.is_err() {
        remove_tree(&staged);
    }
    placed?;
    Ok(value)
}

/// Replaces the directory `out` by `staged`: one atomic exchange where the file system
/// allows it, else two renames. The previous output is removed afterwards.
fn replace(
    staged: &Path,
    out: &Path,
    parent: &Path,
    name: &str,
    what: &Arg<'_>,
) -> Result<(), OutDirError> {
    if exchange(staged, out).map_err(what.io(format!("cannot replace {}", out.display())))? {
        // `staged` now holds the previous output.
        return std::fs::remove_dir_all(staged).map_err(what.io(format!(
            "cannot remove the previous output {}",
            staged.display()
        )));
    }
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    std::fs::rename(out, &old).map_err(what.io(format!("cannot replace {}", out.display())))?;
    if let Err(e) = std::fs::rename(staged, out) {
        // Put the previous output back before reporting.
        let _ = std::fs::rename(&old, out);
        return Err(what
            .io(format!("cannot move output into {}", out.display()))(
            e
        ));
    }
    std::fs::remove_dir_all(&old).map_err(what.io(format!(
        "cannot remove the previous output {}",
        old.display()
    )))
}

//! Output directories written whole or not at all: files go to a temporary directory
//! beside the target, which is renamed into place only when every file is written. An
//! interrupted run leaves the previous output (or nothing), never half a set of files.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// Runs `write` on a fresh temporary directory next to `out`, then moves it to `out`
/// (replacing an existing directory of that name). On error the temporary directory is
/// removed and `out` is left as it was.
pub fn write_dir<T>(out: &Path, write: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent)
        .with_context(|| format!("--out: cannot create directory {}", parent.display()))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}.tmp-"))
        .tempdir_in(&parent)
        .with_context(|| format!("--out: cannot write in {}", parent.display()))?;
    let value = write(tmp.path())?;
    let staged = tmp.keep();
    if out.exists() {
        let old = parent.join(format!(".{name}.old-{}", std::process::id()));
        std::fs::rename(out, &old)
            .with_context(|| format!("--out: cannot replace {}", out.display()))?;
        std::fs::rename(&staged, out)
            .with_context(|| format!("--out: cannot move output into {}", out.display()))?;
        std::fs::remove_dir_all(&old)
            .with_context(|| format!("cannot remove the previous output {}", old.display()))?;
    } else {
        std::fs::rename(&staged, out)
            .with_context(|| format!("--out: cannot move output into {}", out.display()))?;
    }
    Ok(value)
}

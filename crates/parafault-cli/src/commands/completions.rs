//! `parafault completions SHELL` and `parafault man`: shell completion scripts and man
//! pages, generated from the same clap definitions as `--help` (clap_complete,
//! clap_mangen), so they never drift from the real flags.

use std::path::Path;

use anyhow::{Context, Result};
use clap::CommandFactory;

use crate::cli::{Cli, CompletionsArgs, ManArgs};

/// Writes the whole of `bytes` to stdout (a closed pipe ends quietly, any other write
/// error is exit 1, as for `outln!`).
fn write_stdout(bytes: &[u8]) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(bytes).and_then(|()| out.flush()) {
        crate::output::stdout_failed(e);
    }
}

/// Prints the completion script for `a.shell`.
pub fn completions(a: &CompletionsArgs) -> Result<()> {
    let mut cmd = Cli::command();
    let mut buf = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "parafault", &mut buf);
    write_stdout(&buf);
    Ok(())
}

/// Renders one man page.
fn render(cmd: clap::Command) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut buf)
        .context("cannot render the man page")?;
    Ok(buf)
}

/// Prints parafault(1), or with `--out DIR` writes parafault.1 and parafault-SUB.1 for
/// every subcommand into DIR. DIR may hold other pages (it is typically a `man1`
/// directory), so it is not replaced as a whole like `map --out`: each page is written to
/// a temporary file beside it and renamed into place, so no page is ever half written.
pub fn man(a: &ManArgs) -> Result<()> {
    let cmd = Cli::command();
    let Some(dir) = &a.out else {
        write_stdout(&render(cmd)?);
        return Ok(());
    };
    let mut pages = vec![("parafault.1".to_string(), render(cmd.clone())?)];
    for sub in cmd.get_subcommands() {
        // `parafault-recover(1)` and so on, the names git and cargo use.
        let name = format!("parafault-{}", sub.get_name());
        pages.push((format!("{name}.1"), render(sub.clone().name(name.clone()))?));
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--out: cannot create directory {}", dir.display()))?;
    for (file, bytes) in &pages {
        write_file(dir, file, bytes)?;
    }
    Ok(())
}

/// Writes `bytes` to `dir/file` through a temporary file in `dir` and one rename.
fn write_file(dir: &Path, file: &str, bytes: &[u8]) -> Result<()> {
    use std::io::Write as _;
    let target = dir.join(file);
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("--out: cannot write in {}", dir.display()))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", target.display()))?;
    tmp.persist(&target)
        .with_context(|| format!("cannot write {}", target.display()))?;
    Ok(())
}

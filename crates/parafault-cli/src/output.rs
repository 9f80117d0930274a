//! Writing to standard output: `outln!` and [`print`]; the tables themselves are
//! rendered by `parafault_io::report`.

/// `println!` that ends the process quietly when stdout is closed (`parafault ... | head`)
/// instead of panicking on the broken pipe; any other write error (a full disk,
/// `> /dev/full`) ends it with exit code 1 and a message, so that no truncated result
/// passes for a whole one.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = writeln!(out, $($arg)*).and_then(|()| out.flush()) {
            $crate::output::stdout_failed(e);
        }
    }};
}

/// Ends the process after a failed write to stdout: quietly (code 0) for a closed pipe,
/// with a message and code 1 for anything else.
pub fn stdout_failed(e: std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to standard output: {e}");
    std::process::exit(1);
}

/// Writes `text` (whole lines, e.g. a table of [`parafault_io::report`]) to stdout as
/// [`outln!`] does: a closed pipe ends the process quietly, any other error with code 1.
pub fn print(text: &str) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        stdout_failed(e);
    }
}

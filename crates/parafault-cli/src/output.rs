//! Shared pieces of the exporters: fixed-width text tables.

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

/// Width of a number column in the text tables.
pub const COL: usize = 10;

/// A number as the tables print it: three decimals, like the paper.
pub fn num(x: f64) -> String {
    let x = if x.abs() < 5e-4 { 0.0 } else { x };
    // Past 10^9 the fixed-point text would run to hundreds of digits: scientific instead,
    // so the columns keep their width.
    if x.abs() >= 1e9 && x.is_finite() {
        return format!("{x:.3e}");
    }
    format!("{x:.3}")
}

/// `text` (a formatted number) without the sign of a value that rounds to zero: `-0.00`
/// reads as `0.00`.
pub fn unsigned_zero(text: String) -> String {
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

/// One table row: a left label then right-aligned cells.
pub fn row(label: &str, cells: impl IntoIterator<Item = String>) -> String {
    let mut s = format!("{label:<22}");
    for c in cells {
        s.push_str(&format!("{c:>COL$}"));
    }
    s.trim_end().to_string()
}

/// A row of numbers.
pub fn num_row<'a>(label: &str, xs: impl IntoIterator<Item = &'a f64>) -> String {
    row(label, xs.into_iter().map(|x| num(*x)))
}

/// Labels of the twist components for task dimension `m`.
pub fn twist_labels(m: usize) -> &'static [&'static str] {
    if m == 3 {
        &["vx", "vy", "wz"]
    } else {
        &["vx", "vy", "vz", "wx", "wy", "wz"]
    }
}

/// Units of the twist components, for table headers.
pub fn twist_units(m: usize) -> &'static str {
    if m == 3 {
        "m/s, m/s, rad/s"
    } else {
        "m/s and rad/s"
    }
}

/// Cells `s1/s2/s3 0.923` for the joint-parameter (gimbal) singularity measures of a leg's
/// U/S joint groups, `(locked)` where a group is at gimbal lock.
pub fn joint_parameter_cells(groups: &[parafault::robot::JointGroupReport]) -> Vec<String> {
    groups
        .iter()
        .map(|g| {
            format!(
                "{} {:.3}{}",
                g.joints.join("/"),
                g.measure,
                if g.singular { " (locked)" } else { "" }
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn huge_numbers_print_in_scientific_notation_not_hundreds_of_digits() {
        assert_eq!(super::num(1e308), "1.000e308");
        assert_eq!(super::num(-2.5e9), "-2.500e9");
        assert_eq!(super::num(123456.0), "123456.000");
        assert_eq!(super::num(1e-5), "0.000");
    }
}

//! Cell formatting shared by every table of [`crate::report`]: numbers with three
//! decimals like the paper's Table 1, a left label column of 22 characters then
//! right-aligned cells of [`COL`] characters, and the labels and units of twists, wrenches
//! and poses.

use parafault::failure::{Failure, FailureMode};
use parafault::leg::Leg;
use parafault::robot::JointGroupReport;
use parafault::statics::WrenchVerdict;

pub use crate::simulate::twist_labels;

/// Width of a number column in the text tables (characters).
pub const COL: usize = 10;

/// Width of the label column of [`row`] (characters).
pub const LABEL: usize = 22;

/// A number as the tables print it: three decimals, like the paper; values that round to
/// zero print as `0.000` (no `-0.000`), and magnitudes past 10^9 in scientific notation
/// so that the columns keep their width.
pub fn num(x: f64) -> String {
    let x = if x.abs() < 5e-4 { 0.0 } else { x };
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

/// One table row: `label` left-aligned in [`LABEL`] characters, then the cells
/// right-aligned in [`COL`] characters each; trailing blanks removed.
pub fn row(label: &str, cells: impl IntoIterator<Item = String>) -> String {
    let mut s = format!("{label:<LABEL$}");
    for c in cells {
        s.push_str(&format!("{c:>COL$}"));
    }
    s.trim_end().to_string()
}

/// A [`row`] of numbers, each as [`num`] prints it.
pub fn num_row<'a>(label: &str, xs: impl IntoIterator<Item = &'a f64>) -> String {
    row(label, xs.into_iter().map(|x| num(*x)))
}

/// Numbers as [`num`] prints them, joined by `, `.
pub fn num_list<'a>(xs: impl IntoIterator<Item = &'a f64>) -> String {
    xs.into_iter()
        .map(|x| num(*x))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Numbers with three decimals (no rounding of small values to zero), joined by `, `:
/// the required twist or wrench in the heading of a table.
pub fn fixed_list<'a>(xs: impl IntoIterator<Item = &'a f64>) -> String {
    xs.into_iter()
        .map(|x| format!("{x:.3}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `full`, `partial` or `infeasible`: a statics verdict in the words of the JSON.
pub fn verdict_text(v: WrenchVerdict) -> &'static str {
    match v {
        WrenchVerdict::Full => "full",
        WrenchVerdict::Partial => "partial",
        WrenchVerdict::Infeasible => "infeasible",
    }
}

/// `yes` or `no`.
pub fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// A scale (or a margin) with three decimals, `none` when there is none.
pub fn num_or_none(x: Option<f64>) -> String {
    x.map_or("none".to_string(), num)
}

/// A scale factor with six decimals, `none` when there is none.
pub fn scale6(x: Option<f64>) -> String {
    x.map_or("none".to_string(), |s| format!("{s:.6}"))
}

/// Units of the twist components for task dimension `m`, for table headers.
pub fn twist_units(m: usize) -> &'static str {
    if m == 3 {
        "m/s, m/s, rad/s"
    } else {
        "m/s and rad/s"
    }
}

/// Labels of the wrench components (forces then moments, at P in the base frame) for
/// task dimension `m`.
pub fn wrench_labels(m: usize) -> &'static [&'static str] {
    if m == 3 {
        &["fx", "fy", "mz"]
    } else {
        &["fx", "fy", "fz", "nx", "ny", "nz"]
    }
}

/// Units of the wrench components for task dimension `m`, for table headers.
pub fn wrench_units(m: usize) -> &'static str {
    if m == 3 {
        "N, N, N m"
    } else {
        "N and N m"
    }
}

/// Cells `s1/s2/s3 0.923` for the joint-parameter (gimbal) singularity measures of a leg's
/// U/S joint groups (sigma_min of the group's axes), `(locked)` where a group is at
/// gimbal lock.
pub fn joint_parameter_cells(groups: &[JointGroupReport]) -> Vec<String> {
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

/// Whether task coordinate `i` of a pose of dimension `dim` is an angle (planar phi;
/// spatial roll, pitch, yaw).
fn is_angle(i: usize, dim: usize) -> bool {
    i >= if dim == 3 { 2 } else { 3 }
}

/// Pose coordinates (m, rad) as `0.000` text, angles in degrees.
fn pose_cells(c: &[f64], range: std::ops::Range<usize>) -> Vec<String> {
    range
        .filter_map(|i| c.get(i).map(|x| (i, *x)))
        .map(|(i, x)| {
            let x = if is_angle(i, c.len()) {
                x.to_degrees()
            } else {
                x
            };
            format!("{x:.3}")
        })
        .collect()
}

/// A pose (task coordinates: m, rad) as `recover` prints it: `p = (...) m, phi = ... deg`
/// or `p = (...) m, roll/pitch/yaw = (...) deg`.
pub fn pose_text(c: &[f64]) -> String {
    let n = c.len();
    let k = if n == 3 { 2 } else { 3 };
    let (p, a) = (
        pose_cells(c, 0..k).join(", "),
        pose_cells(c, k..n).join(", "),
    );
    if n == 3 {
        format!("p = ({p}) m, phi = {a} deg")
    } else {
        format!("p = ({p}) m, roll/pitch/yaw = ({a}) deg")
    }
}

/// A pose (task coordinates: m, rad) as `inspect` prints it: `1.000 m, 0.500 m, -30.000 deg`.
pub fn pose_list(c: &[f64]) -> String {
    pose_cells(c, 0..c.len())
        .into_iter()
        .enumerate()
        .map(|(i, x)| format!("{x} {}", if is_angle(i, c.len()) { "deg" } else { "m" }))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `LEG.JOINT` names of a failure set joined by `+` (legs from 1, joints by name;
/// `leg 2` for a broken leg).
pub fn set_name(legs: &[Leg], failures: &[Failure]) -> String {
    failures
        .iter()
        .map(|f| {
            if f.mode == FailureMode::Broken {
                format!("leg {}", f.leg + 1)
            } else {
                let joint = legs
                    .get(f.leg)
                    .and_then(|l| l.joints.get(f.joint))
                    .map_or_else(|| (f.joint + 1).to_string(), |j| j.name.clone());
                format!("{}.{joint}", f.leg + 1)
            }
        })
        .collect::<Vec<_>>()
        .join("+")
}

/// The name of joint `joint` (from 0) of `leg`, or its number from 1 when the leg has no
/// such joint (a report that does not belong to the model).
pub(crate) fn joint_name(leg: &Leg, joint: usize) -> String {
    leg.joints
        .get(joint)
        .map_or_else(|| (joint + 1).to_string(), |j| j.name.clone())
}

/// Lines of a table being built: each [`Text::line`] ends with a newline.
#[derive(Default)]
pub(crate) struct Text(String);

impl Text {
    /// Appends one line.
    pub(crate) fn line(&mut self, t: impl std::fmt::Display) {
        use std::fmt::Write as _;
        // writing to a String cannot fail
        let _ = writeln!(self.0, "{t}");
    }

    /// Appends text as it is.
    pub(crate) fn push(&mut self, t: &str) {
        self.0.push_str(t);
    }

    /// The text.
    pub(crate) fn done(self) -> String {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_numbers_print_in_scientific_notation_not_hundreds_of_digits() {
        assert_eq!(num(1e308), "1.000e308");
        assert_eq!(num(-2.5e9), "-2.500e9");
        assert_eq!(num(123456.0), "123456.000");
        assert_eq!(num(1e-5), "0.000");
        assert_eq!(num(-1e-5), "0.000");
    }

    #[test]
    fn rows_align_cells_right_after_the_label_column() {
        let r = num_row("V", [1.0, -0.5].iter());
        assert_eq!(r.len(), LABEL + 2 * COL);
        assert!(r.starts_with("V "));
        assert!(r.ends_with("    -0.500"));
        // no trailing blanks when the last cell is empty
        assert_eq!(row("x", [String::new()]), "x");
    }

    #[test]
    fn poses_print_angles_in_degrees() {
        let c = [1.0, 0.5, (-30f64).to_radians()];
        assert_eq!(pose_text(&c), "p = (1.000, 0.500) m, phi = -30.000 deg");
        assert_eq!(pose_list(&c), "1.000 m, 0.500 m, -30.000 deg");
        let s = [0.0, 0.0, 1.0, 0.0, 0.0, (90f64).to_radians()];
        assert_eq!(
            pose_text(&s),
            "p = (0.000, 0.000, 1.000) m, roll/pitch/yaw = (0.000, 0.000, 90.000) deg"
        );
    }

    #[test]
    fn unsigned_zero_drops_the_sign_of_zero_only() {
        assert_eq!(unsigned_zero("-0.00".into()), "0.00");
        assert_eq!(unsigned_zero("-0.01".into()), "-0.01");
    }
}

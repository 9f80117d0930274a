//! The table `parafault simulate` prints: per controller the tracking errors of the run
//! (position in m, orientation in degrees), the time spent at a joint velocity limit, the
//! binding residual, the verdict spans and the warnings of an uncontrolled platform or
//! of a pass near an actuation singularity (note 4).

use parafault::sim::{Controller, Summary};

use super::cells::Text;

/// Width of the first column (characters).
const FIRST: usize = 10;
/// Width of the other columns (characters).
const CELL: usize = 13;

/// One row: the first cell left-aligned, the others right-aligned.
fn line(cells: [&str; 7]) -> String {
    let mut s = format!("{:<FIRST$}", cells[0]);
    for c in &cells[1..] {
        s.push_str(&format!("{c:>CELL$}"));
    }
    s
}

/// The `simulate` table of the model `name` (with its one-line `description`) for the
/// summaries `runs` of one run per controller ([`parafault::sim::Summary`]: errors in m
/// and rad, printed in m and degrees; times in s). Every line ends with a newline.
pub fn table(name: &str, description: &str, runs: &[(Controller, Summary)]) -> String {
    let mut t = Text::default();
    t.line(format!("{name}: {description}"));
    t.line(line([
        "controller",
        "max |dp| m",
        "rms |dp| m",
        "max ang deg",
        "final |dp| m",
        "saturated s",
        "binding res",
    ]));
    for (c, s) in runs {
        t.line(line([
            c.as_str(),
            &format!("{:.3e}", s.max_position_error),
            &format!("{:.3e}", s.rms_position_error),
            &format!("{:.3}", s.max_orientation_error.to_degrees()),
            &format!("{:.3e}", s.final_position_error),
            &format!("{:.3}", s.saturated_time),
            &format!("{:.1e}", s.max_binding_residual),
        ]));
        let spans: Vec<String> = s
            .verdicts
            .iter()
            .map(|v| format!("{} {:.3}-{:.3} s", v.verdict, v.start, v.end))
            .collect();
        t.line(format!("{:<FIRST$}verdicts: {}", "", spans.join(", ")));
        if s.uncontrolled_time > 0.0 {
            t.line(format!(
                "{:<FIRST$}uncontrolled platform directions during {:.3} s",
                "", s.uncontrolled_time
            ));
        }
        if let Some(sigma) = s.min_sigma.filter(|x| *x < 1e-3) {
            t.line(format!(
                "{:<FIRST$}warning: the run passes near an actuation singularity (smallest singular value of the stacked constraints {:.1e}); the motion there is ill-defined",
                "", sigma
            ));
        }
    }
    t.done()
}

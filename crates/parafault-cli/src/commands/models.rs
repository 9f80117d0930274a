//! `parafault models`: the built-in models, one line each.

use anyhow::Result;
use parafault::model::{parse, BUILTINS};

/// Prints `name  dimension  legs  description` for every built-in model, the columns
/// as wide as their longest entry, then what the leg codes mean.
pub fn run() -> Result<()> {
    let mut rows = Vec::new();
    for (name, text) in BUILTINS {
        let m = parse(text, &format!("builtin:{name}"))?;
        let kind = if m.dimension() == 3 {
            "planar"
        } else {
            "spatial"
        };
        let description = m.description().to_string();
        let robot = parafault::robot::Robot::from_model(m);
        let mut codes: Vec<String> = robot.legs().iter().map(|l| l.layout()).collect();
        codes.dedup();
        rows.push((name.to_string(), kind, codes.join(","), description));
    }
    let wn = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    let wk = rows.iter().map(|r| r.1.len()).max().unwrap_or(0);
    let wc = rows.iter().map(|r| r.2.len()).max().unwrap_or(0);
    crate::outln!(
        "{:<wn$}  {:<wk$}  {:<wc$}  description",
        "name",
        "kind",
        "legs"
    );
    for (name, kind, codes, desc) in &rows {
        crate::outln!("{name:<wn$}  {kind:<wk$}  {codes:<wc$}  {desc}");
    }
    crate::outln!("{}", parafault_io::report::check::LEG_CODES);
    Ok(())
}

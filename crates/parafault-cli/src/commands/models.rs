//! `parafault models`: the built-in models, one line each.

use anyhow::Result;
use parafault::model::{parse, BUILTINS};

/// Prints `name  dimension  description` for every built-in model.
pub fn run() -> Result<()> {
    for (name, text) in BUILTINS {
        let m = parse(text, &format!("builtin:{name}"))?;
        let kind = if m.dimension() == 3 {
            "planar"
        } else {
            "spatial"
        };
        crate::outln!("{name:<16} {kind:<8} {}", m.description());
    }
    Ok(())
}

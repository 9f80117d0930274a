//! Shared plotting set-up (plotters). PNG text is drawn with DejaVu Sans, shipped in
//! this crate's `assets/fonts/` (its licence beside it), so plots look the same on every
//! machine and need no system font library.

use std::sync::Once;

use plotters::style::{register_font, FontStyle};

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the font under `sans-serif` once (normal and bold); every drawing function
/// of [`crate::plot`] calls it before drawing text, so a caller never needs to.
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file shipped with the crate; a failure would only
        // mean text-less plots, never a crash.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
        let _ = register_font("sans-serif", FontStyle::Bold, FONT);
    });
}

//! One module per subcommand.

pub mod check;
pub mod completions;
pub mod inspect;
pub mod map;
pub mod map_merge;
pub mod models;
pub mod platform;
pub mod recover;
pub mod simulate;
pub mod statics;

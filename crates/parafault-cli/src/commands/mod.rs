//! One module per subcommand.

pub mod check;
pub mod inspect;
pub mod models;
pub mod recover;
pub mod simulate;
pub mod simulate_plots;

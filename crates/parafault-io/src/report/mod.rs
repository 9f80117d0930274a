//! The human-readable tables of parafault, laid out like the paper's Table 1: what
//! `parafault recover`, `inspect`, `statics`, `check` and `simulate` print, rendered from the
//! library's result types (the structs their `--json` serialises) to a `String`. Pure
//! functions, no I/O: the CLI prints the strings, the Python package returns them from
//! `str()` of its results. Where a table needs what the result does not hold (the
//! model's name, joint names and kinds, the pose and twist asked for), it takes them
//! explicitly.
//!
//! Numbers print with three decimals ([`cells::num`]); poses in m with angles in
//! degrees; twists at P in the base frame (m/s, rad/s), wrenches at P in the base frame
//! (N, N m); legs and joints numbered from 1.

pub mod cells;
pub mod check;
pub mod inspect;
pub mod platform;
pub mod recover;
pub mod simulate;
pub mod statics;

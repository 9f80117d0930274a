//! Inverse kinematics of a leg: closed forms ([`closed`]: UPS and PUPS legs of
//! Gough-Stewart platforms, Paden-Kahan subproblems) and Newton iterations on the eq. 3
//! Jacobian for every other layout ([`newton`], which also holds the entry point
//! [`Leg::inverse`](crate::leg::Leg::inverse)).
//!
//! Layering: this module uses the kinematics of [`crate::leg`]; `leg` does not import
//! it (no import circle). The closed form polishes its solutions with the Newton steps of
//! [`newton`].

pub mod closed;
pub mod newton;

pub use closed::{closed_form, subproblem1, subproblem2, ups_layout, UpsLayout};

//! The static failure vocabulary: how a failed joint carries load (the dual of the
//! motion modes of [`crate::failure`]). Written `LEG.JOINT=MODE` on the command line like
//! every other failure; the `LEG.JOINT` part is resolved by the front end's joint
//! reference parser, the `MODE` part by [`StaticMode::parse`].

use std::fmt;

use thiserror::Error;

/// How a failed joint carries load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StaticMode {
    /// The actuator went back-drivable: effort 0, the joint turns passive.
    Free,
    /// The actuator is stuck at this effort (N or N m; for a cable, this tension).
    Effort(f64),
    /// The joint is locked (a brake, a stalled winch): it carries any load as structure.
    Jam,
    /// The leg is lost (a snapped cable, a broken link): it transmits nothing.
    Broken,
}

/// A `MODE` that is not one of `free`, `effort:T`, `jam`, `broken`.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("'{text}' is not a static failure mode: use free, effort:T (T in N or N m), jam or broken")]
pub struct ModeError {
    /// What was given.
    pub text: String,
}

impl StaticMode {
    /// Parses `free`, `effort:T` (T a finite number), `jam` or `broken`.
    ///
    /// # Errors
    ///
    /// [`ModeError`] for anything else.
    ///
    /// ```
    /// use parafault::statics::StaticMode;
    /// assert_eq!(StaticMode::parse("effort:-2.5"), Ok(StaticMode::Effort(-2.5)));
    /// assert_eq!(StaticMode::parse("jam"), Ok(StaticMode::Jam));
    /// assert!(StaticMode::parse("vel:1").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<StaticMode, ModeError> {
        let t = text.trim();
        let err = || ModeError {
            text: text.to_string(),
        };
        match t {
            "free" => Ok(StaticMode::Free),
            "jam" => Ok(StaticMode::Jam),
            "broken" => Ok(StaticMode::Broken),
            _ => {
                let v = t.strip_prefix("effort:").ok_or_else(err)?;
                let x: f64 = v.trim().parse().map_err(|_| err())?;
                if x.is_finite() {
                    Ok(StaticMode::Effort(x))
                } else {
                    Err(err())
                }
            }
        }
    }
}

impl fmt::Display for StaticMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StaticMode::Free => f.write_str("free"),
            StaticMode::Effort(t) => write!(f, "effort:{t}"),
            StaticMode::Jam => f.write_str("jam"),
            StaticMode::Broken => f.write_str("broken"),
        }
    }
}

/// One failed joint in statics: leg and joint from 0, and how it carries load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticFailure {
    /// Leg index, from 0.
    pub leg: usize,
    /// Joint index within the leg, from 0.
    pub joint: usize,
    /// How it carries load.
    pub mode: StaticMode,
}

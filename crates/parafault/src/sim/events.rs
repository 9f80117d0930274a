//! Failure events of a simulation (sec. 2, 3.1): joint `h` of leg `i` fails at time `T`
//! and stays failed. The failed joint's velocity `q_dot_ch` comes from its
//! [`FailureMode`]: jammed (0), a constant velocity, a multiple of its command, free
//! (an active joint that became passive, moving as the chain dictates) or broken (the leg
//! and its constraints are lost from then on, sec. 2).

use crate::failure::FailureMode;
use crate::joint::Actuation;
use crate::leg::Leg;

use super::SimError;

/// A joint failing at a time, for good.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FailureEvent {
    /// Time of the failure (s). It takes effect at the first time step starting at or
    /// after it.
    pub time: f64,
    /// Leg index, from 0.
    pub leg: usize,
    /// Joint index within the leg, from 0.
    pub joint: usize,
    /// How the joint moves from then on.
    pub mode: FailureMode,
}

impl FailureEvent {
    /// Whether the failure is in effect for a step starting at `t` (s), with `slack` (s)
    /// to absorb rounding of the time grid.
    pub fn active_at(&self, t: f64, slack: f64) -> bool {
        t >= self.time - slack
    }
}

/// Checks events against the legs: joints exist, each joint fails once, times and mode
/// values are finite, `free` only on active joints.
///
/// # Errors
///
/// [`SimError::BadEvent`] for the first event that names a joint that does not exist,
/// fails a joint twice, has a non-finite time or value, or frees a passive joint.
pub fn validate(legs: &[Leg], events: &[FailureEvent]) -> Result<(), SimError> {
    for (n, e) in events.iter().enumerate() {
        let bad = |reason: String| SimError::BadEvent {
            leg: e.leg,
            joint: e.joint,
            reason,
        };
        let Some(leg) = legs.get(e.leg) else {
            return Err(bad(format!("the model has {} legs", legs.len())));
        };
        let Some(joint) = leg.joints.get(e.joint) else {
            return Err(bad(format!("leg {} has {} joints", e.leg + 1, leg.len())));
        };
        if !e.time.is_finite() {
            return Err(bad("failure time is not finite".into()));
        }
        let value = match e.mode {
            FailureMode::Velocity(v) => v,
            FailureMode::Scaled(k) => k,
            _ => 0.0,
        };
        if !value.is_finite() {
            return Err(bad("failure mode value is not finite".into()));
        }
        if e.mode == FailureMode::Free && joint.actuation != Actuation::Active {
            return Err(bad(format!(
                "joint '{}' is passive already: only an active joint can become free",
                joint.name
            )));
        }
        if events[..n]
            .iter()
            .any(|f| f.leg == e.leg && f.joint == e.joint)
        {
            return Err(bad("the joint is failed twice".into()));
        }
    }
    let broken = |i: usize| {
        events
            .iter()
            .any(|e| e.leg == i && e.mode == FailureMode::Broken)
    };
    if !legs.is_empty() && (0..legs.len()).all(broken) {
        let e = events.last().copied().unwrap_or(FailureEvent {
            time: 0.0,
            leg: 0,
            joint: 0,
            mode: FailureMode::Broken,
        });
        return Err(SimError::BadEvent {
            leg: e.leg + 1,
            joint: e.joint + 1,
            reason: format!("the failures break all {} legs: no leg is left", legs.len()),
        });
    }
    Ok(())
}

//! Joint references as people write them: `LEG.JOINT`, a leg and a joint each given by
//! number (from 1) or by name, e.g. `1.d`, `2.beta`, `leg3.4`.
//!
//! One parser for every front end (the CLI's `--fail`, `--joint`, `--limit`,
//! `--effort-limit` flags and the Python keyword arguments `fail=`, `joints=`, `limits=`,
//! `effort_limits=`). Indices are from 0 in the library ([`JointRef`]) and from 1 in
//! every message ([`RefError`]'s `Display`), as in [`crate::failure`]. Text is trimmed;
//! names are matched exactly (case-sensitive), numbers take precedence over names.

use thiserror::Error;

use crate::leg::Leg;

/// A joint of the manipulator: leg and joint indices, both from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointRef {
    /// Leg index, from 0.
    pub leg: usize,
    /// Joint index within the leg, from 0.
    pub joint: usize,
}

/// A leg or joint reference that names nothing on the model.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum RefError {
    /// A leg number outside `1..=legs`.
    #[error("leg {number} does not exist (legs are numbered 1 to {legs})")]
    NoLegNumber {
        /// The number as written (from 1).
        number: usize,
        /// Number of legs of the model.
        legs: usize,
    },
    /// A leg name that no leg has.
    #[error("no leg '{name}' (legs are numbered 1 to {legs})")]
    NoLegName {
        /// The name as written (trimmed).
        name: String,
        /// Number of legs of the model.
        legs: usize,
    },
    /// A joint number outside `1..=joints` of the leg.
    #[error("joint {number} does not exist on leg {} (joints: {})", .leg + 1, joint_list(.names))]
    NoJointNumber {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// The number as written (from 1).
        number: usize,
        /// The leg's joint names in model order.
        names: Vec<String>,
    },
    /// A joint name that the leg does not have.
    #[error("no joint '{name}' on leg {} (joints: {})", .leg + 1, joint_list(.names))]
    NoJointName {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// The name as written (trimmed).
        name: String,
        /// The leg's joint names in model order.
        names: Vec<String>,
    },
    /// `JOINT` without `LEG.` where no default leg applies.
    #[error("'{key}' names no leg: write it LEG.JOINT, e.g. 1.{key}")]
    NoLeg {
        /// The reference as written (trimmed).
        key: String,
    },
}

/// `1=d, 2=alpha, ...`: the joints of a leg numbered from 1, for messages.
fn joint_list(names: &[String]) -> String {
    names
        .iter()
        .enumerate()
        .map(|(k, n)| format!("{}={n}", k + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Resolves a leg given by number (from 1) or by name to its index (from 0).
///
/// ```
/// use parafault::{reference::parse_leg, robot::Robot};
/// let m = Robot::load("paper-3prpr").unwrap();
/// assert_eq!(parse_leg(m.legs(), "2").unwrap(), 1);
/// assert!(parse_leg(m.legs(), "4").is_err());
/// ```
///
/// # Errors
///
/// [`RefError::NoLegNumber`] or [`RefError::NoLegName`].
pub fn parse_leg(legs: &[Leg], text: &str) -> Result<usize, RefError> {
    let t = text.trim();
    if let Ok(n) = t.parse::<usize>() {
        if n >= 1 && n <= legs.len() {
            return Ok(n - 1);
        }
        return Err(RefError::NoLegNumber {
            number: n,
            legs: legs.len(),
        });
    }
    legs.iter()
        .position(|l| l.name == t)
        .ok_or_else(|| RefError::NoLegName {
            name: t.to_string(),
            legs: legs.len(),
        })
}

/// Resolves a joint of leg `leg` (index from 0, which must exist) given by number (from
/// 1) or by name to its index within the leg (from 0).
///
/// # Errors
///
/// [`RefError::NoJointNumber`] or [`RefError::NoJointName`]; [`RefError::NoLegNumber`]
/// if `leg` itself is out of range.
pub fn parse_joint(legs: &[Leg], leg: usize, text: &str) -> Result<usize, RefError> {
    let Some(l) = legs.get(leg) else {
        return Err(RefError::NoLegNumber {
            number: leg + 1,
            legs: legs.len(),
        });
    };
    let names = || l.joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    let t = text.trim();
    if let Ok(n) = t.parse::<usize>() {
        if n >= 1 && n <= l.len() {
            return Ok(n - 1);
        }
        return Err(RefError::NoJointNumber {
            leg,
            number: n,
            names: names(),
        });
    }
    l.joint_index(t).ok_or_else(|| RefError::NoJointName {
        leg,
        name: t.to_string(),
        names: names(),
    })
}

/// Resolves `LEG.JOINT` (or a bare `JOINT` on `default_leg`, an index from 0) to a
/// [`JointRef`]. The leg part ends at the first `.`.
///
/// ```
/// use parafault::{reference::{parse_joint_ref, JointRef}, robot::Robot};
/// let m = Robot::load("paper-3prpr").unwrap();
/// assert_eq!(parse_joint_ref(m.legs(), "1.beta", None).unwrap(), JointRef { leg: 0, joint: 3 });
/// assert_eq!(parse_joint_ref(m.legs(), "d", Some(2)).unwrap(), JointRef { leg: 2, joint: 0 });
/// assert!(parse_joint_ref(m.legs(), "d", None).is_err());
/// ```
///
/// # Errors
///
/// [`RefError::NoLeg`] for a bare `JOINT` without a default leg, else those of
/// [`parse_leg`] and [`parse_joint`].
pub fn parse_joint_ref(
    legs: &[Leg],
    key: &str,
    default_leg: Option<usize>,
) -> Result<JointRef, RefError> {
    let key = key.trim();
    let (leg, joint) = match key.split_once('.') {
        Some((l, j)) => (parse_leg(legs, l)?, j),
        None => match default_leg {
            Some(l) => (l, key),
            None => {
                return Err(RefError::NoLeg {
                    key: key.to_string(),
                })
            }
        },
    };
    Ok(JointRef {
        leg,
        joint: parse_joint(legs, leg, joint)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    fn legs() -> Vec<Leg> {
        Robot::load("paper-3prpr")
            .expect("built-in")
            .legs()
            .to_vec()
    }

    #[test]
    fn numbers_and_names_resolve_to_zero_based_indices() {
        let mut legs = legs();
        assert_eq!(parse_leg(&legs, " 3 ").unwrap(), 2);
        legs[1].name = "left".into();
        assert_eq!(parse_leg(&legs, "left").unwrap(), 1);
        assert_eq!(
            parse_joint_ref(&legs, "left.beta", None).unwrap(),
            JointRef { leg: 1, joint: 3 }
        );
        for (k, j) in legs[0].joints.iter().enumerate() {
            assert_eq!(parse_joint(&legs, 0, &j.name).unwrap(), k);
            assert_eq!(parse_joint(&legs, 0, &(k + 1).to_string()).unwrap(), k);
            let key = format!("1.{}", j.name);
            assert_eq!(
                parse_joint_ref(&legs, &key, None).unwrap(),
                JointRef { leg: 0, joint: k }
            );
        }
        assert_eq!(
            parse_joint_ref(&legs, "2 . 4", None).unwrap(),
            JointRef { leg: 1, joint: 3 }
        );
        assert_eq!(
            parse_joint_ref(&legs, "alpha", Some(1)).unwrap(),
            JointRef { leg: 1, joint: 1 }
        );
    }

    #[test]
    fn errors_carry_zero_based_indices_and_print_from_one() {
        let legs = legs();
        let e = parse_leg(&legs, "0").unwrap_err();
        assert_eq!(e, RefError::NoLegNumber { number: 0, legs: 3 });
        assert_eq!(
            e.to_string(),
            "leg 0 does not exist (legs are numbered 1 to 3)"
        );
        let e = parse_leg(&legs, "nope").unwrap_err();
        assert_eq!(e.to_string(), "no leg 'nope' (legs are numbered 1 to 3)");
        let e = parse_joint_ref(&legs, "2.zz", None).unwrap_err();
        match &e {
            RefError::NoJointName { leg, name, names } => {
                assert_eq!(*leg, 1);
                assert_eq!(name, "zz");
                assert_eq!(names.len(), legs[1].len());
            }
            other => panic!("unexpected {other:?}"),
        }
        assert_eq!(
            e.to_string(),
            "no joint 'zz' on leg 2 (joints: 1=d, 2=alpha, 3=l, 4=beta)"
        );
        let e = parse_joint_ref(&legs, "3.5", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "joint 5 does not exist on leg 3 (joints: 1=d, 2=alpha, 3=l, 4=beta)"
        );
        let e = parse_joint_ref(&legs, "d", None).unwrap_err();
        assert_eq!(e, RefError::NoLeg { key: "d".into() });
        assert!(e.to_string().contains("1.d"));
        assert!(matches!(
            parse_joint(&legs, 7, "d"),
            Err(RefError::NoLegNumber { number: 8, .. })
        ));
    }
}

//! The single-actuator-failure survey in statics (issue 14; `inspect --wrench` and the
//! wrench columns of `map --wrench`): [`super::statics`] of the manipulator with a base
//! set of failures (none for the intact design), then after each single failure of each
//! asked mode — every actuator `free`, every actuator `jam` (model order), every leg with
//! an actuator `broken` — within the same effort or tension bounds. One function, so that
//! the per-pose report and the workspace map give the same numbers.

use nalgebra::SVector;

use super::wrench_set::{wrench_set, WrenchSet};
use super::{statics_with, StaticFailure, StaticMode, StaticsError, StaticsOptions, WrenchVerdict};
use crate::manipulator::{Configuration, Manipulator};

/// What is left of holding `W` after one failure set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Held {
    /// `full` / `partial` / `infeasible`, without bounds.
    pub verdict: WrenchVerdict,
    /// `W` held within every effort or tension bound ([`super::Statics::feasible`]).
    pub feasible: bool,
    /// Largest scale of `W` held within the bounds ([`super::Statics::scale`]).
    pub scale: Option<f64>,
    /// [`super::Statics::capacity_margin`]; `None` when not asked for.
    pub capacity_margin: Option<f64>,
}

/// One single failure of a survey mode and its result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurveyEntry {
    /// The failure (a broken leg names its first actuator).
    pub failure: StaticFailure,
    /// Its statics.
    pub held: Held,
}

/// The survey of one mode: every single failure of it, and whether `W` is held within
/// the bounds after each.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyMode {
    /// `Free`, `Jam` or `Broken`.
    pub mode: StaticMode,
    /// Its single failures, model order ([`single_failures`]).
    pub entries: Vec<SurveyEntry>,
    /// Every entry is feasible.
    pub tolerant: bool,
}

/// A statics survey at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Survey {
    /// The statics with the base failures (intact without).
    pub base: Held,
    /// Per asked mode, in the order asked.
    pub modes: Vec<SurveyMode>,
}

/// The single failures of `mode` (`Free`, `Jam` or `Broken`; anything else has none) on
/// `m`: each actuator in model order (legs, then joints, from 0), or for `Broken` each
/// leg with an actuator, named by its first actuator.
pub fn single_failures<const M: usize>(m: &Manipulator<M>, mode: StaticMode) -> Vec<StaticFailure> {
    let mut out = Vec::new();
    if !matches!(
        mode,
        StaticMode::Free | StaticMode::Jam | StaticMode::Broken
    ) {
        return out;
    }
    for (l, leg) in m.legs().iter().enumerate() {
        let mut active = (0..leg.len()).filter(|&k| leg.joints[k].actuation.is_active());
        if mode == StaticMode::Broken {
            if let Some(k) = active.next() {
                out.push(StaticFailure {
                    leg: l,
                    joint: k,
                    mode,
                });
            }
        } else {
            out.extend(active.map(|k| StaticFailure {
                leg: l,
                joint: k,
                mode,
            }));
        }
    }
    out
}

/// The survey at `config` for the required platform wrench `wrench` (`W` at P in the
/// base frame, N and N m): [`super::statics`] with the failures `base`, then, for each
/// mode of `modes`, after each of its [`single_failures`] alone (the base failures are
/// not added to them: the single failures are those of the intact design), all with
/// `options`. `measures`: also compute the capacity margin and wrench closure (reported
/// per entry; a map does without them).
///
/// # Errors
///
/// [`StaticsError`] as [`super::statics`] (a bad base failure, a solver without an answer).
pub fn survey<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    wrench: &SVector<f64, M>,
    base: &[StaticFailure],
    modes: &[StaticMode],
    options: &StaticsOptions,
    measures: bool,
) -> Result<Survey, StaticsError> {
    let held = |failures: &[StaticFailure]| -> Result<Held, StaticsError> {
        let s = statics_with(m, config, wrench, failures, options, measures)?;
        Ok(Held {
            verdict: s.verdict,
            feasible: s.feasible,
            scale: s.scale,
            capacity_margin: s.capacity_margin,
        })
    };
    run(m, base, modes, &held)
}

/// [`survey`] for a wrench set ([`WrenchSet`]): each [`Held`] says whether the whole set
/// is held ([`super::WrenchSetResult::feasible`]), `scale` is the set's
/// [`super::WrenchSetResult::box_scale`], `verdict` that of its worst vertex and
/// `capacity_margin` is `None`.
///
/// # Errors
///
/// [`StaticsError`] as [`super::statics`].
pub fn survey_set<const M: usize>(
    m: &Manipulator<M>,
    config: &Configuration,
    set: &WrenchSet<M>,
    base: &[StaticFailure],
    modes: &[StaticMode],
    options: &StaticsOptions,
) -> Result<Survey, StaticsError> {
    let held = |failures: &[StaticFailure]| -> Result<Held, StaticsError> {
        let s = wrench_set(m, config, set, failures, options)?;
        Ok(Held {
            verdict: s.worst_vertex.verdict,
            feasible: s.feasible,
            scale: s.box_scale,
            capacity_margin: None,
        })
    };
    run(m, base, modes, &held)
}

/// The survey loop over `held` of one failure set.
fn run<const M: usize>(
    m: &Manipulator<M>,
    base: &[StaticFailure],
    modes: &[StaticMode],
    held: &dyn Fn(&[StaticFailure]) -> Result<Held, StaticsError>,
) -> Result<Survey, StaticsError> {
    let base = held(base)?;
    let mut out = Vec::with_capacity(modes.len());
    for &mode in modes {
        let mut entries = Vec::new();
        for f in single_failures(m, mode) {
            entries.push(SurveyEntry {
                failure: f,
                held: held(&[f])?,
            });
        }
        out.push(SurveyMode {
            mode,
            tolerant: entries.iter().all(|e| e.held.feasible),
            entries,
        });
    }
    Ok(Survey { base, modes: out })
}

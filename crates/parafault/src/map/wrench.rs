//! The wrench-feasible workspace (`map --wrench`, issue 14): at every reachable pose of a
//! map, the statics survey of [`crate::statics::survey()`] — the same function as
//! `inspect --wrench` — for one required platform wrench `W` (at P, base frame, N and
//! N m; a payload `L` is held by `W = -L`) within the model's effort and tension bounds:
//! whether `W` is held (with the named failures of [`MapWrench::failures`], none for the
//! intact manipulator), the largest scale of `W` held, and per `--modes` mode the single
//! failures after which `W` is still held.

use nalgebra::SVector;

use super::{MapError, ModeResult, Sweep};
use crate::platform::ModeFamily;
use crate::screw::pose_from_coords;
use crate::statics::{survey, survey_set, StaticFailure, StaticMode, StaticsOptions, WrenchSet};

/// The wrench of a map.
#[derive(Clone, Debug, PartialEq)]
pub struct MapWrench<const M: usize> {
    /// Required platform wrench `W` at P in the base frame (planar `[fx, fy, mz]`, spatial
    /// `[fx, fy, fz, nx, ny, nz]`; N, N m).
    pub wrench: SVector<f64, M>,
    /// Static failures in force for [`WrenchResult::feasible`] and
    /// [`WrenchResult::scale`] (e.g. one snapped cable); empty: the intact manipulator.
    /// Not with [`super::MapOptions::modes`], whose single failures are counted from the
    /// intact design.
    pub failures: Vec<StaticFailure>,
    /// A disturbance box about [`MapWrench::wrench`]: half-widths `b_k >= 0` (N, N m).
    /// With it [`WrenchResult::feasible`] means the whole set `W + [-b, b]` is held (every
    /// vertex, [`crate::statics::wrench_set()`]), [`WrenchResult::scale`] is the set's
    /// [`crate::statics::WrenchSetResult::box_scale`] and a mode's single failure counts
    /// when the whole set is still held after it.
    pub wrench_box: Option<SVector<f64, M>>,
}

/// The statics of one pose of a wrench map (the numbers `inspect --wrench` reports).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct WrenchResult {
    /// `W` held within every effort or tension bound (with the map's failures).
    pub feasible: bool,
    /// Largest scale `s >= 0` of `W` held within the bounds; `None` when no finite
    /// largest scale exists: no bound limits it (every scale held, e.g. a model without
    /// effort limits) or no `s >= 0` is held ([`crate::statics::Statics::scale`]).
    pub scale: Option<f64>,
    /// Per mode of [`super::MapOptions::modes`] (same order; `None` past their number):
    /// `n_full` = single failures of the mode after which `W` is still held within the
    /// bounds, `tolerant` = after every one of them.
    pub modes: [Option<ModeResult>; 3],
}

/// The static failure of a platform-level mode family (`jam`, `free`, `broken`).
pub fn static_mode(m: ModeFamily) -> StaticMode {
    match m {
        ModeFamily::Jam => StaticMode::Jam,
        ModeFamily::Free => StaticMode::Free,
        ModeFamily::Broken => StaticMode::Broken,
    }
}

/// Checks the wrench of a map on `robot`: finite, failures naming existing joints once,
/// `free` and `effort:T` on actuators only, no failures together with `modes`.
pub(super) fn check<const M: usize>(
    robot: &crate::manipulator::Manipulator<M>,
    w: &MapWrench<M>,
    modes: &[ModeFamily],
) -> Result<(), MapError> {
    if w.wrench.iter().any(|x| !x.is_finite()) {
        return Err(MapError::NonFinite("the wrench"));
    }
    if let Some(b) = &w.wrench_box {
        if b.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(MapError::NonFinite(
                "the wrench box (need finite values >= 0)",
            ));
        }
    }
    if !w.failures.is_empty() && !modes.is_empty() {
        return Err(MapError::WrenchFailuresWithModes);
    }
    for (n, f) in w.failures.iter().enumerate() {
        let joint = robot.legs().get(f.leg).and_then(|l| l.joints.get(f.joint));
        let bad = |why: &str| {
            MapError::BadWrenchFailure(format!("leg {} joint {}: {why}", f.leg + 1, f.joint + 1))
        };
        let Some(j) = joint else {
            return Err(bad("no such joint"));
        };
        if matches!(f.mode, StaticMode::Free | StaticMode::Effort(_)) && !j.actuation.is_active() {
            return Err(bad(
                "passive: only an actuator can be free or stuck at an effort",
            ));
        }
        if let StaticMode::Effort(t) = f.mode {
            if !t.is_finite() {
                return Err(bad("non-finite stuck effort"));
            }
        }
        if w.failures[..n]
            .iter()
            .any(|g| g.leg == f.leg && g.joint == f.joint)
        {
            return Err(bad("given twice"));
        }
    }
    Ok(())
}

impl<const M: usize> Sweep<'_, M> {
    /// With [`super::MapOptions::wrench`]: the statics survey of pose `p` within the
    /// model's effort and tension bounds ([`crate::statics::survey()`] at the configuration
    /// of [`crate::manipulator::Manipulator::inverse_kinematics`], as `inspect --wrench`
    /// computes it); `None` without a wrench or when the pose is unreachable (no leg
    /// configuration), as the other columns of an unreachable pose.
    ///
    /// # Errors
    ///
    /// [`MapError::Statics`] when the statics fail at a reachable pose (a solver without
    /// an answer).
    pub fn evaluate_wrench(&self, p: usize) -> Result<Option<WrenchResult>, MapError> {
        let Some(w) = &self.opts.wrench else {
            return Ok(None);
        };
        let pose = pose_from_coords(&self.coords(p));
        let Ok(config) = self.robot.inverse_kinematics(&pose, &[], None) else {
            return Ok(None);
        };
        let modes: Vec<StaticMode> = self.opts.modes.iter().map(|&m| static_mode(m)).collect();
        let s = match &w.wrench_box {
            None => survey(
                self.robot,
                &config,
                &w.wrench,
                &w.failures,
                &modes,
                &StaticsOptions::default(),
                false,
            ),
            Some(b) => WrenchSet::new(w.wrench, *b, Vec::new()).and_then(|set| {
                survey_set(
                    self.robot,
                    &config,
                    &set,
                    &w.failures,
                    &modes,
                    &StaticsOptions::default(),
                )
            }),
        }
        .map_err(|source| MapError::Statics { pose: p, source })?;
        let mut out = WrenchResult {
            feasible: s.base.feasible,
            scale: s.base.scale,
            modes: [None; 3],
        };
        for (slot, m) in out.modes.iter_mut().zip(&s.modes) {
            let n = m.entries.iter().filter(|e| e.held.feasible).count();
            *slot = Some(ModeResult {
                n_full: u32::try_from(n).unwrap_or(u32::MAX),
                tolerant: m.tolerant,
            });
        }
        Ok(Some(out))
    }
}

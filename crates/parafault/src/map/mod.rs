//! Fault-tolerance maps of the workspace: at every pose of an x-y grid (the other pose
//! coordinates fixed), every leg and every set of up to `K` jammed joints of that leg,
//! the rank of the reduced Jacobian `J_f` (eq. 7), its `M`-th singular value `sigma_min`
//! (sec. 3.2), the relative manipulability `prod sigma(J_f) / prod sigma(J)` and the
//! verdict of sec. 3.1 for the required twist `V` (`dV_r = 0`, eq. 11, with
//! `q_dot = J^# V`, eq. 24, and the jammed joints at zero velocity, eq. 27).
//!
//! Two evaluation paths give the same numbers:
//! - [`kernel`]: a fixed-size, allocation-free closed form for planar legs of the 3-PRPR
//!   type (a held prismatic joint, then revolute - prismatic - revolute), detected from
//!   the leg's data and checked against [`Leg::forward`] and [`Leg::jacobian`] before it
//!   is used; it switches to the SVD of [`crate::linalg`] where a matrix is ill
//!   conditioned (see [`MapOptions::svd_switch`]);
//! - [`spatial_kernel`] (with [`spatial_ik`] for U-P-S / P-U-P-S legs): the same for
//!   spatial legs of 6 or 7 joints (`M = 6`), one factorization of the leg Jacobian per
//!   leg and pose shared by its failure sets, the SVD where a set may be ill conditioned;
//! - the general path: [`Leg::inverse`] (Newton) and
//!   [`crate::singularity::failure_measures`] (the per-pose reference of
//!   `parafault inspect`, Jacobi SVD), for every other leg.
//!
//! Decision rules (one set, used on both paths and by `inspect`, those of
//! [`crate::linalg::Tolerances`]): a singular value counts when
//! `sigma > max(rank_atol, rank_rtol sigma_1)`; a set of jams is fully recoverable when
//! every component of `V_perp = (I - J_f J_f^#) V` (eq. 14-15; for jams the same vector
//! as `dV_r` of eq. 11) has `|x| <= zero_atol + zero_rtol |V|_inf`.
//!
//! With [`MapOptions::limits`], [`Sweep::evaluate_limited`] counts the sets still fully
//! recovered within the joint velocity limits ([`crate::limits::limited_failures`]).

pub mod accum;
mod exact_sum;
pub mod grid;
mod histogram;
pub mod kernel;
pub mod kernel_simd;
pub mod spatial_ik;
pub mod spatial_kernel;
pub mod wrench;

use nalgebra::SVector;
use thiserror::Error;

use crate::leg::{Leg, LegJacobian};
use crate::limits::{limited_failures, LimitsError};
use crate::manipulator::Manipulator;
use crate::platform::{
    joint_roles, mode_failure_sets, survey_verdict, ModeFamily, PlatformError, PlatformVerdict,
    Roles,
};
use crate::recovery::Verdict;
use crate::screw::{pose_from_coords, Twist};
use crate::singularity::{failure_measure, failure_measures, FailureMeasure, SingularityError};

pub use grid::{Axis, Grid, GridAxis, GridSpec, PoseCursor, PoseGrid, Shard, MAX_POSES};
pub use wrench::{MapWrench, WrenchResult};

/// Errors of a map.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MapError {
    /// An axis `MIN:MAX:N` that holds no points or is not increasing.
    #[error("axis {min}:{max}:{n} must have finite MIN < MAX and N >= 2, or N = 1")]
    BadAxis {
        /// First value.
        min: f64,
        /// Last value.
        max: f64,
        /// Number of points.
        n: usize,
    },
    /// A shard `I/N` with `I` outside `1..=N`.
    #[error("shard {index}/{count} must have 1 <= I <= N")]
    BadShard {
        /// Part, from 1.
        index: usize,
        /// Number of parts.
        count: usize,
    },
    /// The number of jammed joints per set must be at least 1.
    #[error("the number of jammed joints per failure set must be at least 1 (got {0})")]
    BadFailureCount(usize),
    /// A leg with more joints than the map handles (failure sets are bit masks).
    #[error("leg {} has {joints} joints; maps handle at most 16", .leg + 1)]
    TooManyJoints {
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// Its joints.
        joints: usize,
    },
    /// A grid of more than [`MAX_POSES`] poses (or whose `nx * ny` overflows).
    #[error("a grid of {nx} x {ny} poses is more than the {max} poses a map handles")]
    TooManyPoses {
        /// Points along x.
        nx: usize,
        /// Points along y.
        ny: usize,
        /// [`MAX_POSES`].
        max: u64,
    },
    /// An N-D grid of more than [`MAX_POSES`] poses (or whose product overflows).
    #[error("a grid of {} poses is more than the {max} poses a map handles", .points.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" x "))]
    TooManyGridPoses {
        /// Points per axis.
        points: Vec<usize>,
        /// [`MAX_POSES`].
        max: u64,
    },
    /// A grid axis over a task coordinate the model does not have (or no axis at all).
    #[error("grid coordinate {coord} is not one of the {dim} task coordinates (or the grid has no axis)")]
    BadCoordinate {
        /// The coordinate index.
        coord: usize,
        /// The task dimension.
        dim: usize,
    },
    /// A grid text (`--grid`) that does not parse: the message names the item.
    #[error("{0}")]
    BadGrid(String),
    /// Two grid axes over one task coordinate.
    #[error("grid coordinate {0} is given twice")]
    DuplicateCoordinate(usize),
    /// The recovery within limits scales a required twist: it needs one.
    #[error("the recovery within joint velocity limits needs a required twist")]
    LimitsNeedTwist,
    /// A non-finite twist or fixed pose coordinate.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    /// The measures failed on the library path.
    #[error("pose index {pose}, leg {}: {source}", .leg + 1)]
    Measure {
        /// Pose index in the grid.
        pose: usize,
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// What failed.
        source: SingularityError,
    },
    /// The platform-level analysis failed.
    #[error("pose index {pose}: {source}")]
    Platform {
        /// Pose index in the grid.
        pose: usize,
        /// What failed.
        source: PlatformError,
    },
    /// More than three modes, or one twice.
    #[error("the failure modes of a map are jam, free and broken, each at most once")]
    BadModes,
    /// The statics of `--wrench` failed (a solver without an answer).
    #[error("pose index {pose}: the statics of the wrench: {source}")]
    Statics {
        /// Pose index in the grid.
        pose: usize,
        /// What failed.
        source: crate::statics::StaticsError,
    },
    /// Named static failures of the wrench together with `modes`: the single failures of
    /// the modes are counted from the intact design, so the two do not combine.
    #[error("the wrench's failures (--wrench-fail) do not go with the failure modes (--modes), whose single failures are those of the intact manipulator")]
    WrenchFailuresWithModes,
    /// A static failure of the wrench that does not fit the manipulator.
    #[error("wrench failure: {0}")]
    BadWrenchFailure(String),
    /// The recovery within limits failed.
    #[error("pose index {pose}, leg {}: {source}", .leg + 1)]
    Limits {
        /// Pose index in the grid.
        pose: usize,
        /// Leg index, from 0 (the message prints it from 1).
        leg: usize,
        /// What failed.
        source: LimitsError,
    },
}

/// What a map computes, besides the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct MapOptions<const M: usize> {
    /// Required platform twist `V` at P in the base frame (m/s, rad/s). `None`: a failure
    /// set counts as fully recoverable when `J_f` keeps rank `M`, i.e. for every twist
    /// (`V_perp = 0` for all `V`, eq. 15); cannot go with `limits`, which scales a twist.
    pub twist: Option<Twist<M>>,
    /// Largest number of jammed joints in a failure set (`K`, at least 1; default 2).
    pub max_failures: usize,
    /// Task coordinates of every pose (see [`crate::screw::pose_from_coords`]); the
    /// components the grid's axes vary are replaced by the grid's.
    pub fixed: SVector<f64, M>,
    /// Where the fast kernel hands a matrix to the SVD: when its smallest singular value
    /// may be below `svd_switch * sigma_1` (a conditioning switch, not a decision
    /// tolerance: both paths decide with [`crate::linalg::Tolerances`]). Default `1e-6`.
    pub svd_switch: f64,
    /// Use the fast kernel where a leg allows it (default true; false forces the general
    /// path, for comparisons).
    pub fast: bool,
    /// Also evaluate the recovery within joint velocity limits (slow: the library's
    /// iterative optimum for every set). Default false.
    pub limits: bool,
    /// Failure modes of the platform-level columns (at most 3, each once): per mode, the
    /// single failures whose platform verdict is full ([`crate::platform::survey_verdict`]
    /// on the general path) and whether all are. Default none.
    pub modes: Vec<ModeFamily>,
    /// The wrench-feasible workspace (`map --wrench`): per pose the statics of
    /// [`wrench`] for this wrench within the model's effort and tension bounds (and per
    /// mode of `modes` its single failures). Default none.
    pub wrench: Option<MapWrench<M>>,
}

impl<const M: usize> MapOptions<M> {
    /// Options with the defaults: `K = 2`, `svd_switch = 1e-6`, fast kernel on.
    pub fn new(twist: Twist<M>, fixed: SVector<f64, M>) -> Self {
        MapOptions {
            twist: Some(twist),
            max_failures: 2,
            fixed,
            svd_switch: 1e-6,
            fast: true,
            limits: false,
            modes: Vec::new(),
            wrench: None,
        }
    }
}

/// The per-pose aggregates of a map row over failure sets, reduced as
/// [`Sweep::evaluate`] reduces them (in the order the sets are added): the number
/// of sets fully recovered, and over the single jams the smallest `sigma_min`, the
/// smallest relative manipulability and whether every one is fully recovered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetTally {
    /// Sets fully recovered.
    pub n_full: u32,
    /// Smallest `sigma_min` over the single jams (`+inf` before any).
    pub worst_sigma_min: f64,
    /// Smallest relative manipulability over the single jams (`+inf` before any).
    pub min_relative_manipulability: f64,
    /// Every single jam fully recovered.
    pub all_single_full: bool,
}

impl Default for SetTally {
    fn default() -> Self {
        SetTally {
            n_full: 0,
            worst_sigma_min: f64::INFINITY,
            min_relative_manipulability: f64::INFINITY,
            all_single_full: true,
        }
    }
}

impl SetTally {
    /// Adds one set.
    #[inline(always)]
    pub fn add(&mut self, r: &SetResult) {
        self.add_parts(
            r.joints,
            r.verdict == Verdict::Full,
            r.sigma_min,
            r.relative_manipulability,
        );
    }

    /// Adds the set `joints` with its verdict (`full`), `sigma_min` and relative
    /// manipulability.
    #[inline(always)]
    fn add_parts(&mut self, joints: u16, full: bool, sigma_min: f64, rel: f64) {
        // a single jam (is_power_of_two: count_ones has no popcnt on baseline x86-64)
        if joints.is_power_of_two() {
            self.add_single(full, sigma_min, rel);
        } else {
            self.add_multiple(full);
        }
    }

    /// Adds a single jam.
    #[inline(always)]
    pub(super) fn add_single(&mut self, full: bool, sigma_min: f64, rel: f64) {
        self.n_full += full as u32;
        self.worst_sigma_min = self.worst_sigma_min.min(sigma_min);
        self.min_relative_manipulability = self.min_relative_manipulability.min(rel);
        self.all_single_full &= full;
    }

    /// Adds a set of two or more jammed joints (or none).
    #[inline(always)]
    pub(super) fn add_multiple(&mut self, full: bool) {
        self.n_full += full as u32;
    }

    /// The row of a reachable pose whose sets were all added: the minima over the single
    /// jams, 0 where there was none.
    #[inline]
    pub fn pose_result(&self) -> PoseResult {
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        PoseResult {
            reachable: true,
            worst_sigma_min: finite(self.worst_sigma_min),
            min_relative_manipulability: finite(self.min_relative_manipulability),
            n_full: self.n_full,
            all_single_full: self.all_single_full,
            ..PoseResult::default()
        }
    }
}

/// One failure set of one leg at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetResult {
    /// Leg index, from 0.
    pub leg: usize,
    /// Jammed joints as a bit mask (bit k = joint k, from 0).
    pub joints: u16,
    /// Rank of `J_f` (eq. 7).
    pub rank: u8,
    /// `M`-th singular value of `J_f` (0 when fewer than `M` columns are left).
    pub sigma_min: f64,
    /// `prod sigma(J_f) / prod sigma(J)` over the `M` singular values (0 when the leg
    /// itself is singular, rank `J < M`).
    pub relative_manipulability: f64,
    /// Whether the healthy joints of the leg recover `V` fully (eq. 11).
    pub verdict: Verdict,
}

impl SetResult {
    /// Number of jammed joints.
    pub fn size(&self) -> u32 {
        self.joints.count_ones()
    }
}

/// The per-pose summary a map row holds.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PoseResult {
    /// Whether every leg reaches the pose (within its joint ranges).
    pub reachable: bool,
    /// Smallest `sigma_min` over the single-joint failures of every leg (0 if unreachable).
    pub worst_sigma_min: f64,
    /// Smallest relative manipulability over the single-joint failures (0 if unreachable).
    pub min_relative_manipulability: f64,
    /// Number of failure sets (all legs, all sizes up to `K`) fully recovered.
    pub n_full: u32,
    /// Whether every single-joint failure of every leg is fully recovered.
    pub all_single_full: bool,
    /// With limits: the sets fully recovered within the joint velocity limits.
    pub n_full_limited: Option<u32>,
    /// With limits: the smallest task scale of the limited optima over the sets that are
    /// fully recovered without limits (`None` when none has a scale): the factor by which
    /// the twist must be slowed so that every recoverable failure stays within the limits.
    pub min_scale: Option<f64>,
    /// With limits: whether every single failure is fully recovered within the limits.
    pub all_single_full_limited: Option<bool>,
    /// Per mode of [`MapOptions::modes`] (same order; `None` past their number or when
    /// unreachable): the platform-level result of its single failures.
    pub modes: [Option<ModeResult>; 3],
    /// With [`MapOptions::wrench`] at a reachable pose: its statics (`None` without a
    /// wrench, at an unreachable pose or where the library's inverse kinematics finds no
    /// configuration).
    pub wrench: Option<WrenchResult>,
}

/// The platform-level result of one failure mode at one pose (sec. 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ModeResult {
    /// Single failures of the mode whose platform verdict is `full` (for the twist, or for
    /// every twist without one).
    pub n_full: u32,
    /// Whether every single failure of the mode is `full` (the manipulator tolerates it).
    pub tolerant: bool,
}

#[allow(clippy::large_enum_variant)] // a few per sweep
enum LegPath {
    Fast(kernel::PrprLeg),
    /// A spatial leg of 6 or 7 joints: [`spatial_ik`] where the leg has its layout (the
    /// library IK otherwise, or where it hands a pose on), then [`spatial_kernel`].
    Spatial(Option<spatial_ik::UpsLeg>),
    General,
}

/// The leg Jacobians at one pose on [`Sweep::evaluate_tally`]'s path, one per leg.
struct TallyScratch<const M: usize> {
    /// From [`spatial_ik`] (where `library` is `None`; then the same columns as `library`
    /// once the pose's factorizations are made).
    fast: Vec<spatial_kernel::SpatialJacobian>,
    /// From the library's inverse kinematics.
    library: Vec<Option<LegJacobian<M>>>,
    /// The factorization of each leg at the pose, refilled from pose to pose.
    factors: Vec<spatial_kernel::LegFactor>,
    /// Whether `factors` holds the leg's factorization at this pose (false where the leg
    /// needs the SVD or is not of 6 or 7 joints).
    factored: Vec<bool>,
    /// The single jams of each leg's sets (bit mask).
    singles: Vec<u16>,
}

/// The batch path's scratch of [`Sweep::evaluate_into`], reused from batch to batch
/// (nothing in it is zeroed per batch).
struct BatchScratch {
    /// Per leg: its Jacobian columns at the batch's poses, in lane layout (one per leg,
    /// allocated once per call: a fixed array for the largest sweep cost a 3 kB memset).
    cols: Vec<kernel_simd::LegLanes>,
    /// Per pose: the sets of the current leg the kernel hands to the SVD path (the first
    /// `n_pending[l]` of `evaluate_batch`; at most 10 sets per leg of 4 joints with 2 jams,
    /// 15 with 4).
    pending: [[u16; 16]; kernel_simd::LANES],
}

/// A configured sweep of one manipulator over a grid.
pub struct Sweep<'a, const M: usize> {
    robot: &'a Manipulator<M>,
    opts: MapOptions<M>,
    grid: PoseGrid,
    /// The x-y grid of the heatmaps ([`PoseGrid::plane`]).
    plane: Grid,
    paths: Vec<LegPath>,
    sets: Vec<Vec<u16>>,
    /// `sets` counted by kind for the batch kernel's per-pose aggregates.
    plans: Vec<kernel_simd::SetPlan>,
    /// Per mode of `opts.modes`: the joint roles of each single failure.
    mode_roles: Vec<Vec<Roles>>,
}

/// [`crate::singularity::failure_sets`] as bit masks (bit k = joint k): all subsets of
/// `0..l` with 1 to `k` elements, by size, then in lexicographic order.
pub fn failure_sets(l: usize, k: usize) -> Vec<u16> {
    crate::singularity::failure_sets(l, k)
        .iter()
        .map(|s| s.iter().fold(0u16, |m, &j| m | (1 << j)))
        .collect()
}

impl<'a, const M: usize> Sweep<'a, M> {
    /// Checks the options and chooses the evaluation path of each leg. `grid`: an x-y
    /// [`Grid`] or an N-D [`PoseGrid`] over task coordinates `0..M`. The planar closed
    /// form ([`kernel`]) holds the orientation fixed: a grid that varies phi takes the
    /// general path for every leg.
    ///
    /// # Errors
    ///
    /// [`MapError`] for options that do not fit the manipulator (failure count, joints,
    /// limits without a twist, non-finite values, grid coordinates past `M`).
    pub fn new(
        robot: &'a Manipulator<M>,
        grid: impl Into<PoseGrid>,
        opts: MapOptions<M>,
    ) -> Result<Self, MapError> {
        let grid: PoseGrid = grid.into();
        grid.checked_len()?;
        if let Some(a) = grid.axes().iter().find(|a| a.coord >= M) {
            return Err(MapError::BadCoordinate {
                coord: a.coord,
                dim: M,
            });
        }
        let orientation_varies = grid.varies(M - 1);
        if opts.max_failures == 0 {
            return Err(MapError::BadFailureCount(0));
        }
        if opts.limits && opts.twist.is_none() {
            return Err(MapError::LimitsNeedTwist);
        }
        if opts.twist.iter().flatten().any(|x| !x.is_finite()) {
            return Err(MapError::NonFinite("the twist"));
        }
        if opts.fixed.iter().any(|x| !x.is_finite()) {
            return Err(MapError::NonFinite("the fixed pose coordinates"));
        }
        let mut paths = Vec::new();
        let mut sets = Vec::new();
        for (i, leg) in robot.legs().iter().enumerate() {
            if leg.len() > 16 {
                return Err(MapError::TooManyJoints {
                    leg: i,
                    joints: leg.len(),
                });
            }
            sets.push(failure_sets(leg.len(), opts.max_failures));
            let fast = if opts.fast && M == 3 && !orientation_varies {
                // a one-point phi axis: its value, as the poses have it
                let phi = grid.axis_of(M - 1).map_or(opts.fixed[M - 1], |a| a.min);
                kernel::PrprLeg::detect(leg, phi)
            } else {
                None
            };
            let spatial = opts.fast
                && M == 6
                && (spatial_kernel::MIN_JOINTS..=spatial_kernel::MAX_JOINTS).contains(&leg.len());
            paths.push(match fast {
                Some(k) => LegPath::Fast(k),
                None if spatial => {
                    LegPath::Spatial(spatial_ik::UpsLeg::detect(leg, i, &robot.tolerances))
                }
                None => LegPath::General,
            });
        }
        if opts.modes.len() > 3
            || opts
                .modes
                .iter()
                .enumerate()
                .any(|(i, m)| opts.modes[..i].contains(m))
        {
            return Err(MapError::BadModes);
        }
        if let Some(w) = &opts.wrench {
            wrench::check(robot, w, &opts.modes)?;
        }
        let mut mode_roles = Vec::with_capacity(opts.modes.len());
        for &m in &opts.modes {
            let roles = mode_failure_sets(robot.legs(), m, 1)
                .iter()
                .map(|fs| joint_roles(robot.legs(), fs, None))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|_| MapError::BadModes)?;
            mode_roles.push(roles);
        }
        let plane = grid.plane(opts.fixed.as_slice());
        Ok(Sweep {
            robot,
            opts,
            grid,
            plane,
            paths,
            plans: sets.iter().map(|s| kernel_simd::SetPlan::new(s)).collect(),
            sets,
            mode_roles,
        })
    }

    /// The x-y grid of the heatmaps: the grid's x and y axes (a fixed coordinate as one
    /// point); the whole grid for a map over x and y.
    pub fn grid(&self) -> &Grid {
        &self.plane
    }

    /// The pose grid (every axis, first fastest).
    pub fn pose_grid(&self) -> &PoseGrid {
        &self.grid
    }

    /// The options.
    pub fn options(&self) -> &MapOptions<M> {
        &self.opts
    }

    /// Whether leg `leg` (from 0) runs on a fast path ([`kernel`] or [`spatial_kernel`]).
    pub fn is_fast(&self, leg: usize) -> bool {
        matches!(
            self.paths.get(leg),
            Some(LegPath::Fast(_) | LegPath::Spatial(_))
        )
    }

    /// Number of failure sets per pose (all legs).
    pub fn sets_per_pose(&self) -> usize {
        self.sets.iter().map(|s| s.len()).sum()
    }

    /// Task coordinates of pose index `p`.
    pub fn coords(&self, p: usize) -> SVector<f64, M> {
        let mut c = self.opts.fixed;
        self.grid.fill(p, c.as_mut_slice());
        c
    }

    /// The required twist; zero without one, whose verdicts [`Sweep::visit`] replaces.
    fn twist(&self) -> Twist<M> {
        self.opts.twist.unwrap_or_else(Twist::<M>::zeros)
    }

    /// Every failure set at pose `p`, handed to `f` leg by leg (within a leg, sets the
    /// closed form hands to the SVD come last); returns whether the pose is reachable
    /// (nothing is handed on when it is not).
    ///
    /// # Errors
    ///
    /// [`MapError`] when a pose's evaluation fails (see [`Sweep::evaluate`]).
    pub fn visit(&self, p: usize, f: &mut impl FnMut(SetResult)) -> Result<bool, MapError> {
        if self.opts.twist.is_none() {
            // Full for every twist exactly when J_f keeps rank M (eq. 15 for all V).
            let mut g = |r: SetResult| {
                let verdict = if usize::from(r.rank) == M {
                    Verdict::Full
                } else {
                    Verdict::Partial
                };
                f(SetResult { verdict, ..r })
            };
            return self.visit_sets(p, &mut g);
        }
        self.visit_sets(p, f)
    }

    /// [`Sweep::visit`] with the verdicts for the required twist.
    fn visit_sets(&self, p: usize, f: &mut impl FnMut(SetResult)) -> Result<bool, MapError> {
        let c = self.coords(p);
        // Reachability first: no set is reported for a pose some leg cannot reach.
        let mut fast_cols: [Option<kernel::LegState>; 8] = [None; 8];
        let mut general_j: Vec<(usize, LegJacobian<M>)> = Vec::new();
        let mut spatial_j: [Option<spatial_kernel::SpatialJacobian>; 8] = [None; 8];
        // The pose once for every spatial leg (rotation matrix and position of P).
        let spatial_pose = (M == 6).then(|| {
            let pose = pose_from_coords(&c);
            (
                *pose.rotation.to_rotation_matrix().matrix(),
                pose.translation.vector,
            )
        });
        for (i, (leg, path)) in self.robot.legs().iter().zip(&self.paths).enumerate() {
            match path {
                LegPath::Fast(k) => match k.solve(c[0], c[1]) {
                    Some(s) if i < fast_cols.len() => fast_cols[i] = Some(s),
                    Some(_) => general_j.push((i, k.jacobian::<M>(c[0], c[1]))),
                    None => return Ok(false),
                },
                LegPath::Spatial(Some(k)) if i < spatial_j.len() => {
                    let jac = spatial_pose
                        .as_ref()
                        .and_then(|(rt, p)| k.jacobian_at(rt, p, &self.robot.tolerances));
                    match jac {
                        Some(j) => spatial_j[i] = Some(j),
                        None => match self.general_jacobian(leg, i, &c) {
                            Some(j) => general_j.push((i, j)),
                            None => return Ok(false),
                        },
                    }
                }
                LegPath::General | LegPath::Spatial(_) => match self.general_jacobian(leg, i, &c) {
                    Some(j) => general_j.push((i, j)),
                    None => return Ok(false),
                },
            }
        }
        let tol = &self.robot.tolerances;
        for (i, path) in self.paths.iter().enumerate() {
            if let (LegPath::Fast(k), Some(Some(s))) = (path, fast_cols.get(i)) {
                let sets = &self.sets[i];
                // Sets the closed form hands to the SVD: done after the leg, so that the
                // per-set callback stays small enough to be inlined.
                let mut pending = [0u16; 16];
                let mut n_pending = 0;
                let done = kernel::eval_sets(
                    s,
                    &Twist::<3>::from_fn(|r, _| self.twist()[r]),
                    sets,
                    tol,
                    self.opts.svd_switch,
                    &mut |o| match o {
                        kernel::Outcome::Done(r) => f(SetResult { leg: i, ..r }),
                        kernel::Outcome::NeedsSvd(mask) => {
                            if let Some(slot) = pending.get_mut(n_pending) {
                                *slot = mask;
                                n_pending += 1;
                            }
                        }
                    },
                );
                if n_pending > 0 {
                    let j = k.jacobian::<M>(c[0], c[1]);
                    for &mask in &pending[..n_pending] {
                        self.general_sets(p, i, &j, Some(mask), f)?;
                    }
                }
                if !done {
                    // Ill-conditioned healthy leg: the whole leg on the SVD path.
                    let j = k.jacobian::<M>(c[0], c[1]);
                    self.general_sets(p, i, &j, None, f)?;
                }
            } else if let Some(Some(jac)) = spatial_j.get(i) {
                self.spatial_sets(p, i, jac, None, f)?;
            } else if let Some((_, j)) = general_j.iter().find(|(l, _)| *l == i) {
                if matches!(path, LegPath::Spatial(_)) {
                    match spatial_kernel::SpatialJacobian::from_fn(j.ncols(), |r, c| j[(r, c)]) {
                        Some(jac) if M == 6 => self.spatial_sets(p, i, &jac, Some(j), f)?,
                        _ => self.general_sets(p, i, j, None, f)?,
                    }
                } else {
                    self.general_sets(p, i, j, None, f)?;
                }
            }
        }
        Ok(true)
    }

    /// The sets of leg `i` with Jacobian `j` on [`spatial_kernel`] (`M = 6`, 6 or 7
    /// joints), the ill-conditioned ones (or the whole leg) on the library path.
    /// `j`: the same Jacobian as the library's type when the caller has it (built here
    /// only when a set needs the SVD).
    fn spatial_sets(
        &self,
        p: usize,
        i: usize,
        jac: &spatial_kernel::SpatialJacobian,
        j: Option<&LegJacobian<M>>,
        f: &mut impl FnMut(SetResult),
    ) -> Result<(), MapError> {
        let tw = self.twist();
        let v: [f64; 6] = std::array::from_fn(|r| tw[r]);
        let mut pending = [0u16; 128];
        let mut n_pending = 0;
        let mut overflow = false;
        let done = spatial_kernel::eval_sets(
            jac,
            &v,
            &self.sets[i],
            &self.robot.tolerances,
            self.opts.svd_switch,
            &mut |o| match o {
                kernel::Outcome::Done(r) => f(SetResult { leg: i, ..r }),
                kernel::Outcome::NeedsSvd(mask) => match pending.get_mut(n_pending) {
                    Some(slot) => {
                        *slot = mask;
                        n_pending += 1;
                    }
                    None => overflow = true,
                },
            },
        );
        // At most 127 sets for 7 joints: the pending list cannot overflow.
        debug_assert!(!overflow);
        self.spatial_hand_on(p, i, jac, j, done, &pending[..n_pending], f)
    }

    /// The sets [`spatial_kernel`] handed on for leg `i` at pose `p` (`pending`; the
    /// whole leg when not `done`) on the library path, with `j`, or the library matrix
    /// of `jac` built here when `j` is `None` (only if some set needs it).
    #[allow(clippy::too_many_arguments)]
    fn spatial_hand_on(
        &self,
        p: usize,
        i: usize,
        jac: &spatial_kernel::SpatialJacobian,
        j: Option<&LegJacobian<M>>,
        done: bool,
        pending: &[u16],
        f: &mut impl FnMut(SetResult),
    ) -> Result<(), MapError> {
        if done && pending.is_empty() {
            return Ok(());
        }
        let built;
        let j = match j {
            Some(j) => j,
            None => {
                built = jac.to_leg_jacobian::<M>();
                &built
            }
        };
        if !done {
            return self.general_sets(p, i, j, None, f);
        }
        for &mask in pending {
            self.general_sets(p, i, j, Some(mask), f)?;
        }
        Ok(())
    }

    fn general_jacobian(&self, leg: &Leg, i: usize, c: &SVector<f64, M>) -> Option<LegJacobian<M>> {
        let pose = pose_from_coords(c);
        let fixed = vec![None; leg.len()];
        let q = leg
            .inverse(i, &pose, M, &fixed, None, &self.robot.tolerances)
            .ok()?;
        Some(leg.jacobian::<M>(q.as_slice()))
    }

    /// The library path for the sets of leg `i` with Jacobian `j` (only the set `only`
    /// when given): [`crate::singularity::failure_measures`], the per-pose reference of
    /// `parafault inspect`.
    pub(crate) fn general_sets(
        &self,
        p: usize,
        i: usize,
        j: &LegJacobian<M>,
        only: Option<u16>,
        f: &mut impl FnMut(SetResult),
    ) -> Result<(), MapError> {
        let err = |source| MapError::Measure {
            pose: p,
            leg: i,
            source,
        };
        let v = &self.twist();
        let tol = &self.robot.tolerances;
        let emit = |m: &FailureMeasure, f: &mut dyn FnMut(SetResult)| {
            f(SetResult {
                leg: i,
                joints: m.joints.iter().fold(0u16, |a, &k| a | (1 << k)),
                rank: m.rank as u8,
                sigma_min: m.sigma_min,
                relative_manipulability: m.relative_manipulability,
                verdict: m.verdict.unwrap_or(Verdict::Partial),
            })
        };
        match only {
            Some(mask) => {
                let joints: Vec<usize> = (0..j.ncols()).filter(|k| mask & (1 << k) != 0).collect();
                let m = failure_measure(j, &joints, Some(v), tol).map_err(err)?;
                emit(&m, f);
            }
            None => {
                for m in failure_measures(j, self.opts.max_failures, Some(v), tol).map_err(err)? {
                    emit(&m, f);
                }
            }
        }
        Ok(())
    }

    /// With [`MapOptions::limits`]: per leg, the jammed failure sets still fully
    /// recovered within the joint velocity limits ([`crate::limits::limited_failures`],
    /// the library's iterative optimum) at pose `p`: `(count, smallest task scale over the
    /// sets fully recovered without limits, every single failure full)`, `None` when the
    /// pose is unreachable.
    ///
    /// # Errors
    ///
    /// [`MapError::Limits`] when the limited recovery fails at a reachable pose.
    pub fn evaluate_limited(&self, p: usize) -> Result<Option<(u32, Option<f64>, bool)>, MapError> {
        let c = self.coords(p);
        let ropts = self.robot.recovery_options();
        let mut n = 0u32;
        let mut min_scale: Option<f64> = None;
        let mut all_single = true;
        for (i, (leg, path)) in self.robot.legs().iter().zip(&self.paths).enumerate() {
            let j = match path {
                LegPath::Fast(k) => match k.solve(c[0], c[1]) {
                    Some(_) => k.jacobian::<M>(c[0], c[1]),
                    None => return Ok(None),
                },
                LegPath::General | LegPath::Spatial(_) => match self.general_jacobian(leg, i, &c) {
                    Some(j) => j,
                    None => return Ok(None),
                },
            };
            let limits: Vec<_> = leg.joints.iter().map(|jt| jt.velocity_limit).collect();
            let sets = limited_failures(&j, self.opts.max_failures, &self.twist(), &limits, &ropts)
                .map_err(|source| MapError::Limits {
                    pose: p,
                    leg: i,
                    source,
                })?;
            let unlimited = failure_measures(
                &j,
                self.opts.max_failures,
                Some(&self.twist()),
                &self.robot.tolerances,
            )
            .map_err(|source| MapError::Measure {
                pose: p,
                leg: i,
                source,
            })?;
            for (s, u) in sets.iter().zip(&unlimited) {
                let full = s.verdict == Verdict::Full;
                n += full as u32;
                if s.joints.len() == 1 {
                    all_single &= full;
                }
                // The scale matters for the sets the healthy joints recover without limits.
                if let (Some(x), Some(Verdict::Full)) = (s.scale, u.verdict) {
                    min_scale = Some(min_scale.map_or(x, |m: f64| m.min(x)));
                }
            }
        }
        Ok(Some((n, min_scale, all_single)))
    }

    /// Every leg Jacobian at pose `p` (eq. 3, `M x l_i` at P in the base frame; the planar
    /// closed form where the kernel applies, the library IK otherwise), `None` when a leg
    /// cannot reach it.
    pub fn jacobians(&self, p: usize) -> Option<Vec<LegJacobian<M>>> {
        let c = self.coords(p);
        let mut out = Vec::with_capacity(self.paths.len());
        for (i, (leg, path)) in self.robot.legs().iter().zip(&self.paths).enumerate() {
            out.push(match path {
                LegPath::Fast(k) => {
                    k.solve(c[0], c[1])?;
                    k.jacobian::<M>(c[0], c[1])
                }
                // The platform analysis takes a full leg Jacobian: the spatial fast path's
                // stack layout is not one, so spatial legs take the library IK here.
                LegPath::General | LegPath::Spatial(_) => self.general_jacobian(leg, i, &c)?,
            });
        }
        Some(out)
    }

    /// With [`MapOptions::modes`]: per mode, the single failures whose platform verdict
    /// ([`crate::platform::survey_verdict`]) is full, and whether all are; `None` when the
    /// pose is unreachable. The general path (Jacobi SVDs), also for jams.
    ///
    /// # Errors
    ///
    /// [`MapError::Platform`] when the platform analysis fails at a reachable pose.
    pub fn evaluate_modes(&self, p: usize) -> Result<Option<[Option<ModeResult>; 3]>, MapError> {
        let Some(jacobians) = self.jacobians(p) else {
            return Ok(None);
        };
        let twist = self.opts.twist;
        let mut out = [None; 3];
        for (slot, roles) in out.iter_mut().zip(&self.mode_roles) {
            let mut n_full = 0u32;
            for r in roles {
                let (verdict, _) =
                    survey_verdict(&jacobians, r, twist.as_ref(), &self.robot.tolerances)
                        .map_err(|source| MapError::Platform { pose: p, source })?;
                n_full += (verdict == PlatformVerdict::Full) as u32;
            }
            *slot = Some(ModeResult {
                n_full,
                tolerant: n_full as usize == roles.len(),
            });
        }
        Ok(Some(out))
    }

    /// The per-pose summary of pose index `p`.
    ///
    /// # Errors
    ///
    /// [`MapError::Measure`], [`MapError::Limits`] or [`MapError::Platform`] when a
    /// measure, a limited recovery or a platform analysis fails at a reachable pose.
    pub fn evaluate(&self, p: usize) -> Result<PoseResult, MapError> {
        let mut tally = SetTally::default();
        if !self.visit(p, &mut |r: SetResult| tally.add(&r))? {
            return Ok(PoseResult::default());
        }
        let mut r = tally.pose_result();
        if !self.opts.modes.is_empty() {
            r.modes = self.evaluate_modes(p)?.unwrap_or_default();
        }
        r.wrench = self.evaluate_wrench(p)?;
        if self.opts.limits {
            if let Some((n, scale, single)) = self.evaluate_limited(p)? {
                r.n_full_limited = Some(n);
                r.min_scale = scale;
                r.all_single_full_limited = Some(single);
            }
        }
        Ok(r)
    }

    /// Every failure set at pose `p`, leg by leg in [`failure_sets`] order (allocates;
    /// for reports and tests).
    ///
    /// # Errors
    ///
    /// As [`Sweep::evaluate`].
    pub fn evaluate_sets(&self, p: usize) -> Result<Option<Vec<SetResult>>, MapError> {
        let mut out = Vec::new();
        let reachable = self.visit(p, &mut |r| out.push(r))?;
        out.sort_by_key(|r| (r.leg, self.sets[r.leg].iter().position(|&m| m == r.joints)));
        Ok(reachable.then_some(out))
    }

    /// Summaries of poses `start .. start + out.len()`, one thread.
    ///
    /// # Errors
    ///
    /// As [`Sweep::evaluate`], for the first pose that fails.
    ///
    /// Where every leg runs on [`kernel`], a twist is given, `limits` is off and no
    /// platform-level `modes` are asked for (the batch kernel computes the jam sets only), poses go
    /// in batches of [`kernel_simd::LANES`] through [`kernel_simd::eval_aggregates_batch`] on
    /// the path of [`kernel_simd::KernelPath::detect`] (AVX2 when the CPU has it, unless
    /// `PARAFAULT_SIMD=off`): the same results as [`Sweep::evaluate`], bit for bit.
    pub fn evaluate_into(&self, start: usize, out: &mut [PoseResult]) -> Result<(), MapError> {
        let path = kernel_simd::KernelPath::detect();
        // Rows that need only the jam sets' aggregates (no limits, modes or wrench).
        let jams_only = self.opts.twist.is_some()
            && !self.opts.limits
            && self.opts.modes.is_empty()
            && self.opts.wrench.is_none();
        let batch = jams_only
            && self.paths.iter().all(|p| matches!(p, LegPath::Fast(_)))
            && path == kernel_simd::KernelPath::Avx2;
        // Spatial sweeps of such rows: the sets of each leg reduced in the kernel
        // (spatial_kernel::eval_tally), no SetResult per set.
        let tally =
            M == 6 && jams_only && self.paths.iter().all(|p| matches!(p, LegPath::Spatial(_)));
        if tally {
            let mut legs = TallyScratch {
                fast: vec![spatial_kernel::SpatialJacobian::default(); self.paths.len()],
                library: (0..self.paths.len()).map(|_| None).collect(),
                factors: (0..self.paths.len())
                    .map(|_| spatial_kernel::LegFactor::default())
                    .collect(),
                factored: vec![false; self.paths.len()],
                singles: self
                    .sets
                    .iter()
                    .map(|s| spatial_kernel::single_jams(s))
                    .collect(),
            };
            for (j, o) in out.iter_mut().enumerate() {
                *o = self.evaluate_tally(start + j, &mut legs)?;
            }
            return Ok(());
        }
        let mut k = 0;
        if batch {
            const L: usize = kernel_simd::LANES;
            // Reused from batch to batch: nothing zeroed per batch.
            let mut scratch = BatchScratch {
                cols: vec![kernel_simd::LegLanes::ZERO; self.paths.len()],
                pending: [[0; 16]; L],
            };
            // The legs (every one on the kernel: `batch`).
            let legs: Vec<&kernel::PrprLeg> = self
                .paths
                .iter()
                .filter_map(|p| match p {
                    LegPath::Fast(k) => Some(k),
                    _ => None,
                })
                .collect();
            // consecutive poses: their coordinates by a cursor (no division per pose)
            let mut at = self.grid.cursor(start);
            while let Some(part) = out.get_mut(k..k + L) {
                let Ok(part) = <&mut [PoseResult; L]>::try_from(part) else {
                    break;
                };
                let (mut px, mut py) = ([0.0; L], [0.0; L]);
                at.take_xy(self.opts.fixed.as_slice(), &mut px, &mut py);
                let xy = (&px, &py);
                let (s, lg) = (&mut scratch, legs.as_slice());
                // one instance per number of legs: the leg columns in `scratch`
                let done = match legs.len() {
                    1 => self.evaluate_batch::<1>(start + k, lg, xy, path, part, s)?,
                    2 => self.evaluate_batch::<2>(start + k, lg, xy, path, part, s)?,
                    3 => self.evaluate_batch::<3>(start + k, lg, xy, path, part, s)?,
                    4 => self.evaluate_batch::<4>(start + k, lg, xy, path, part, s)?,
                    5 => self.evaluate_batch::<5>(start + k, lg, xy, path, part, s)?,
                    6 => self.evaluate_batch::<6>(start + k, lg, xy, path, part, s)?,
                    7 => self.evaluate_batch::<7>(start + k, lg, xy, path, part, s)?,
                    8 => self.evaluate_batch::<8>(start + k, lg, xy, path, part, s)?,
                    _ => false,
                };
                if !done {
                    for (j, o) in part.iter_mut().enumerate() {
                        *o = self.evaluate(start + k + j)?;
                    }
                }
                k += L;
            }
        }
        for (j, o) in out[k..].iter_mut().enumerate() {
            *o = self.evaluate(start + k + j)?;
        }
        Ok(())
    }

    /// [`Sweep::evaluate`] of pose `p` for a sweep of spatial legs only
    /// ([`LegPath::Spatial`]) with a twist and without limits, platform modes or wrench
    /// (checked by the caller): the inverse kinematics of [`Sweep::visit`], then per leg
    /// [`spatial_kernel::eval_tally`] instead of a [`SetResult`] per set, the sets it
    /// hands on (or the whole leg) on the library path after the leg's other sets, as
    /// [`Sweep::visit`] reports them: the same aggregates in the same order of
    /// reduction, so the same results as [`Sweep::evaluate`] bit for bit. `legs`: the
    /// leg Jacobians (reused from pose to pose), one per leg.
    fn evaluate_tally(&self, p: usize, legs: &mut TallyScratch<M>) -> Result<PoseResult, MapError> {
        let c = self.coords(p);
        let pose = pose_from_coords(&c);
        let (rt, pp) = (
            *pose.rotation.to_rotation_matrix().matrix(),
            pose.translation.vector,
        );
        let tol = &self.robot.tolerances;
        // Reachability first, as in visit_sets: nothing is evaluated at a pose some leg
        // cannot reach.
        let legs_it = self.robot.legs().iter().zip(&self.paths);
        for (i, ((leg, path), (fast, library))) in legs_it
            .zip(legs.fast.iter_mut().zip(legs.library.iter_mut()))
            .enumerate()
        {
            // (visit_sets keeps the Jacobians of the first 8 legs on the stack: the
            // others take the library IK there, and here.)
            let found = match path {
                LegPath::Spatial(Some(k)) if i < 8 => k.jacobian_into(&rt, &pp, tol, fast),
                _ => false,
            };
            *library = None;
            if !found {
                match self.general_jacobian(leg, i, &c) {
                    Some(j) => *library = Some(j),
                    None => return Ok(PoseResult::default()),
                }
            }
        }
        let tw = self.twist();
        let v: [f64; 6] = std::array::from_fn(|r| tw[r]);
        // Every leg's factorization first, and the largest lower bound of lambda =
        // 1 / sigma_min^2 over the single jams of the pose (LegFactor): the jams whose
        // upper bound is below it are not the minimum.
        let TallyScratch {
            fast,
            library,
            factors,
            factored,
            singles,
        } = legs;
        let mut floor = 0.0f64;
        for (i, (((fast, library), factor), ok)) in fast
            .iter_mut()
            .zip(&*library)
            .zip(factors.iter_mut())
            .zip(factored.iter_mut())
            .enumerate()
        {
            *ok = false;
            if let Some(j) = library {
                // A leg not of 6 or 7 joints: no factorization, the whole leg on the
                // library path below.
                let Some(jac) =
                    spatial_kernel::SpatialJacobian::from_fn(j.ncols(), |r, c| j[(r, c)])
                else {
                    continue;
                };
                *fast = jac;
            }
            *ok = factor.factor(fast, &v, tol, self.opts.svd_switch, singles[i]);
            if *ok {
                floor = floor.max(factor.floor(singles[i]));
            }
        }
        let mut tally = SetTally::default();
        for (i, (((jac, library), factor), &ok)) in fast
            .iter()
            .zip(&*library)
            .zip(factors.iter_mut())
            .zip(&*factored)
            .enumerate()
        {
            let mut pending = [0u16; 128];
            let mut n_pending = 0;
            if ok {
                factor.tally(&v, &self.sets[i], tol, floor, &mut tally, &mut |mask| {
                    // At most 127 sets for 7 joints: the list cannot overflow.
                    if let Some(slot) = pending.get_mut(n_pending) {
                        *slot = mask;
                        n_pending += 1;
                    }
                });
            }
            self.spatial_hand_on(
                p,
                i,
                jac,
                library.as_ref(),
                ok,
                &pending[..n_pending],
                &mut |r| tally.add(&r),
            )?;
        }
        Ok(tally.pose_result())
    }

    /// [`Sweep::evaluate`] of the poses `start .. start + LANES` at the platform positions
    /// `xy = (px, py)` through the batch kernel (`N` legs `legs`, every leg of the sweep on
    /// [`kernel`], a twist, no limits: checked by the caller): the batch inverse kinematics
    /// ([`kernel_simd::solve_lanes_all`], the columns in lane layout in `scratch`), then per
    /// leg [`kernel_simd::eval_aggregates_lanes`]; false, having written nothing, when
    /// there are not `N` legs on the kernel or some leg does not reach one of the poses
    /// (the caller then evaluates them one by one).
    fn evaluate_batch<const N: usize>(
        &self,
        start: usize,
        legs: &[&kernel::PrprLeg],
        xy: (&[f64; kernel_simd::LANES], &[f64; kernel_simd::LANES]),
        path: kernel_simd::KernelPath,
        out: &mut [PoseResult; kernel_simd::LANES],
        scratch: &mut BatchScratch,
    ) -> Result<bool, MapError> {
        const L: usize = kernel_simd::LANES;
        let (px, py) = xy;
        let (Ok(legs), true) = (
            <&[&kernel::PrprLeg; N]>::try_from(legs),
            self.paths.len() == N,
        ) else {
            return Ok(false);
        };
        let BatchScratch { cols, pending } = scratch;
        let Some(cols) = cols.get_mut(..N) else {
            return Ok(false);
        };
        // Every leg at every pose first (nothing is evaluated when one misses a pose).
        if !kernel_simd::solve_lanes_all(path, legs, px, py, cols) {
            return Ok(false);
        }
        let tw = self.twist();
        let v = Twist::<3>::from_fn(|r, _| tw[r]);
        let tol = &self.robot.tolerances;
        // The pose tallies (SetTally) in lanes: what the kernel adds in registers
        // (n_full and the minima), and `all_single_full` (only the library path's sets
        // change it).
        let mut acc = kernel_simd::LegAggregates::NONE;
        let mut all_single_full = [true; L];
        for (i, (k, c)) in legs.iter().zip(&*cols).enumerate() {
            // `pending[l][..n_pending[l]]`: the sets of pose `l` handed on (the rest of
            // the arrays is stale, never read).
            let mut n_pending = [0usize; L];
            let mut handed_on = false;
            // Per-pose aggregates (vector mins and counts) added into `acc` as
            // SetTally adds them; a callback only for the sets that need the SVD.
            let done = kernel_simd::eval_aggregates_lanes_into(
                path,
                c,
                &v,
                &self.plans[i],
                tol,
                self.opts.svd_switch,
                &mut acc,
                &mut |l, mask| {
                    if let Some(slot) = pending[l].get_mut(n_pending[l]) {
                        *slot = mask;
                        n_pending[l] += 1;
                        handed_on = true;
                    }
                },
            );
            // The library path, as in Sweep::visit, for the sets (or legs) the kernel
            // hands on (rare: one test when there are none), after the leg's kernel sets.
            if !handed_on && done == [true; L] {
                continue;
            }
            for l in 0..L {
                if n_pending[l] == 0 && done[l] {
                    continue;
                }
                let j = k.jacobian::<M>(px[l], py[l]);
                let mut t = SetTally {
                    n_full: acc.n_full[l],
                    worst_sigma_min: acc.worst_sigma_min[l],
                    min_relative_manipulability: acc.min_relative_manipulability[l],
                    all_single_full: all_single_full[l],
                };
                let mut g = |r: SetResult| t.add(&r);
                for &mask in &pending[l][..n_pending[l]] {
                    self.general_sets(start + l, i, &j, Some(mask), &mut g)?;
                }
                if !done[l] {
                    self.general_sets(start + l, i, &j, None, &mut g)?;
                }
                acc.n_full[l] = t.n_full;
                acc.worst_sigma_min[l] = t.worst_sigma_min;
                acc.min_relative_manipulability[l] = t.min_relative_manipulability;
                all_single_full[l] = t.all_single_full;
            }
        }
        for (l, o) in out.iter_mut().enumerate() {
            let t = SetTally {
                n_full: acc.n_full[l],
                worst_sigma_min: acc.worst_sigma_min[l],
                min_relative_manipulability: acc.min_relative_manipulability[l],
                all_single_full: all_single_full[l],
            };
            *o = t.pose_result();
        }
        Ok(true)
    }
}

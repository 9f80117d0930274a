//! The outputs of `parafault map` (README, `parafault map`): `map.csv`, `map.parquet`
//! (row groups of fixed size), `sets.csv` and `summary.json`, and the pipeline that
//! computes poses in batches on a rayon pool and streams them to those writers in grid
//! order ([`run`]), so memory stays flat as the grid grows.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

use parafault::manipulator::Manipulator;
use parafault::map::accum::{Histogram, MapStats};
use parafault::map::{Grid, GridAxis, ModeResult, PoseCursor, PoseGrid, PoseResult, Shard, Sweep};
use parquet::data_type::{BoolType, DoubleType, Int32Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::text::{Grow, Line, Out, LINE, WIDEST};
use crate::{Error, Result};

/// Cells per axis of the heatmap raster (memory: 2 x 800 x 800 x 4 bytes at most).
pub const RASTER_CELLS: usize = 800;
/// Rows per parquet row group (and per CSV flush).
const ROW_GROUP: usize = 65_536;
/// Poses per batch and thread.
const BATCH_PER_THREAD: usize = 8_192;

/// One grid axis in `summary.json` (m): `min`, `max` and the number of points `n`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisMeta {
    /// Last point (m).
    pub max: f64,
    /// First point (m).
    pub min: f64,
    /// Number of points.
    pub n: usize,
}

/// One axis of an N-D grid in `summary.json`: its task coordinate (`x`, `y`, `phi`;
/// spatial `x`, `y`, `z`, `roll`, `pitch`, `yaw`), `min`, `max` (m or rad) and `n`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridAxisMeta {
    /// The task coordinate ([`parafault::map::grid::coordinate_names`]).
    pub coordinate: String,
    /// Last point (m or rad).
    pub max: f64,
    /// First point (m or rad).
    pub min: f64,
    /// Number of points.
    pub n: usize,
}

/// The grid in `summary.json`: both axes and the row order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridMeta {
    /// The axes of an N-D grid (`--grid`), first fastest; absent for an x-y grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axes: Option<Vec<GridAxisMeta>>,
    /// Row order of the files: `x fastest: row = iy * nx + ix`, or for an N-D grid
    /// `first axis fastest: row = i0 + n0 (i1 + n1 (i2 + ...))`.
    pub order: String,
    /// The x axis (base frame, m).
    pub x: AxisMeta,
    /// The y axis (base frame, m).
    pub y: AxisMeta,
}

/// The shard `I/N` of a map in `summary.json` (both from 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardMeta {
    /// Number of shards `N`.
    pub count: usize,
    /// This shard `I`, from 1.
    pub index: usize,
}

/// The rank and zero tolerances of the verdicts (eq. 7 rank, eq. 14-15 `V_perp = 0`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TolerancesMeta {
    /// Absolute rank tolerance on singular values.
    pub rank_atol: f64,
    /// Relative rank tolerance on singular values.
    pub rank_rtol: f64,
    /// Absolute tolerance of a zero vector.
    pub zero_atol: f64,
    /// Relative tolerance of a zero vector.
    pub zero_rtol: f64,
}

/// Everything that identifies a map (shards of one map agree on it but for `shard`): the
/// metadata part of `summary.json`. Fields are in the alphabetical order of the file's
/// keys.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapMeta {
    /// The base attachment points A_i of the legs, in leg order: x and y in the base frame
    /// (m). The heatmaps draw them; `map-merge` reads them from here, so a merged map of a
    /// model file equals the single run without the model.
    pub base_points: Vec<[f64; 2]>,
    /// The failure mode of the sets: `jam`.
    pub failure_mode: String,
    /// Legs (from 1) evaluated by the closed-form fast kernel.
    pub fast_kernel_legs: Vec<usize>,
    /// The fixed task coordinates (m and rad; x, y entries unused).
    pub fixed_coordinates: Vec<f64>,
    /// The grid.
    pub grid: GridMeta,
    /// Whether the `--limits` measures were computed.
    pub limits: bool,
    /// Largest number of jammed joints per set.
    pub max_failures: usize,
    /// Model name.
    pub model: String,
    /// The `--modes` of the platform-level columns (keys `modes` and `singles_<mode>`;
    /// none without `--modes`).
    #[serde(flatten)]
    pub modes: ModesMeta,
    /// Whether `sets.csv` was written.
    pub per_set: bool,
    /// The fixed orientation (rad): the last task coordinate.
    pub phi_rad: f64,
    /// Failure sets evaluated per pose.
    pub sets_per_pose: usize,
    /// Which part of the grid this map holds.
    pub shard: ShardMeta,
    /// Tolerances of the verdicts.
    pub tolerances: TolerancesMeta,
    /// The required twist (m/s, rad/s), if one was given.
    pub twist: Option<Vec<f64>>,
    /// How the verdict is decided.
    pub verdict_rule: String,
    /// The `--wrench` of the wrench columns (key `wrench`; absent without `--wrench`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench: Option<WrenchMeta>,
}

/// The `--wrench` of a map in `summary.json` (key `wrench`): the required platform wrench,
/// the static failures in force for `wrench_feasible` and `wrench_scale`, and per
/// `--modes` mode its single actuator failures per pose (the largest
/// `n_full_wrench_<mode>`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WrenchMeta {
    /// `--wrench-fail` failures, `LEG.JOINT=MODE` (legs from 1, joint names); empty: the
    /// intact manipulator.
    pub failures: Vec<String>,
    /// How `wrench_feasible` is decided.
    pub rule: String,
    /// Per `--modes` mode: its single actuator failures per pose
    /// ([`parafault::statics::single_failures`]).
    pub singles: BTreeMap<String, u32>,
    /// The required wrench `W` at P in the base frame (N, N m), held by the legs on the
    /// platform (a payload `L` is held by `W = -L`).
    pub wrench: Vec<f64>,
    /// `--wrench-box` half-widths (N, N m): then `wrench_feasible` means the whole set
    /// `W + [-B, B]` is held and `wrench_scale` is the largest scale of the box about `W`.
    #[serde(default, rename = "box", skip_serializing_if = "Option::is_none")]
    pub wrench_box: Option<Vec<f64>>,
}

impl WrenchMeta {
    /// The single failures per pose of mode `name` (0 when it has none recorded).
    pub fn singles_of(&self, name: &str) -> u32 {
        self.singles.get(name).copied().unwrap_or(0)
    }
}

/// The `--wrench` metadata of `sweep` over `robot` (`None` without a wrench).
pub fn wrench_meta<const M: usize>(robot: &Manipulator<M>, sweep: &Sweep<M>) -> Option<WrenchMeta> {
    let o = sweep.options();
    let w = o.wrench.as_ref()?;
    let legs = robot.legs();
    Some(WrenchMeta {
        failures: w
            .failures
            .iter()
            .map(|f| {
                let name = legs
                    .get(f.leg)
                    .and_then(|l| l.joints.get(f.joint))
                    .map_or("?", |j| j.name.as_str());
                format!("{}.{}={}", f.leg + 1, name, f.mode)
            })
            .collect(),
        rule: if w.wrench_box.is_some() {
            "every vertex of W + [-B, B] held within the model's effort and tension bounds (statics LP/QP per vertex, clarabel; the set is convex)"
                .into()
        } else {
            "W held within the model's effort and tension bounds (statics LP/QP, clarabel)".into()
        },
        singles: o
            .modes
            .iter()
            .map(|&m| {
                let n = parafault::statics::single_failures(
                    robot,
                    parafault::map::wrench::static_mode(m),
                )
                .len();
                (m.as_str().to_string(), u32::try_from(n).unwrap_or(u32::MAX))
            })
            .collect(),
        wrench: w.wrench.iter().copied().collect(),
        wrench_box: w.wrench_box.map(|b| b.iter().copied().collect()),
    })
}

/// One `--modes` mode of a map: its name and its single failures per pose.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModeMeta {
    /// `jam`, `free` or `broken` ([`parafault::platform::ModeFamily::as_str`]).
    pub name: String,
    /// Single failures of the mode per pose, the largest `n_full_<mode>`
    /// ([`parafault::platform::mode_failure_sets`] with one failure).
    pub singles: u32,
}

/// The `--modes` of a map, in column order. In `summary.json` (flattened into the
/// summary object) they are the key `modes` (the names) and per mode `singles_<mode>`;
/// without `--modes` neither key is written.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModesMeta(pub Vec<ModeMeta>);

impl ModesMeta {
    /// Whether the map has no `--modes` columns.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl Serialize for ModesMeta {
    fn serialize<S: Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = ser.serialize_map(None)?;
        if !self.0.is_empty() {
            let names: Vec<&str> = self.0.iter().map(|m| m.name.as_str()).collect();
            m.serialize_entry("modes", &names)?;
            for mode in &self.0 {
                m.serialize_entry(&format!("singles_{}", mode.name), &mode.singles)?;
            }
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for ModesMeta {
    fn deserialize<D: Deserializer<'de>>(de: D) -> std::result::Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = ModesMeta;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("the keys modes and singles_<mode> of a map summary")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<ModesMeta, A::Error> {
                use serde::de::Error as _;
                let mut names: Vec<String> = Vec::new();
                let mut singles: Vec<(String, u32)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if key == "modes" {
                        names = map.next_value()?;
                    } else if let Some(mode) = key.strip_prefix("singles_") {
                        singles.push((mode.to_string(), map.next_value()?));
                    } else {
                        map.next_value::<serde::de::IgnoredAny>()?;
                    }
                }
                let mut out = Vec::with_capacity(names.len());
                for (i, name) in names.iter().enumerate() {
                    let family = parafault::platform::ModeFamily::parse(name).map_err(|_| {
                        A::Error::custom(format!(
                            "modes: '{name}' is not a failure mode of the survey (jam, free, broken)"
                        ))
                    })?;
                    if family.as_str() != name || names[..i].contains(name) {
                        return Err(A::Error::custom(format!(
                            "modes: '{name}' is not written as map --modes writes it, or twice"
                        )));
                    }
                    let n = singles
                        .iter()
                        .find(|(m, _)| m == name)
                        .map(|&(_, n)| n)
                        .ok_or_else(|| {
                            A::Error::custom(format!("missing field `singles_{name}`"))
                        })?;
                    out.push(ModeMeta {
                        name: name.clone(),
                        singles: n,
                    });
                }
                Ok(ModesMeta(out))
            }
        }
        de.deserialize_map(Visit)
    }
}

/// The `--modes` of `sweep` over `robot`: per mode of [`parafault::map::MapOptions::modes`],
/// its name and number of single failures.
pub fn modes_meta<const M: usize>(robot: &Manipulator<M>, sweep: &Sweep<M>) -> ModesMeta {
    ModesMeta(
        sweep
            .options()
            .modes
            .iter()
            .map(|&m| ModeMeta {
                name: m.as_str().to_string(),
                singles: u32::try_from(
                    parafault::platform::mode_failure_sets(robot.legs(), m, 1).len(),
                )
                .unwrap_or(u32::MAX),
            })
            .collect(),
    )
}

/// The metadata of the map of `sweep` over `robot`, part `shard`, with `sets.csv` when
/// `per_set`.
pub fn metadata<const M: usize>(
    robot: &Manipulator<M>,
    sweep: &Sweep<M>,
    shard: Shard,
    per_set: bool,
) -> MapMeta {
    let g = sweep.grid();
    let pg = sweep.pose_grid();
    let o = sweep.options();
    let t = &robot.tolerances;
    let axis = |a: &parafault::map::Axis| AxisMeta {
        max: a.max,
        min: a.min,
        n: a.n,
    };
    MapMeta {
        base_points: robot.legs().iter().map(|l| [l.base.x, l.base.y]).collect(),
        failure_mode: "jam".into(),
        fast_kernel_legs: (0..robot.legs().len())
            .filter(|&i| sweep.is_fast(i))
            .map(|i| i + 1)
            .collect(),
        fixed_coordinates: o.fixed.iter().copied().collect(),
        grid: GridMeta {
            axes: (!pg.is_plane()).then(|| {
                let names = parafault::map::grid::coordinate_names(M);
                pg.axes()
                    .iter()
                    .map(|a| GridAxisMeta {
                        coordinate: names.get(a.coord).copied().unwrap_or("?").to_string(),
                        max: a.axis.max,
                        min: a.axis.min,
                        n: a.axis.n,
                    })
                    .collect()
            }),
            order: if pg.is_plane() {
                "x fastest: row = iy * nx + ix"
            } else {
                "first axis fastest: row = i0 + n0 (i1 + n1 (i2 + ...))"
            }
            .into(),
            x: axis(&g.x),
            y: axis(&g.y),
        },
        limits: o.limits,
        max_failures: o.max_failures,
        model: robot.name().to_string(),
        modes: modes_meta(robot, sweep),
        per_set,
        phi_rad: o.fixed[M - 1],
        sets_per_pose: sweep.sets_per_pose(),
        shard: ShardMeta {
            count: shard.count,
            index: shard.index,
        },
        tolerances: TolerancesMeta {
            rank_atol: t.rank_atol,
            rank_rtol: t.rank_rtol,
            zero_atol: t.zero_atol,
            zero_rtol: t.zero_rtol,
        },
        twist: o.twist.map(|v| v.iter().copied().collect()),
        verdict_rule: if o.twist.is_none() {
            "rank J_f = m (every twist)"
        } else {
            "V_perp = 0 for the twist (eq. 14-15)"
        }
        .into(),
        wrench: wrench_meta(robot, sweep),
    }
}

impl MapMeta {
    /// The grid of the map.
    ///
    /// # Errors
    ///
    /// [`parafault::map::MapError`] when an axis of the metadata is not a valid axis.
    pub fn grid(&self) -> Result<Grid, parafault::map::MapError> {
        let a = |m: &AxisMeta| parafault::map::Axis::new(m.min, m.max, m.n);
        Ok(Grid {
            x: a(&self.grid.x)?,
            y: a(&self.grid.y)?,
        })
    }

    /// The pose grid of the map: its N-D axes, or the x-y grid.
    ///
    /// # Errors
    ///
    /// [`parafault::map::MapError`] when an axis of the metadata is not valid.
    pub fn pose_grid(&self) -> Result<PoseGrid, parafault::map::MapError> {
        let Some(axes) = &self.grid.axes else {
            return Ok(self.grid()?.into());
        };
        let dim = self.fixed_coordinates.len();
        let names = parafault::map::grid::coordinate_names(dim);
        let mut out = Vec::with_capacity(axes.len());
        for a in axes {
            let coord = names
                .iter()
                .position(|n| *n == a.coordinate)
                .ok_or(parafault::map::MapError::BadCoordinate { coord: dim, dim })?;
            out.push(GridAxis {
                coord,
                axis: parafault::map::Axis::new(a.min, a.max, a.n)?,
            });
        }
        PoseGrid::new(out, dim)
    }
}

/// The workspace measures of `summary.json` (key `workspace`): fractions of all the
/// poses of the rows, and per-axis marginals.
#[derive(Serialize)]
pub struct WorkspaceJson {
    /// Reachable poses over all poses (null for no pose).
    pub fraction_reachable: Option<f64>,
    /// Poses fault tolerant to any single jam over all poses (null for no pose).
    pub fraction_single_fault_tolerant: Option<f64>,
    /// Per `--modes` mode: poses where every single failure of the mode leaves the
    /// platform fully recovered, over all poses.
    pub fraction_tolerant_by_mode: BTreeMap<String, Option<f64>>,
    /// With `--wrench`: poses where `W` is held within the bounds, over all poses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fraction_wrench_feasible: Option<Option<f64>>,
    /// With `--wrench` and `--modes`: per mode, poses where `W` is held after every single
    /// failure of the mode, over all poses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fraction_tolerant_wrench_by_mode: Option<BTreeMap<String, Option<f64>>>,
    /// Per axis of the grid (first fastest): per point, the fractions over the poses
    /// with that value.
    pub marginals: Vec<MarginalJson>,
}

/// The marginal of one grid axis.
#[derive(Serialize)]
pub struct MarginalJson {
    /// The task coordinate.
    pub coordinate: String,
    /// Per point: reachable poses over the poses with this value.
    pub fraction_reachable: Vec<Option<f64>>,
    /// Per point: single fault tolerant poses over the poses with this value.
    pub fraction_single_fault_tolerant: Vec<Option<f64>>,
    /// Per point: reachable poses.
    pub reachable: Vec<u64>,
    /// Per point: single fault tolerant poses.
    pub single_fault_tolerant: Vec<u64>,
    /// The points (m or rad).
    pub values: Vec<f64>,
}

/// The workspace measures of statistics `s` of a map with metadata `meta`, the `--modes`
/// columns `modes` and the `--wrench` tallies `wrench` (none without `--wrench`).
pub fn workspace(
    meta: &MapMeta,
    s: &MapStats,
    modes: &[ModeColumn],
    wrench: Option<&WrenchColumns>,
) -> WorkspaceJson {
    let frac = |a: u64, b: u64| (b > 0).then(|| a as f64 / b as f64);
    let names = parafault::map::grid::coordinate_names(meta.fixed_coordinates.len());
    let marginals = match meta.pose_grid() {
        Ok(g) => g
            .axes()
            .iter()
            .zip(&s.marginals)
            .map(|(a, m)| MarginalJson {
                coordinate: names.get(a.coord).copied().unwrap_or("?").to_string(),
                fraction_reachable: m.iter().map(|c| frac(c[1], c[0])).collect(),
                fraction_single_fault_tolerant: m.iter().map(|c| frac(c[2], c[0])).collect(),
                reachable: m.iter().map(|c| c[1]).collect(),
                single_fault_tolerant: m.iter().map(|c| c[2]).collect(),
                values: (0..a.axis.n).map(|i| a.axis.value(i)).collect(),
            })
            .collect(),
        Err(_) => Vec::new(),
    };
    WorkspaceJson {
        fraction_reachable: frac(s.reachable, s.poses),
        fraction_single_fault_tolerant: frac(s.single_fault_tolerant, s.poses),
        fraction_tolerant_by_mode: modes
            .iter()
            .map(|m| (m.name.clone(), frac(m.tolerant, s.poses)))
            .collect(),
        fraction_wrench_feasible: wrench.map(|w| frac(w.feasible, s.poses)),
        fraction_tolerant_wrench_by_mode: wrench.map(|w| {
            w.modes
                .iter()
                .map(|m| (m.name.clone(), frac(m.tolerant, s.poses)))
                .collect()
        }),
        marginals,
    }
}

/// The bins of a histogram in `summary.json`.
#[derive(Serialize)]
pub struct BinsJson {
    /// Number of bins.
    pub count: usize,
    /// Upper edge of the last bin (log10 of the value when `log10`).
    pub hi: f64,
    /// Lower edge of the first bin.
    pub lo: f64,
    /// Whether the bins are in log10 of the value.
    pub log10: bool,
}

/// A histogram of [`MapStats`] as `summary.json` holds it (`min`, `max`, `mean` null when
/// empty).
#[derive(Serialize)]
pub struct HistogramJson<'a> {
    /// The bins.
    pub bins: BinsJson,
    /// Counts per bin.
    pub counts: &'a [u64],
    /// Largest value.
    pub max: Option<f64>,
    /// Mean value.
    pub mean: Option<f64>,
    /// Smallest value.
    pub min: Option<f64>,
    /// Number of values.
    pub n: u64,
    /// Values at or above the last edge.
    pub over: u64,
    /// Values below the first edge.
    pub under: u64,
}

impl<'a> From<&'a Histogram> for HistogramJson<'a> {
    fn from(h: &'a Histogram) -> Self {
        HistogramJson {
            bins: BinsJson {
                count: h.counts.len(),
                hi: h.hi,
                lo: h.lo,
                log10: h.log,
            },
            counts: &h.counts,
            max: (h.n > 0).then_some(h.max),
            mean: h.mean(),
            min: (h.n > 0).then_some(h.min),
            n: h.n,
            over: h.over,
            under: h.under,
        }
    }
}

/// The distributions of the measures in `summary.json` (the `--limits` two only with it).
#[derive(Serialize)]
pub struct Distributions<'a> {
    /// Smallest relative manipulability over the failure sets, per reachable pose.
    pub min_relative_manipulability: HistogramJson<'a>,
    /// Smallest twist scale within the limits (`--limits`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_scale: Option<HistogramJson<'a>>,
    /// Failure sets with full recovery per pose.
    pub n_full: HistogramJson<'a>,
    /// Failure sets with full recovery within the limits (`--limits`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_full_limited: Option<HistogramJson<'a>>,
    /// Worst smallest singular value of `J_f` (eq. 7) over the failure sets.
    pub worst_sigma_min: HistogramJson<'a>,
}

/// `summary.json` of a map: the metadata, the pose range `[first, end)`, the counts and
/// fractions, and the distributions. Fields are in the alphabetical order of the keys.
#[derive(Serialize)]
pub struct MapSummary<'a> {
    /// See [`MapMeta::base_points`].
    pub base_points: &'a [[f64; 2]],
    /// The distributions.
    pub distributions: Distributions<'a>,
    /// See [`MapMeta::failure_mode`].
    pub failure_mode: &'a str,
    /// See [`MapMeta::fast_kernel_legs`].
    pub fast_kernel_legs: &'a [usize],
    /// See [`MapMeta::fixed_coordinates`].
    pub fixed_coordinates: &'a [f64],
    /// Fault tolerant poses over reachable poses (null when none is reachable).
    pub fraction_single_fault_tolerant: Option<f64>,
    /// The same within the joint velocity limits (`--limits`).
    pub fraction_single_fault_tolerant_within_limits: Option<f64>,
    /// See [`MapMeta::grid`].
    pub grid: &'a GridMeta,
    /// See [`MapMeta::limits`].
    pub limits: bool,
    /// See [`MapMeta::max_failures`].
    pub max_failures: usize,
    /// See [`MapMeta::model`].
    pub model: &'a str,
    /// The `--modes` keys: `modes`, per mode `singles_<mode>`, `tolerant_<mode>` and
    /// `fraction_tolerant_<mode>` (none without `--modes`).
    #[serde(flatten)]
    pub modes: ModesSummary<'a>,
    /// See [`MapMeta::per_set`].
    pub per_set: bool,
    /// See [`MapMeta::phi_rad`].
    pub phi_rad: f64,
    /// Pose indices `[first, end)` of the rows.
    pub pose_range: [usize; 2],
    /// Number of poses.
    pub poses: u64,
    /// Reachable poses.
    pub reachable: u64,
    /// See [`MapMeta::sets_per_pose`].
    pub sets_per_pose: usize,
    /// See [`MapMeta::shard`].
    pub shard: &'a ShardMeta,
    /// Poses at which every single failure is fully recovered.
    pub single_fault_tolerant: u64,
    /// The same within the joint velocity limits (`--limits`; null without).
    pub single_fault_tolerant_within_limits: Option<u64>,
    /// See [`MapMeta::tolerances`].
    pub tolerances: &'a TolerancesMeta,
    /// See [`MapMeta::twist`].
    pub twist: Option<&'a [f64]>,
    /// See [`MapMeta::verdict_rule`].
    pub verdict_rule: &'a str,
    /// The workspace measures.
    pub workspace: WorkspaceJson,
    /// See [`MapMeta::wrench`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrench: Option<&'a WrenchMeta>,
    /// The `--wrench` counts: `wrench_feasible`, `wrench_feasible_fraction`, per mode
    /// `tolerant_wrench_<mode>` and `fraction_tolerant_wrench_<mode>` (none without).
    #[serde(flatten)]
    pub wrench_counts: WrenchSummary<'a>,
}

/// The `--wrench` counts of `summary.json`, from the [`WrenchColumns`] of the rows; the
/// fractions are over the reachable poses, as `fraction_single_fault_tolerant`.
#[derive(Clone, Copy, Debug)]
pub struct WrenchSummary<'a> {
    /// The tallies (`None` without `--wrench`: no key is written).
    pub columns: Option<&'a WrenchColumns>,
    /// Reachable poses of the map.
    pub reachable: u64,
}

impl Serialize for WrenchSummary<'_> {
    fn serialize<S: Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = ser.serialize_map(None)?;
        if let Some(w) = self.columns {
            let frac = |n: u64| (self.reachable > 0).then(|| n as f64 / self.reachable as f64);
            m.serialize_entry("wrench_feasible", &w.feasible)?;
            m.serialize_entry("wrench_feasible_fraction", &frac(w.feasible))?;
            for c in &w.modes {
                m.serialize_entry(&format!("tolerant_wrench_{}", c.name), &c.tolerant)?;
                m.serialize_entry(
                    &format!("fraction_tolerant_wrench_{}", c.name),
                    &frac(c.tolerant),
                )?;
            }
        }
        m.end()
    }
}

/// The `--modes` keys of `summary.json`, from the [`ModeColumn`]s of the rows.
#[derive(Clone, Copy, Debug)]
pub struct ModesSummary<'a> {
    /// The columns of the modes, in column order.
    pub columns: &'a [ModeColumn],
    /// Reachable poses of the map (the denominator of `fraction_tolerant_<mode>`).
    pub reachable: u64,
}

impl Serialize for ModesSummary<'_> {
    fn serialize<S: Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = ser.serialize_map(None)?;
        if !self.columns.is_empty() {
            let names: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
            m.serialize_entry("modes", &names)?;
            for c in self.columns {
                // reachable poses where every single failure of the mode leaves the platform
                // controlled with the twist reachable (sec. 2), and their fraction
                m.serialize_entry(&format!("tolerant_{}", c.name), &c.tolerant)?;
                m.serialize_entry(
                    &format!("fraction_tolerant_{}", c.name),
                    &(self.reachable > 0).then(|| c.tolerant as f64 / self.reachable as f64),
                )?;
                m.serialize_entry(&format!("singles_{}", c.name), &c.singles)?;
            }
        }
        m.end()
    }
}

/// The summary.json of a map with metadata `meta` and statistics `s` of poses
/// `first .. end`, with the `--modes` columns `modes` of its rows ([`Writers::modes`];
/// empty without `--modes`) and the `--wrench` tallies `wrench` ([`Writers::wrench`];
/// `None` without `--wrench`).
pub fn summary<'a>(
    meta: &'a MapMeta,
    first: usize,
    end: usize,
    s: &'a MapStats,
    modes: &'a [ModeColumn],
    wrench: Option<&'a WrenchColumns>,
) -> MapSummary<'a> {
    let limits = meta.limits;
    MapSummary {
        base_points: &meta.base_points,
        distributions: Distributions {
            min_relative_manipulability: (&s.relative_manipulability).into(),
            min_scale: limits.then(|| (&s.min_scale).into()),
            n_full: (&s.n_full).into(),
            n_full_limited: limits.then(|| (&s.n_full_limited).into()),
            worst_sigma_min: (&s.sigma_min).into(),
        },
        failure_mode: &meta.failure_mode,
        fast_kernel_legs: &meta.fast_kernel_legs,
        fixed_coordinates: &meta.fixed_coordinates,
        fraction_single_fault_tolerant: s.fault_tolerant_fraction(),
        fraction_single_fault_tolerant_within_limits: if limits {
            (s.reachable > 0).then(|| s.single_fault_tolerant_limited as f64 / s.reachable as f64)
        } else {
            None
        },
        grid: &meta.grid,
        limits,
        max_failures: meta.max_failures,
        model: &meta.model,
        modes: ModesSummary {
            columns: modes,
            reachable: s.reachable,
        },
        per_set: meta.per_set,
        phi_rad: meta.phi_rad,
        pose_range: [first, end],
        poses: s.poses,
        reachable: s.reachable,
        sets_per_pose: meta.sets_per_pose,
        shard: &meta.shard,
        single_fault_tolerant: s.single_fault_tolerant,
        single_fault_tolerant_within_limits: limits.then_some(s.single_fault_tolerant_limited),
        tolerances: &meta.tolerances,
        twist: meta.twist.as_deref(),
        verdict_rule: &meta.verdict_rule,
        workspace: workspace(meta, s, modes, wrench),
        wrench: meta.wrench.as_ref(),
        wrench_counts: WrenchSummary {
            columns: wrench,
            reachable: s.reachable,
        },
    }
}

/// The text of `summary.json` (pretty JSON and a newline), every object's keys in
/// alphabetical order (through a `serde_json::Value`, whose objects are sorted: the
/// flattened `--modes` keys fall among the others).
///
/// # Errors
///
/// [`Error::Json`] if serialisation fails.
pub fn summary_text(s: &MapSummary<'_>) -> Result<String> {
    Ok(serde_json::to_string_pretty(&serde_json::to_value(s)?)? + "\n")
}

/// Finishes the output directory `dir` of a map whose rows are written: its
/// `summary.json` (poses `range` of the map with metadata `meta`, the accumulators
/// `stats`, `modes` and `wrench` of its rows) and, with the cargo feature `plot`, its
/// PNGs ([`crate::plot::map::map_plots`]: heatmaps over `plane`, N-D plots of `grid`,
/// drawn on up to `threads` threads; the bytes do not depend on it). What `parafault
/// map`, `map-merge` and Python's `MapResult.write` end with.
///
/// # Errors
///
/// [`Error::File`], [`Error::Json`], and [`Error::Plot`] for a plot that cannot be drawn.
#[allow(clippy::too_many_arguments)]
pub fn finish_dir(
    dir: &Path,
    meta: &MapMeta,
    range: std::ops::Range<usize>,
    stats: &MapStats,
    modes: &[ModeColumn],
    wrench: Option<&WrenchColumns>,
    (plane, grid): (&Grid, &PoseGrid),
    threads: usize,
) -> Result<()> {
    let text = summary_text(&summary(meta, range.start, range.end, stats, modes, wrench))?;
    std::fs::write(dir.join("summary.json"), text)
        .map_err(Error::file("cannot write summary.json"))?;
    #[cfg(feature = "plot")]
    crate::plot::map::map_plots(dir, meta, range, stats, modes, wrench, plane, grid, threads)?;
    #[cfg(not(feature = "plot"))]
    let _ = (plane, grid, threads);
    Ok(())
}

/// Reads the metadata of the map in `dir` (its `summary.json`), as `map-merge` does.
///
/// # Errors
///
/// [`Error::NotAMap`] when the file cannot be read, [`Error::Summary`] when it is not the
/// summary of a map.
pub fn read_meta(dir: &Path) -> Result<MapMeta> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::NotAMap {
        path: path.display().to_string(),
        source: e,
    })?;
    serde_json::from_str(&text).map_err(|e| Error::Summary {
        path: path.display().to_string(),
        source: e,
    })
}

/// One output row, as written and as read back by `map-merge`.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Grid point (m, m) and orientation (rad).
    pub x: f64,
    /// See `x`.
    pub y: f64,
    /// See `x`.
    pub phi: f64,
    /// Spatial poses: z (m), roll and pitch (rad), the columns of an N-D grid (zero for
    /// planar poses).
    pub zrp: [f64; 3],
    /// The measures.
    pub r: PoseResult,
}

impl Row {
    /// The row of the pose with task coordinates `c` (3 planar: x, y, phi; 6 spatial:
    /// x, y, z, roll, pitch, yaw; m and rad) and measures `r`.
    pub fn at(c: &[f64], r: PoseResult) -> Row {
        let g = |i: usize| if c.len() == 6 { c[i] } else { 0.0 };
        Row {
            x: c[0],
            y: c[1],
            phi: c[c.len() - 1],
            zrp: [g(2), g(3), g(4)],
            r,
        }
    }
}

/// Bits of no float a row holds (a NaN payload no arithmetic produces): an empty slot of
/// the [`RowText`] caches.
const NO_BITS: u64 = 0x7ff8_dead_beef_0001;

/// Grid indices along the first axis whose x text [`RowText::format_at`] keeps.
pub(crate) const X_CACHE: usize = 4096;

/// Up to `N` bytes of cached text and their length, written into the line by one
/// fixed-size copy (no call of `memcpy` per cell).
#[derive(Clone, Copy)]
struct Cell<const N: usize> {
    bytes: [u8; N],
    len: u8,
}

impl<const N: usize> Default for Cell<N> {
    fn default() -> Self {
        Cell {
            bytes: [0; N],
            len: 0,
        }
    }
}

impl<const N: usize> Cell<N> {
    /// The first `N` bytes of `s` (shortest float texts have at most 24, `,y,phi` 50).
    fn new(s: &[u8]) -> Self {
        let mut c = Cell::default();
        let n = s.len().min(N);
        c.bytes[..n].copy_from_slice(&s[..n]);
        c.len = n as u8;
        c
    }

    /// Writes the text into `line`: `N` bytes copied, the cursor advanced by its length.
    #[inline(always)]
    fn put(&self, line: &mut impl Out) {
        line.put::<N>(&self.bytes, self.len as usize);
    }
}

/// The CSV text of rows: per row and independent of the others, so the workers of the
/// pool run it on their own chunks and the writer only appends the bytes in grid order.
///
/// A line is written into a fixed buffer (constant-size copies, no capacity
/// check per cell) and appended to the output once.
pub struct RowText {
    num: zmij::Buffer,
    /// The buffer of the line being written.
    line: [u8; LINE + WIDEST],
    /// y and phi change once per grid row or never: the bits of the two and the text
    /// `,<y>,<phi>` are kept.
    yphi: (u64, u64, Cell<64>),
    /// [`RowText::format_at`]: per index along the grid's first axis (below
    /// [`X_CACHE`]), the bits of x and its text, formatted once per value.
    x_cache: Vec<(u64, Cell<32>)>,
    cols: TextColumns,
}

/// The optional columns of the lines of a [`RowText`].
#[derive(Clone, Copy)]
struct TextColumns {
    limits: bool,
    modes: usize,
    /// Whether the `z, roll, pitch` columns follow `phi` ([`columns_full`]).
    zrp: bool,
    /// With `--wrench`: its `--modes` count ([`columns_full`]).
    wrench: Option<usize>,
}

impl RowText {
    /// A formatter for rows with (`limits`) or without the `--limits` columns, and the
    /// `modes` pairs of `--modes` columns (`n_full_<mode>,tolerant_<mode>`) at the end.
    pub fn new(limits: bool, modes: usize) -> Self {
        RowText {
            num: zmij::Buffer::new(),
            line: [0; LINE + WIDEST],
            // no text yet: the bits of no float of a row (a NaN payload)
            yphi: (NO_BITS, NO_BITS, Cell::default()),
            x_cache: Vec::new(),
            cols: TextColumns {
                limits,
                modes,
                zrp: false,
                wrench: None,
            },
        }
    }

    /// This formatter with the `--wrench` columns (`Some(number of --modes)`) or without.
    pub fn with_wrench(mut self, wrench: Option<usize>) -> Self {
        self.cols.wrench = wrench;
        self
    }

    /// [`RowText::new`] with (`zrp`) or without the `z, roll, pitch` columns.
    pub fn with_zrp(limits: bool, modes: usize, zrp: bool) -> Self {
        let mut t = RowText::new(limits, modes);
        t.cols.zrp = zrp;
        t
    }

    /// Appends the CSV line of `row` (with its newline) to `l`.
    pub fn format(&mut self, row: &Row, l: &mut Vec<u8>) {
        let mut line = Line::new(&mut self.line);
        line.text(self.num.format(row.x).as_bytes());
        write_rest(&mut self.num, &mut self.yphi, self.cols, row, &mut line);
        if !line.append_to(l) {
            self.format_long(row, l);
        }
    }

    /// [`RowText::format`] of a row at index `ix` along the grid's first axis: the text
    /// of x is kept per index (checked against the bits of x), so a grid row's x values
    /// are formatted once, not once per row. The same bytes as [`RowText::format`].
    pub fn format_at(&mut self, ix: usize, row: &Row, l: &mut Vec<u8>) {
        let bits = row.x.to_bits();
        let mut line = Line::new(&mut self.line);
        if ix >= X_CACHE {
            line.text(self.num.format(row.x).as_bytes());
        } else {
            if self.x_cache.len() <= ix {
                self.x_cache.resize(ix + 1, (NO_BITS, Cell::default()));
            }
            if let Some(slot) = self.x_cache.get_mut(ix) {
                if slot.0 != bits {
                    *slot = (bits, Cell::new(self.num.format(row.x).as_bytes()));
                }
                slot.1.put(&mut line);
            }
        }
        write_rest(&mut self.num, &mut self.yphi, self.cols, row, &mut line);
        if !line.append_to(l) {
            self.format_long(row, l);
        }
    }

    /// A line longer than the buffer (more modes than a sweep has), written straight
    /// into `l` by the same code.
    #[cold]
    #[inline(never)]
    fn format_long(&mut self, row: &Row, l: &mut Vec<u8>) {
        let mut out = Grow(l);
        out.text(self.num.format(row.x).as_bytes());
        write_rest(&mut self.num, &mut self.yphi, self.cols, row, &mut out);
    }
}

/// Writes the cells of `row` after x, with the newline, into `line`; `yphi` is the kept
/// text of `,<y>,<phi>` ([`RowText`]).
#[inline(always)]
fn write_rest(
    num: &mut zmij::Buffer,
    yphi: &mut (u64, u64, Cell<64>),
    cols: TextColumns,
    row: &Row,
    line: &mut impl Out,
) {
    let r = &row.r;
    // Shortest round-trip decimal text of each float (zmij; parses back exactly).
    if (yphi.0, yphi.1) != (row.y.to_bits(), row.phi.to_bits()) {
        new_yphi(num, yphi, row.y, row.phi);
    }
    yphi.2.put(line);
    if cols.zrp {
        for v in row.zrp {
            line.byte(b',');
            line.text(num.format(v).as_bytes());
        }
    }
    if r.reachable {
        line.put::<8>(b",true,\0\0", 6);
        line.text(num.format(r.worst_sigma_min).as_bytes());
        line.byte(b',');
        line.text(num.format(r.min_relative_manipulability).as_bytes());
        line.byte(b',');
        line.count(r.n_full);
        line.flag(r.all_single_full);
        if cols.limits {
            line.byte(b',');
            if let Some(n) = r.n_full_limited {
                line.count(n);
            }
            line.byte(b',');
            if let Some(x) = r.min_scale {
                line.text(num.format(x).as_bytes());
            }
            match r.all_single_full_limited {
                Some(b) => line.flag(b),
                None => line.byte(b','),
            }
        }
        for m in r.modes.iter().take(cols.modes) {
            mode_cells(line, m);
        }
    } else {
        if cols.limits {
            line.put::<16>(b",false,,,,,,,\0\0\0", 13);
        } else {
            line.put::<16>(b",false,,,,\0\0\0\0\0\0", 10);
        }
        for _ in 0..cols.modes {
            line.put::<2>(b",,", 2);
        }
    }
    if let Some(n) = cols.wrench {
        wrench_cells(num, r, n, line);
    }
    line.byte(b'\n');
}

/// `,<n_full>,<tolerant>` of a mode, or `,,` without a result.
#[inline(always)]
fn mode_cells(line: &mut impl Out, m: &Option<ModeResult>) {
    match m {
        Some(m) => {
            line.byte(b',');
            line.count(m.n_full);
            line.flag(m.tolerant);
        }
        None => line.put::<2>(b",,", 2),
    }
}

/// The `--wrench` cells of `r` (each after a comma): `wrench_feasible,wrench_scale`, then
/// per mode (`n` of them) `n_full_wrench_<mode>,tolerant_wrench_<mode>`; empty where there
/// is no result (an unreachable pose).
#[inline(always)]
fn wrench_cells(num: &mut zmij::Buffer, r: &PoseResult, n: usize, line: &mut impl Out) {
    match r.wrench.filter(|_| r.reachable) {
        Some(w) => {
            line.flag(w.feasible);
            line.byte(b',');
            if let Some(x) = w.scale {
                line.text(num.format(x).as_bytes());
            }
            for m in w.modes.iter().take(n) {
                mode_cells(line, m);
            }
        }
        None => {
            line.put::<2>(b",,", 2);
            for _ in 0..n {
                line.put::<2>(b",,", 2);
            }
        }
    }
}

/// Formats and keeps the text `,<y>,<phi>` in `yphi` (once per grid row).
#[cold]
#[inline(never)]
fn new_yphi(num: &mut zmij::Buffer, yphi: &mut (u64, u64, Cell<64>), y: f64, phi: f64) {
    let mut t = [0u8; 64];
    let mut n = 0;
    for v in [y, phi] {
        let s = num.format(v).as_bytes();
        if let Some(d) = t.get_mut(n..n + 1 + s.len()) {
            d[0] = b',';
            d[1..].copy_from_slice(s);
        }
        n += 1 + s.len();
    }
    *yphi = (y.to_bits(), phi.to_bits(), Cell::new(&t[..n.min(64)]));
}

/// CSV text of a batch from which [`Writers::push_batch`] writes it to the file directly
/// (vectored) rather than through the 1 MB buffer.
const CSV_DIRECT: usize = 1 << 16;

/// Writes all of `texts`, in order, by vectored writes (as many as the file takes).
fn write_all_vectored(out: &mut impl Write, texts: &[Vec<u8>]) -> std::io::Result<()> {
    let mut slices: Vec<std::io::IoSlice<'_>> = texts
        .iter()
        .filter(|t| !t.is_empty())
        .map(|t| std::io::IoSlice::new(t))
        .collect();
    let mut rest = &mut slices[..];
    while !rest.is_empty() {
        match out.write_vectored(rest) {
            Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
            Ok(n) => std::io::IoSlice::advance_slices(&mut rest, n),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// The streaming writers of map.csv, map.parquet and the statistics.
pub struct Writers {
    /// `map.csv`; none for a Parquet part of a dataset ([`Writers::parquet_only`]).
    csv: Option<BufWriter<File>>,
    line: Vec<u8>,
    text: RowText,
    /// On the file itself: the writer's own 8 kB buffer takes the small writes (page
    /// headers, metadata) and its pages (~160 kB) go to the file without a copy.
    pq: SerializedFileWriter<File>,
    cols: Columns,
    /// The columns, in file order.
    columns: Vec<Column>,
    /// Statistics and rasters.
    pub stats: MapStats,
    grid: PoseGrid,
    /// At the pose index of the next row expected (rows come in grid order): its indices
    /// for the statistics without a division per row.
    at: PoseCursor,
    limits: bool,
    zrp: bool,
    /// Per `--modes` mode (column order): its tallies and per-pose counts.
    pub modes: Vec<ModeColumn>,
    /// With `--wrench`: its tallies and per-pose values.
    pub wrench: Option<WrenchColumns>,
}

/// The `--wrench` columns as the rows pass: the tallies of `summary.json` and the
/// per-pose values of the heatmaps `wrench_feasible.png` and `tolerant_wrench_<mode>.png`.
#[derive(Clone, Debug, Default)]
pub struct WrenchColumns {
    /// Poses where `W` is held within the bounds.
    pub feasible: u64,
    /// Per pose of the rows, in order: 1 held, 0 not, [`WrenchColumns::NONE`] no result.
    pub held: Vec<u8>,
    /// Per `--modes` mode: `tolerant` = poses where `W` is held after every single
    /// failure, `counts` = `n_full_wrench_<mode>` per pose (`u32::MAX`: no result),
    /// `singles` = single failures per pose.
    pub modes: Vec<ModeColumn>,
}

impl WrenchColumns {
    /// [`WrenchColumns::held`] of a pose without a result (unreachable).
    pub const NONE: u8 = u8::MAX;

    /// Empty columns of the wrench `w` with the `--modes` `modes`.
    pub fn new(w: &WrenchMeta, modes: &ModesMeta) -> Self {
        WrenchColumns {
            modes: modes
                .0
                .iter()
                .map(|m| ModeColumn {
                    name: m.name.clone(),
                    singles: w.singles_of(&m.name),
                    ..ModeColumn::default()
                })
                .collect(),
            ..WrenchColumns::default()
        }
    }

    /// Tallies the wrench result of pose result `r`.
    pub fn add(&mut self, r: &PoseResult) {
        let w = r.wrench.filter(|_| r.reachable);
        match w {
            Some(w) => {
                self.feasible += w.feasible as u64;
                self.held.push(w.feasible as u8);
            }
            None => self.held.push(Self::NONE),
        }
        for (k, mc) in self.modes.iter_mut().enumerate() {
            mc.add(w.and_then(|w| w.modes.get(k).copied().flatten()));
        }
    }
}

/// The platform-level columns of one `--modes` mode, as the rows pass: the tally of
/// `summary.json` and the counts of its heatmap `recoverable_<mode>.png`.
#[derive(Clone, Debug, Default)]
pub struct ModeColumn {
    /// `jam`, `free` or `broken`.
    pub name: String,
    /// Reachable poses where every single failure of the mode is full (sec. 2: the
    /// platform stays controlled with the twist reachable).
    pub tolerant: u64,
    /// Largest `n_full_<mode>` possible (the number of single failures of the mode).
    pub singles: u32,
    /// `n_full_<mode>` per pose of the rows, in order (`u32::MAX`: unreachable).
    pub counts: Vec<u32>,
}

impl ModeColumn {
    /// An empty column of mode `m`.
    pub fn new(m: &ModeMeta) -> Self {
        ModeColumn {
            name: m.name.clone(),
            singles: m.singles,
            ..ModeColumn::default()
        }
    }

    /// Tallies the result `m` of a pose (`None`: unreachable or not evaluated).
    pub fn add(&mut self, m: Option<ModeResult>) {
        match m {
            Some(m) => {
                self.tolerant += m.tolerant as u64;
                self.counts.push(m.n_full);
            }
            None => self.counts.push(u32::MAX),
        }
    }
}

#[derive(Default)]
struct Columns {
    x: Vec<f64>,
    y: Vec<f64>,
    phi: Vec<f64>,
    zrp: [Vec<f64>; 3],
    reachable: Vec<bool>,
    sigma: Vec<f64>,
    rel: Vec<f64>,
    n_full: Vec<i32>,
    sft: Vec<bool>,
    def: Vec<i16>,
    n_lim: Vec<i32>,
    sft_lim: Vec<bool>,
    def_lim: Vec<i16>,
    scale: Vec<f64>,
    def_scale: Vec<i16>,
    /// Per `--modes` mode: `n_full_<mode>`, `tolerant_<mode>` and their definition levels.
    mode_n: Vec<Vec<i32>>,
    mode_t: Vec<Vec<bool>>,
    def_mode: Vec<Vec<i16>>,
    /// `--wrench`: `wrench_feasible`, `wrench_scale`, per mode `n_full_wrench_<mode>`,
    /// `tolerant_wrench_<mode>`, and their definition levels.
    w_feas: Vec<bool>,
    def_w: Vec<i16>,
    w_scale: Vec<f64>,
    def_w_scale: Vec<i16>,
    w_mode_n: Vec<Vec<i32>>,
    w_mode_t: Vec<Vec<bool>>,
    def_w_mode: Vec<Vec<i16>>,
}

/// Where the values of a column come from: a field of [`Row`] (the `--modes` ones with
/// the index of their mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnData {
    /// [`Row::x`] (m).
    X,
    /// [`Row::y`] (m).
    Y,
    /// [`Row::phi`] (rad).
    Phi,
    /// Component k of [`Row::zrp`] (z m, roll rad, pitch rad).
    Zrp(usize),
    /// [`PoseResult::reachable`].
    Reachable,
    /// [`PoseResult::worst_sigma_min`].
    WorstSigmaMin,
    /// [`PoseResult::min_relative_manipulability`].
    MinRelativeManipulability,
    /// [`PoseResult::n_full`].
    NFull,
    /// [`PoseResult::all_single_full`].
    SingleFaultTolerant,
    /// [`PoseResult::n_full_limited`].
    NFullLimited,
    /// [`PoseResult::min_scale`].
    MinScale,
    /// [`PoseResult::all_single_full_limited`].
    SingleFaultTolerantLimited,
    /// [`ModeResult::n_full`] of `--modes` mode k ([`PoseResult::modes`]).
    ModeNFull(usize),
    /// [`ModeResult::tolerant`] of `--modes` mode k.
    ModeTolerant(usize),
    /// [`parafault::map::WrenchResult::feasible`] (`--wrench`).
    WrenchFeasible,
    /// [`parafault::map::WrenchResult::scale`].
    WrenchScale,
    /// [`parafault::map::WrenchResult::modes`] `n_full` of mode k.
    WrenchModeNFull(usize),
    /// [`parafault::map::WrenchResult::modes`] `tolerant` of mode k.
    WrenchModeTolerant(usize),
}

/// One column of `map.csv` and `map.parquet`: its name (CSV header, parquet field),
/// parquet type with repetition (`OPTIONAL`: null where the CSV cell is empty) and the
/// field it holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Column {
    /// Column name (`n_full_<mode>`, `tolerant_<mode>` built per `--modes` mode).
    pub name: Cow<'static, str>,
    /// Parquet repetition and physical type, e.g. `OPTIONAL DOUBLE`.
    pub parquet: &'static str,
    /// The values.
    pub data: ColumnData,
}

const fn col(name: &'static str, parquet: &'static str, data: ColumnData) -> Column {
    Column {
        name: Cow::Borrowed(name),
        parquet,
        data,
    }
}

/// The columns of every map, in file order.
pub const COLUMNS: &[Column] = &[
    col("x", "REQUIRED DOUBLE", ColumnData::X),
    col("y", "REQUIRED DOUBLE", ColumnData::Y),
    col("phi", "REQUIRED DOUBLE", ColumnData::Phi),
    col("reachable", "REQUIRED BOOLEAN", ColumnData::Reachable),
    col(
        "worst_sigma_min",
        "OPTIONAL DOUBLE",
        ColumnData::WorstSigmaMin,
    ),
    col(
        "min_relative_manipulability",
        "OPTIONAL DOUBLE",
        ColumnData::MinRelativeManipulability,
    ),
    col("n_full", "OPTIONAL INT32", ColumnData::NFull),
    col(
        "single_fault_tolerant",
        "OPTIONAL BOOLEAN",
        ColumnData::SingleFaultTolerant,
    ),
];

/// The columns `--limits` adds after [`COLUMNS`].
pub const LIMIT_COLUMNS: &[Column] = &[
    col("n_full_limited", "OPTIONAL INT32", ColumnData::NFullLimited),
    col("min_scale", "OPTIONAL DOUBLE", ColumnData::MinScale),
    col(
        "single_fault_tolerant_limited",
        "OPTIONAL BOOLEAN",
        ColumnData::SingleFaultTolerantLimited,
    ),
];

/// The two columns of `--modes` mode number `k` named `mode`: `n_full_<mode>` (single
/// failures of the mode with the platform fully recovered) and `tolerant_<mode>` (all of
/// them), null where the pose is unreachable.
pub fn mode_columns(k: usize, mode: &str) -> [Column; 2] {
    [
        Column {
            name: Cow::Owned(format!("n_full_{mode}")),
            parquet: "OPTIONAL INT32",
            data: ColumnData::ModeNFull(k),
        },
        Column {
            name: Cow::Owned(format!("tolerant_{mode}")),
            parquet: "OPTIONAL BOOLEAN",
            data: ColumnData::ModeTolerant(k),
        },
    ]
}

/// The columns `--wrench` adds at the end: `wrench_feasible` (`W` held within the
/// bounds) and `wrench_scale` (the largest scale of `W` held; null when no finite one
/// exists: unbounded, or no scale held), null where the pose is unreachable.
pub const WRENCH_COLUMNS: &[Column] = &[
    col(
        "wrench_feasible",
        "OPTIONAL BOOLEAN",
        ColumnData::WrenchFeasible,
    ),
    col("wrench_scale", "OPTIONAL DOUBLE", ColumnData::WrenchScale),
];

/// The two `--wrench` columns of `--modes` mode number `k` named `mode`:
/// `n_full_wrench_<mode>` (single failures of the mode after which `W` is still held
/// within the bounds) and `tolerant_wrench_<mode>` (after all of them).
pub fn wrench_mode_columns(k: usize, mode: &str) -> [Column; 2] {
    [
        Column {
            name: Cow::Owned(format!("n_full_wrench_{mode}")),
            parquet: "OPTIONAL INT32",
            data: ColumnData::WrenchModeNFull(k),
        },
        Column {
            name: Cow::Owned(format!("tolerant_wrench_{mode}")),
            parquet: "OPTIONAL BOOLEAN",
            data: ColumnData::WrenchModeTolerant(k),
        },
    ]
}

/// The columns of a map with (`limits`) or without the `--limits` columns and with the
/// columns of the `--modes` `modes` (empty without), in file order.
pub fn columns(limits: bool, modes: &ModesMeta) -> Vec<Column> {
    columns_full(limits, modes, false, false)
}

/// The `z, roll, pitch` columns (m, rad, rad) that follow `phi` in maps of spatial N-D
/// grids.
pub const ZRP_COLUMNS: &[Column] = &[
    col("z", "REQUIRED DOUBLE", ColumnData::Zrp(0)),
    col("roll", "REQUIRED DOUBLE", ColumnData::Zrp(1)),
    col("pitch", "REQUIRED DOUBLE", ColumnData::Zrp(2)),
];

/// Whether the rows of a map over `grid` carry the `z, roll, pitch` columns: a spatial
/// grid (dimension 6) other than an x-y one.
pub fn has_zrp(grid: &PoseGrid) -> bool {
    grid.dim() == 6 && !grid.is_plane()
}

/// [`columns`] with (`zrp`) or without the [`ZRP_COLUMNS`] after `phi`, and with
/// (`wrench`) the [`WRENCH_COLUMNS`] and per mode the [`wrench_mode_columns`] at the end.
pub fn columns_full(limits: bool, modes: &ModesMeta, zrp: bool, wrench: bool) -> Vec<Column> {
    let mut c = COLUMNS[..3].to_vec();
    if zrp {
        c.extend_from_slice(ZRP_COLUMNS);
    }
    c.extend_from_slice(&COLUMNS[3..]);
    if limits {
        c.extend_from_slice(LIMIT_COLUMNS);
    }
    for (k, m) in modes.0.iter().enumerate() {
        c.extend(mode_columns(k, &m.name));
    }
    if wrench {
        c.extend_from_slice(WRENCH_COLUMNS);
        for (k, m) in modes.0.iter().enumerate() {
            c.extend(wrench_mode_columns(k, &m.name));
        }
    }
    c
}

/// The CSV header line (without newline) of `columns`.
pub fn csv_header(columns: &[Column]) -> String {
    columns
        .iter()
        .map(|c| c.name.as_ref())
        .collect::<Vec<_>>()
        .join(",")
}

/// The parquet message type of `columns`.
pub fn parquet_schema(columns: &[Column]) -> String {
    let mut s = String::from("message map {\n");
    for c in columns {
        s.push_str(&format!("  {} {};\n", c.parquet, c.name));
    }
    s.push('}');
    s
}

impl Writers {
    /// Creates the files in `dir` for the rows of `grid` with `sets` failure sets per pose,
    /// with (`limits`) or without the `--limits` columns, with the columns of the
    /// `--modes` `modes` and those of the `--wrench` `wrench` (none without).
    ///
    /// # Errors
    ///
    /// A file that cannot be created or written.
    pub fn new(
        dir: &Path,
        grid: impl Into<PoseGrid>,
        sets: usize,
        limits: bool,
        modes: &ModesMeta,
        wrench: Option<&WrenchMeta>,
    ) -> Result<Self> {
        let grid: PoseGrid = grid.into();
        let mut csv = BufWriter::with_capacity(
            1 << 20,
            File::create(dir.join("map.csv")).map_err(Error::file("cannot create map.csv"))?,
        );
        let cols = columns_full(limits, modes, has_zrp(&grid), wrench.is_some());
        writeln!(csv, "{}", csv_header(&cols)).map_err(Error::file("map.csv"))?;
        let parquet = dir.join("map.parquet");
        let mut w = Self::with_files(
            Some(csv),
            &parquet,
            "map.parquet",
            grid,
            sets,
            limits,
            modes,
            wrench,
        )?;
        // the small multiples of an N-D map's heatmaps (not kept for dataset parts)
        w.stats.keep_panels(&w.grid);
        Ok(w)
    }

    /// Writers of the Parquet file `path` alone (a part of a `--format dataset` map: no
    /// map.csv), for the rows of `grid` as [`Writers::new`].
    ///
    /// # Errors
    ///
    /// A file that cannot be created.
    pub fn parquet_only(
        path: &Path,
        grid: impl Into<PoseGrid>,
        sets: usize,
        limits: bool,
        modes: &ModesMeta,
        wrench: Option<&WrenchMeta>,
    ) -> Result<Self> {
        let name = path.display().to_string();
        Self::with_files(None, path, &name, grid.into(), sets, limits, modes, wrench)
    }

    /// The writers over an open map.csv (its header written) or none, and the Parquet
    /// file `parquet` (`name` in messages).
    #[allow(clippy::too_many_arguments)]
    fn with_files(
        csv: Option<BufWriter<File>>,
        parquet: &Path,
        name: &str,
        grid: PoseGrid,
        sets: usize,
        limits: bool,
        modes: &ModesMeta,
        wrench: Option<&WrenchMeta>,
    ) -> Result<Self> {
        let zrp = has_zrp(&grid);
        let cols = columns_full(limits, modes, zrp, wrench.is_some());
        let schema = Arc::new(parquet::schema::parser::parse_message_type(
            &parquet_schema(&cols),
        )?);
        // Plain encoding: the measures rarely repeat, a dictionary only costs time.
        let props = Arc::new(
            WriterProperties::builder()
                .set_dictionary_enabled(false)
                .build(),
        );
        let file = File::create(parquet).map_err(Error::file(format!("cannot create {name}")))?;
        let pq = SerializedFileWriter::new(file, schema, props)?;
        let n_modes = modes.0.len();
        Ok(Writers {
            line: Vec::with_capacity(if csv.is_some() { 256 } else { 0 }),
            csv,
            text: RowText::with_zrp(limits, n_modes, zrp).with_wrench(wrench.map(|_| n_modes)),
            pq,
            cols: Columns {
                mode_n: vec![Vec::new(); n_modes],
                mode_t: vec![Vec::new(); n_modes],
                def_mode: vec![Vec::new(); n_modes],
                w_mode_n: vec![Vec::new(); n_modes],
                w_mode_t: vec![Vec::new(); n_modes],
                def_w_mode: vec![Vec::new(); n_modes],
                ..Columns::default()
            },
            columns: cols,
            stats: MapStats::with_axes(&grid, &grid.plane(&[]), sets, RASTER_CELLS),
            at: grid.cursor(0),
            grid,
            limits,
            zrp,
            modes: modes.0.iter().map(ModeColumn::new).collect(),
            wrench: wrench.map(|w| WrenchColumns::new(w, modes)),
        })
    }

    /// Appends the row of pose index `p`.
    pub fn push(&mut self, p: usize, row: &Row) -> Result<()> {
        if let Some(csv) = self.csv.as_mut() {
            self.line.clear();
            self.text.format(row, &mut self.line);
            csv.write_all(&self.line).map_err(Error::file("map.csv"))?;
        }
        self.record(p, std::slice::from_ref(row))
    }

    /// Appends `text`, the CSV lines (by [`RowText`]) of `rows`, the rows of pose
    /// indices `start ..`.
    pub fn push_formatted(&mut self, start: usize, rows: &[Row], text: &[u8]) -> Result<()> {
        if let Some(csv) = self.csv.as_mut() {
            csv.write_all(text).map_err(Error::file("map.csv"))?;
        }
        self.record(start, rows)
    }

    /// [`Writers::push_formatted`] of a batch: the rows of pose indices `start ..` and
    /// `texts`, the CSV lines of the rows in order (one text per chunk of rows). From
    /// 64 kB on, the texts go to map.csv by vectored writes on the file
    /// (the buffer flushed before), without a copy into the buffer; the same bytes.
    pub fn push_batch(&mut self, start: usize, rows: &[Row], texts: &[Vec<u8>]) -> Result<()> {
        if let Some(csv) = self.csv.as_mut() {
            let total: usize = texts.iter().map(Vec::len).sum();
            if total >= CSV_DIRECT {
                csv.flush().map_err(Error::file("map.csv"))?;
                write_all_vectored(csv.get_mut(), texts).map_err(Error::file("map.csv"))?;
            } else {
                for t in texts {
                    csv.write_all(t).map_err(Error::file("map.csv"))?;
                }
            }
        }
        self.record(start, rows)
    }

    /// The statistics and the parquet columns of the rows of pose indices `start ..`, in
    /// row groups of [`ROW_GROUP`] rows.
    fn record(&mut self, start: usize, rows: &[Row]) -> Result<()> {
        let mut p = start;
        let mut rest = rows;
        while !rest.is_empty() {
            let room = ROW_GROUP.saturating_sub(self.cols.x.len()).max(1);
            let (now, later) = rest.split_at(room.min(rest.len()));
            self.record_group(p, now);
            if self.cols.x.len() >= ROW_GROUP {
                self.flush_group()?;
            }
            p += now.len();
            rest = later;
        }
        Ok(())
    }

    /// [`Writers::record`] of rows that fit in the current row group: the statistics row
    /// by row, the columns column by column.
    fn record_group(&mut self, start: usize, rows: &[Row]) {
        if self.at.pose() != start {
            self.at = self.grid.cursor(start);
        }
        let reachable_before = self.stats.reachable;
        self.stats
            .add_run(&self.grid, &mut self.at, rows.iter().map(|row| &row.r));
        let c = &mut self.cols;
        if self.zrp {
            for (k, v) in c.zrp.iter_mut().enumerate() {
                v.extend(rows.iter().map(|row| row.zrp[k]));
            }
        }
        c.x.extend(rows.iter().map(|row| row.x));
        c.y.extend(rows.iter().map(|row| row.y));
        c.phi.extend(rows.iter().map(|row| row.phi));
        c.reachable.extend(rows.iter().map(|row| row.r.reachable));
        c.def.extend(rows.iter().map(|row| row.r.reachable as i16));
        // the columns of the reachable rows in one pass (their number is the one the
        // statistics just counted: room made once)
        let nr = usize::try_from(self.stats.reachable - reachable_before).unwrap_or(0);
        c.sigma.reserve(nr);
        c.rel.reserve(nr);
        c.n_full.reserve(nr);
        c.sft.reserve(nr);
        for row in rows.iter().filter(|row| row.r.reachable) {
            c.sigma.push(row.r.worst_sigma_min);
            c.rel.push(row.r.min_relative_manipulability);
            c.n_full.push(row.r.n_full as i32);
            c.sft.push(row.r.all_single_full);
        }
        if self.limits || !self.modes.is_empty() || self.wrench.is_some() {
            for row in rows {
                self.record_extras(row);
            }
        }
    }

    /// The `--limits`, `--modes` and `--wrench` columns and tallies of one row.
    fn record_extras(&mut self, row: &Row) {
        let r = &row.r;
        let c = &mut self.cols;
        if self.limits {
            c.def_lim.push(r.n_full_limited.is_some() as i16);
            if let (Some(n), Some(b)) = (r.n_full_limited, r.all_single_full_limited) {
                c.n_lim.push(n as i32);
                c.sft_lim.push(b);
            }
            c.def_scale.push(r.min_scale.is_some() as i16);
            if let Some(x) = r.min_scale {
                c.scale.push(x);
            }
        }
        for (k, mc) in self.modes.iter_mut().enumerate() {
            let m = r.modes.get(k).copied().flatten().filter(|_| r.reachable);
            if let (Some(m), Some(n), Some(t)) = (m, c.mode_n.get_mut(k), c.mode_t.get_mut(k)) {
                n.push(i32::try_from(m.n_full).unwrap_or(i32::MAX));
                t.push(m.tolerant);
            }
            if let Some(d) = c.def_mode.get_mut(k) {
                d.push(m.is_some() as i16);
            }
            mc.add(m);
        }
        if let Some(wc) = self.wrench.as_mut() {
            let w = r.wrench.filter(|_| r.reachable);
            c.def_w.push(w.is_some() as i16);
            c.def_w_scale
                .push(w.is_some_and(|w| w.scale.is_some()) as i16);
            if let Some(w) = w {
                c.w_feas.push(w.feasible);
                if let Some(x) = w.scale {
                    c.w_scale.push(x);
                }
            }
            for k in 0..wc.modes.len() {
                let m = w.and_then(|w| w.modes.get(k).copied().flatten());
                if let (Some(m), Some(n), Some(t)) =
                    (m, c.w_mode_n.get_mut(k), c.w_mode_t.get_mut(k))
                {
                    n.push(i32::try_from(m.n_full).unwrap_or(i32::MAX));
                    t.push(m.tolerant);
                }
                if let Some(d) = c.def_w_mode.get_mut(k) {
                    d.push(m.is_some() as i16);
                }
            }
            wc.add(r);
        }
    }

    fn flush_group(&mut self) -> Result<()> {
        let c = std::mem::take(&mut self.cols);
        if c.x.is_empty() {
            self.cols = c;
            return Ok(());
        }
        let mut rg = self.pq.next_row_group()?;
        for column in &self.columns {
            let Some(mut col) = rg.next_column()? else {
                break;
            };
            let mode = |k: usize| -> Result<(&[i32], &[bool], &[i16])> {
                match (c.mode_n.get(k), c.mode_t.get(k), c.def_mode.get(k)) {
                    (Some(n), Some(t), Some(d)) => Ok((n, t, d)),
                    _ => Err(Error::UnknownColumn(column.name.to_string())),
                }
            };
            let w_mode = |k: usize| -> Result<(&[i32], &[bool], &[i16])> {
                match (c.w_mode_n.get(k), c.w_mode_t.get(k), c.def_w_mode.get(k)) {
                    (Some(n), Some(t), Some(d)) => Ok((n, t, d)),
                    _ => Err(Error::UnknownColumn(column.name.to_string())),
                }
            };
            match column.data {
                ColumnData::X => col.typed::<DoubleType>().write_batch(&c.x, None, None)?,
                ColumnData::Y => col.typed::<DoubleType>().write_batch(&c.y, None, None)?,
                ColumnData::Phi => col.typed::<DoubleType>().write_batch(&c.phi, None, None)?,
                ColumnData::Zrp(k) => {
                    let v = c.zrp.get(k).map_or(&[][..], |v| v.as_slice());
                    col.typed::<DoubleType>().write_batch(v, None, None)?
                }
                ColumnData::Reachable => {
                    col.typed::<BoolType>()
                        .write_batch(&c.reachable, None, None)?
                }
                ColumnData::WorstSigmaMin => {
                    col.typed::<DoubleType>()
                        .write_batch(&c.sigma, Some(&c.def), None)?
                }
                ColumnData::MinRelativeManipulability => {
                    col.typed::<DoubleType>()
                        .write_batch(&c.rel, Some(&c.def), None)?
                }
                ColumnData::NFull => {
                    col.typed::<Int32Type>()
                        .write_batch(&c.n_full, Some(&c.def), None)?
                }
                ColumnData::SingleFaultTolerant => {
                    col.typed::<BoolType>()
                        .write_batch(&c.sft, Some(&c.def), None)?
                }
                ColumnData::NFullLimited => {
                    col.typed::<Int32Type>()
                        .write_batch(&c.n_lim, Some(&c.def_lim), None)?
                }
                ColumnData::MinScale => {
                    col.typed::<DoubleType>()
                        .write_batch(&c.scale, Some(&c.def_scale), None)?
                }
                ColumnData::SingleFaultTolerantLimited => {
                    col.typed::<BoolType>()
                        .write_batch(&c.sft_lim, Some(&c.def_lim), None)?
                }
                ColumnData::ModeNFull(k) => {
                    let (n, _, d) = mode(k)?;
                    col.typed::<Int32Type>().write_batch(n, Some(d), None)?
                }
                ColumnData::ModeTolerant(k) => {
                    let (_, t, d) = mode(k)?;
                    col.typed::<BoolType>().write_batch(t, Some(d), None)?
                }
                ColumnData::WrenchFeasible => {
                    col.typed::<BoolType>()
                        .write_batch(&c.w_feas, Some(&c.def_w), None)?
                }
                ColumnData::WrenchScale => {
                    col.typed::<DoubleType>()
                        .write_batch(&c.w_scale, Some(&c.def_w_scale), None)?
                }
                ColumnData::WrenchModeNFull(k) => {
                    let (n, _, d) = w_mode(k)?;
                    col.typed::<Int32Type>().write_batch(n, Some(d), None)?
                }
                ColumnData::WrenchModeTolerant(k) => {
                    let (_, t, d) = w_mode(k)?;
                    col.typed::<BoolType>().write_batch(t, Some(d), None)?
                }
            };
            col.close()?;
        }
        rg.close()?;
        let mut c = c;
        for v in [&mut c.x, &mut c.y, &mut c.phi, &mut c.sigma, &mut c.rel] {
            v.clear();
        }
        for v in &mut c.zrp {
            v.clear();
        }
        c.reachable.clear();
        c.n_full.clear();
        c.sft.clear();
        c.def.clear();
        c.n_lim.clear();
        c.sft_lim.clear();
        c.def_lim.clear();
        c.scale.clear();
        c.def_scale.clear();
        for v in &mut c.mode_n {
            v.clear();
        }
        for v in &mut c.mode_t {
            v.clear();
        }
        for v in &mut c.def_mode {
            v.clear();
        }
        c.w_feas.clear();
        c.def_w.clear();
        c.w_scale.clear();
        c.def_w_scale.clear();
        for v in c.w_mode_n.iter_mut() {
            v.clear();
        }
        for v in c.w_mode_t.iter_mut() {
            v.clear();
        }
        for v in c.def_w_mode.iter_mut() {
            v.clear();
        }
        self.cols = c;
        Ok(())
    }

    /// Flushes and closes the files; returns the statistics.
    pub fn finish(mut self) -> Result<MapStats> {
        self.flush_group()?;
        if let Some(csv) = self.csv.as_mut() {
            csv.flush().map_err(Error::file("map.csv"))?;
        }
        self.pq.close()?;
        Ok(self.stats)
    }
}

/// The header of `sets.csv`.
pub const SETS_HEADER: &str = "pose,leg,jammed,rank,sigma_min,relative_manipulability,verdict";

/// `sets.csv` (`--per-set`): one row per pose, leg and failure set, in grid order, into
/// the file (`W` = `BufWriter<File>`, [`SetsWriter::new`]) or any writer
/// ([`SetsWriter::to`]: Python keeps the text in memory).
pub struct SetsWriter<W: Write = BufWriter<File>> {
    out: W,
    names: Vec<Vec<String>>,
    num: zmij::Buffer,
    line: String,
}

impl SetsWriter {
    /// Creates `sets.csv` in `dir`; `legs` give the joint names.
    pub fn new(dir: &Path, legs: &[parafault::leg::Leg]) -> Result<Self> {
        let out = BufWriter::with_capacity(
            1 << 20,
            File::create(dir.join("sets.csv")).map_err(Error::file("cannot create sets.csv"))?,
        );
        SetsWriter::to(out, legs)
    }
}

impl<W: Write> SetsWriter<W> {
    /// The rows of sets.csv, its header first, into `out`; `legs` give the joint names.
    pub fn to(mut out: W, legs: &[parafault::leg::Leg]) -> Result<Self> {
        writeln!(out, "{SETS_HEADER}").map_err(Error::file("sets.csv"))?;
        Ok(SetsWriter {
            out,
            names: legs
                .iter()
                .map(|l| l.joints.iter().map(|j| j.name.clone()).collect())
                .collect(),
            num: zmij::Buffer::new(),
            line: String::with_capacity(128),
        })
    }

    /// Writes the sets of pose `p` (nothing for an unreachable pose).
    pub fn write<const M: usize>(&mut self, sweep: &Sweep<M>, p: usize) -> Result<()> {
        let Some(sets) = sweep.evaluate_sets(p)? else {
            return Ok(());
        };
        for r in sets {
            let l = &mut self.line;
            l.clear();
            l.push_str(itoa::Buffer::new().format(p));
            l.push(',');
            l.push_str(itoa::Buffer::new().format(r.leg + 1));
            l.push(',');
            let names = &self.names[r.leg];
            let mut first = true;
            for (k, n) in names.iter().enumerate() {
                if r.joints & (1 << k) != 0 {
                    if !first {
                        l.push('+');
                    }
                    l.push_str(n);
                    first = false;
                }
            }
            l.push(',');
            l.push_str(itoa::Buffer::new().format(r.rank));
            l.push(',');
            l.push_str(self.num.format(r.sigma_min));
            l.push(',');
            l.push_str(self.num.format(r.relative_manipulability));
            l.push(',');
            l.push_str(r.verdict.as_str());
            l.push('\n');
            self.out
                .write_all(l.as_bytes())
                .map_err(Error::file("sets.csv"))?;
        }
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(self) -> Result<()> {
        self.into_inner().map(|_| ())
    }

    /// Flushes and returns the writer.
    pub fn into_inner(mut self) -> Result<W> {
        self.out.flush().map_err(Error::file("sets.csv"))?;
        Ok(self.out)
    }
}

/// Poses per chunk: a worker computes a chunk and formats its CSV text.
const CHUNK: usize = 512;

/// Where [`run`] streams the rows of a map, in grid order, from one thread.
pub trait MapSink<const M: usize>: Send {
    /// Appends the rows of poses `start .. start + rows.len()` (at most 512) and `text`,
    /// their CSV lines as [`RowText`] formats them.
    ///
    /// # Errors
    ///
    /// A file that cannot be written, a pose of `sweep` that cannot be evaluated again.
    fn append(&mut self, sweep: &Sweep<M>, start: usize, rows: &[Row], text: &[u8]) -> Result<()>;

    /// Appends a batch: the rows of poses `start .. start + rows.len()` and, per chunk of
    /// 512 of them in order, its CSV text (`texts`, one per chunk). By default
    /// [`MapSink::append`] per chunk.
    ///
    /// # Errors
    ///
    /// As [`MapSink::append`].
    fn append_batch(
        &mut self,
        sweep: &Sweep<M>,
        start: usize,
        rows: &[Row],
        texts: &[Vec<u8>],
    ) -> Result<()> {
        for (c, (rows, text)) in rows.chunks(CHUNK).zip(texts).enumerate() {
            self.append(sweep, start + c * CHUNK, rows, text)?;
        }
        Ok(())
    }

    /// Whether [`MapSink::append`] reads the CSV text; when `false` the workers do not
    /// format it and `text` is empty.
    fn wants_text(&self) -> bool {
        true
    }
}

impl<const M: usize> MapSink<M> for Writers {
    fn append(&mut self, _: &Sweep<M>, start: usize, rows: &[Row], text: &[u8]) -> Result<()> {
        self.push_formatted(start, rows, text)
    }

    fn append_batch(
        &mut self,
        _: &Sweep<M>,
        start: usize,
        rows: &[Row],
        texts: &[Vec<u8>],
    ) -> Result<()> {
        self.push_batch(start, rows, texts)
    }

    fn wants_text(&self) -> bool {
        self.csv.is_some()
    }
}

/// The files of one `parafault map` run: the rows and, with `--per-set`, `sets.csv`.
pub struct MapFiles {
    /// `map.csv`, `map.parquet` and the statistics.
    pub rows: Writers,
    /// `sets.csv`, when written.
    pub sets: Option<SetsWriter>,
}

impl<const M: usize> MapSink<M> for MapFiles {
    fn append(&mut self, sweep: &Sweep<M>, start: usize, rows: &[Row], text: &[u8]) -> Result<()> {
        self.rows.push_formatted(start, rows, text)?;
        self.write_sets(sweep, start, rows.len())
    }

    fn append_batch(
        &mut self,
        sweep: &Sweep<M>,
        start: usize,
        rows: &[Row],
        texts: &[Vec<u8>],
    ) -> Result<()> {
        self.rows.push_batch(start, rows, texts)?;
        self.write_sets(sweep, start, rows.len())
    }
}

impl MapFiles {
    /// With `--per-set`, the `sets.csv` lines of the `n` poses from index `start`.
    fn write_sets<const M: usize>(
        &mut self,
        sweep: &Sweep<M>,
        start: usize,
        n: usize,
    ) -> Result<()> {
        if let Some(sw) = self.sets.as_mut() {
            for p in start..start + n {
                sw.write(sweep, p)?;
            }
        }
        Ok(())
    }
}

/// A batch of rows and, per chunk of [`CHUNK`] rows, their CSV text.
#[derive(Default)]
struct Batch {
    start: usize,
    rows: Vec<Row>,
    text: Vec<Vec<u8>>,
}

impl Batch {
    /// Sizes the batch for poses `start .. start + n`, keeping the buffers.
    fn reset(&mut self, start: usize, n: usize) {
        self.start = start;
        self.rows.resize(
            n,
            Row {
                x: 0.0,
                y: 0.0,
                phi: 0.0,
                zrp: [0.0; 3],
                r: PoseResult::default(),
            },
        );
        self.text.resize_with(n.div_ceil(CHUNK), Vec::new);
    }

    /// Hands the rows and text to the sink, in grid order.
    fn write<const M: usize>(&self, sweep: &Sweep<M>, sink: &mut impl MapSink<M>) -> Result<()> {
        sink.append_batch(sweep, self.start, &self.rows, &self.text)
    }
}

/// The CSV formatter of the rows of `sweep`.
fn row_text<const M: usize>(sweep: &Sweep<M>) -> RowText {
    let n_modes = sweep.options().modes.len();
    RowText::with_zrp(sweep.options().limits, n_modes, has_zrp(sweep.pose_grid()))
        .with_wrench(sweep.options().wrench.as_ref().map(|_| n_modes))
}

/// What a thread of the pipeline keeps across its chunks: the CSV formatter (from
/// [`row_text`]) and the chunk's results before they become rows (made once, not per
/// chunk).
struct Worker {
    fmt: RowText,
    res: Vec<PoseResult>,
}

impl Worker {
    fn new<const M: usize>(sweep: &Sweep<M>) -> Self {
        Worker {
            fmt: row_text(sweep),
            res: vec![PoseResult::default(); CHUNK],
        }
    }
}

/// Computes the chunk of poses `start .. start + rows.len()` (at most [`CHUNK`]) into
/// `rows` and, with `format`, their CSV lines into `text` (by the worker's formatter).
fn fill_chunk<const M: usize>(
    sweep: &Sweep<M>,
    start: usize,
    rows: &mut [Row],
    text: &mut Vec<u8>,
    worker: &mut Worker,
    format: bool,
) -> Result<(), parafault::map::MapError> {
    if worker.res.len() < rows.len() {
        worker.res.resize(rows.len(), PoseResult::default());
    }
    let res = &mut worker.res[..rows.len()];
    sweep.evaluate_into(start, res)?;
    text.clear();
    // consecutive poses: their coordinates by a cursor (no division per pose)
    let mut at = sweep.pose_grid().cursor(start);
    // the fixed coordinates once: the cursor writes those of the grid's axes per row
    let mut c = sweep.options().fixed;
    for (row, r) in rows.iter_mut().zip(res.iter()) {
        at.fill(c.as_mut_slice());
        let ix = at.index(0);
        at.advance();
        *row = Row::at(c.as_slice(), *r);
        if format {
            worker.fmt.format_at(ix, row, text);
        }
    }
    Ok(())
}

/// The one map pipeline: computes poses `range` of `sweep` on `threads` threads (batches
/// of 8,192 poses per thread, the CSV text formatted in the workers) and streams them to
/// `sink` in grid order; `progress` is told the poses done after each batch and stops the
/// run by returning an error (e.g. [`Error::Interrupted`]), which `run` returns.
///
/// # Errors
///
/// A pose that cannot be evaluated, a sink that fails, a pool that cannot be started, the
/// error of `progress`.
pub fn run<const M: usize>(
    sweep: &Sweep<M>,
    range: std::ops::Range<usize>,
    threads: usize,
    sink: &mut impl MapSink<M>,
    progress: &mut dyn FnMut(u64) -> Result<()>,
) -> Result<()> {
    let batch = BATCH_PER_THREAD
        .checked_mul(threads.max(1))
        .ok_or(Error::TooManyThreads(threads))?;
    let format = sink.wants_text();
    if threads <= 1 {
        let mut worker = Worker::new(sweep);
        let mut b = Batch::default();
        let mut s = range.start;
        while s < range.end {
            let n = batch.min(range.end - s);
            b.reset(s, n);
            for (c, (rows, text)) in b.rows.chunks_mut(CHUNK).zip(&mut b.text).enumerate() {
                fill_chunk(sweep, s + c * CHUNK, rows, text, &mut worker, format)?;
            }
            b.write(sweep, sink)?;
            progress(n as u64)?;
            s += n;
        }
        return Ok(());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    // The pool computes and formats batch k + 1 while one thread appends batch k to the
    // files and statistics (in grid order); a rendezvous channel: two batches in memory.
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(0);
        let (back_tx, back_rx) = std::sync::mpsc::channel::<Batch>();
        let writer = scope.spawn(move || -> Result<()> {
            for b in rx {
                b.write(sweep, sink)?;
                let _ = back_tx.send(b);
            }
            Ok(())
        });
        let mut s = range.start;
        let mut result = Ok(());
        while s < range.end {
            let n = batch.min(range.end - s);
            let mut b = back_rx.try_recv().unwrap_or_default();
            b.reset(s, n);
            let filled = pool.install(|| {
                use rayon::prelude::*;
                b.rows
                    .par_chunks_mut(CHUNK)
                    .zip(b.text.par_iter_mut())
                    .enumerate()
                    .try_for_each_init(
                        || Worker::new(sweep),
                        |worker, (c, (rows, text))| {
                            fill_chunk(sweep, s + c * CHUNK, rows, text, worker, format)
                        },
                    )
            });
            if let Err(e) = filled {
                result = Err(Error::from(e));
                break;
            }
            if tx.send(b).is_err() {
                break; // the writer stopped on an error, reported below
            }
            if let Err(e) = progress(n as u64) {
                result = Err(e);
                break;
            }
            s += n;
        }
        drop(tx);
        let written = writer.join().map_err(|_| Error::WriterPanicked)?;
        result.and(written)
    })
}

/// `true` or `false`; `None` for anything else.
fn strict_bool(s: &str) -> Option<bool> {
    match s {
        "true" => Some(true),
        "false" => Some(false),
        _ => None,
    }
}

/// The row of one `map.csv` line with `modes` pairs of `--modes` columns at the end (8
/// columns, or 11 with `--limits`, then `n_full_<mode>,tolerant_<mode>` per mode), as
/// `map-merge` reads the parts back; `None` when `line` is not such a map row. This reads
/// the text only; [`crate::merge::read_row`] also checks each value against the grid and
/// its domain.
pub fn parse_row(line: &str, modes: usize) -> Option<Row> {
    let all: Vec<&str> = line.split(',').collect();
    let base = all.len().checked_sub(modes.checked_mul(2)?)?;
    let (f, mode_cells) = all.split_at(base);
    if f.len() != COLUMNS.len() && f.len() != COLUMNS.len() + LIMIT_COLUMNS.len() {
        return None;
    }
    if modes > 3 {
        return None;
    }
    let mut mode_results: [Option<ModeResult>; 3] = Default::default();
    for (slot, pair) in mode_results.iter_mut().zip(mode_cells.chunks(2)) {
        *slot = match pair {
            ["", ""] => None,
            [n, t] => Some(ModeResult {
                n_full: n.parse().ok()?,
                tolerant: match *t {
                    "true" => true,
                    "false" => false,
                    _ => return None,
                },
            }),
            _ => return None,
        };
    }
    let num = |s: &str| s.parse::<f64>().ok();
    let reachable = match f[3] {
        "true" => true,
        "false" => false,
        _ => return None,
    };
    let r = if reachable {
        PoseResult {
            reachable,
            worst_sigma_min: num(f[4])?,
            min_relative_manipulability: num(f[5])?,
            n_full: f[6].parse().ok()?,
            all_single_full: strict_bool(f[7])?,
            n_full_limited: if f.len() > 8 && !f[8].is_empty() {
                Some(f[8].parse().ok()?)
            } else {
                None
            },
            min_scale: if f.len() > 9 && !f[9].is_empty() {
                Some(num(f[9])?)
            } else {
                None
            },
            all_single_full_limited: if f.len() > 10 && !f[10].is_empty() {
                Some(strict_bool(f[10])?)
            } else {
                None
            },
            modes: mode_results,
            wrench: None,
        }
    } else {
        PoseResult::default()
    };
    Some(Row {
        x: num(f[0])?,
        y: num(f[1])?,
        phi: num(f[2])?,
        zrp: [0.0; 3],
        r,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use parafault::map::{Axis, MapOptions};
    use parafault::nalgebra::Vector3;
    use parafault::platform::ModeFamily;

    /// Two `--modes` (jam, broken) or none.
    fn mode_sets() -> [ModesMeta; 2] {
        let m = |name: &str, singles| ModeMeta {
            name: name.into(),
            singles,
        };
        [
            ModesMeta::default(),
            ModesMeta(vec![m("jam", 9), m("broken", 3)]),
        ]
    }

    fn rows() -> Vec<Row> {
        let reach = PoseResult {
            reachable: true,
            worst_sigma_min: 0.1 + 0.2,
            min_relative_manipulability: 1.0 / 3.0,
            n_full: 7,
            all_single_full: true,
            n_full_limited: Some(3),
            min_scale: Some(0.625),
            all_single_full_limited: Some(false),
            modes: [
                Some(ModeResult {
                    n_full: 8,
                    tolerant: false,
                }),
                Some(ModeResult {
                    n_full: 3,
                    tolerant: true,
                }),
                None,
            ],
            wrench: None,
        };
        vec![
            Row {
                x: -1.5,
                y: 0.1,
                phi: (-30.0f64).to_radians(),
                zrp: [0.0; 3],
                r: reach,
            },
            Row {
                x: 2e-300,
                y: 0.1,
                phi: (-30.0f64).to_radians(),
                zrp: [0.0; 3],
                r: PoseResult::default(),
            },
        ]
    }

    #[test]
    fn csv_rows_parse_back_exactly_with_and_without_limits_and_modes() {
        for modes in mode_sets() {
            let n = modes.0.len();
            for limits in [false, true] {
                let mut text = RowText::new(limits, n);
                for row in rows() {
                    let mut line = Vec::new();
                    text.format(&row, &mut line);
                    let line = String::from_utf8(line).unwrap();
                    let cells = line.trim_end().split(',').count();
                    assert_eq!(cells, columns(limits, &modes).len(), "{line}");
                    let back = parse_row(line.trim_end(), n).unwrap();
                    let mut want = row.r;
                    if !limits {
                        want.n_full_limited = None;
                        want.min_scale = None;
                        want.all_single_full_limited = None;
                    }
                    for m in &mut want.modes[n..] {
                        *m = None;
                    }
                    assert_eq!(back.r, if row.r.reachable { want } else { row.r });
                    assert_eq!(
                        (back.x.to_bits(), back.y.to_bits(), back.phi.to_bits()),
                        (row.x.to_bits(), row.y.to_bits(), row.phi.to_bits())
                    );
                    // a line read with the wrong number of modes is not a row
                    assert!(parse_row(line.trim_end(), n + 1).is_none(), "{line}");
                }
            }
        }
    }

    #[test]
    fn cached_x_and_y_phi_texts_give_the_bytes_of_a_fresh_formatter() {
        // rows whose x, y, phi change, repeat and come back at the same and other
        // indices (cache hits, misses, stale slots, an index past the cache), of every
        // length of shortest text up to the 24 of -2.2250738585072014e-308
        let xs = [
            -1.5,
            0.1 + 0.2,
            -2.2250738585072014e-308,
            1e300,
            -0.0,
            0.0,
            1.0 / 3.0,
            -1.2e-7,
        ];
        let ys = [0.1, -1.2, 1.7976931348623157e308, -0.0];
        let phis = [(-30.0f64).to_radians(), 0.0, -5e-324];
        for modes in mode_sets() {
            let n = modes.0.len();
            for limits in [false, true] {
                for zrp in [false, true] {
                    let mut cached = RowText::with_zrp(limits, n, zrp);
                    let mut k = 0usize;
                    for (b, base) in rows().into_iter().enumerate() {
                        for (iy, &y) in ys.iter().enumerate() {
                            for (ip, &phi) in phis.iter().enumerate() {
                                for (ix, &x) in xs.iter().enumerate() {
                                    k += 1;
                                    let row = Row {
                                        x,
                                        y,
                                        phi,
                                        zrp: [y, x, phi],
                                        ..base
                                    };
                                    let mut want = Vec::new();
                                    RowText::with_zrp(limits, n, zrp).format(&row, &mut want);
                                    // same index for several x values: a stale slot
                                    let key =
                                        [ix, ix / 3, X_CACHE + ix, (ix + iy + ip + b) % 5][k % 4];
                                    let mut got = b"prefix".to_vec();
                                    cached.format_at(key, &row, &mut got);
                                    assert_eq!(
                                        String::from_utf8_lossy(&got[6..]),
                                        String::from_utf8_lossy(&want)
                                    );
                                    let mut plain = Vec::new();
                                    cached.format(&row, &mut plain);
                                    assert_eq!(plain, want);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn parquet_schema_has_the_csv_columns_in_order() {
        for modes in mode_sets() {
            for limits in [false, true] {
                let cols = columns(limits, &modes);
                let schema =
                    parquet::schema::parser::parse_message_type(&parquet_schema(&cols)).unwrap();
                let names: Vec<String> = schema
                    .get_fields()
                    .iter()
                    .map(|f| f.name().to_string())
                    .collect();
                assert_eq!(names.join(","), csv_header(&cols));
            }
        }
        let header = csv_header(&columns(false, &mode_sets()[1]));
        assert!(
            header.ends_with(
                ",single_fault_tolerant,n_full_jam,tolerant_jam,n_full_broken,tolerant_broken"
            ),
            "{header}"
        );
    }

    /// The top-level keys of a pretty-printed JSON object, in text order.
    fn top_keys(text: &str) -> Vec<String> {
        text.lines()
            .filter_map(|l| l.strip_prefix("  \""))
            .filter_map(|l| l.split_once('"').map(|(k, _)| k.to_string()))
            .collect()
    }

    /// `summary.json` has its keys sorted (as the `serde_json::Value` it was built as),
    /// the flattened `--modes` keys among the others, and its metadata reads back.
    #[test]
    fn summary_keys_are_sorted_and_the_metadata_reads_back() {
        let robot = parafault::robot::Robot::load("paper-3prpr").unwrap();
        let robot = robot.as_planar().unwrap();
        let grid = Grid {
            x: Axis::new(-1.0, 1.0, 4).unwrap(),
            y: Axis::new(-1.0, 1.0, 3).unwrap(),
        };
        for modes in [vec![], vec![ModeFamily::Jam, ModeFamily::Broken]] {
            for twist in [None, Some(Vector3::new(1.0, 2.0, 0.873))] {
                let mut opts =
                    MapOptions::new(twist.unwrap_or_else(Vector3::zeros), Vector3::zeros());
                opts.twist = twist;
                opts.modes = modes.clone();
                let sweep = Sweep::new(robot, grid, opts).unwrap();
                let meta = metadata(robot, &sweep, Shard::whole(), false);
                let mut stats = MapStats::new(&grid, sweep.sets_per_pose(), RASTER_CELLS);
                let mut cols: Vec<ModeColumn> = meta.modes.0.iter().map(ModeColumn::new).collect();
                for p in 0..grid.len() {
                    let mut r = [PoseResult::default()];
                    sweep.evaluate_into(p, &mut r).unwrap();
                    let (ix, iy) = grid.indices(p);
                    stats.add(ix, iy, &r[0]);
                    for (k, c) in cols.iter_mut().enumerate() {
                        c.add(r[0].modes[k].filter(|_| r[0].reachable));
                    }
                }
                let s = summary(&meta, 0, grid.len(), &stats, &cols, None);
                let text = summary_text(&s).unwrap();
                let keys = top_keys(&text);
                let mut sorted = keys.clone();
                sorted.sort();
                assert_eq!(keys, sorted);
                let value: serde_json::Value = serde_json::from_str(&text).unwrap();
                assert_eq!(value["poses"], grid.len() as u64);
                for (m, c) in modes.iter().zip(&cols) {
                    let name = m.as_str();
                    assert_eq!(value[format!("tolerant_{name}")], c.tolerant);
                    assert_eq!(value[format!("singles_{name}")], c.singles);
                    assert_eq!(
                        c.singles as usize,
                        parafault::platform::mode_failure_sets(robot.legs(), *m, 1).len()
                    );
                    assert_eq!(c.counts.len(), grid.len());
                    let f = value[format!("fraction_tolerant_{name}")].as_f64();
                    assert_eq!(
                        f,
                        (stats.reachable > 0).then(|| c.tolerant as f64 / stats.reachable as f64)
                    );
                }
                assert_eq!(keys.contains(&"modes".to_string()), !modes.is_empty());
                // the metadata reads back from the summary, modes and singles included
                let back: MapMeta = serde_json::from_str(&text).unwrap();
                assert_eq!(back, meta);
                assert_eq!(back.modes.0.len(), modes.len());
            }
        }
    }

    #[test]
    fn modes_of_a_summary_are_checked_when_read() {
        let meta =
            |extra: &str| format!(r#"{{"modes": ["jam", "free"], "singles_jam": 9{extra}}}"#);
        let read = |t: &str| serde_json::from_str::<ModesMeta>(t);
        assert!(read(&meta("")).is_err(), "singles_free missing");
        let ok = read(&meta(r#", "singles_free": 3, "tolerant_jam": 4"#)).unwrap();
        assert_eq!(
            ok.0[1],
            ModeMeta {
                name: "free".into(),
                singles: 3
            }
        );
        assert!(read(r#"{"modes": ["stuck"], "singles_stuck": 1}"#).is_err());
        assert!(read(r#"{"modes": ["jam", "jam"], "singles_jam": 1}"#).is_err());
        assert!(read("{}").unwrap().is_empty());
    }
}

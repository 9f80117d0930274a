//! Command-line arguments (clap). Values are parsed and checked in `input.rs`.

use clap::{Args, Parser, Subcommand};

/// Fault tolerance of parallel manipulators: what platform motion a failed joint takes
/// away, whether the healthy joints recover it, and with which correctional velocities.
#[derive(Debug, Parser)]
#[command(name = "parafault", version, about, long_about = None, after_help = EXAMPLES)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Shown under `parafault --help`.
const EXAMPLES: &str = "\
Examples:
  parafault models
  parafault check paper-3prpr
  parafault recover paper-3prpr --pose 1,0.5,-30 --twist 1,2,0.873 --leg 1 --fail d=5
  parafault inspect paper-3prpr --pose 1,0.5,-30 --twist 1,2,0.873 --failures 2
  parafault map paper-3rpr --out map-3rpr
  parafault completions bash > ~/.local/share/bash-completion/completions/parafault

Legs and joints are numbered from 1; pose angles on the command line are in degrees,
everything else is SI (m, rad, m/s, rad/s). See the README for every flag.";

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the built-in models, one line each.
    Models,
    /// Validate a model and print its legs, joints and limits.
    Check(CheckArgs),
    /// Sec. 3 of the paper at one pose: lost twist, verdict, correctional joint velocities.
    Recover(RecoverArgs),
    /// Statics at one pose (the force dual, ref. [13]): actuator efforts for a platform
    /// wrench, static failures, the wrench held, effort limits.
    Statics(StaticsArgs),
    /// Sec. 3.2-3.3 at one pose: leg singularities, control of the platform, and the
    /// fault-tolerance measures of every failure set of up to K joints.
    Inspect(InspectArgs),
    /// Follow a task path with joint failures: drift without recovery, the recovered path.
    Simulate(SimulateArgs),
    /// Fault-tolerance map of the workspace: every pose of an x-y grid, every failure set.
    Map(MapArgs),
    /// Join the parts of `map --shard I/N` (or `--format dataset` directories) into the
    /// files of a single run.
    MapMerge(MapMergeArgs),
    /// Print a shell completion script to stdout, e.g.
    /// `parafault completions bash > ~/.local/share/bash-completion/completions/parafault`.
    Completions(CompletionsArgs),
    /// Print the man page parafault(1), or write it and one page per subcommand into a
    /// directory (`--out DIR`), e.g. `parafault man --out ~/.local/share/man/man1`.
    Man(ManArgs),
}

/// `parafault completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// `parafault man`.
#[derive(Debug, Args)]
pub struct ManArgs {
    /// Directory to write parafault.1 and parafault-SUBCOMMAND.1 into (created if needed;
    /// other files in it are left alone); without it, parafault(1) goes to stdout.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
}

/// `parafault check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Built-in model name (see `parafault models`) or path to a TOML model file.
    pub model: String,
}

/// Pose, redundant joints: what every per-pose command takes.
#[derive(Debug, Args, Clone)]
pub struct PoseArgs {
    /// Built-in model name (see `parafault models`) or path to a TOML model file.
    pub model: String,
    /// Platform pose: planar PX,PY,PHI_DEG (m, m, degrees); spatial X,Y,Z,ROLL,PITCH,YAW
    /// (m and degrees, fixed-axis X-Y-Z).
    #[arg(long, allow_hyphen_values = true, value_name = "PX,PY,PHI_DEG")]
    pub pose: String,
    /// Value of a redundant joint, LEG.JOINT=VALUE (m or rad); default its home value.
    /// Repeatable.
    #[arg(
        long = "joint",
        allow_hyphen_values = true,
        value_name = "LEG.JOINT=VALUE"
    )]
    pub joints: Vec<String>,
}

/// `parafault recover`.
#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// Model and pose.
    #[command(flatten)]
    pub pose: PoseArgs,
    /// Required platform twist at P in the base frame: planar VX,VY,WZ (m/s, rad/s);
    /// spatial VX,VY,VZ,WX,WY,WZ.
    #[arg(long, allow_hyphen_values = true, value_name = "VX,VY,WZ")]
    pub twist: String,
    /// The leg whose joints `--fail` names (from 1); not needed when every failure is
    /// written LEG.JOINT=VEL.
    #[arg(long, allow_hyphen_values = true)]
    pub leg: Option<usize>,
    /// A failed joint and how it fails: JOINT=MODE or LEG.JOINT=MODE (JOINT a number from
    /// 1 or a name). MODE: `jam` (velocity 0), `vel:V` or a bare number V (the joint runs
    /// at V m/s or rad/s), `free` (an active joint reduced to a passive one), `broken`
    /// (the leg and every constraint it put on the platform are lost). The per-leg tables
    /// of sec. 3 cover the jam and vel failures; the platform section covers them all.
    /// Repeatable.
    #[arg(
        long = "fail",
        allow_hyphen_values = true,
        value_name = "JOINT=MODE",
        required = true
    )]
    pub fails: Vec<String>,
    /// Task weights W1,..,WM (one per twist component, > 0) of the platform section: the
    /// achievable twist minimises sum W_k (V*_k - V_k)^2, so a heavier component is kept
    /// closer (e.g. 1,1,100 puts orientation before position). Default all 1.
    #[arg(
        long = "weights-task",
        allow_hyphen_values = true,
        value_name = "W1,.."
    )]
    pub weights_task: Option<String>,
    /// Joint weights W1,W2,... (diagonal of W in eq. 12, one per joint of the leg, > 0).
    #[arg(long, allow_hyphen_values = true, value_name = "W1,W2,...")]
    pub weights: Option<String>,
    /// Null-space vector lambda of eq. 24, one value per joint of the leg (default zero).
    #[arg(long, allow_hyphen_values = true, value_name = "L1,L2,...")]
    pub lambda: Option<String>,
    /// One JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also recover within joint velocity limits (sec. 3.1.3): the model's
    /// `velocity_limit`s, overridden by `--limit`; the paper's iteration and the optimum.
    #[arg(long)]
    pub limits: bool,
    /// A joint velocity limit, JOINT=MAX (|q_dot| <= MAX) or JOINT=MIN:MAX, JOINT or
    /// LEG.JOINT as in --fail (m/s or rad/s); overrides the model's; implies --limits.
    /// Repeatable.
    #[arg(
        long = "limit",
        allow_hyphen_values = true,
        value_name = "[LEG.]JOINT=MAX"
    )]
    pub limit: Vec<String>,
}

/// `parafault statics`.
#[derive(Debug, Args)]
pub struct StaticsArgs {
    /// Model and pose.
    #[command(flatten)]
    pub pose: PoseArgs,
    /// Required platform wrench W that the legs exert on the platform, at P in the base
    /// frame: planar FX,FY,MZ (N, N, N m); spatial FX,FY,FZ,NX,NY,NZ. A payload L is held
    /// by W = -L.
    #[arg(long, allow_hyphen_values = true, value_name = "FX,FY,MZ")]
    pub wrench: String,
    /// A disturbance box about --wrench: half-widths B1,..,Bm >= 0 (N, N m; one per
    /// wrench component), the set W + [-B, B]. Adds the verdict for the whole set
    /// (every box vertex held within the bounds), its worst vertex and the largest scale
    /// of the box held (JSON key `wrench_set`).
    #[arg(long = "wrench-box", value_name = "BX,BY,BMZ")]
    pub wrench_box: Option<String>,
    /// A failed joint: LEG.JOINT=MODE (LEG and JOINT numbers from 1 or names), MODE one
    /// of `free` (effort 0), `effort:T` (stuck at T N or N m; a cable's tension), `jam`
    /// (locked, carries any load), `broken` (the leg is lost). Repeatable.
    #[arg(
        long = "fail",
        allow_hyphen_values = true,
        value_name = "LEG.JOINT=MODE"
    )]
    pub fails: Vec<String>,
    /// An effort limit, LEG.JOINT=MAX (|tau| <= MAX) or LEG.JOINT=MIN:MAX (N or N m; a
    /// cable's tension bounds); overrides the model's `effort_limit`. Repeatable.
    #[arg(
        long = "effort-limit",
        allow_hyphen_values = true,
        value_name = "LEG.JOINT=MIN:MAX"
    )]
    pub effort_limit: Vec<String>,
    /// Actuator weights W1,W2,... one per actuator in model order (> 0): the efforts
    /// minimise sum tau_k^2 / W_k (a larger weight lets an actuator carry more).
    #[arg(long, allow_hyphen_values = true, value_name = "W1,W2,...")]
    pub weights: Option<String>,
    /// One JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// `parafault inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// Model and pose.
    #[command(flatten)]
    pub pose: PoseArgs,
    /// Required platform twist at P in the base frame (m/s, rad/s): adds V_perp per leg,
    /// the verdict and |V_perp| of every failure set, and whether the platform allows it.
    #[arg(long, allow_hyphen_values = true, value_name = "VX,VY,WZ")]
    pub twist: Option<String>,
    /// Largest failure set: every set of 1 up to K locked joints of each leg.
    #[arg(long, default_value_t = 2, value_name = "K")]
    pub failures: usize,
    /// Failure modes of the platform-level survey, comma-separated: `jam` (any joint
    /// seized), `free` (an active joint reduced to passive), `broken` (a leg lost). Every
    /// set of up to K failures of each mode (within one leg for jam and free; up to K legs
    /// for broken) gets the platform verdict, and per mode whether the manipulator
    /// tolerates every single failure.
    #[arg(long, default_value = "jam", value_name = "MODES")]
    pub modes: String,
    /// Required platform wrench at P in the base frame (N, N m; a payload L is held by
    /// W = -L): adds the single-actuator-failure survey in statics, every actuator free
    /// and jammed and every leg broken, whether W is still held within the model's
    /// effort or tension bounds and at what scale (JSON key `wrench_survey`).
    #[arg(long, allow_hyphen_values = true, value_name = "FX,FY,MZ")]
    pub wrench: Option<String>,
    /// With --wrench: a disturbance box B1,..,Bm >= 0 (N, N m) about it; the survey then
    /// asks whether the whole set W + [-B, B] is held (its `scale` is the box scale).
    #[arg(long = "wrench-box", value_name = "BX,BY,BMZ", requires = "wrench")]
    pub wrench_box: Option<String>,
    /// One JSON object on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
}

/// `parafault simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Built-in model name (see `parafault models`) or path to a TOML model file.
    pub model: String,
    /// The task path: `line:X0,Y0,PHI0,X1,Y1,PHI1` (m and degrees; spatial: two poses of
    /// six numbers), `circle:CX,CY,R,PHI` (one counter-clockwise turn from (CX+R, CY) at
    /// orientation PHI; spatial `circle:CX,CY,CZ,R,ROLL,PITCH,YAW`), both over
    /// `--duration` with a quintic time law, or a CSV file of waypoints `t,px,py,phi_deg`
    /// (spatial `t,px,py,pz,roll_deg,pitch_deg,yaw_deg`) joined by a cubic spline.
    #[arg(long, allow_hyphen_values = true, value_name = "SPEC")]
    pub path: String,
    /// Duration of the run (s); for a CSV path, default the last waypoint's time.
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Time step (s) of the 4th-order Runge-Kutta integrator and of the output samples.
    #[arg(long, value_name = "DT")]
    pub dt: f64,
    /// Time (s) of every `--fail` that does not give its own `@T`.
    #[arg(long, value_name = "T")]
    pub fail_at: Option<f64>,
    /// A failed joint: LEG.JOINT=MODE or LEG.JOINT=MODE@T (LEG and JOINT numbers from 1 or
    /// names), MODE one of `jam`, `vel:V` (runs at V m/s or rad/s), `scale:K` (runs at K
    /// times its command), `free` (an active joint turned passive). Repeatable.
    #[arg(
        long = "fail",
        allow_hyphen_values = true,
        value_name = "LEG.JOINT=MODE[@T]"
    )]
    pub fails: Vec<String>,
    /// What the healthy joints do: `none` (commands planned as if nothing failed),
    /// `paper` (sec. 3 correction on the failed leg), `optimal` (best correction within
    /// the joint velocity limits).
    /// Task weights W1,..,WM (one per twist component, > 0) of the platform-level re-plan
    /// after a failure: the controllers drive every leg for the achievable twist V* that
    /// minimises sum W_k (V*_k - V_c,k)^2, so a heavier component drifts less (e.g.
    /// 1,1,100 keeps a planar platform's orientation before its position). Default all 1.
    #[arg(
        long = "weights-task",
        allow_hyphen_values = true,
        value_name = "W1,.."
    )]
    pub weights_task: Option<String>,
    #[arg(long, default_value = "paper", value_name = "none|paper|optimal")]
    pub recover: String,
    /// Closed-loop inverse-kinematics gain K (1/s) on the pose error; 0 = open loop.
    #[arg(long, default_value_t = 0.0, value_name = "K")]
    pub gain: f64,
    /// Run none, paper and optimal on the same path; all three go in the plots and summary.
    #[arg(long)]
    pub compare: bool,
    /// Value of a redundant joint at the start, LEG.JOINT=VALUE (m or rad). Repeatable.
    #[arg(
        long = "joint",
        allow_hyphen_values = true,
        value_name = "LEG.JOINT=VALUE"
    )]
    pub joints: Vec<String>,
    /// Run even when timeseries.csv is estimated past 2 GB (the series is held in memory
    /// until the end: about as many bytes of RAM as of CSV).
    #[arg(long)]
    pub force: bool,
    /// Output directory (timeseries.csv, summary.json, path.svg, path.png, errors.png,
    /// joints.png),
    /// written whole or not at all.
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
}

/// `parafault map`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// Built-in model name (see `parafault models`) or path to a TOML model file.
    pub model: String,
    /// Platform x positions MIN:MAX:N (m): N points from MIN to MAX inclusive (shorthand
    /// of `--grid x=MIN:MAX:N,...`).
    #[arg(long, allow_hyphen_values = true, value_name = "MIN:MAX:N")]
    pub x: Option<String>,
    /// Platform y positions MIN:MAX:N (m).
    #[arg(long, allow_hyphen_values = true, value_name = "MIN:MAX:N")]
    pub y: Option<String>,
    /// N-D grid over any pose coordinates, instead of --x/--y/--phi/--fix: comma-separated
    /// NAME=MIN:MAX:N (an axis) or NAME=VALUE (fixed); planar x, y, phi, spatial x, y, z,
    /// roll, pitch, yaw (m, degrees); the first axis runs fastest in the rows, e.g.
    /// x=-0.2:0.2:41,y=-0.2:0.2:41,z=0.8:1.2:21,yaw=-15:15:7.
    #[arg(long, allow_hyphen_values = true, value_name = "NAME=MIN:MAX:N,..")]
    pub grid: Option<String>,
    /// Platform orientation (degrees): phi for planar models, yaw for spatial ones
    /// (default 0).
    #[arg(long, allow_hyphen_values = true, value_name = "DEG")]
    pub phi: Option<String>,
    /// Spatial models: the other fixed pose coordinates, e.g. z=0.4,roll=5,pitch=0 (m,
    /// degrees; default 0).
    #[arg(long, allow_hyphen_values = true, value_name = "z=..,roll=..,pitch=..")]
    pub fix: Option<String>,
    /// Required platform twist at P in the base frame: planar VX,VY,WZ (m/s, rad/s);
    /// spatial VX,VY,VZ,WX,WY,WZ. Without it a failure set counts as fully recoverable
    /// when J_f keeps full rank (every twist recoverable).
    #[arg(long, allow_hyphen_values = true, value_name = "VX,VY,WZ")]
    pub twist: Option<String>,
    /// Largest number of jammed joints per failure set (all sets of 1..=K joints per leg).
    #[arg(long, default_value_t = 2, value_name = "K")]
    pub failures: usize,
    /// Platform-level columns per failure mode, comma-separated among `jam`, `free`,
    /// `broken`: `n_full_<mode>` (single failures of the mode whose platform verdict is
    /// full) and `tolerant_<mode>` (all of them are: the platform stays controlled with
    /// the twist, or every twist without --twist, reachable), fractions in summary.json,
    /// `recoverable_<mode>.png` with a discrete colour scale. General path (slower than
    /// the jam kernel; see bench/README.md).
    #[arg(long, value_name = "MODES")]
    pub modes: Option<String>,
    /// Also count the sets still fully recoverable within the joint velocity limits.
    #[arg(long)]
    pub limits: bool,
    /// The wrench-feasible workspace: the required platform wrench W the legs exert on
    /// the platform, at P in the base frame (planar FX,FY,MZ in N, N, N m; spatial 6
    /// values; a payload L is held by W = -L). Columns `wrench_feasible` (W held within
    /// the model's effort and tension bounds) and `wrench_scale` (largest scale of W held,
    /// empty when none is finite), with --modes per mode `n_full_wrench_<mode>` and
    /// `tolerant_wrench_<mode>` (the single actuator failures of `inspect --wrench`);
    /// heatmaps wrench_feasible.png and tolerant_wrench_<mode>.png.
    #[arg(long, allow_hyphen_values = true, value_name = "FX,FY,MZ")]
    pub wrench: Option<String>,
    /// With --wrench: a static failure in force for `wrench_feasible` and `wrench_scale`,
    /// LEG.JOINT=MODE (free, effort:T, jam, broken; e.g. 3.l=broken for a snapped cable),
    /// repeatable; not with --modes.
    #[arg(long = "wrench-fail", value_name = "LEG.JOINT=MODE")]
    pub wrench_fail: Vec<String>,
    /// With --wrench: a disturbance box B1,..,Bm >= 0 (N, N m) about W; then
    /// `wrench_feasible` means the whole set W + [-B, B] is held (every box vertex) and
    /// `wrench_scale` is the largest scale of the box about W held.
    #[arg(long = "wrench-box", value_name = "BX,BY,BMZ", requires = "wrench")]
    pub wrench_box: Option<String>,
    /// Also write sets.csv: rank of J_f, sigma_min, relative manipulability and verdict of
    /// every failure set of every leg at every pose (30 rows per pose for W1).
    #[arg(long)]
    pub per_set: bool,
    /// Output directory (map.csv, map.parquet, summary.json, sigma_min.png,
    /// recoverable.png), written whole or not at all.
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
    /// Output format: `files` (map.csv, map.parquet, summary.json, heatmaps) or `dataset`
    /// (a directory of Parquet parts `part-IIIII-of-NNNNN.parquet`, one per shard, their
    /// statistics in `_stats/`, and the merged summary.json; read as one table by
    /// `polars.scan_parquet("DIR/*.parquet")` or `pyarrow.dataset`).
    #[arg(long, default_value = "files", value_name = "FORMAT")]
    pub format: String,
    /// With `--format dataset`: number of parts (default: one per million poses, at
    /// least 1).
    #[arg(long, value_name = "N")]
    pub parts: Option<usize>,
    /// Compute grids past the size guard: more than 100,000,000 poses or an estimated
    /// output of more than 8 GB (about 200 bytes a pose, plus 64 a failure set with
    /// --per-set).
    #[arg(long)]
    pub force: bool,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Compute only part I of N contiguous parts of the grid (I from 1); join the parts
    /// with `parafault map-merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// `parafault map-merge`.
#[derive(Debug, Args)]
pub struct MapMergeArgs {
    /// Output directories of `parafault map --shard I/N`, one per part, any order; or
    /// `--format dataset` directories, each with one or more parts.
    #[arg(required = true, value_name = "DIR")]
    pub parts: Vec<std::path::PathBuf>,
    /// Output directory: the same files a single run writes (a dataset for datasets).
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
}

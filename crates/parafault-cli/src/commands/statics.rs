//! `parafault statics`: the force dual of `recover` at one pose (issue 14): actuator
//! efforts for a required platform wrench, static failures (`free`, `effort:T`, `jam`,
//! `broken`), the wrench held, and within effort or tension bounds the largest scale of
//! the wrench held. A table laid out like `recover`'s, or one JSON object.

use anyhow::Result;
use parafault::joint::EffortLimit;
use parafault::leg::Leg;
use parafault::robot::{RobotError, StaticsReport};
use parafault::statics::{StaticFailure, StaticMode, StaticsOptions, WrenchVerdict};

use crate::cli::StaticsArgs;
use crate::input::{self, bad};
use crate::output::{num_row, row};

/// Wrench component labels.
fn wrench_labels(m: usize) -> &'static [&'static str] {
    if m == 3 {
        &["fx", "fy", "mz"]
    } else {
        &["fx", "fy", "fz", "nx", "ny", "nz"]
    }
}

/// Units of the wrench components.
fn wrench_units(m: usize) -> &'static str {
    if m == 3 {
        "N, N, N m"
    } else {
        "N and N m"
    }
}

/// The `--fail LEG.JOINT=MODE` flags (the joint reference parsed as every other command
/// does, the mode by the library).
pub fn failures(legs: &[Leg], flags: &[String]) -> Result<Vec<StaticFailure>> {
    failures_of("--fail", legs, flags)
}

/// [`failures`] of the flag `flag` (`--fail`, or `map --wrench-fail`), named in messages.
pub fn failures_of(flag: &str, legs: &[Leg], flags: &[String]) -> Result<Vec<StaticFailure>> {
    let mut out: Vec<StaticFailure> = Vec::new();
    for f in flags {
        let (leg, joint, v) = input::joint_ref(flag, legs, f, None, false)?;
        let mode = StaticMode::parse(v).map_err(|e| bad(format!("{flag}: {e}")))?;
        let j = &legs[leg].joints[joint];
        if matches!(mode, StaticMode::Free | StaticMode::Effort(_)) && !j.actuation.is_active() {
            return Err(bad(format!(
                "{flag}: joint '{}' of leg {} is passive: only an actuator can be free or stuck at an effort (use jam or broken)",
                j.name,
                leg + 1
            )));
        }
        if out.iter().any(|g| g.leg == leg && g.joint == joint) {
            return Err(bad(format!(
                "{flag}: joint '{}' of leg {} is given twice",
                j.name,
                leg + 1
            )));
        }
        out.push(StaticFailure { leg, joint, mode });
    }
    Ok(out)
}

/// The `--effort-limit LEG.JOINT=MAX` or `=MIN:MAX` flags.
pub fn effort_limits(legs: &[Leg], flags: &[String]) -> Result<Vec<(usize, usize, EffortLimit)>> {
    let mut out = Vec::new();
    for f in flags {
        let (leg, joint, v) = input::joint_ref("--effort-limit", legs, f, None, false)?;
        let j = &legs[leg].joints[joint];
        if !j.actuation.is_active() {
            return Err(bad(format!(
                "--effort-limit: joint '{}' of leg {} is passive: only actuators have effort limits",
                j.name,
                leg + 1
            )));
        }
        let unit = if j.kind == parafault::joint::JointKind::Prismatic {
            "N"
        } else {
            "N m"
        };
        let what = format!("MAX or MIN:MAX in {unit}, MIN <= MAX");
        let lim = match v.split_once(':') {
            Some((lo, hi)) => EffortLimit {
                min: input::number("--effort-limit", lo.trim(), &what)?,
                max: input::number("--effort-limit", hi.trim(), &what)?,
            },
            None => {
                let m = input::number("--effort-limit", v, &what)?;
                if m < 0.0 {
                    return Err(bad(format!(
                        "--effort-limit: '{f}': MAX must be >= 0 (|tau| <= MAX)"
                    )));
                }
                EffortLimit::symmetric(m)
            }
        };
        if lim.min > lim.max {
            return Err(bad(format!(
                "--effort-limit: '{f}': MIN must not exceed MAX"
            )));
        }
        out.push((leg, joint, lim));
    }
    Ok(out)
}

/// Runs the command.
pub fn run(a: &StaticsArgs) -> Result<()> {
    let robot = input::load_robot(&a.pose.model)?;
    let dim = robot.dimension();
    let coords = input::pose("--pose", &a.pose.pose, dim)?;
    let what = if dim == 3 {
        "FX,FY,MZ in N, N, N m"
    } else {
        "FX,FY,FZ,NX,NY,NZ in N and N m"
    };
    let w = input::numbers("--wrench", &a.wrench, dim, what)?;
    let fixed = input::fixed_joints(robot.legs(), &a.pose.joints)?;
    let config = input::configuration(&robot, &coords, &fixed)?;
    let fails = failures(robot.legs(), &a.fails)?;
    let limits = effort_limits(robot.legs(), &a.effort_limit)?;
    let n_act: usize = robot
        .legs()
        .iter()
        .map(|l| l.joints.iter().filter(|j| j.actuation.is_active()).count())
        .sum();
    let weights = match &a.weights {
        None => None,
        Some(t) => {
            let v = input::numbers(
                "--weights",
                t,
                n_act,
                "one positive weight per actuator, model order",
            )?;
            if let Some(x) = v.iter().find(|x| **x <= 0.0) {
                return Err(bad(format!(
                    "--weights: {x} is not positive; weights must be > 0"
                )));
            }
            Some(v)
        }
    };
    let opts = StaticsOptions {
        weights,
        limits,
        model_limits: true,
    };
    let wbox = match &a.wrench_box {
        Some(t) => Some(input::wrench_box(t, dim)?),
        None => None,
    };
    let r = robot
        .statics_set(&config, &w, wbox.as_deref(), &fails, &opts)
        .map_err(|e| match e {
            RobotError::Statics(parafault::statics::StaticsError::Solver(s)) => {
                anyhow::anyhow!("statics: {s}")
            }
            RobotError::Linalg(e) => anyhow::Error::new(e),
            e => bad(e.to_string()),
        })?;
    if a.json {
        crate::outln!("{}", serde_json::to_value(&r)?);
        return Ok(());
    }
    print_table(robot.name(), &coords, &w, &fails, &r, robot.legs());
    Ok(())
}

fn print_table(
    name: &str,
    coords: &[f64],
    w: &[f64],
    fails: &[StaticFailure],
    r: &StaticsReport,
    legs: &[Leg],
) {
    let m = w.len();
    crate::outln!(
        "{name}: pose {}, wrench W = [{}] ({}; on the platform, at P, base frame)",
        input::pose_text(coords),
        w.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        wrench_units(m)
    );
    crate::outln!("\nactuator efforts (N for P, N m for R; cables: tension in N)");
    crate::outln!(
        "{}",
        row(
            "actuator",
            r.actuators.iter().map(|a| format!("{}.{}", a.leg, a.joint))
        )
    );
    let fail_cells = r.actuators.iter().map(|a| {
        let leg = a.leg - 1;
        let joint = legs[leg].joint_index(&a.joint);
        fails
            .iter()
            .find(|f| f.leg == leg && Some(f.joint) == joint)
            .or_else(|| {
                fails
                    .iter()
                    .find(|f| f.leg == leg && f.mode == StaticMode::Broken)
            })
            .map_or("-".to_string(), |f| f.mode.to_string())
    });
    crate::outln!("{}", row("failed", fail_cells));
    crate::outln!(
        "{}",
        row(
            "limit",
            r.actuators.iter().map(|a| match a.limit {
                None => "-".to_string(),
                Some(l) if l.min == -l.max => format!("+-{}", l.max),
                Some(l) => format!("{}:{}", l.min, l.max),
            })
        )
    );
    crate::outln!(
        "{}",
        num_row("tau_h (no failure)", r.healthy_efforts.iter())
    );
    if let Some(c) = &r.dtau_corr {
        crate::outln!("{}", num_row("dtau_corr (eq. 9 dual)", c.iter()));
    }
    crate::outln!("{}", num_row("efforts", r.efforts.iter()));
    if let Some(h) = &r.wrench_map {
        crate::outln!(
            "\nwrench map H = -J^T (eq. 1), rows {}",
            wrench_labels(m).join(", ")
        );
        for hr in h {
            crate::outln!("{}", num_row("", hr.iter()));
        }
    }
    crate::outln!("\nwrenches at P, base frame ({})", wrench_units(m));
    crate::outln!(
        "{}",
        row("", wrench_labels(m).iter().map(|s| s.to_string()))
    );
    crate::outln!("{}", num_row("W", w.iter()));
    if let Some(l) = &r.lost_wrench {
        crate::outln!("{}", num_row("dW_f (eq. 5 dual)", l.iter()));
    }
    crate::outln!("{}", num_row("W held", r.wrench.iter()));
    crate::outln!("{}", num_row("dW", r.dwrench.iter()));
    crate::outln!(
        "{}",
        row(
            "held",
            r.recoverable.iter().map(|b| if *b {
                "yes".to_string()
            } else {
                "no".to_string()
            })
        )
    );
    crate::outln!(
        "\nconstraint rows: {}, internal-force space: dimension {}",
        r.constraint_rows,
        r.internal_forces.len()
    );
    if r.actuators.iter().any(|a| a.limit.is_some()) {
        let names: Vec<String> = r
            .at_limits
            .iter()
            .filter_map(|&k| r.actuators.get(k - 1))
            .map(|a| format!("{}.{}", a.leg, a.joint))
            .collect();
        crate::outln!(
            "within bounds: {}; largest scale of W held s = {}; at a limit: {}",
            if r.feasible {
                "feasible"
            } else {
                "not feasible"
            },
            r.scale.map_or("none".to_string(), |s| format!("{s:.6}")),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        );
    }
    if r.actuators.iter().any(|a| a.limit.is_some()) && !r.feasible && r.scale.is_none() {
        crate::outln!(
            "no wrench of the form s W (s >= 0) is held within the bounds: efforts and W held above ignore them"
        );
    }
    if let Some(c) = r.capacity_margin {
        crate::outln!(
            "capacity margin (distance of W to the boundary of the available wrench set, > 0 inside): {}",
            crate::output::num(c)
        );
    }
    if let Some(c) = r.wrench_closure {
        crate::outln!(
            "wrench closure of the cables: {}",
            if c { "yes" } else { "no" }
        );
    }
    if let Some(ws) = &r.wrench_set {
        let v = |x: &[f64]| {
            x.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        crate::outln!(
            "\nwrench set W + [-B, B], B = [{}]: {} ({} vertices; W itself {})",
            v(&ws.r#box),
            if ws.feasible {
                "held (every vertex within the bounds)"
            } else {
                "not held"
            },
            ws.vertices,
            if ws.centre_feasible {
                "held"
            } else {
                "not held"
            }
        );
        let wv = &ws.worst_vertex;
        crate::outln!(
            "worst vertex #{} [{}]: {}, scale {}",
            wv.index,
            v(&wv.wrench),
            if wv.feasible { "held" } else { "not held" },
            wv.scale.map_or("none".to_string(), |s| format!("{s:.6}"))
        );
        crate::outln!(
            "largest scale of the box about W held: {}",
            ws.box_scale
                .map_or("none (unbounded, or W not held)".to_string(), |s| format!(
                    "{s:.6}"
                ))
        );
    }
    let why = match r.verdict {
        WrenchVerdict::Full => "W held, dW = 0",
        WrenchVerdict::Partial => "only the closest wrench held, dW != 0",
        WrenchVerdict::Infeasible => "stuck efforts that no equilibrium balances",
    };
    let v = serde_json::to_value(r.verdict)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    crate::outln!("\nverdict: {v} ({why})");
}

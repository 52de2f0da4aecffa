//! The `edmik` command line: `table`, `solve`, `batch`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use edmik::eval::{self, Row};
use edmik::ik::{Continuation, Settings, Solution};
use edmik::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use edmik::{Chain, Goal, Solver};
use serde_json::json;

#[derive(Parser)]
#[command(
    name = "edmik",
    version,
    about = "Collision-free inverse kinematics as low-rank EDM completion"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper's Table 1 (planar, spherical, UR10; without and with limits).
    Table(TableArgs),
    /// Solve one goal given on the command line, or every goal of a scene file.
    Solve(SolveArgs),
    /// Run the random goals of scene files and print success and timing per scene.
    Batch(BatchArgs),
}

#[derive(clap::Args)]
struct TableArgs {
    /// Trials per row.
    #[arg(long, default_value_t = 1000)]
    trials: usize,
    /// Seed of the random limits and goals.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Only the rows whose robot is named here (comma-separated).
    #[arg(long, value_delimiter = ',')]
    rows: Vec<String>,
    /// UR10 URDF for the paper rows.
    #[arg(long, default_value = "scenes/robots/ur10.urdf")]
    ur10: PathBuf,
    /// Folder of real URDFs for the extra rows (Panda, KUKA iiwa 14) and the
    /// free-space suite.
    #[arg(long, default_value = "../shared/robots")]
    robots: PathBuf,
    /// `paper`: the paper's protocol (one attempt from the zero
    /// configuration; `--attempts` allows more, outside the protocol).
    /// `free-space`: twelve real arms from `--robots` with the default
    /// pipeline (polish, up to 50 attempts).
    #[arg(long, default_value = "paper")]
    suite: Suite,
    /// Where each trial's first attempt starts: `zero` (the zero
    /// configuration clamped into the limits; the paper suite's default) or
    /// `default` (the solver's own start for the goal; the free-space suite's
    /// default).
    #[arg(long)]
    start: Option<StartArg>,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Suite {
    Paper,
    FreeSpace,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum StartArg {
    Zero,
    Default,
}

#[derive(clap::Args)]
struct PipelineArgs {
    /// Treat anchors as free variables on the quotient manifold (the paper's
    /// variant) instead of fixed.
    #[arg(long)]
    free_anchors: bool,
    /// Trust-region iteration budget per attempt.
    #[arg(long, default_value_t = 500)]
    max_iterations: usize,
    /// Skip the QP polish of the recovered angles.
    #[arg(long)]
    no_polish: bool,
    /// Leave obstacles out of the distance model (only check them afterwards).
    #[arg(long)]
    no_obstacle_model: bool,
    /// Most attempts per goal (overrides a scene's `restarts`).
    #[arg(long)]
    attempts: Option<usize>,
    /// Weight of the joint-limit terms in the distance model (default 0.4).
    #[arg(long, value_parser = positive)]
    limit_weight: Option<f64>,
    /// Wall-clock budget per goal in milliseconds (overrides a scene's
    /// `time_budget_ms`; 0: no budget, attempts only).
    #[arg(long, value_parser = budget_ms)]
    time_budget_ms: Option<std::time::Duration>,
    /// Which chains follow a path of goals from the start's tip pose to the
    /// goal first, where the tip must turn about the first joint's axis.
    #[arg(long, value_enum, default_value_t = ContinuationArg::RedundantArms)]
    continuation: ContinuationArg,
    /// Turn about the first joint's axis, in radians, beyond which an
    /// attempt follows the goal path (default π/4; 0: wherever the tip turns).
    #[arg(long, value_parser = non_negative)]
    continuation_gate: Option<f64>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ContinuationArg {
    /// Never.
    Off,
    /// Revolute arms with more joints than the goal constrains.
    RedundantArms,
    /// Every chain with more joints than the goal constrains.
    Redundant,
}

impl PipelineArgs {
    fn settings(&self) -> Settings {
        let mut s = Settings::default();
        if self.free_anchors {
            s.anchors = edmik::riemannian::Anchors::Free;
        }
        s.trust_region.max_iterations = self.max_iterations;
        s.polish = !self.no_polish;
        s.obstacle_model = !self.no_obstacle_model;
        if let Some(n) = self.attempts {
            s.max_attempts = n;
        }
        if let Some(w) = self.limit_weight {
            s.graph.limit_weight = w;
        }
        if let Some(budget) = self.overrides().time_budget {
            s.time_budget = budget;
        }
        s.continuation = match self.continuation {
            ContinuationArg::Off => Continuation::Off,
            ContinuationArg::RedundantArms => Continuation::RedundantArms,
            ContinuationArg::Redundant => Continuation::Redundant,
        };
        if let Some(gate) = self.continuation_gate {
            s.continuation_gate = gate;
        }
        s
    }

    /// What these switches set in place of a scene's options.
    fn overrides(&self) -> eval::Overrides {
        eval::Overrides {
            max_attempts: self.attempts,
            time_budget: self.time_budget_ms.map(|b| (!b.is_zero()).then_some(b)),
        }
    }
}

#[derive(clap::Args)]
struct SolveArgs {
    /// Scene file (TOML or JSON); alternatively give --urdf/--builtin and a goal.
    scene: Option<PathBuf>,
    /// URDF file of the robot.
    #[arg(long, conflicts_with = "builtin")]
    urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long, requires = "urdf")]
    base: Option<String>,
    /// Tip link of the chain.
    #[arg(long, requires = "urdf")]
    tip: Option<String>,
    /// Built-in robot: planar-N or spherical-N.
    #[arg(long)]
    builtin: Option<String>,
    /// Goal position x,y,z (metres, base frame).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    position: Option<Vec<f64>>,
    /// Goal orientation as a quaternion x,y,z,w.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        conflicts_with = "rpy"
    )]
    quaternion: Option<Vec<f64>>,
    /// Goal orientation as roll,pitch,yaw (fixed axes, radians).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    rpy: Option<Vec<f64>>,
    /// Solve a scene's goals in sequence, each warm-started from the answer
    /// before (polish first, the full pipeline only if that fails).
    #[arg(long)]
    warm_start: bool,
    /// Folder of the URDFs named by a reference file.
    #[arg(long)]
    robots: Option<PathBuf>,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct BatchArgs {
    /// Scene files (TOML/JSON), or reference files (`spheres-v1` JSON).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Folder of the URDFs named by reference files.
    #[arg(long)]
    robots: Option<PathBuf>,
    /// Only the scenes named here (comma-separated, as the `scene` column
    /// prints them: a reference file's `panda/icosahedron`); a name that no
    /// file holds is an error.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Worker threads (answers do not depend on it; timings do).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Skip the per-step comparison (EDM only, EDM + polish, default).
    #[arg(long)]
    no_ablation: bool,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Table(a) => table(a),
        Command::Solve(a) => solve(a),
        Command::Batch(a) => batch(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("edmik: {e}");
            ExitCode::from(2)
        }
    }
}

/// Milliseconds ≥ 0 that fit a [`Duration`](std::time::Duration), for
/// `--time-budget-ms`.
fn budget_ms(text: &str) -> Result<std::time::Duration, String> {
    text.parse::<f64>()
        .ok()
        .and_then(|ms| std::time::Duration::try_from_secs_f64(ms / 1e3).ok())
        .ok_or_else(|| format!("expected milliseconds between 0 and 1e21, got {text:?}"))
}

/// A finite number > 0, for `--limit-weight`.
fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a number > 0, got {text:?}")),
    }
}

fn non_negative(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("expected a number ≥ 0, got {text:?}")),
    }
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn table(a: TableArgs) -> edmik::Result<ExitCode> {
    let mut settings = a.pipeline.settings();
    let (mut specs, notes) = match a.suite {
        Suite::Paper => {
            // The protocol: one attempt, unless asked otherwise.
            if a.pipeline.attempts.is_none() {
                settings.max_attempts = 1;
            }
            eval::table_rows(&a.ur10, Some(a.robots.as_path()))?
        }
        Suite::FreeSpace => {
            if a.pipeline.attempts.is_none() {
                settings.max_attempts = 50;
            }
            // A success here is precise: pose error at most polish's tolerance.
            settings.position_tolerance = settings.polish_settings.tolerance;
            settings.orientation_tolerance = settings.polish_settings.tolerance;
            eval::free_space_rows(&a.robots)?
        }
    };
    let start = match (a.start, a.suite) {
        (Some(StartArg::Zero), _) | (None, Suite::Paper) => eval::Start::Zero,
        (Some(StartArg::Default), _) | (None, Suite::FreeSpace) => eval::Start::Default,
    };
    if !a.rows.is_empty() {
        specs.retain(|s| a.rows.iter().any(|r| r == &s.robot));
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    let mut rows: Vec<Row> = Vec::new();
    if !a.json {
        println!(
            "{:<16} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8} {:>9} {:>8} {:>10}",
            "robot",
            "trials",
            "success%",
            "1st try%",
            "mean ms",
            "median",
            "p95",
            "paper%",
            "paper ms",
            "attempts",
            "max err m"
        );
    }
    for spec in &specs {
        let row = eval::run_row(
            spec,
            a.trials,
            eval::row_seed(a.seed, spec),
            &settings,
            start,
        );
        if !a.json {
            let name = format!(
                "{}{}{}",
                row.robot,
                if spec.random_limits { "*" } else { "" },
                if row.extra { " (extra)" } else { "" }
            );
            println!(
                "{:<16} {:>7} {:>9} {:>9} {:>9.3} {:>9.3} {:>9.3} {:>8} {:>9} {:>8.2} {:>10.1e}",
                name,
                row.trials,
                pct(row.success_rate),
                pct(row.first_attempt_rate),
                row.mean_ms,
                row.median_ms,
                row.p95_ms,
                row.paper_success_rate.map_or("-".into(), pct),
                row.paper_mean_ms.map_or("-".into(), |m| format!("{m:.1}")),
                row.mean_attempts,
                row.max_position_error,
            );
        }
        rows.push(row);
    }
    if a.json {
        println!("{}", json!({ "rows": rows, "notes": notes }));
    } else {
        println!(
            "* random symmetric joint limits (≥ 0.2 rad about 0); (extra) = the robot's own URDF limits"
        );
        println!(
            "first attempts start from {}",
            match start {
                eval::Start::Zero => "the zero configuration (clamped into the limits)",
                eval::Start::Default => "the solver's default start for the goal",
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn goal_from_args(chain: &Chain, a: &SolveArgs) -> edmik::Result<Goal> {
    let Some(p) = &a.position else {
        return Err(edmik::Error::Invalid(
            "a goal needs --position x,y,z".into(),
        ));
    };
    let count = |name: &str, v: &Option<Vec<f64>>, n: usize| match v {
        Some(v) if v.len() != n || v.iter().any(|x| !x.is_finite()) => Err(edmik::Error::Invalid(
            format!("--{name} takes {n} finite comma-separated numbers, got {v:?}"),
        )),
        _ => Ok(()),
    };
    count("position", &a.position, 3)?;
    count("quaternion", &a.quaternion, 4)?;
    count("rpy", &a.rpy, 3)?;
    let position = Point3::new(p[0], p[1], p[2]);
    let rotation = match (&a.quaternion, &a.rpy) {
        (Some(q), _) => {
            let quat = edmik::nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]);
            if quat.norm().is_nan() || quat.norm() <= 1e-12 {
                return Err(edmik::Error::Invalid(
                    "--quaternion must not be zero".into(),
                ));
            }
            Some(UnitQuaternion::from_quaternion(quat))
        }
        (None, Some(r)) => Some(UnitQuaternion::from_euler_angles(r[0], r[1], r[2])),
        (None, None) => None,
    };
    Ok(match rotation {
        Some(r) if chain.kind == edmik::ChainKind::Spherical => Goal::Aim {
            position,
            direction: edmik::nalgebra::Unit::new_normalize(r * edmik::nalgebra::Vector3::z()),
        },
        Some(r) => Goal::Pose(Isometry3::from_parts(
            Translation3::from(position.coords),
            r,
        )),
        None => Goal::Position(position),
    })
}

fn solution_json(solver: &Solver, sol: &Solution) -> serde_json::Value {
    let chain = solver.chain();
    json!({
        "status": sol.status.as_str(),
        "unreachable_by": match sol.status { edmik::Status::Unreachable { excess } => Some(excess), _ => None },
        "joints": chain.joints.iter().zip(&sol.q).map(|(j, q)| json!({"name": j.name, "angle": q})).collect::<Vec<_>>(),
        "q": sol.q,
        "position_error": finite(sol.position_error),
        "orientation_error": finite(sol.orientation_error),
        "within_limits": !sol.failures.limits,
        "failed": sol.failures.names(),
        "min_clearance": sol.clearance.map(|c| c.distance),
        "clearance_pair": sol.clearance.map(|c| solver.describe(&c)),
        "recovery_residual": sol.recovery_residual,
        "attempts": sol.attempts,
        "iterations": sol.iterations,
        "polish_steps": sol.polish.map(|p| p.steps),
        "warm": sol.warm,
        "time_ms": sol.time.as_secs_f64() * 1e3,
        "seed": sol.seed,
    })
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn print_solution(solver: &Solver, label: &str, sol: &Solution) {
    let chain = solver.chain();
    println!("{label}: {}", sol.status.as_str());
    if let edmik::Status::Unreachable { excess } = sol.status {
        println!("  the goal lies {excess:.4} m beyond the chain's reach");
        return;
    }
    for (j, q) in chain.joints.iter().zip(&sol.q) {
        println!("  {:<24} {:>+10.6} rad", j.name, q);
    }
    println!(
        "  position error {:.3e} m, orientation error {:.3e} rad",
        sol.position_error, sol.orientation_error
    );
    if let Some(c) = sol.clearance {
        println!(
            "  min clearance {:+.4} m ({})",
            c.distance,
            solver.describe(&c)
        );
    }
    println!(
        "  {} attempt(s){}, {} iterations, {:.3} ms",
        sol.attempts,
        if sol.warm {
            " (warm start: polish only)"
        } else {
            ""
        },
        sol.iterations,
        sol.time.as_secs_f64() * 1e3
    );
    let f = sol.failures.names();
    if !f.is_empty() {
        println!("  failed: {}", f.join(", "));
    }
}

fn solve(a: SolveArgs) -> edmik::Result<ExitCode> {
    if let Some(path) = &a.scene {
        return solve_scenes(path, &a);
    }
    let chain = match (&a.urdf, &a.builtin) {
        (Some(u), _) => {
            let (Some(b), Some(t)) = (&a.base, &a.tip) else {
                return Err(edmik::Error::Invalid(
                    "--urdf needs --base and --tip".into(),
                ));
            };
            Chain::from_urdf_file(u, b, t)?
        }
        (None, Some(b)) => Chain::builtin_by_name(b)?,
        (None, None) => {
            return Err(edmik::Error::Invalid(
                "give a scene file, or --urdf FILE --base LINK --tip LINK, or --builtin NAME"
                    .into(),
            ));
        }
    };
    let goal = goal_from_args(&chain, &a)?;
    let mut settings = a.pipeline.settings();
    if a.pipeline.attempts.is_none() {
        settings.max_attempts = 50;
    }
    let mut solver = Solver::new(chain, settings);
    let sol = solver.solve(&goal);
    if a.json {
        println!("{}", json!({ "goals": [solution_json(&solver, &sol)] }));
    } else {
        print_solution(&solver, "goal 0", &sol);
    }
    Ok(exit_for(&[sol]))
}

fn exit_for(sols: &[Solution]) -> ExitCode {
    if sols.iter().all(|s| s.status == edmik::Status::Solved) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn solve_scenes(path: &Path, a: &SolveArgs) -> edmik::Result<ExitCode> {
    if a.urdf.is_some() || a.builtin.is_some() || a.position.is_some() {
        return Err(edmik::Error::Invalid(
            "a scene file brings its own robot and goals: drop --urdf/--builtin/--position".into(),
        ));
    }
    let scenes = edmik::scene::load_any(path, a.robots.as_deref())?;
    let mut out = Vec::new();
    let mut all = Vec::new();
    for scene in &scenes {
        let settings = eval::scene_settings(scene, &a.pipeline.settings(), &a.pipeline.overrides());
        let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, settings);
        let goals = if scene.goals.is_empty() {
            let count = scene.random_goals.map_or(0, |r| r.count);
            let seed = scene.random_goals.map_or(0, |r| r.seed);
            eval::random_goals(&mut solver, count, seed, 2_000_000)
        } else {
            scene.goals.clone()
        };
        if !a.json {
            println!(
                "scene {} ({}): {} goal(s)",
                scene.name,
                scene.chain.name,
                goals.len()
            );
            for w in solver.warnings() {
                println!("  warning: {w}");
            }
            if goals.is_empty() {
                println!(
                    "  no goals: no collision-free configuration found to draw random goals from"
                );
            }
        }
        let mut sols = Vec::new();
        let mut previous: Option<Vec<f64>> = None;
        let base_seed = solver.settings.seed;
        for (i, goal) in goals.iter().enumerate() {
            solver.settings.seed = eval::goal_seed(base_seed, i);
            let sol = match (&previous, a.warm_start) {
                (Some(p), true) => solver.track(goal, p),
                _ => solver.solve(goal),
            };
            if sol.status == edmik::Status::Solved {
                previous = Some(sol.q.clone());
            }
            if !a.json {
                print_solution(&solver, &format!("  goal {i}"), &sol);
            }
            sols.push(sol);
        }
        out.push(json!({
            "scene": scene.name,
            "robot": scene.chain.name,
            "warnings": solver.warnings(),
            "goals": sols.iter().map(|s| solution_json(&solver, s)).collect::<Vec<_>>(),
        }));
        all.extend(sols);
    }
    if a.json {
        println!("{}", json!({ "scenes": out }));
    }
    Ok(exit_for(&all))
}

fn batch(a: BatchArgs) -> edmik::Result<ExitCode> {
    let settings = a.pipeline.settings();
    let mut runs = Vec::new();
    let mut errors = Vec::new();
    if !a.json {
        println!(
            "{:<28} {:<14} {:>5} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
            "scene",
            "robot",
            "goals",
            "success%",
            "free%",
            "mean ms",
            "median",
            "p95",
            "EDM%",
            "+polish%"
        );
    }
    let mut named = vec![false; a.only.len()];
    for path in &a.scenes {
        let scenes = match edmik::scene::load_any(path, a.robots.as_deref()) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("edmik: {e}");
                errors.push(json!({ "scene": path.display().to_string(), "error": e.to_string() }));
                continue;
            }
        };
        for scene in &scenes {
            if !a.only.is_empty() {
                let Some(k) = a.only.iter().position(|n| *n == scene.name) else {
                    continue;
                };
                named[k] = true;
            }
            match eval::run_scene(
                scene,
                &settings,
                &a.pipeline.overrides(),
                a.threads,
                !a.no_ablation,
            ) {
                Ok(run) => {
                    if !a.json {
                        let ab = |f: fn(&eval::Ablation) -> f64| {
                            run.ablation.as_ref().map_or("-".to_string(), |x| pct(f(x)))
                        };
                        println!(
                            "{:<28} {:<14} {:>5} {:>8} {:>8} {:>8.3} {:>8.3} {:>8.3} {:>8} {:>8}",
                            run.scene,
                            run.robot,
                            run.goals,
                            pct(run.success_rate),
                            pct(run.collision_free_rate),
                            run.mean_ms,
                            run.median_ms,
                            run.p95_ms,
                            ab(|x| x.edm_only.success_rate),
                            ab(|x| x.edm_polish.success_rate),
                        );
                        for w in &run.warnings {
                            println!("    warning: {w}");
                        }
                    }
                    runs.push(run);
                }
                Err(e) => {
                    let msg = format!("{}: {e}", scene.name);
                    if a.json {
                        eprintln!("edmik: {msg}");
                    } else {
                        println!("{:<28} {:<14} error: {e}", scene.name, scene.chain.name);
                    }
                    errors.push(json!({ "scene": scene.name, "error": e }));
                }
            }
        }
    }
    for (name, _) in a.only.iter().zip(&named).filter(|(_, found)| !**found) {
        let e = format!("--only: no scene named {name:?} in the files given");
        eprintln!("edmik: {e}");
        errors.push(json!({ "scene": name, "error": e }));
    }
    if a.json {
        println!("{}", json!({ "scenes": runs, "errors": errors }));
    }
    Ok(if errors.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

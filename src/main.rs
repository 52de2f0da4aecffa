//! The `edmik` command line: `table`, `solve`, `batch`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use edmik::eval::{self, Row};
use edmik::ik::{Settings, Solution};
use edmik::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use edmik::{Chain, Goal};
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
    /// Folder of real URDFs for the extra rows (Panda, KUKA iiwa 14).
    #[arg(long, default_value = "../shared/robots")]
    robots: PathBuf,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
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
}

impl PipelineArgs {
    fn settings(&self) -> Settings {
        let mut s = Settings::default();
        if self.free_anchors {
            s.anchors = edmik::riemannian::Anchors::Free;
        }
        s.trust_region.max_iterations = self.max_iterations;
        s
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
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 3,
        allow_negative_numbers = true
    )]
    position: Option<Vec<f64>>,
    /// Goal orientation as a quaternion x,y,z,w.
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 4,
        allow_negative_numbers = true,
        conflicts_with = "rpy"
    )]
    quaternion: Option<Vec<f64>>,
    /// Goal orientation as roll,pitch,yaw (fixed axes, radians).
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 3,
        allow_negative_numbers = true
    )]
    rpy: Option<Vec<f64>>,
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

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn table(a: TableArgs) -> edmik::Result<ExitCode> {
    let robots = Some(a.robots.as_path()).filter(|p| p.is_dir());
    let (mut specs, notes) = eval::table_rows(&a.ur10, robots.or(Some(a.robots.as_path())))?;
    if !a.rows.is_empty() {
        specs.retain(|s| a.rows.iter().any(|r| r == &s.robot));
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    let settings = a.pipeline.settings();
    let mut rows: Vec<Row> = Vec::new();
    if !a.json {
        println!(
            "{:<16} {:>7} {:>9} {:>9} {:>9} {:>9} {:>8} {:>9}",
            "robot", "trials", "success%", "mean ms", "median", "p95", "paper%", "paper ms"
        );
    }
    for (i, spec) in specs.iter().enumerate() {
        let row = eval::run_row(spec, a.trials, a.seed.wrapping_add(i as u64), &settings);
        if !a.json {
            let name = format!(
                "{}{}{}",
                row.robot,
                if spec.random_limits { "*" } else { "" },
                if row.extra { " (extra)" } else { "" }
            );
            println!(
                "{:<16} {:>7} {:>9} {:>9.3} {:>9.3} {:>9.3} {:>8} {:>9}",
                name,
                row.trials,
                pct(row.success_rate),
                row.mean_ms,
                row.median_ms,
                row.p95_ms,
                row.paper_success_rate.map_or("-".into(), pct),
                row.paper_mean_ms.map_or("-".into(), |m| format!("{m:.1}")),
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
    }
    Ok(ExitCode::SUCCESS)
}

fn goal_from_args(chain: &Chain, a: &SolveArgs) -> edmik::Result<Goal> {
    let Some(p) = &a.position else {
        return Err(edmik::Error::Invalid(
            "a goal needs --position x,y,z".into(),
        ));
    };
    let position = Point3::new(p[0], p[1], p[2]);
    let rotation = match (&a.quaternion, &a.rpy) {
        (Some(q), _) => {
            let quat = edmik::nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]);
            if !(quat.norm() > 1e-12) {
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

fn solution_json(chain: &Chain, sol: &Solution) -> serde_json::Value {
    json!({
        "status": sol.status.as_str(),
        "unreachable_by": match sol.status { edmik::Status::Unreachable { excess } => Some(excess), _ => None },
        "joints": chain.joints.iter().zip(&sol.q).map(|(j, q)| json!({"name": j.name, "angle": q})).collect::<Vec<_>>(),
        "q": sol.q,
        "position_error": finite(sol.position_error),
        "orientation_error": finite(sol.orientation_error),
        "within_limits": !sol.failures.limits,
        "failed": failed(sol),
        "recovery_residual": sol.recovery_residual,
        "attempts": sol.attempts,
        "iterations": sol.iterations,
        "time_ms": sol.time.as_secs_f64() * 1e3,
        "seed": sol.seed,
    })
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn failed(sol: &Solution) -> Vec<&'static str> {
    let f = sol.failures;
    let mut out = Vec::new();
    if f.position {
        out.push("position");
    }
    if f.orientation {
        out.push("orientation");
    }
    if f.limits {
        out.push("limits");
    }
    out
}

fn print_solution(chain: &Chain, label: &str, sol: &Solution) {
    println!("{label}: {}", sol.status.as_str());
    if let edmik::Status::Unreachable { excess } = sol.status {
        println!("  the goal lies {excess:.4} m beyond the chain's reach");
        return;
    }
    for (j, q) in chain.joints.iter().zip(&sol.q) {
        println!("  {:<24} {:>+10.6} rad", j.name, q);
    }
    println!(
        "  position error {:.3e} m, orientation error {:.3e} rad, {} attempt(s), {} iterations, {:.3} ms",
        sol.position_error,
        sol.orientation_error,
        sol.attempts,
        sol.iterations,
        sol.time.as_secs_f64() * 1e3
    );
    let f = failed(sol);
    if !f.is_empty() {
        println!("  failed: {}", f.join(", "));
    }
}

fn solve(a: SolveArgs) -> edmik::Result<ExitCode> {
    if a.scene.is_some() {
        return Err(edmik::Error::Invalid(
            "scene files are not supported yet".into(),
        ));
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
    let mut solver = edmik::Solver::new(chain.clone(), a.pipeline.settings());
    let sol = solver.solve(&goal);
    if a.json {
        println!("{}", json!({ "goals": [solution_json(&chain, &sol)] }));
    } else {
        print_solution(&chain, "goal 0", &sol);
    }
    Ok(if sol.status == edmik::Status::Solved {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn batch(a: BatchArgs) -> edmik::Result<ExitCode> {
    let _ = (&a.scenes, &a.robots, &a.json, Path::new("."));
    Err(edmik::Error::Invalid("batch is not supported yet".into()))
}

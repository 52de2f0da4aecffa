//! The command line's arguments, and how they become a config, options and
//! goals.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use edmik::eval;
use edmik::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use edmik::solver::Anchors;
use edmik::{Chain, Config, Continuation, Goal, Options, OrientationTolerance, PositionTolerance};

#[derive(Parser)]
#[command(
    name = "edmik",
    version,
    about = "Collision-free inverse kinematics as low-rank EDM completion"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Reproduce the paper's Table 1 (planar, spherical, UR10; without and with limits).
    Table(TableArgs),
    /// Solve one goal given on the command line, or every goal of a scene file.
    Solve(SolveArgs),
    /// Run the random goals of scene files and print success and timing per scene.
    Batch(BatchArgs),
    /// Follow a scene's Cartesian paths (`[[paths]]`): whether each is
    /// complete, how far it got and why it stopped, its clearance and joint
    /// steps.
    Path(PathArgs),
    /// Scene files: `edmik scenes generate` writes random sphere scenes.
    #[command(subcommand)]
    Scenes(ScenesCommand),
    /// Combine shards' records (`edmik batch --jsonl FILE --shard K/N`) into
    /// the summary one unsharded batch prints.
    Merge(MergeArgs),
    /// Draw a scene's answer to a goal as an SVG: four views of the robot and its obstacles.
    Render(crate::pictures::RenderArgs),
    /// Write an HTML page of a batch's results (`edmik batch --json`), with plots.
    Report(crate::pictures::ReportArgs),
}

#[derive(clap::Args)]
pub(crate) struct TableArgs {
    /// Trials per row.
    #[arg(long, default_value_t = 1000, value_parser = at_least_one)]
    pub(crate) trials: usize,
    /// Seed of the random limits and goals.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Only the rows whose robot is named here (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub(crate) rows: Vec<String>,
    /// UR10 URDF for the paper rows.
    #[arg(long, default_value = "scenes/robots/ur10.urdf")]
    pub(crate) ur10: PathBuf,
    /// Folder of real URDFs for the extra rows (Panda, KUKA iiwa 14) and the
    /// free-space suite.
    #[arg(long, default_value = "../shared/robots")]
    pub(crate) robots: PathBuf,
    /// `paper`: the paper's protocol (one attempt from the zero
    /// configuration; `--attempts` allows more, outside the protocol).
    /// `free-space`: twelve real arms from `--robots` with the default
    /// pipeline (polish, up to 50 attempts).
    #[arg(long, default_value = "paper")]
    pub(crate) suite: Suite,
    /// Where each trial's first attempt starts: `zero` (the zero
    /// configuration clamped into the limits; the paper suite's default) or
    /// `default` (the solver's own start for the goal; the free-space suite's
    /// default).
    #[arg(long)]
    pub(crate) start: Option<StartArg>,
    #[command(flatten)]
    pub(crate) pipeline: PipelineArgs,
    /// No progress bar (it is drawn on standard error only when that is a
    /// terminal).
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Suite {
    Paper,
    FreeSpace,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum StartArg {
    Zero,
    Default,
}

#[derive(clap::Args)]
pub(crate) struct PipelineArgs {
    /// Treat anchors as free variables on the quotient manifold (the paper's
    /// variant) instead of fixed.
    #[arg(long)]
    pub(crate) free_anchors: bool,
    /// Trust-region iteration budget per attempt.
    #[arg(long, default_value_t = 500)]
    pub(crate) max_iterations: usize,
    /// Skip the QP polish of the recovered angles.
    #[arg(long)]
    pub(crate) no_polish: bool,
    /// Leave obstacles out of the distance model (only check them afterwards).
    #[arg(long)]
    pub(crate) no_obstacle_model: bool,
    /// Most attempts per goal, at least 1 (overrides a scene's `attempts`).
    #[arg(long, value_parser = at_least_one)]
    pub(crate) attempts: Option<usize>,
    /// Weight of the joint-limit terms in the distance model (default 0.4).
    #[arg(long, value_parser = positive)]
    pub(crate) limit_weight: Option<f64>,
    /// Wall-clock budget per goal in milliseconds (overrides a scene's
    /// `time_budget_ms`; 0: no budget, attempts only).
    #[arg(long, value_parser = budget_ms)]
    pub(crate) time_budget_ms: Option<std::time::Duration>,
    /// Which chains follow a path of goals from the start's tip pose to the
    /// goal first, where the tip must turn about the first joint's axis.
    #[arg(long, value_enum, default_value_t = ContinuationArg::RedundantArms)]
    pub(crate) continuation: ContinuationArg,
    /// Turn about the first joint's axis, in radians, beyond which an
    /// attempt follows the goal path (default π/4; 0: wherever the tip turns).
    #[arg(long, value_parser = non_negative)]
    pub(crate) continuation_gate: Option<f64>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum ContinuationArg {
    /// Never.
    Off,
    /// Revolute arms with more joints than the goal constrains.
    RedundantArms,
    /// Every chain with more joints than the goal constrains.
    Redundant,
}

impl PipelineArgs {
    /// The config and options these switches ask for.
    pub fn pipeline(&self) -> (Config, Options) {
        let mut config = Config::default();
        if self.free_anchors {
            config.anchors = Anchors::Free;
        }
        config.tuning.trust_region.max_iterations = self.max_iterations;
        config.polish = !self.no_polish;
        config.obstacle_model = !self.no_obstacle_model;
        if let Some(w) = self.limit_weight {
            config.tuning.graph.limit_weight = w;
        }
        config.continuation = match self.continuation {
            ContinuationArg::Off => Continuation::Off,
            ContinuationArg::RedundantArms => Continuation::RedundantArms,
            ContinuationArg::Redundant => Continuation::Redundant,
        };
        if let Some(gate) = self.continuation_gate {
            config.tuning.continuation_gate = gate;
        }
        let mut options = Options::default();
        if let Some(n) = self.attempts {
            options.max_attempts = n;
        }
        if let Some(budget) = self.overrides().time_budget {
            options.time_budget = budget;
        }
        (config, options)
    }

    /// What these switches set in place of a scene's options.
    pub fn overrides(&self) -> eval::Overrides {
        eval::Overrides {
            max_attempts: self.attempts,
            time_budget: self.time_budget_ms.map(|b| (!b.is_zero()).then_some(b)),
            ..eval::Overrides::default()
        }
    }
}

#[derive(clap::Args)]
pub(crate) struct SolveArgs {
    /// Scene file (TOML or JSON); alternatively give --urdf/--builtin and a goal.
    pub(crate) scene: Option<PathBuf>,
    /// URDF file of the robot.
    #[arg(long, conflicts_with = "builtin")]
    pub(crate) urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long, requires = "urdf")]
    pub(crate) base: Option<String>,
    /// Tip link of the chain.
    #[arg(long, requires = "urdf")]
    pub(crate) tip: Option<String>,
    /// Built-in robot: planar-N or spherical-N.
    #[arg(long)]
    pub(crate) builtin: Option<String>,
    /// Goal position x,y,z (metres, base frame).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub(crate) position: Option<Vec<f64>>,
    /// Goal orientation as a quaternion x,y,z,w.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        conflicts_with = "rpy"
    )]
    pub(crate) quaternion: Option<Vec<f64>>,
    /// Goal orientation as roll,pitch,yaw (fixed axes, radians).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub(crate) rpy: Option<Vec<f64>>,
    /// Solve a scene's goals in sequence, each warm-started from the answer
    /// before (polish first, the full pipeline only if that fails).
    #[arg(long)]
    pub(crate) warm_start: bool,
    /// Folder of the URDFs named by a reference file.
    #[arg(long)]
    pub(crate) robots: Option<PathBuf>,
    /// Up to K valid answers a goal, pairwise at least --min-separation
    /// apart in joint space (distinct branches and turns).
    #[arg(long, value_name = "K", value_parser = at_least_one)]
    pub(crate) solutions: Option<usize>,
    /// Least joint-space distance between the answers of --solutions,
    /// radians.
    #[arg(long, value_parser = non_negative)]
    pub(crate) min_separation: Option<f64>,
    /// The configuration `nearest` measures joint travel from, and the
    /// consistency limits are centred on (one angle per joint, comma-separated;
    /// default: the start).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub(crate) reference: Option<Vec<f64>>,
    /// Consistency limits: every joint within ±DELTA radians of the
    /// reference (one value, or one per joint).
    #[arg(long, value_delimiter = ',', value_name = "DELTA")]
    pub(crate) consistency: Option<Vec<f64>>,
    #[command(flatten)]
    pub(crate) query: QueryArgs,
    #[command(flatten)]
    pub(crate) pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What every goal asks: tolerance, preference, clearance slack (over a
/// scene's options and goals).
#[derive(clap::Args)]
pub(crate) struct QueryArgs {
    /// Position tolerance: a ball of this radius, metres (default 1e-6).
    #[arg(long, value_parser = positive, conflicts_with = "position_box")]
    pub(crate) position_tolerance: Option<f64>,
    /// Position tolerance: a box of these half-widths x,y,z along the goal
    /// frame's axes, metres.
    #[arg(long, value_delimiter = ',', num_args = 3)]
    pub(crate) position_box: Option<Vec<f64>>,
    /// Orientation tolerance: the largest rotation from the goal, radians
    /// (default 1e-6).
    #[arg(long, value_parser = positive, conflicts_with = "free_axis")]
    pub(crate) orientation_tolerance: Option<f64>,
    /// Rotation about the tool's z axis free; the axis within this many
    /// radians of the goal's.
    #[arg(long, value_parser = positive, value_name = "WITHIN")]
    pub(crate) free_axis: Option<f64>,
    /// Which valid answer to return: `fast` (the first), `nearest` (least
    /// joint travel from the reference), `clearance` (most clearance among
    /// those found within the budget).
    #[arg(long, value_parser = prefer)]
    pub(crate) prefer: Option<edmik::Prefer>,
    /// Clearance beyond the margin that polish aims for, metres (default
    /// 1e-4).
    #[arg(long, value_parser = non_negative)]
    pub(crate) clearance_slack: Option<f64>,
}

impl QueryArgs {
    /// `overrides` with what these switches set. An error for a box with a
    /// non-positive half-width.
    pub(crate) fn fill(&self, mut o: eval::Overrides) -> edmik::Result<eval::Overrides> {
        if let Some(r) = self.position_tolerance {
            o.position_tolerance = Some(PositionTolerance::Ball(r));
        }
        if let Some(b) = &self.position_box {
            if b.len() != 3 || b.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(edmik::Error::Invalid(format!(
                    "--position-box takes 3 comma-separated numbers > 0, got {b:?}"
                )));
            }
            o.position_tolerance = Some(PositionTolerance::Box([b[0], b[1], b[2]]));
        }
        if let Some(a) = self.orientation_tolerance {
            o.orientation_tolerance = Some(OrientationTolerance::Angle(a));
        }
        if let Some(w) = self.free_axis {
            o.orientation_tolerance = Some(OrientationTolerance::FreeAxis { within: w });
        }
        o.prefer = self.prefer.or(o.prefer);
        o.clearance_slack = self.clearance_slack.or(o.clearance_slack);
        Ok(o)
    }
}

/// `fast`, `nearest` or `clearance`, for `--prefer`.
pub(crate) fn prefer(text: &str) -> Result<edmik::Prefer, String> {
    edmik::Prefer::from_name(text).map_err(|e| e.to_string())
}

#[derive(clap::Args)]
pub(crate) struct BatchArgs {
    /// Scene files (TOML/JSON), or reference files (`spheres-v1` JSON).
    #[arg(required = true)]
    pub(crate) scenes: Vec<PathBuf>,
    /// Folder of the URDFs named by reference files.
    #[arg(long)]
    pub(crate) robots: Option<PathBuf>,
    /// Only the scenes named here (comma-separated, as the `scene` column
    /// prints them: a reference file's `panda/icosahedron`); a name that no
    /// file holds is an error.
    #[arg(long, value_delimiter = ',')]
    pub(crate) only: Vec<String>,
    /// Worker threads, at least 1 (answers do not depend on it; timings do).
    #[arg(long, default_value_t = 1, value_parser = at_least_one)]
    pub(crate) threads: usize,
    /// Write one JSON record per goal to FILE as it finishes (`-`: standard
    /// output, the summary then goes to standard error). An existing FILE of
    /// the same batch and shard is resumed: its goals are not run again.
    #[arg(long, value_name = "FILE")]
    pub(crate) jsonl: Option<PathBuf>,
    /// Run a deterministic part K/N of the goals (goal g of the batch when
    /// g mod N = K); `edmik merge` combines the parts.
    #[arg(long, default_value = "0/1", value_parser = shard)]
    pub(crate) shard: eval::Shard,
    /// No progress bar (it is drawn on standard error only when that is a
    /// terminal).
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Skip the per-step comparison (EDM only, EDM + polish, default).
    #[arg(long)]
    pub(crate) no_ablation: bool,
    #[command(flatten)]
    pub(crate) query: QueryArgs,
    #[command(flatten)]
    pub(crate) pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(clap::Args)]
pub(crate) struct PathArgs {
    /// Scene file (TOML or JSON) with `[[paths]]`.
    pub(crate) scene: PathBuf,
    /// Only this path: its name, or its index from 0 in file order.
    #[arg(long, value_name = "NAME_OR_INDEX")]
    pub(crate) path: Option<String>,
    /// Seed of the attempts that find start candidates (overrides the
    /// scene's `seed`).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Largest move of a joint between consecutive points, radians: one
    /// value, or one per joint comma-separated (overrides each path's
    /// `max_joint_step`).
    #[arg(long, value_delimiter = ',', value_parser = positive, value_name = "RAD")]
    pub(crate) max_joint_step: Option<Vec<f64>>,
    /// A step whose joint travel per unit of path exceeds this many times
    /// the mean so far is a jump (overrides each path's `jump_factor`; 0:
    /// no relative check).
    #[arg(long, value_parser = non_negative)]
    pub(crate) jump_factor: Option<f64>,
    /// Run the path benchmark instead of the scene's paths: N straight tool
    /// moves of the scene's robot among its obstacles, each made from a
    /// known continuous configuration path and followed from its start,
    /// then checked by forward kinematics, the joint steps and a dense
    /// collision check (docs/paths.md). `--seed` draws them (default 0).
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    pub(crate) lines: Option<usize>,
    /// The benchmark's line length, metres.
    #[arg(long, default_value_t = 0.2, value_parser = positive)]
    pub(crate) length: f64,
    /// The benchmark's step between waypoints, metres.
    #[arg(long, default_value_t = 0.001, value_parser = positive)]
    pub(crate) step: f64,
    /// The benchmark without the scene's obstacles (free space).
    #[arg(long)]
    pub(crate) free_space: bool,
    #[command(flatten)]
    pub(crate) query: QueryArgs,
    #[command(flatten)]
    pub(crate) pipeline: PipelineArgs,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Milliseconds ≥ 0 that fit a [`Duration`](std::time::Duration), for
/// `--time-budget-ms`.
/// `K/N`, for `--shard`.
pub(crate) fn shard(text: &str) -> Result<eval::Shard, String> {
    text.parse()
}

#[derive(Subcommand)]
pub(crate) enum ScenesCommand {
    /// Write COUNT random scenes of SPHERES spheres each into OUT, each with
    /// free space (its spheres placed clear of a random configuration of
    /// the robot) and random goals: scene-00000.toml, scene-00001.toml, …
    Generate(GenerateArgs),
}

#[derive(clap::Args)]
pub(crate) struct GenerateArgs {
    /// URDF file of the robot.
    #[arg(long, conflicts_with = "builtin", requires_all = ["base", "tip"])]
    pub(crate) urdf: Option<PathBuf>,
    /// Base link of the chain.
    #[arg(long)]
    pub(crate) base: Option<String>,
    /// Tip link of the chain.
    #[arg(long)]
    pub(crate) tip: Option<String>,
    /// Built-in robot: planar-N or spherical-N.
    #[arg(long)]
    pub(crate) builtin: Option<String>,
    /// Spheres a scene.
    #[arg(long, value_parser = at_least_one)]
    pub(crate) spheres: usize,
    /// Scenes to write.
    #[arg(long, value_parser = at_least_one)]
    pub(crate) count: usize,
    /// Seed of the set: the same seed writes the same scenes.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Random goals a scene asks for.
    #[arg(long, default_value_t = 100, value_parser = at_least_one)]
    pub(crate) goals: usize,
    /// Smallest and largest sphere radius, metres.
    #[arg(long, value_delimiter = ',', num_args = 2, default_values_t = [0.1, 0.2])]
    pub(crate) radius: Vec<f64>,
    /// Clearance of the chain from every sphere at the configuration each
    /// scene keeps free, metres.
    #[arg(long, default_value_t = 0.02, value_parser = non_negative)]
    pub(crate) clearance: f64,
    /// Folder to write the scenes into (made if missing).
    #[arg(long)]
    pub(crate) out: PathBuf,
}

#[derive(clap::Args)]
pub(crate) struct MergeArgs {
    /// Record files written by `edmik batch --jsonl` (the shards of one
    /// batch, in any order).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
    /// Print JSON (the document `edmik batch --json` prints).
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn budget_ms(text: &str) -> Result<std::time::Duration, String> {
    let max = edmik::error::MAX_BUDGET_MS;
    text.parse::<f64>()
        .ok()
        .filter(|ms| (0.0..=max).contains(ms))
        .map(|ms| std::time::Duration::from_secs_f64(ms / 1e3))
        .ok_or_else(|| format!("expected milliseconds between 0 and {max}, got {text:?}"))
}

/// A finite number > 0, for `--limit-weight`.
pub(crate) fn positive(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("expected a number > 0, got {text:?}")),
    }
}

/// A finite number ≥ 0, for `--continuation-gate`.
pub(crate) fn non_negative(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("expected a number ≥ 0, got {text:?}")),
    }
}

/// A whole number ≥ 1, for `--attempts` and `--threads`.
pub(crate) fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("expected a whole number ≥ 1, got {text:?}")),
    }
}

/// The goal given by `--position` and `--quaternion` or `--rpy`.
pub(crate) fn goal_from_args(chain: &Chain, a: &SolveArgs) -> edmik::Result<Goal> {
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

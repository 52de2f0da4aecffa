//! Evaluations: the paper's Table 1 ([`run_row`] over [`table_rows`]) and batch runs over scenes
//! ([`batch`](crate::eval::run_scene)), with timing statistics.

use std::path::Path;
use std::time::Duration;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::goal::Goal;
use crate::robot::Chain;
use crate::scene::Scene;
use crate::solver::{Config, Options, Solution, Solver, Status};

/// Mean, median and 95th percentile of a set of durations, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Mean.
    pub mean_ms: f64,
    /// Median.
    pub median_ms: f64,
    /// 95th percentile (nearest rank).
    pub p95_ms: f64,
}

impl Timing {
    /// Statistics of `times` (empty: all zero).
    pub fn of(times: &[Duration]) -> Timing {
        if times.is_empty() {
            return Timing::default();
        }
        let mut ms: Vec<f64> = times.iter().map(|t| t.as_secs_f64() * 1e3).collect();
        ms.sort_by(f64::total_cmp);
        let rank = |p: f64| ms[((p * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
        Timing {
            mean_ms: ms.iter().sum::<f64>() / ms.len() as f64,
            median_ms: rank(0.5),
            p95_ms: rank(0.95),
        }
    }
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Robot name (`planar-10`, `ur10`, …).
    pub robot: String,
    /// Whether random symmetric joint limits were drawn.
    pub limits: bool,
    /// Number of trials.
    pub trials: usize,
    /// Fraction of trials solved (0 … 1).
    pub success_rate: f64,
    /// Time per solve (`mean_ms`, `median_ms`, `p95_ms` in JSON).
    #[serde(flatten)]
    pub timing: Timing,
    /// The paper's success rate for this row (0 … 1), if it has one.
    pub paper_success_rate: Option<f64>,
    /// The paper's mean time, ms, if it has one.
    pub paper_mean_ms: Option<f64>,
    /// Whether the row is an extra beyond the paper's table.
    pub extra: bool,
    /// Mean trust-region iterations per solve.
    pub mean_iterations: f64,
    /// Mean attempts per solve.
    pub mean_attempts: f64,
    /// Fraction of trials solved by their first attempt (0 … 1).
    pub first_attempt_rate: f64,
    /// Where each trial's first attempt started: `zero` or `default`.
    pub start: Start,
    /// Largest position error among successes, metres.
    pub max_position_error: f64,
    /// Largest orientation error among successes, radians.
    pub max_orientation_error: f64,
}

/// What a table row runs.
#[derive(Clone, Debug)]
pub struct RowSpec {
    /// Name printed.
    pub robot: String,
    /// The chain (its own limits are used when `limits` is false for extra
    /// rows).
    pub chain: Chain,
    /// Draw random symmetric limits (≥ 0.2 rad, about 0) for every trial.
    pub random_limits: bool,
    /// The paper's success rate and mean ms.
    pub paper: Option<(f64, f64)>,
    /// An extra row (real URDF, its own limits).
    pub extra: bool,
}

/// Where a table row's first attempt starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// The zero configuration, clamped into the limits ([`Chain::neutral`]):
    /// the paper's protocol.
    Zero,
    /// The solver's default start for the goal ([`Solver::start_for`]).
    Default,
}

/// The seed of a row: `seed` mixed with the row's name and whether it draws
/// limits, so a row's goals do not depend on which other rows run.
pub fn row_seed(seed: u64, spec: &RowSpec) -> u64 {
    // FNV-1a over the row's identity.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in spec.robot.bytes().chain([spec.random_limits as u8]) {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    seed ^ h
}

/// The paper's figures: (robot, limits) → (success rate, mean ms).
pub fn paper_figures(robot: &str, limits: bool) -> Option<(f64, f64)> {
    Some(match (robot, limits) {
        ("planar-10", false) => (1.0, 8.1),
        ("planar-10", true) => (1.0, 101.9),
        ("planar-100", false) => (1.0, 166.5),
        ("planar-100", true) => (1.0, 1882.0),
        ("spherical-10", false) => (1.0, 24.1),
        ("spherical-10", true) => (1.0, 58.4),
        ("spherical-100", false) => (1.0, 641.7),
        ("spherical-100", true) => (0.999, 9759.0),
        ("ur10", false) => (0.842, 462.5),
        ("ur10", true) => (0.63, 350.5),
        _ => return None,
    })
}

/// The trials of a row, in order: for each, `f` gets the chain with the
/// trial's limits (random symmetric ones, ≥ 0.2 rad about 0, drawn anew for
/// each trial where the row draws them: then `new_limits` is true) and a goal
/// from forward kinematics of a random configuration within them. The same
/// `spec`, `trials` and `seed` give the same trials.
pub fn for_each_trial(
    spec: &RowSpec,
    trials: usize,
    seed: u64,
    mut f: impl FnMut(&Chain, bool, &Goal),
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut chain = spec.chain.clone();
    for _ in 0..trials {
        if spec.random_limits {
            chain.draw_symmetric_limits(&mut rng);
        }
        let q = chain.random_config(&mut rng);
        let goal = Goal::reached_in_full(&chain, &q);
        f(&chain, spec.random_limits, &goal);
    }
}

/// Runs one row of the table: `trials` goals from forward kinematics of random
/// configurations within limits, each solved from `start` by a solver built
/// with `config` and solving with `options` (the paper's protocol:
/// [`Start::Zero`], `max_attempts = 1`). Only the
/// solve is timed (the graph of a row with random limits is rebuilt for every
/// trial, and the start chosen, before its clock starts).
pub fn run_row(
    spec: &RowSpec,
    trials: usize,
    seed: u64,
    (config, options): (&Config, &Options),
    start: Start,
) -> crate::Result<Row> {
    let build = |chain: &Chain| -> crate::Result<Solver> {
        let mut solver = Solver::new(chain.clone(), config.clone())?;
        solver.set_options(options.clone())?;
        Ok(solver)
    };
    let mut solver = build(&spec.chain)?;
    let mut failed = None;
    let mut times = Vec::with_capacity(trials);
    let (mut solved, mut iterations, mut attempts, mut first) = (0, 0, 0, 0);
    let (mut max_pe, mut max_oe) = (0.0f64, 0.0f64);
    for_each_trial(spec, trials, seed, |chain, new_limits, goal| {
        if failed.is_some() {
            return;
        }
        if new_limits {
            match build(chain) {
                Ok(s) => solver = s,
                Err(e) => {
                    failed = Some(e);
                    return;
                }
            }
        }
        solver.prepare(goal);
        let q0 = match start {
            Start::Zero => chain.neutral(),
            Start::Default => solver.start_for(goal),
        };
        let sol = match solver.solve_from(goal, &q0) {
            Ok(sol) => sol,
            Err(e) => {
                failed = Some(e);
                return;
            }
        };
        times.push(sol.time);
        iterations += sol.iterations;
        attempts += sol.attempts;
        if sol.status == Status::Solved {
            solved += 1;
            first += (sol.attempts == 1) as usize;
            max_pe = max_pe.max(sol.position_error);
            max_oe = max_oe.max(sol.orientation_error);
        }
    });
    if let Some(e) = failed {
        return Err(e);
    }
    let t = Timing::of(&times);
    Ok(Row {
        robot: spec.robot.clone(),
        limits: spec.random_limits || spec.extra,
        trials,
        success_rate: solved as f64 / trials.max(1) as f64,
        timing: t,
        paper_success_rate: spec.paper.map(|p| p.0),
        paper_mean_ms: spec.paper.map(|p| p.1),
        extra: spec.extra,
        mean_iterations: iterations as f64 / trials.max(1) as f64,
        mean_attempts: attempts as f64 / trials.max(1) as f64,
        first_attempt_rate: first as f64 / trials.max(1) as f64,
        start,
        max_position_error: max_pe,
        max_orientation_error: max_oe,
    })
}

/// A real arm: its name in the tables, its URDF's file name in a robots
/// folder, and the base and tip links of its chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Arm {
    /// Name in the tables (`ur10`, `panda`, …).
    pub name: &'static str,
    /// URDF file name.
    pub file: &'static str,
    /// Base link.
    pub base: &'static str,
    /// Tip link.
    pub tip: &'static str,
}

impl Arm {
    /// The arm of [`ARMS`] with this name.
    pub fn named(name: &str) -> Option<Arm> {
        ARMS.into_iter().find(|a| a.name == name)
    }

    /// Its chain from `dir`'s copy of its URDF.
    pub fn load(&self, dir: &Path) -> crate::Result<Chain> {
        Chain::from_urdf_file(dir.join(self.file), self.base, self.tip)
    }
}

const fn arm(name: &'static str, file: &'static str, base: &'static str, tip: &'static str) -> Arm {
    Arm {
        name,
        file,
        base,
        tip,
    }
}

/// The free-space suite's twelve arms, in table order (the project's own
/// `scenes/robots/` holds UR10, Panda and iiwa14; `../shared/robots` all).
pub const ARMS: [Arm; 12] = [
    arm("ur10", "ur10.urdf", "world", "ee_link"),
    arm("ur5", "ur5.urdf", "world", "ee_link"),
    arm("ur3", "ur3.urdf", "world", "ee_link"),
    arm("panda", "panda.urdf", "panda_link0", "panda_link8"),
    arm("iiwa14", "iiwa14.urdf", "base_link", "tool0"),
    arm("iiwa7", "iiwa7.urdf", "lbr_iiwa_link_0", "lbr_iiwa_link_7"),
    arm(
        "jaco2",
        "kinova_jaco2.urdf",
        "base",
        "j2s6s200_end_effector",
    ),
    arm("irb140", "abb_irb140.urdf", "base_link", "tool0"),
    arm("kr16", "kuka_kr16_2.urdf", "base_link", "tool0"),
    arm("kr120", "kuka_kr120r2500pro.urdf", "base_link", "tool0"),
    arm("kr210", "kuka_kr210l150.urdf", "base_link", "tool0"),
    arm("puma560", "puma560.urdf", "link1", "link7"),
];

/// The free-space suite: the real URDFs of `robots_dir` (UR10, UR5, UR3,
/// Panda, KUKA iiwa 14 and 7, Kinova Jaco2, ABB IRB 140, KUKA KR 16, KR 120,
/// KR 210, PUMA 560) with their own limits; a note for each one not found.
pub fn free_space_rows(robots_dir: &Path) -> crate::Result<(Vec<RowSpec>, Vec<String>)> {
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    for arm in ARMS {
        let path = robots_dir.join(arm.file);
        if !path.exists() {
            notes.push(format!(
                "row {} skipped: {} not found",
                arm.name,
                path.display()
            ));
            continue;
        }
        rows.push(RowSpec {
            robot: arm.name.to_string(),
            chain: arm.load(robots_dir)?,
            random_limits: false,
            paper: None,
            extra: true,
        });
    }
    Ok((rows, notes))
}

/// The paper's rows: its four built-in chains and the UR10.
const PAPER_ROWS: [&str; 5] = [
    "planar-10",
    "planar-100",
    "spherical-10",
    "spherical-100",
    "ur10",
];

/// The paper suite's extra rows: real arms of [`ARMS`] with their own limits.
const PAPER_EXTRAS: [&str; 2] = ["panda", "iiwa14"];

/// The names `--rows` takes: the paper suite's robots (its five chains and
/// the extra Panda and iiwa14), or the free-space suite's arms.
pub fn row_names(free_space: bool) -> Vec<&'static str> {
    if free_space {
        ARMS.iter().map(|a| a.name).collect()
    } else {
        PAPER_ROWS.into_iter().chain(PAPER_EXTRAS).collect()
    }
}

/// The rows of the table: the paper's ten, then the extra rows whose URDFs
/// are found in `robots_dir` (a note for each one that is not).
pub fn table_rows(
    ur10: &Path,
    robots_dir: Option<&Path>,
) -> crate::Result<(Vec<RowSpec>, Vec<String>)> {
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    for name in PAPER_ROWS {
        let chain = match Arm::named(name) {
            Some(arm) => Chain::from_urdf_file(ur10, arm.base, arm.tip)?,
            None => Chain::builtin_by_name(name)?,
        };
        for limits in [false, true] {
            let mut chain = chain.clone();
            if !limits {
                for j in &mut chain.joints {
                    j.limits = None;
                }
            }
            rows.push(RowSpec {
                robot: name.to_string(),
                chain,
                random_limits: limits,
                paper: paper_figures(name, limits),
                extra: false,
            });
        }
    }
    for arm in PAPER_EXTRAS.into_iter().filter_map(Arm::named) {
        let (name, file) = (arm.name, arm.file);
        let dir: Option<&Path> = robots_dir.filter(|d| d.join(file).exists());
        match dir {
            Some(d) => rows.push(RowSpec {
                robot: name.to_string(),
                chain: arm.load(d)?,
                random_limits: false,
                paper: None,
                extra: true,
            }),
            None => notes.push(format!(
                "extra row {name} skipped: {file} not found in {}",
                robots_dir.map_or("(no robots folder)".to_string(), |d| d
                    .display()
                    .to_string())
            )),
        }
    }
    Ok((rows, notes))
}

/// Success and time of one pipeline configuration on a scene's goals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Fraction of goals solved (pose, limits and clearance checked).
    pub success_rate: f64,
    /// Fraction of goals whose answer is parry-verified clear.
    pub collision_free_rate: f64,
    /// Time per goal (`mean_ms`, `median_ms`, `p95_ms` in JSON).
    #[serde(flatten)]
    pub timing: Timing,
}

/// The contribution of each step: the Riemannian solve alone (one attempt),
/// with polish (one attempt), and the default pipeline (with restarts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Ablation {
    /// Riemannian solve and recovery, one attempt.
    pub edm_only: Summary,
    /// Plus the QP polish, one attempt.
    pub edm_polish: Summary,
    /// The pipeline as configured (polish and restarts).
    pub default: Summary,
}

/// The outcome of a scene's goals.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SceneRun {
    /// Scene name.
    pub scene: String,
    /// Robot name.
    pub robot: String,
    /// Number of goals run.
    pub goals: usize,
    /// Fraction solved.
    pub success_rate: f64,
    /// Fraction whose answer is collision-free (parry).
    pub collision_free_rate: f64,
    /// Time per goal (`mean_ms`, `median_ms`, `p95_ms` in JSON).
    #[serde(flatten)]
    pub timing: Timing,
    /// Goals per status.
    pub statuses: std::collections::BTreeMap<String, usize>,
    /// Largest position error among solved goals, metres.
    pub max_position_error: f64,
    /// Largest orientation error among solved goals, radians.
    pub max_orientation_error: f64,
    /// Smallest clearance among solved goals, metres (`None` without
    /// obstacles).
    pub min_clearance: Option<f64>,
    /// Mean attempts per goal.
    pub mean_attempts: f64,
    /// Per-step contribution (when asked for).
    pub ablation: Option<Ablation>,
    /// Warnings (collision geometry fallbacks, fewer goals than asked).
    pub warnings: Vec<String>,
}

/// What a caller (the command line) sets in place of a scene's options.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Most attempts per goal, instead of the scene's `attempts`.
    pub max_attempts: Option<usize>,
    /// Wall-clock budget per goal, instead of the scene's `time_budget_ms`
    /// (`Some(None)`: no budget, attempts only, which keeps answers
    /// independent of the machine's speed).
    pub time_budget: Option<Option<Duration>>,
}

/// The config and options a scene asks for, on top of `base`, then
/// `overrides`.
pub fn scene_pipeline(
    scene: &Scene,
    (config, options): (&Config, &Options),
    overrides: &Overrides,
) -> (Config, Options) {
    let config = scene.options.config(config.clone());
    let mut options = scene.options.options(options.clone());
    if let Some(n) = overrides.max_attempts {
        options.max_attempts = n;
    }
    if let Some(budget) = overrides.time_budget {
        options.time_budget = budget;
    }
    (config, options)
}

/// Goals from forward kinematics of random configurations within limits that
/// are collision-free (clearance ≥ the margin), drawn one at a time from
/// `seed`: the same goals, in the same order, whoever draws them. At most
/// `max_draws` configurations are drawn; fewer goals than asked come when the
/// free space is too small for that ([`GoalDraws::draws`] tells how many
/// configurations were drawn).
pub struct GoalDraws {
    solver: Solver,
    rng: ChaCha8Rng,
    q: Vec<f64>,
    count: usize,
    made: usize,
    draws: usize,
    max_draws: usize,
}

impl GoalDraws {
    /// Draws for `solver`'s chain among its obstacles (the solver is cloned:
    /// its clearance checks judge the draws).
    pub fn new(solver: &Solver, count: usize, seed: u64, max_draws: usize) -> GoalDraws {
        GoalDraws {
            q: vec![0.0; solver.chain().dof()],
            solver: solver.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            count,
            made: 0,
            draws: 0,
            max_draws,
        }
    }

    /// Configurations drawn so far.
    pub fn draws(&self) -> usize {
        self.draws
    }

    /// Goals made so far.
    pub fn made(&self) -> usize {
        self.made
    }
}

impl Iterator for GoalDraws {
    type Item = Goal;

    fn next(&mut self) -> Option<Goal> {
        let margin = self.solver.config().margin;
        while self.made < self.count && self.draws < self.max_draws {
            self.draws += 1;
            self.solver
                .chain()
                .random_config_into(&mut self.rng, &mut self.q);
            if self
                .solver
                .clearance(&self.q)
                .is_none_or(|c| c.distance >= margin)
            {
                self.made += 1;
                return Some(Goal::reached_in_full(self.solver.chain(), &self.q));
            }
        }
        None
    }
}

/// [`GoalDraws`] collected: `count` goals at most.
pub fn random_goals(solver: &Solver, count: usize, seed: u64, max_draws: usize) -> Vec<Goal> {
    GoalDraws::new(solver, count, seed, max_draws).collect()
}

/// Most configurations drawn for a scene's random goals.
pub const MAX_GOAL_DRAWS: usize = 2_000_000;

/// A seed for goal `i` of a run seeded with `seed`.
pub fn goal_seed(seed: u64, i: usize) -> u64 {
    seed ^ (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// Solves `goals` with `solver` (goal `i` with seed [`goal_seed`] of
/// `first + i`), on `threads` threads; the answers do not depend on the
/// thread count.
pub fn solve_all(solver: &Solver, goals: &[Goal], first: usize, threads: usize) -> Vec<Solution> {
    use rayon::prelude::*;
    let base = solver.options().seed;
    let work = |s: &mut Solver, (i, g): (usize, &Goal)| {
        s.set_seed(goal_seed(base, first + i));
        s.prepare(g);
        s.solve(g)
    };
    if threads <= 1 {
        let mut s = solver.clone();
        return goals
            .iter()
            .enumerate()
            .map(|ig| work(&mut s, ig))
            .collect();
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build();
    match pool {
        Ok(pool) => pool.install(|| {
            goals
                .par_iter()
                .enumerate()
                .map_init(|| solver.clone(), work)
                .collect()
        }),
        Err(_) => solve_all(solver, goals, first, 1),
    }
}

/// Running statistics of a run's solutions, in constant memory but for one
/// time per goal.
#[derive(Clone, Debug, Default)]
struct Tally {
    times: Vec<Duration>,
    solved: usize,
    collision_free: usize,
    attempts: usize,
    statuses: std::collections::BTreeMap<String, usize>,
    max_position_error: f64,
    max_orientation_error: f64,
    min_clearance: Option<f64>,
}

impl Tally {
    fn add(&mut self, s: &Solution) {
        self.times.push(s.time);
        self.attempts += s.attempts;
        *self
            .statuses
            .entry(s.status.as_str().to_string())
            .or_insert(0) += 1;
        if !s.failures.collision && !matches!(s.status, Status::Unreachable { .. }) {
            self.collision_free += 1;
        }
        if s.status == Status::Solved {
            self.solved += 1;
            self.max_position_error = self.max_position_error.max(s.position_error);
            self.max_orientation_error = self.max_orientation_error.max(s.orientation_error);
            if let Some(c) = s.clearance {
                self.min_clearance =
                    Some(self.min_clearance.map_or(c.distance, |m| m.min(c.distance)));
            }
        }
    }

    fn summary(&self) -> Summary {
        let n = self.times.len().max(1) as f64;
        Summary {
            success_rate: self.solved as f64 / n,
            collision_free_rate: self.collision_free as f64 / n,
            timing: Timing::of(&self.times),
        }
    }
}

/// How many goals a scene runs: its explicit goals, else the random goals it
/// asks for (fewer come where collision-free configurations are rare).
pub fn goal_count(scene: &Scene) -> usize {
    match scene.random_goals {
        Some(rg) if scene.goals.is_empty() => rg.count,
        _ => scene.goals.len(),
    }
}

/// Goals solved per chunk of a scene run: the memory a run holds at once.
const CHUNK: usize = 1024;

/// Runs a scene: its explicit goals, or else its random goals; with
/// `ablation`, also the pipeline without restarts and without polish.
/// Goals are drawn and solved a chunk at a time, so memory does not grow
/// with their number; `progress` hears how many goals are done after each
/// chunk.
pub fn run_scene(
    scene: &Scene,
    base: (&Config, &Options),
    overrides: &Overrides,
    threads: usize,
    ablation: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<SceneRun, String> {
    let (config, options) = scene_pipeline(scene, base, overrides);
    let build = |config: &Config, options: &Options| -> Result<Solver, String> {
        let mut solver =
            Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config.clone())
                .map_err(|e| e.to_string())?;
        solver
            .set_options(options.clone())
            .map_err(|e| e.to_string())?;
        Ok(solver)
    };
    let solver = build(&config, &options)?;
    let mut warnings = solver.warnings().to_vec();
    let mut draws = None;
    let mut goals: Box<dyn Iterator<Item = Goal>> = if !scene.goals.is_empty() {
        Box::new(scene.goals.iter().copied())
    } else if let Some(rg) = scene.random_goals {
        draws = Some(GoalDraws::new(&solver, rg.count, rg.seed, MAX_GOAL_DRAWS));
        Box::new(std::iter::from_fn(|| draws.as_mut()?.next()))
    } else {
        return Err("the scene has neither goals nor random_goals".to_string());
    };
    let one = Options {
        max_attempts: 1,
        ..options.clone()
    };
    let ablation = if ablation {
        let edm = Config {
            polish: false,
            ..config.clone()
        };
        Some((build(&edm, &one)?, build(&config, &one)?))
    } else {
        None
    };
    let (mut main, mut edm_only, mut edm_polish) =
        (Tally::default(), Tally::default(), Tally::default());
    let mut done = 0;
    let mut chunk = Vec::with_capacity(CHUNK);
    loop {
        chunk.clear();
        chunk.extend(goals.by_ref().take(CHUNK));
        if chunk.is_empty() {
            break;
        }
        for s in &solve_all(&solver, &chunk, done, threads) {
            main.add(s);
        }
        if let Some((edm, polish)) = &ablation {
            for s in &solve_all(edm, &chunk, done, threads) {
                edm_only.add(s);
            }
            for s in &solve_all(polish, &chunk, done, threads) {
                edm_polish.add(s);
            }
        }
        done += chunk.len();
        progress(done);
    }
    drop(goals);
    if let (Some(d), Some(rg)) = (&draws, scene.random_goals) {
        if d.made() == 0 {
            warnings.push(format!(
                "no collision-free configuration within the joint limits in {} random draws: no goal can be drawn",
                d.draws()
            ));
            return Ok(SceneRun {
                scene: scene.name.clone(),
                robot: scene.chain.name.clone(),
                warnings,
                ..SceneRun::default()
            });
        }
        if d.made() < rg.count {
            warnings.push(format!(
                "only {} of {} random goals drawn: collision-free configurations are rare ({} in {} draws)",
                d.made(),
                rg.count,
                d.made(),
                d.draws()
            ));
        }
    }
    let summary = main.summary();
    Ok(SceneRun {
        scene: scene.name.clone(),
        robot: scene.chain.name.clone(),
        goals: done,
        success_rate: summary.success_rate,
        collision_free_rate: summary.collision_free_rate,
        timing: summary.timing,
        statuses: main.statuses,
        max_position_error: main.max_position_error,
        max_orientation_error: main.max_orientation_error,
        min_clearance: main.min_clearance,
        mean_attempts: main.attempts as f64 / done.max(1) as f64,
        ablation: ablation.map(|_| Ablation {
            edm_only: edm_only.summary(),
            edm_polish: edm_polish.summary(),
            default: summary,
        }),
        warnings,
    })
}

/// What `edmik table --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableReport {
    /// One row per robot and limit setting.
    pub rows: Vec<Row>,
    /// Rows skipped and why (a URDF not found).
    pub notes: Vec<String>,
}

/// What `edmik batch --json` prints.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BatchReport {
    /// One summary per scene run.
    pub scenes: Vec<SceneRun>,
    /// Scenes (or files) that could not run, and why.
    pub errors: Vec<SceneError>,
}

/// A scene or file that could not run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneError {
    /// The scene's name, or the file's path.
    pub scene: String,
    /// What went wrong (the file and field are named).
    pub error: String,
}

/// One joint's angle, by name.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointAngle {
    /// The joint's name in the URDF.
    pub name: String,
    /// Its angle, radians.
    pub angle: f64,
}

/// One goal's answer as `edmik solve --json` prints it: the [`Solution`]'s
/// fields, the joints by name and the closest pair by name.
#[derive(Clone, Debug, Serialize)]
pub struct GoalAnswer {
    /// The answer.
    #[serde(flatten)]
    pub solution: Solution,
    /// The answer's angles by joint name.
    pub joints: Vec<JointAngle>,
    /// Between what the smallest clearance is (`link ↔ obstacle i` or
    /// `link ↔ link`).
    pub clearance_pair: Option<String>,
}

impl GoalAnswer {
    /// `solution`, named with `solver`'s chain.
    pub fn new(solver: &Solver, solution: Solution) -> GoalAnswer {
        GoalAnswer {
            joints: solver
                .chain()
                .joints
                .iter()
                .zip(&solution.q)
                .map(|(j, &angle)| JointAngle {
                    name: j.name.clone(),
                    angle,
                })
                .collect(),
            clearance_pair: solution.clearance.map(|c| solver.describe(&c)),
            solution,
        }
    }
}

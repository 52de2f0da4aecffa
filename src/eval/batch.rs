//! Batch runs over scenes at any scale.
//!
//! A batch runs every scene's goals: its explicit goals, or its random goals,
//! drawn *by index* (goal `i` is the tip pose of the first collision-free
//! configuration of random stream `i` of the scene's seed), so any subset of
//! them can be drawn anywhere, in parallel, and give the same goals. Goals are
//! drawn and solved in chunks on a thread pool; each finished goal becomes a
//! [`Record`] (one line of JSON, written as it finishes, in goal order), and
//! the per-scene summaries ([`SceneRun`]) are computed from those records by
//! a [`Merge`], which holds one time per goal and a few counters. The same
//! records give the same summary, however they were split: a [`Shard`] `K/N`
//! runs goal `g` of the whole batch (scenes in order, goals in order) when
//! `g mod N = K`, and merging the shards' records gives the summary of the
//! unsharded run; a shard rerun on its own records solves only the goals
//! they lack.

use std::collections::BTreeMap;
use std::io;

use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Overrides, Timing, goal_seed, scene_pipeline};
use crate::goal::Goal;
use crate::scene::Scene;
use crate::solver::{Config, Options, Solution, Solver, Status};

/// Most configurations drawn for one random goal, and for the probe that
/// looks for any collision-free configuration at all.
pub const MAX_GOAL_DRAWS: usize = 2_000_000;

/// The probe's draws are cut into this many blocks, block `j` from stream
/// `u64::MAX - j` (no goal's), so threads can share them.
const PROBE_BLOCKS: usize = 64;

/// Goals drawn and solved at once: the memory a run holds for them.
const CHUNK: usize = 256;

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
    pub statuses: BTreeMap<String, usize>,
    /// Largest position error among solved goals, metres.
    pub max_position_error: f64,
    /// Largest orientation error among solved goals, radians.
    pub max_orientation_error: f64,
    /// Smallest clearance among solved goals, metres (`None` without
    /// obstacles).
    pub min_clearance: Option<f64>,
    /// Mean attempts per goal.
    pub mean_attempts: f64,
    /// Configurations drawn for the scene's random goals, collision-free or
    /// not (`null` for explicit goals).
    pub draws: Option<usize>,
    /// Per-step contribution (when asked for).
    pub ablation: Option<Ablation>,
    /// Warnings (collision geometry fallbacks, fewer goals than asked).
    pub warnings: Vec<String>,
}

/// What `edmik batch --json` and `edmik merge --json` print.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BatchReport {
    /// One summary per scene run, in batch order.
    pub scenes: Vec<SceneRun>,
    /// Scenes (or files) that could not run, and why.
    pub errors: Vec<SceneError>,
}

/// A scene or file that could not run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneError {
    /// The scene's name, or the file's path.
    pub scene: String,
    /// What went wrong (the file and field are named).
    pub error: String,
}

/// One line of a batch's records (`edmik batch --jsonl`), tagged by its
/// `record` field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "record", rename_all = "snake_case")]
pub enum Record {
    /// A scene's header, before its first goal: written by every run or
    /// shard that runs the scene.
    Scene(SceneHeader),
    /// One goal's answer.
    Goal(Box<GoalRecord>),
    /// A random goal none of whose draws was collision-free.
    Undrawn {
        /// The scene's place in the batch.
        scene_index: usize,
        /// The goal's index in its scene.
        goal: usize,
        /// Configurations drawn for it.
        draws: usize,
    },
    /// A scene or file that could not run.
    Error(SceneError),
}

/// A scene as a batch runs it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneHeader {
    /// The scene's place in the batch (from 0).
    pub scene_index: usize,
    /// The scene's name.
    pub scene: String,
    /// The robot's name.
    pub robot: String,
    /// Goals the scene asks for.
    pub goals: usize,
    /// Warnings from building its solver.
    pub warnings: Vec<String>,
    /// The shard that wrote the header, `K/N` (`0/1`: the whole batch).
    pub shard: String,
    /// Set where the scene's random goals could not be drawn at all: the
    /// configurations drawn without finding a collision-free one.
    pub no_free_configuration: Option<usize>,
    /// A fingerprint of how the scene runs (its config and options after the
    /// command line's switches, and the ablation): records of different runs
    /// do not mix.
    pub run: String,
}

/// One goal's answer, as a batch record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GoalRecord {
    /// The scene's place in the batch (from 0).
    pub scene_index: usize,
    /// The scene's name.
    pub scene: String,
    /// The goal's index in its scene (from 0).
    pub goal: usize,
    /// The goal's position, base frame, metres.
    pub position: [f64; 3],
    /// The goal's orientation `[x, y, z, w]`, for a pose goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion: Option<[f64; 4]>,
    /// The tip's z direction, for an aim goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
    /// The answer's status (`solved`, `unreachable`, …).
    pub status: String,
    /// The joint angles of the answer (the best attempt).
    pub q: Vec<f64>,
    /// Position error, metres (`null` when not finite).
    pub position_error: Option<f64>,
    /// Orientation error, radians (`null` when not finite).
    pub orientation_error: Option<f64>,
    /// Whether the answer is clear of every obstacle (parry) and the goal
    /// reachable.
    pub collision_free: bool,
    /// Smallest clearance, metres (`null` without collision checks).
    pub min_clearance: Option<f64>,
    /// Between what the smallest clearance is.
    pub clearance_pair: Option<String>,
    /// Attempts made.
    pub attempts: usize,
    /// Wall-clock time of the solve, milliseconds.
    pub time_ms: f64,
    /// Seed of the goal's restarts.
    pub seed: u64,
    /// Configurations drawn for a random goal until one was collision-free.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub draws: Option<usize>,
    /// The one-attempt ablation of the goal, when the batch runs it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ablation: Option<StepRecords>,
}

/// A goal's one-attempt answers without and with polish.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecords {
    /// The Riemannian solve and recovery alone.
    pub edm_only: StepRecord,
    /// Plus polish.
    pub edm_polish: StepRecord,
}

/// What one step of the ablation answered for a goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Its status.
    pub status: String,
    /// Whether its answer is clear (and the goal reachable).
    pub collision_free: bool,
    /// Its time, milliseconds.
    pub time_ms: f64,
}

impl StepRecord {
    fn of(s: &Solution) -> StepRecord {
        StepRecord {
            status: s.status.as_str().to_string(),
            collision_free: collision_free(s),
            time_ms: s.time.as_secs_f64() * 1e3,
        }
    }
}

fn collision_free(s: &Solution) -> bool {
    !s.failures.collision && !matches!(s.status, Status::Unreachable { .. })
}

impl GoalRecord {
    /// The record of `solution` to goal `goal` of scene `scene_index`.
    pub fn new(
        (scene_index, scene): (usize, &str),
        (goal, target): (usize, &Goal),
        solver: &Solver,
        solution: &Solution,
        ablation: Option<StepRecords>,
    ) -> GoalRecord {
        let (quaternion, direction) = match target {
            Goal::Pose(p) => {
                let c = p.rotation.coords;
                (Some([c.x, c.y, c.z, c.w]), None)
            }
            Goal::Position(_) => (None, None),
            Goal::Aim { direction, .. } => (None, Some([direction.x, direction.y, direction.z])),
        };
        let p: Point3<f64> = target.point();
        let finite = |x: f64| x.is_finite().then_some(x);
        GoalRecord {
            scene_index,
            scene: scene.to_string(),
            goal,
            position: [p.x, p.y, p.z],
            quaternion,
            direction,
            status: solution.status.as_str().to_string(),
            q: solution.q.clone(),
            position_error: finite(solution.position_error),
            orientation_error: finite(solution.orientation_error),
            collision_free: collision_free(solution),
            min_clearance: solution.clearance.map(|c| c.distance),
            clearance_pair: solution.clearance.map(|c| solver.describe(&c)),
            attempts: solution.attempts,
            time_ms: solution.time.as_secs_f64() * 1e3,
            seed: solution.seed,
            draws: None,
            ablation,
        }
    }
}

/// Goal `index` of random goals drawn from `seed`: the tip pose of the first
/// configuration within limits of random stream `index` that keeps the
/// margin from every obstacle, with the configurations drawn for it; or the
/// number of draws where none of `max_draws` did.
pub fn draw_goal(
    solver: &mut Solver,
    seed: u64,
    index: u64,
    max_draws: usize,
) -> Result<(Goal, usize), usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let margin = solver.config().margin;
    let mut q = vec![0.0; solver.chain().dof()];
    for n in 1..=max_draws {
        solver.chain().random_config_into(&mut rng, &mut q);
        if solver.clearance(&q).is_none_or(|c| c.distance >= margin) {
            return Ok((Goal::reached_in_full(solver.chain(), &q), n));
        }
    }
    Err(max_draws)
}

/// Whether any collision-free configuration within limits is found in
/// [`MAX_GOAL_DRAWS`] draws (of streams no goal uses): `Err` with the draws
/// where none is.
pub fn probe_free_space(solver: &mut Solver, seed: u64) -> Result<(), usize> {
    let solver = &*solver;
    probe_on(None, solver, seed)
}

/// [`probe_free_space`] on `pool`: the same answer on any number of threads.
fn probe_on(pool: Option<&rayon::ThreadPool>, solver: &Solver, seed: u64) -> Result<(), usize> {
    let per_block = MAX_GOAL_DRAWS / PROBE_BLOCKS;
    let blocks: Vec<u64> = (0..PROBE_BLOCKS as u64).map(|j| u64::MAX - j).collect();
    let found = std::sync::atomic::AtomicBool::new(false);
    let hits = par_map(
        pool,
        &blocks,
        || solver.clone(),
        |s, &stream| {
            use std::sync::atomic::Ordering::Relaxed;
            // Once a block has found one, the answer is known.
            if found.load(Relaxed) {
                return true;
            }
            let hit = draw_goal(s, seed, stream, per_block).is_ok();
            if hit {
                found.store(true, Relaxed);
            }
            hit
        },
    );
    if hits.iter().any(|h| *h) {
        Ok(())
    } else {
        Err(per_block * PROBE_BLOCKS)
    }
}

/// Random goals `0..count` of `seed` ([`draw_goal`]), those that can be
/// drawn in `max_draws` each; none where [`probe_free_space`] finds no
/// collision-free configuration.
pub fn random_goals(solver: &Solver, count: usize, seed: u64, max_draws: usize) -> Vec<Goal> {
    let mut s = solver.clone();
    if probe_free_space(&mut s, seed).is_err() {
        return Vec::new();
    }
    (0..count as u64)
        .filter_map(|i| draw_goal(&mut s, seed, i, max_draws).ok().map(|d| d.0))
        .collect()
}

/// A scene's random goals one at a time, in index order, for a sequential
/// run (`edmik solve`); the same goals as a batch draws.
pub struct GoalDraws {
    solver: Solver,
    seed: u64,
    count: usize,
    next: usize,
    undrawn: usize,
    no_free_configuration: Option<usize>,
}

impl GoalDraws {
    /// Draws for `solver`'s chain among its obstacles (the solver is cloned:
    /// its clearance checks judge the draws); first a [probe](probe_free_space).
    pub fn new(solver: &Solver, count: usize, seed: u64) -> GoalDraws {
        let mut solver = solver.clone();
        let no_free_configuration = probe_free_space(&mut solver, seed).err();
        GoalDraws {
            solver,
            seed,
            count,
            next: 0,
            undrawn: 0,
            no_free_configuration,
        }
    }

    /// Goals that could not be drawn so far.
    pub fn undrawn(&self) -> usize {
        self.undrawn
    }

    /// The probe's draws, where it found no collision-free configuration.
    pub fn no_free_configuration(&self) -> Option<usize> {
        self.no_free_configuration
    }
}

impl Iterator for GoalDraws {
    type Item = (usize, Goal);

    fn next(&mut self) -> Option<(usize, Goal)> {
        if self.no_free_configuration.is_some() {
            return None;
        }
        while self.next < self.count {
            let i = self.next;
            self.next += 1;
            match draw_goal(&mut self.solver, self.seed, i as u64, MAX_GOAL_DRAWS) {
                Ok((g, _)) => return Some((i, g)),
                Err(_) => self.undrawn += 1,
            }
        }
        None
    }
}

/// The warnings of a scene's random goals: none found at all, or fewer
/// than asked.
pub fn draw_warnings(
    asked: usize,
    made: usize,
    no_free_configuration: Option<usize>,
) -> Vec<String> {
    match no_free_configuration {
        Some(draws) => vec![format!(
            "no collision-free configuration within the joint limits in {draws} random draws: no goal can be drawn"
        )],
        None if made < asked => vec![format!(
            "only {made} of {asked} random goals drawn: collision-free configurations are rare ({} goals found none in {MAX_GOAL_DRAWS} draws)",
            asked - made
        )],
        None => Vec::new(),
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

/// Runs `f` on each item on `threads` threads (in order on one), each
/// thread with its own `init()`; the results in item order.
fn par_map<T: Sync, S, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: &[T],
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, &T) -> R + Sync + Send,
) -> Vec<R> {
    use rayon::prelude::*;
    match pool {
        Some(pool) => pool.install(|| items.par_iter().map_init(&init, &f).collect()),
        None => {
            let mut s = init();
            items.iter().map(|t| f(&mut s, t)).collect()
        }
    }
}

/// A pool of `threads` workers, or none for one thread (or where one cannot
/// be made).
fn pool(threads: usize) -> Option<rayon::ThreadPool> {
    (threads > 1)
        .then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .ok()
        })
        .flatten()
}

/// Solves goals `(i, goal)` with `solver` (goal `i` with seed
/// [`goal_seed`] of `i`), on `pool`; the answers do not depend on the
/// thread count.
fn solve_indexed(
    pool: Option<&rayon::ThreadPool>,
    solver: &Solver,
    goals: &[(usize, Goal)],
) -> Vec<Solution> {
    let base = solver.options().seed;
    par_map(
        pool,
        goals,
        || solver.clone(),
        |s, (i, g)| {
            s.set_seed(goal_seed(base, *i));
            s.prepare(g);
            s.solve(g)
        },
    )
}

/// Solves `goals` with `solver` (goal `i` with seed [`goal_seed`] of
/// `first + i`), on `threads` threads; the answers do not depend on the
/// thread count.
pub fn solve_all(solver: &Solver, goals: &[Goal], first: usize, threads: usize) -> Vec<Solution> {
    let goals: Vec<(usize, Goal)> = goals
        .iter()
        .enumerate()
        .map(|(i, g)| (first + i, *g))
        .collect();
    solve_indexed(pool(threads).as_ref(), solver, &goals)
}

/// Which part of a batch a run takes: goal `g` of the whole batch (scenes
/// in order, goals in order) when `g mod count = index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 0.
    pub index: usize,
    /// How many shards there are (at least 1).
    pub count: usize,
}

impl Default for Shard {
    /// The whole batch: `0/1`.
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with `0 ≤ K < N`.
    fn from_str(text: &str) -> Result<Shard, String> {
        let bad = || format!("expected K/N with 0 ≤ K < N (e.g. 0/4), got {text:?}");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if index < count {
            Ok(Shard { index, count })
        } else {
            Err(bad())
        }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// How a batch runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BatchOptions {
    /// Worker threads (answers do not depend on them).
    pub threads: usize,
    /// Run the one-attempt ablation (without and with polish) too.
    pub ablation: bool,
    /// The part of the batch to run.
    pub shard: Shard,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            threads: 1,
            ablation: true,
            shard: Shard::default(),
        }
    }
}

/// Running statistics of one pipeline configuration's answers.
#[derive(Clone, Debug, Default)]
struct Tally {
    times_ms: Vec<f64>,
    solved: usize,
    collision_free: usize,
    attempts: usize,
    statuses: BTreeMap<String, usize>,
    max_position_error: f64,
    max_orientation_error: f64,
    min_clearance: Option<f64>,
    draws: Option<usize>,
}

impl Tally {
    fn step(&mut self, s: &StepRecord) {
        self.times_ms.push(s.time_ms);
        self.solved += (s.status == "solved") as usize;
        self.collision_free += s.collision_free as usize;
    }

    fn goal(&mut self, r: &GoalRecord) {
        self.step(&StepRecord {
            status: r.status.clone(),
            collision_free: r.collision_free,
            time_ms: r.time_ms,
        });
        self.attempts += r.attempts;
        if let Some(n) = r.draws {
            self.draws = Some(self.draws.unwrap_or(0) + n);
        }
        *self.statuses.entry(r.status.clone()).or_insert(0) += 1;
        if r.status == "solved" {
            // A solved answer's errors are finite.
            self.max_position_error = self
                .max_position_error
                .max(r.position_error.unwrap_or(f64::NAN));
            self.max_orientation_error = self
                .max_orientation_error
                .max(r.orientation_error.unwrap_or(f64::NAN));
            if let Some(c) = r.min_clearance {
                self.min_clearance = Some(self.min_clearance.map_or(c, |m| m.min(c)));
            }
        }
    }

    fn summary(&self) -> Summary {
        let n = self.times_ms.len().max(1) as f64;
        Summary {
            success_rate: self.solved as f64 / n,
            collision_free_rate: self.collision_free as f64 / n,
            timing: Timing::of_ms(self.times_ms.clone()),
        }
    }
}

/// What a merge knows of one scene.
#[derive(Clone, Debug, Default)]
struct SceneState {
    header: Option<SceneHeader>,
    main: Tally,
    edm_only: Tally,
    edm_polish: Tally,
    ablation: bool,
    undrawn: usize,
    /// Which goals have a record (or could not be drawn).
    done: Vec<bool>,
}

impl SceneState {
    fn mark(&mut self, goal: usize) -> bool {
        if self.done.len() <= goal {
            self.done.resize(goal + 1, false);
        }
        !std::mem::replace(&mut self.done[goal], true)
    }

    fn run(&self) -> Option<SceneRun> {
        let h = self.header.as_ref()?;
        let mut warnings = h.warnings.clone();
        let made = self.main.times_ms.len();
        let random = h.no_free_configuration.is_some() || self.undrawn > 0;
        if random {
            warnings.extend(draw_warnings(h.goals, made, h.no_free_configuration));
        }
        if h.no_free_configuration.is_some() {
            return Some(SceneRun {
                scene: h.scene.clone(),
                robot: h.robot.clone(),
                draws: h.no_free_configuration,
                warnings,
                ..SceneRun::default()
            });
        }
        let summary = self.main.summary();
        Some(SceneRun {
            scene: h.scene.clone(),
            robot: h.robot.clone(),
            goals: made,
            success_rate: summary.success_rate,
            collision_free_rate: summary.collision_free_rate,
            timing: summary.timing,
            statuses: self.main.statuses.clone(),
            max_position_error: self.main.max_position_error,
            max_orientation_error: self.main.max_orientation_error,
            min_clearance: self.main.min_clearance,
            mean_attempts: self.main.attempts as f64 / made.max(1) as f64,
            draws: self.main.draws,
            ablation: self.ablation.then(|| Ablation {
                edm_only: self.edm_only.summary(),
                edm_polish: self.edm_polish.summary(),
                default: summary,
            }),
            warnings,
        })
    }
}

/// The summary of a batch's records, whatever runs or shards wrote them and
/// in whatever order: the same records give the same [`BatchReport`]. A
/// record seen twice (a scene's header in every shard, an error in every
/// shard, a goal in a resumed file) counts once.
#[derive(Clone, Debug, Default)]
pub struct Merge {
    scenes: BTreeMap<usize, SceneState>,
    errors: Vec<SceneError>,
}

impl Merge {
    /// Takes one record in. An error where records contradict each other
    /// (two different headers for one scene).
    pub fn absorb(&mut self, record: &Record) -> Result<(), String> {
        match record {
            Record::Scene(h) => {
                let s = self.scenes.entry(h.scene_index).or_default();
                match &s.header {
                    Some(old) if !same_scene(old, h) => {
                        return Err(format!(
                            "two different headers for scene {} ({:?} and {:?}): records of different batches, or of another run's switches",
                            h.scene_index, old.scene, h.scene
                        ));
                    }
                    Some(_) => {}
                    None => s.header = Some(h.clone()),
                }
            }
            Record::Goal(r) => {
                let s = self.scenes.entry(r.scene_index).or_default();
                if s.mark(r.goal) {
                    s.main.goal(r);
                    if let Some(a) = &r.ablation {
                        s.ablation = true;
                        s.edm_only.step(&a.edm_only);
                        s.edm_polish.step(&a.edm_polish);
                    }
                }
            }
            Record::Undrawn {
                scene_index,
                goal,
                draws,
            } => {
                let s = self.scenes.entry(*scene_index).or_default();
                if s.mark(*goal) {
                    s.undrawn += 1;
                    s.main.draws = Some(s.main.draws.unwrap_or(0) + draws);
                }
            }
            Record::Error(e) => {
                if !self.errors.contains(e) {
                    self.errors.push(e.clone());
                }
            }
        }
        Ok(())
    }

    /// Whether goal `goal` of scene `scene_index` has a record.
    pub fn has_goal(&self, scene_index: usize, goal: usize) -> bool {
        self.scenes
            .get(&scene_index)
            .is_some_and(|s| s.done.get(goal).copied().unwrap_or(false))
    }

    /// Whether scene `scene_index` has its header.
    pub fn has_scene(&self, scene_index: usize) -> bool {
        self.scenes
            .get(&scene_index)
            .is_some_and(|s| s.header.is_some())
    }

    /// The scenes with a header, in batch order (the order of
    /// [`Merge::report`]'s scenes).
    pub fn scene_indices(&self) -> Vec<usize> {
        self.scenes
            .iter()
            .filter(|(_, s)| s.header.is_some())
            .map(|(k, _)| *k)
            .collect()
    }

    /// The shard that wrote the records' headers, if any header says.
    pub fn shard(&self) -> Option<&str> {
        self.scenes
            .values()
            .find_map(|s| s.header.as_ref().map(|h| h.shard.as_str()))
    }

    /// The scenes with fewer records than goals (a shard not merged, or not
    /// finished): their names and how many goals have no record.
    pub fn incomplete(&self) -> Vec<(String, usize)> {
        self.scenes
            .values()
            .filter_map(|s| {
                let h = s.header.as_ref()?;
                let seen = s.done.iter().filter(|d| **d).count();
                (h.no_free_configuration.is_none() && seen < h.goals)
                    .then(|| (h.scene.clone(), h.goals - seen))
            })
            .collect()
    }

    /// The summary: one [`SceneRun`] per scene with a header, in batch
    /// order, and the errors in the order first seen.
    pub fn report(&self) -> BatchReport {
        BatchReport {
            scenes: self.scenes.values().filter_map(SceneState::run).collect(),
            errors: self.errors.clone(),
        }
    }
}

/// Two headers of one scene from different shards agree but for the shard.
fn same_scene(a: &SceneHeader, b: &SceneHeader) -> bool {
    (
        &a.scene,
        &a.robot,
        a.goals,
        &a.warnings,
        a.no_free_configuration,
        &a.run,
    ) == (
        &b.scene,
        &b.robot,
        b.goals,
        &b.warnings,
        b.no_free_configuration,
        &b.run,
    )
}

/// FNV-1a of the debug form of how a scene runs.
fn fingerprint(config: &Config, options: &Options, ablation: bool) -> String {
    let text = format!("{config:?} {options:?} {ablation}");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Runs `scenes` (scene `i` of the list is `scene_index` `first + i`) as
/// `options` ask, on top of `base` and `overrides`: for each scene its
/// header, then a chunk of goals at a time, each finished goal's record
/// given to `emit` (in goal order) and to `merge`. Goals `merge` already
/// has are not run again (a resumed shard). `progress` hears the scene's
/// place in the list and how many of its goals in this shard are done.
/// Stops at the first error `emit` returns.
pub fn run_batch(
    scenes: &[Scene],
    (base, overrides): ((&Config, &Options), &Overrides),
    options: &BatchOptions,
    merge: &mut Merge,
    emit: &mut dyn FnMut(&Record) -> io::Result<()>,
    progress: &mut dyn FnMut(usize, usize),
) -> io::Result<()> {
    let pool = pool(options.threads);
    let shard = options.shard;
    let mut offset = 0;
    for (k, scene) in scenes.iter().enumerate() {
        let asked = goal_count(scene);
        let mine: Vec<usize> = (0..asked)
            .filter(|i| (offset + i) % shard.count == shard.index)
            .collect();
        offset += asked;
        let mut give = |r: Record, merge: &mut Merge| -> io::Result<()> {
            emit(&r)?;
            merge.absorb(&r).map_err(io::Error::other)
        };
        let built = build_solvers(scene, base, overrides, options.ablation);
        let (solver, steps) = match built {
            Ok(s) => s,
            Err(error) => {
                give(
                    Record::Error(SceneError {
                        scene: scene.name.clone(),
                        error,
                    }),
                    merge,
                )?;
                continue;
            }
        };
        let random = scene
            .goals
            .is_empty()
            .then_some(scene.random_goals)
            .flatten();
        if !merge.has_scene(k) {
            let no_free_configuration = match random {
                Some(rg) => probe_on(pool.as_ref(), &solver, rg.seed).err(),
                None => None,
            };
            give(
                Record::Scene(SceneHeader {
                    scene_index: k,
                    scene: scene.name.clone(),
                    robot: scene.chain.name.clone(),
                    goals: asked,
                    warnings: solver.warnings().to_vec(),
                    shard: shard.to_string(),
                    no_free_configuration,
                    run: fingerprint(solver.config(), solver.options(), options.ablation),
                }),
                merge,
            )?;
        }
        if merge
            .scenes
            .get(&k)
            .and_then(|s| s.header.as_ref())
            .is_some_and(|h| h.no_free_configuration.is_some())
        {
            continue;
        }
        let todo: Vec<usize> = mine
            .iter()
            .copied()
            .filter(|&i| !merge.has_goal(k, i))
            .collect();
        let mut done = mine.len() - todo.len();
        progress(k, done);
        for chunk in todo.chunks(CHUNK) {
            // Draw (random goals) in parallel: each goal from its own stream.
            let drawn: Vec<(usize, Drawn)> = match random {
                Some(rg) => par_map(
                    pool.as_ref(),
                    chunk,
                    || solver.clone(),
                    |s, &i| {
                        let d = draw_goal(s, rg.seed, i as u64, MAX_GOAL_DRAWS);
                        (i, d.map(|(g, n)| (g, Some(n))))
                    },
                ),
                None => chunk
                    .iter()
                    .map(|&i| (i, Ok((scene.goals[i], None))))
                    .collect(),
            };
            let goals: Vec<(usize, Goal)> = drawn
                .iter()
                .filter_map(|(i, g)| g.as_ref().ok().map(|(g, _)| (*i, *g)))
                .collect();
            let answers = solve_indexed(pool.as_ref(), &solver, &goals);
            let ablation = steps.as_ref().map(|(edm, polish)| {
                (
                    solve_indexed(pool.as_ref(), edm, &goals),
                    solve_indexed(pool.as_ref(), polish, &goals),
                )
            });
            let mut answered = 0;
            for (i, g) in &drawn {
                match g {
                    Ok((goal, draws)) => {
                        let j = answered;
                        answered += 1;
                        let steps = ablation.as_ref().map(|(e, p)| StepRecords {
                            edm_only: StepRecord::of(&e[j]),
                            edm_polish: StepRecord::of(&p[j]),
                        });
                        let mut r = GoalRecord::new(
                            (k, &scene.name),
                            (*i, goal),
                            &solver,
                            &answers[j],
                            steps,
                        );
                        r.draws = *draws;
                        give(Record::Goal(Box::new(r)), merge)?;
                    }
                    Err(draws) => give(
                        Record::Undrawn {
                            scene_index: k,
                            goal: *i,
                            draws: *draws,
                        },
                        merge,
                    )?,
                }
            }
            done += chunk.len();
            progress(k, done);
        }
    }
    Ok(())
}

/// A goal of a chunk: the goal and, for a random one, its draws; or the
/// draws of a random goal that could not be drawn.
type Drawn = Result<(Goal, Option<usize>), usize>;

/// A scene's solver, and with `ablation` its one-attempt solvers without and
/// with polish.
type Solvers = (Solver, Option<(Solver, Solver)>);

fn build_solvers(
    scene: &Scene,
    base: (&Config, &Options),
    overrides: &Overrides,
    ablation: bool,
) -> Result<Solvers, String> {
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
    if scene.goals.is_empty() && scene.random_goals.is_none() {
        return Err("the scene has neither goals nor random_goals".to_string());
    }
    let steps = if ablation {
        let one = Options {
            max_attempts: 1,
            ..options.clone()
        };
        let edm = Config {
            polish: false,
            ..config.clone()
        };
        // The stages' share: the solve and its polish, without a probe from
        // the start (the pipeline column has it).
        let mut edm_polish = config.clone();
        edm_polish.tuning.start_probe = false;
        Some((build(&edm, &one)?, build(&edm_polish, &one)?))
    } else {
        None
    };
    Ok((solver, steps))
}

/// Runs one scene (batch index 0) and returns its summary, or why it could
/// not run; `progress` hears how many goals are done.
pub fn run_scene(
    scene: &Scene,
    base: (&Config, &Options),
    overrides: &Overrides,
    threads: usize,
    ablation: bool,
    progress: &mut dyn FnMut(usize),
) -> Result<SceneRun, String> {
    let mut merge = Merge::default();
    let options = BatchOptions {
        threads,
        ablation,
        shard: Shard::default(),
    };
    run_batch(
        std::slice::from_ref(scene),
        (base, overrides),
        &options,
        &mut merge,
        &mut |_| Ok(()),
        &mut |_, done| progress(done),
    )
    .map_err(|e| e.to_string())?;
    let report = merge.report();
    if let Some(e) = report.errors.first() {
        return Err(e.error.clone());
    }
    report
        .scenes
        .into_iter()
        .next()
        .ok_or_else(|| "the scene did not run".to_string())
}

//! The pipeline as one reusable [`Solver`]: graph → Riemannian solve →
//! recovery → polish → verification, restarting until an answer passes every
//! check or the budget is spent.
//!
//! A solver is built once per robot and obstacle set from a [`Config`] and
//! reused for many goals; what a solve may change is its [`Options`]. Its
//! graphs are built on first use of a goal kind and its start pool on the
//! first restart (or by [`Solver::prepare`]), both shared between clones
//! (`Arc`); its buffers live in the solver, so a clone for another thread is
//! cheap. Numerical outcomes are a [`Status`], never an error; every reported
//! success is checked by forward kinematics, the joint limits and, with
//! obstacles, parry's exact distances.
//!
//! Files: [`config`](self) (options and tuning), `solution` (what a solve
//! answers), `starts` (first starts, the start pool, random restarts),
//! `attempt` (one attempt: a probe from its start, then solve, recover,
//! polish, flips, verify), `path`
//! (Cartesian paths: [`Solver::path`]); this file holds the solver and its
//! restart loop.

mod attempt;
mod config;
mod path;
mod solution;
mod starts;

pub use config::{
    Anchors, Config, Continuation, GraphSettings, Options, OrientationTolerance, PolishSettings,
    PositionTolerance, Preconditioner, Prefer, QpMode, Tolerance, TrustRegionSettings, Tuning,
};
pub use path::{PathAnswer, PathClearance, PathFailure, PathPoint, PathSettings, PathStop};
pub use solution::{Failures, Solution, Status};

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::collision::{self, Body, Clearance, CollisionModel};
use crate::error::{Error, Result};
use crate::goal::{Goal, GoalKind};
use crate::graph::{Edge, Graph, Sphere};
use crate::obstacle::{Obstacle, cover};
use crate::polish::Polisher;
use crate::riemannian::Workspace;
use crate::robot::{Chain, ChainKind, Limits, nearest_turn};

use attempt::{Attempt, Cap, PoolProbes, Probes};
use starts::{Pool, Ranked};

/// What a solver builds once and its clones share: the chain with its
/// resolved collision geometry, the obstacles, the config, the distance graphs
/// and the start pool.
pub(crate) struct Setup {
    config: Config,
    chain: Chain,
    obstacles: Vec<Obstacle>,
    spheres: Vec<Sphere>,
    collision: Option<CollisionModel>,
    warnings: Vec<String>,
    graph_settings: GraphSettings,
    /// Per goal kind: the graph with the obstacles, and the one without.
    graphs: [[OnceLock<Graph>; 2]; 3],
    /// The start pool, filled on first use.
    pool: OnceLock<Pool>,
    /// Metres per radian of orientation error when starts are ranked by how
    /// close their tip comes to a goal: `0.3 · reach / π`.
    closeness_weight: f64,
    /// The joints [`Chain::flip`] flips exactly or within
    /// [`Tuning::flip_tolerance`] (none where there are more than
    /// [`MAX_FLIPS`]): their flips are tried on an answer in collision and
    /// offered by [`Solver::solve_many`] and `nearest`.
    flippable: Vec<usize>,
    /// Those of `flippable` that are not exact: a probe follows their flip.
    inexact_flips: Vec<usize>,
    /// Whether answers of isolated solutions get their branch moves tried
    /// ([`Tuning::branch_moves`], on chains of three joints or more).
    branch_moves: bool,
    /// The joints whose flip is off by more than [`Tuning::flip_tolerance`]
    /// (a UR's wrist): branch moves, each followed by a probe.
    pub(super) far_flips: Vec<usize>,
    /// Whether an answer in collision gets its flips tried (with collision
    /// checks and [`Tuning::flips`]).
    flip_collisions: bool,
}

/// The valid answers a search found: distinct ones, and those that differ
/// from one of them only by whole turns of joints (offered after the
/// distinct ones by [`Solver::solve_many`]).
#[derive(Default)]
struct Found {
    answers: Vec<(Attempt, Vec<f64>)>,
    turns: Vec<(Attempt, Vec<f64>)>,
    /// One answer by [`Prefer::Nearest`]: each is kept at the turns of its
    /// angles nearest the reference ([`Solver::solve_many`] keeps turns
    /// apart), and slid only within [`Tuning::nearest_slide_within`].
    nearest: bool,
}

/// Which graph an attempt uses: the solver's shared one, or one built for
/// the solve's consistency limits.
enum GraphRef {
    Shared,
    Window(Arc<Graph>),
}

/// Least wrapped joint-space distance (radians) of a pool start from every
/// answer found, for [`Solver::solve_many`].
const POOL_SPREAD: f64 = 1.0;

/// Weighted joint distance (up to whole turns) within which two answers of
/// a goal whose solutions are isolated lie on one branch: two probes onto
/// one branch near a singularity end up to about 1e-3 apart.
const SAME_BRANCH: f64 = 1e-2;

/// Most flippable joints whose flips, alone and combined, are tried on an
/// answer in collision.
const MAX_FLIPS: usize = 3;

/// A branch move ([`Tuning::branch_moves`]): from a configuration or its
/// [mirror](crate::Chain::mirror), then a far flip or none.
#[derive(Clone, Copy, Debug)]
struct Move {
    mirrored: bool,
    flip: Option<usize>,
}

impl Setup {
    /// The branch moves in the order they are tried: each far flip, the
    /// mirror, and where `combined`, the mirror with each far flip.
    fn moves(&self, combined: bool) -> impl Iterator<Item = Move> + '_ {
        let flips = self.far_flips.iter().map(|&j| (false, Some(j)));
        let mirror = std::iter::once((true, None));
        let both = self.far_flips.iter().filter(move |_| combined);
        let both = both.map(|&j| (true, Some(j)));
        let moves = flips.chain(mirror).chain(both);
        moves.map(|(mirrored, flip)| Move { mirrored, flip })
    }

    /// The index of `kind`'s graphs in [`Setup::graphs`].
    fn slot(kind: GoalKind) -> usize {
        match kind {
            GoalKind::Pose => 0,
            GoalKind::Position => 1,
            GoalKind::Aim => 2,
        }
    }

    /// The graph for goals of `kind`, with the obstacle bounds or without.
    fn graph(&self, kind: GoalKind, obstacles: bool) -> &Graph {
        let spheres: &[Sphere] = if obstacles { &self.spheres } else { &[] };
        self.graphs[Setup::slot(kind)][obstacles as usize]
            .get_or_init(|| Graph::new(&self.chain, kind, spheres, &self.graph_settings))
    }

    /// Whether the chain at body poses `frames` keeps `margin` from every
    /// obstacle (true without obstacles).
    fn clear(&self, frames: &[Isometry3<f64>], margin: f64) -> bool {
        self.collision.as_ref().is_none_or(|col| {
            col.clearance(&self.chain, frames)
                .is_none_or(|c| c.distance >= margin)
        })
    }

    /// Whether `chain` at configuration `q` keeps `margin` from every
    /// obstacle.
    fn clear_at(&self, chain: &Chain, q: &[f64], margin: f64) -> bool {
        let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
        chain.body_frames(q, &mut frames);
        self.clear(&frames, margin)
    }

    /// How far a tip pose is from a goal, for choosing starts: the position
    /// error plus [`Setup::closeness_weight`] per radian of orientation error.
    fn closeness(&self, goal: &Goal, tip: &Isometry3<f64>) -> f64 {
        let (pe, oe) = goal.errors(tip);
        pe + self.closeness_weight * oe
    }

    /// A lower bound of [`Setup::closeness`] that needs no quaternion
    /// product and no arctangent, and whether it is the closeness itself
    /// (a position goal). For a pose goal the angle θ between the two
    /// rotations has cos(θ/2) = |q₁·q₂| = c, and cos t ≥ 1 − t²/2 gives
    /// θ ≥ 2√(2(1 − c)); `c` is taken 1e-14 larger, more than its rounding,
    /// so that the bound holds in floating point too.
    fn closeness_bound(&self, goal: &Goal, tip: &Isometry3<f64>) -> (f64, bool) {
        let pe = goal.position_error(tip);
        match goal {
            Goal::Pose(p) => {
                let c = tip.rotation.coords.dot(&p.rotation.coords).abs();
                let x = (1.0 - c - 1e-14).max(0.0);
                (pe + self.closeness_weight * 2.0 * (2.0 * x).sqrt(), false)
            }
            Goal::Position(_) => (pe, true),
            Goal::Aim { .. } => (pe, false),
        }
    }
}

/// Reusable inverse-kinematics solver for one chain and obstacle set (see the
/// module docs).
///
/// ```
/// use edmik::{Chain, Config, Goal, Solver, Status};
/// let chain = Chain::planar(5);
/// let goal = Goal::Pose(chain.fk(&[0.3, -0.2, 0.5, 0.1, -0.4]));
/// let mut solver = Solver::new(chain, Config::default())?;
/// let sol = solver.solve(&goal);
/// assert_eq!(sol.status, Status::Solved);
/// assert!(sol.position_error < 1e-6);
/// # Ok::<(), edmik::Error>(())
/// ```
#[derive(Clone)]
pub struct Solver {
    setup: Arc<Setup>,
    options: Options,
    ws: Workspace,
    x: Vec<f64>,
    target: Vec<f64>,
    extra: Vec<Edge>,
    frames: Vec<Isometry3<f64>>,
    q: Vec<f64>,
    q_start: Vec<f64>,
    x_aligned: Vec<f64>,
    /// The angles before a polish that may be retried.
    q_polish: Vec<f64>,
    /// A precise answer in collision whose flips are being tried.
    q_flip: Vec<f64>,
    polisher: Polisher,
    /// A copy of the chain whose joint limits are the consistency limits of
    /// the current solve (made on first use, its limits reset per solve).
    windowed: Option<Chain>,
    /// Whether the current solve has consistency limits.
    window_on: bool,
    /// The graphs built for the current solve's consistency limits.
    window_graphs: Vec<(GoalKind, bool, Arc<Graph>)>,
    /// The planner's validity check, if set.
    validity: Option<Validity>,
    /// Answers the validity check rejected in the current solve.
    rejections: usize,
    /// Whether probes keep polish's trust radius (see
    /// [`Tuning::probe_trust_radius`]): `nearest`'s attempts once it holds
    /// the answer `fast` returns.
    local_probes: bool,
    /// The start-pool entries the current search's first attempt probed
    /// from ([`Tuning::pool_probes`]).
    pool_probed: Vec<usize>,
    /// The start-pool entries not yet taken from the ranking for the goal
    /// ([`Solver::rank_pool`], [`Solver::next_nearest`]): the first
    /// attempt's pool probes take them, then the restarts, ranked afresh.
    pool_ranking: BinaryHeap<Reverse<Ranked>>,
    /// A pool probe's answer and angles that an attempt kept for the search
    /// ([`PoolProbes::Keep`]).
    pool_kept: Option<(Attempt, Vec<f64>)>,
    /// When the current search's [`Options::time_budget`] runs out.
    deadline: Option<Instant>,
}

/// A planner's own check of a candidate configuration (its self-collision
/// model, an attached object, a custom cost): `false` rejects it, and the
/// search goes on as after a collision. Shared by a solver's clones, so it
/// must be `Send + Sync`.
pub type Validity = Arc<dyn Fn(&[f64]) -> bool + Send + Sync>;

impl Solver {
    /// A solver for `chain` in free space. An error where `config` does not
    /// [validate](Config::validate).
    pub fn new(chain: Chain, config: Config) -> Result<Solver> {
        Solver::with_obstacles(chain, &[], config)
    }

    /// A solver for `chain` among `obstacles` (base frame). Links without
    /// usable collision geometry get a capsule (see
    /// [`collision::resolve_colliders`]); [`Solver::warnings`] names them,
    /// after the chain's [mesh warnings](Chain::mesh_warnings). An error
    /// where `config` does not [validate](Config::validate) or an obstacle
    /// does not [validate](Obstacle::validate).
    pub fn with_obstacles(
        mut chain: Chain,
        obstacles: &[Obstacle],
        config: Config,
    ) -> Result<Solver> {
        config.validate()?;
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(&format!("obstacles[{i}]"))?;
        }
        let n = chain.dof();
        let tuning = &config.tuning;
        let collision_settings = config.collision();
        let checks = !obstacles.is_empty() || config.self_collision;
        let mut warnings = Vec::new();
        let mut collision = None;
        if checks {
            warnings.extend(chain.mesh_warnings.iter().map(ToString::to_string));
            let fell_back = collision::resolve_colliders(&mut chain, &collision_settings);
            if !fell_back.is_empty() {
                warnings.push(format!(
                    "links without usable collision geometry were given a capsule of radius {} m: {}",
                    config.fallback_link_radius,
                    fell_back.join(", ")
                ));
            }
            collision = Some(CollisionModel::new(&chain, obstacles, &collision_settings));
        }
        let spheres = if config.obstacle_model {
            obstacles
                .iter()
                .flat_map(|o| cover(o, tuning.cover_radius, tuning.max_cover_balls))
                .map(|(center, radius)| Sphere { center, radius })
                .collect()
        } else {
            Vec::new()
        };
        let polisher = Polisher::new(&chain);
        let within = chain.flippable_within(tuning.flip_tolerance.max(1e-9));
        let mut flippable = within.clone();
        if flippable.len() > MAX_FLIPS {
            flippable.clear();
        }
        let exact = chain.flippable();
        let inexact_flips = flippable
            .iter()
            .copied()
            .filter(|j| !exact.contains(j))
            .collect();
        let flip_collisions = tuning.flips && collision.is_some();
        let far = chain.flippable_within(f64::INFINITY);
        let far_flips = far.into_iter().filter(|j| !within.contains(j)).collect();
        let mut graph_settings = tuning.graph.clone();
        graph_settings.margin += config.margin;
        let setup = Setup {
            obstacles: obstacles.to_vec(),
            spheres,
            collision,
            warnings,
            graph_settings,
            graphs: Default::default(),
            pool: OnceLock::new(),
            closeness_weight: 0.3 * chain.reach() / std::f64::consts::PI,
            flippable,
            inexact_flips,
            far_flips,
            branch_moves: tuning.branch_moves && chain.dof() >= 3,
            flip_collisions,
            chain,
            config,
        };
        Ok(Solver {
            setup: Arc::new(setup),
            options: Options::default(),
            ws: Workspace::default(),
            x: Vec::new(),
            target: Vec::new(),
            extra: Vec::new(),
            frames: vec![Isometry3::identity(); n + 1],
            q: vec![0.0; n],
            q_start: vec![0.0; n],
            x_aligned: Vec::new(),
            q_polish: Vec::new(),
            q_flip: Vec::new(),
            polisher,
            windowed: None,
            window_on: false,
            window_graphs: Vec::new(),
            validity: None,
            rejections: 0,
            local_probes: false,
            pool_probed: Vec::new(),
            pool_ranking: BinaryHeap::new(),
            pool_kept: None,
            deadline: None,
        })
    }

    /// What the solver was built with (fixed for its life).
    pub fn config(&self) -> &Config {
        &self.setup.config
    }

    /// What the next solves use.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// Sets what the next solves use. An error where `options` do not
    /// [validate](Options::validate), or a per-joint vector has not one value
    /// per joint (consistency limits: one value or one per joint); the
    /// options in force stay then.
    pub fn set_options(&mut self, options: Options) -> Result<()> {
        options.validate()?;
        let dof = self.setup.chain.dof();
        let lengths = [
            (
                "options.reference",
                options.reference.as_ref().map(Vec::len),
                false,
            ),
            (
                "options.joint_weights",
                options.joint_weights.as_ref().map(Vec::len),
                false,
            ),
            (
                "options.consistency",
                options.consistency.as_ref().map(Vec::len),
                true,
            ),
        ];
        for (field, len, one) in lengths {
            if let Some(n) = len
                && n != dof
                && !(one && n == 1)
            {
                return Err(Error::Invalid(format!(
                    "{field}: {n} values given, the chain {} has {dof} joints",
                    self.setup.chain.name
                )));
            }
        }
        self.options = options;
        Ok(())
    }

    /// Sets (or with `None` clears) the planner's validity check: every
    /// answer that passes the pose, limit and collision checks is also put
    /// to it, and a rejected one makes the search go on (see [`Validity`]).
    ///
    /// ```
    /// use std::sync::Arc;
    /// use edmik::{Chain, Config, Goal, Solver, Status};
    /// let chain = Chain::planar(3);
    /// let goal = Goal::Pose(chain.fk(&[0.3, 0.8, -0.2]));
    /// let mut solver = Solver::new(chain, Config::default())?;
    /// // Only elbow-down answers: the middle joint bent negatively.
    /// solver.set_validity(Some(Arc::new(|q: &[f64]| q[1] < 0.0)));
    /// let sol = solver.solve(&goal);
    /// assert_eq!(sol.status, Status::Solved);
    /// assert!(sol.q[1] < 0.0);
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn set_validity(&mut self, validity: Option<Validity>) {
        self.validity = validity;
    }

    /// Sets the seed of the random restarts for the next solves.
    pub fn set_seed(&mut self, seed: u64) {
        self.options.seed = seed;
    }

    /// The chain (with its resolved collision geometry).
    pub fn chain(&self) -> &Chain {
        &self.setup.chain
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.setup.obstacles
    }

    /// Warnings from building the solver, with collision checks only: mesh
    /// colliders the chain dropped, then the links that fell back to capsules.
    pub fn warnings(&self) -> &[String] {
        &self.setup.warnings
    }

    /// The distance graph for goals of `kind` (built on first use).
    pub fn graph(&self, kind: GoalKind) -> &Graph {
        self.setup.graph(kind, !self.setup.spheres.is_empty())
    }

    /// Builds the one-time setup for goals of `goal`'s kind now: its
    /// graphs, and with restarts or [`Tuning::pool_probes`] the start pool
    /// (shared by the solver's clones). A solve does it itself where it has not been done, outside
    /// its clock and budget, and reports the time in
    /// [`Solution::setup_time`]. Returns the time spent here (zero where
    /// everything was built already).
    pub fn prepare(&self, goal: &Goal) -> std::time::Duration {
        let kind = GoalKind::of(&self.options.tolerance.solved_goal(goal));
        let t = &self.setup.config.tuning;
        let probes = self.setup.config.polish && t.start_probe && t.pool_probes > 0;
        let pool = self.options.max_attempts > 1 || probes;
        let slot = &self.setup.graphs[Setup::slot(kind)];
        if slot.iter().all(|g| g.get().is_some()) && (!pool || self.setup.pool.get().is_some()) {
            return std::time::Duration::ZERO;
        }
        let t0 = Instant::now();
        self.setup.graph(kind, false);
        self.setup.graph(kind, true);
        if pool {
            self.setup.pool();
        }
        t0.elapsed()
    }

    /// Names a clearance: `link ↔ obstacle i` or `link ↔ link`.
    pub fn describe(&self, c: &Clearance) -> String {
        let links = &self.setup.chain.links;
        match c.other {
            Body::Obstacle(i) => format!("{} ↔ obstacle {i}", links[c.link].name),
            Body::Link(j) => format!("{} ↔ {}", links[c.link].name, links[j].name),
        }
    }

    /// Smallest clearance at configuration `q` (`None` with nothing to check).
    pub fn clearance(&mut self, q: &[f64]) -> Option<Clearance> {
        let setup = &self.setup;
        let col = setup.collision.as_ref()?;
        setup.chain.body_frames(q, &mut self.frames);
        col.clearance(&setup.chain, &self.frames)
    }

    /// Solves for `goal`, starting from [`Solver::start_for`] it.
    pub fn solve(&mut self, goal: &Goal) -> Solution {
        let start = self.start_for(goal);
        self.run(goal, &start, false)
    }

    /// Solves for `goal`, the first attempt starting from `start`. An error
    /// where `start` does not hold one finite angle per joint.
    pub fn solve_from(&mut self, goal: &Goal, start: &[f64]) -> Result<Solution> {
        self.check_configuration("start", start)?;
        Ok(self.run(goal, start, false))
    }

    /// Warm start for a planner tracking a moving goal: polishes `previous`
    /// (an earlier answer, for a nearby goal) towards `goal` first, and runs
    /// the full pipeline from `previous` only if that answer fails a check or
    /// is not precise. An error where `previous` does not hold one finite
    /// angle per joint.
    pub fn track(&mut self, goal: &Goal, previous: &[f64]) -> Result<Solution> {
        self.check_configuration("previous", previous)?;
        Ok(self.run(goal, previous, true))
    }

    fn check_configuration(&self, what: &str, q: &[f64]) -> Result<()> {
        let dof = self.setup.chain.dof();
        if q.len() != dof {
            return Err(Error::Invalid(format!(
                "{what}: {} angles given, the chain {} has {dof} joints",
                q.len(),
                self.setup.chain.name
            )));
        }
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(Error::Invalid(format!(
                "{what}: angle {i} is {}, not a finite number",
                q[i]
            )));
        }
        Ok(())
    }

    /// Solves for `goal` as [`Solver::solve_from`] does, and returns up to
    /// `k` valid answers, pairwise at least `min_separation` apart in
    /// weighted joint space ([`Options::joint_weights`]): distinct branches
    /// and turns of the same goal. Attempts go on until `k` are found or the
    /// budget is spent; each answer's flips are tried as candidates too. The
    /// answers are sorted by [`Options::prefer`] (`fast`: in the order
    /// found); their `attempts`, `iterations` and `time` are the whole
    /// call's. Never empty: without a valid answer, the one element is the
    /// best attempt with its status. An error where `start` does not hold
    /// one finite angle per joint or `k` is 0.
    pub fn solve_many(
        &mut self,
        goal: &Goal,
        start: &[f64],
        k: usize,
        min_separation: f64,
    ) -> Result<Vec<Solution>> {
        self.check_configuration("start", start)?;
        if k == 0 {
            return Err(Error::Invalid("solve_many: k must be at least 1".into()));
        }
        if !(min_separation.is_finite() && min_separation >= 0.0) {
            return Err(Error::Invalid(format!(
                "solve_many: min_separation must be a finite number ≥ 0, got {min_separation}"
            )));
        }
        Ok(self.search(goal, start, false, Some((k, min_separation))))
    }

    /// Solves every goal of `goals`, in parallel on rayon's threads, each
    /// as [`Solver::solve`] would (same options and seed): the answers are
    /// the same as one by one, in the order of `goals`. Each thread works on
    /// its own clone of the solver, which shares the graphs and start pool
    /// (build them first with [`Solver::prepare`] to keep that out of the
    /// goals' times).
    pub fn solve_all(&self, goals: &[Goal]) -> Vec<Solution> {
        use rayon::prelude::*;
        goals
            .par_iter()
            .map_init(|| self.clone(), |s, g| s.solve(g))
            .collect()
    }

    fn run(&mut self, goal: &Goal, start: &[f64], warm: bool) -> Solution {
        self.search(goal, start, warm, None)
            .into_iter()
            .next()
            .expect("a search answers")
    }

    /// The restart loop. `many`: collect up to `k` valid answers at least
    /// the separation apart ([`Solver::solve_many`]); else one answer, by
    /// [`Options::prefer`].
    fn search(
        &mut self,
        asked: &Goal,
        start: &[f64],
        warm: bool,
        many: Option<(usize, f64)>,
    ) -> Vec<Solution> {
        // One-time setup is timed apart, outside the budget.
        let setup_time = self.prepare(asked);
        let t0 = Instant::now();
        self.deadline = self.options.time_budget.map(|b| t0 + b);
        let setup = Arc::clone(&self.setup);
        let chain = &setup.chain;
        let seed = self.options.seed;
        let goal = &self.options.tolerance.solved_goal(asked);
        let reference = self
            .options
            .reference
            .clone()
            .unwrap_or_else(|| start.to_vec());
        self.window_on = false;
        if let Some(delta) = &self.options.consistency {
            let limits = window(chain, &reference, delta);
            let w = self.windowed.get_or_insert_with(|| chain.clone());
            for (j, l) in w.joints.iter_mut().zip(limits) {
                j.limits = l;
            }
            self.window_on = true;
            self.window_graphs.clear();
        }
        // Beyond reach by more than the position tolerance allows.
        let excess = unreachable_by(chain, goal);
        if excess > self.options.tolerance.reach_slack() {
            let failures = Failures {
                position: true,
                ..Failures::default()
            };
            let mut sol = self.answer(asked, goal, &reference, start.to_vec(), failures);
            sol.status = Status::Unreachable { excess };
            (sol.position_error, sol.orientation_error) = (f64::NAN, f64::NAN);
            sol.time = t0.elapsed();
            sol.setup_time = setup_time;
            return vec![sol];
        }
        let prefer = self.options.prefer;
        // Valid answers wanted before the search stops.
        let (wanted, separation) = match (many, prefer) {
            (Some((k, sep)), _) => (k, sep),
            (None, Prefer::Fast) => (1, 0.0),
            (None, Prefer::Nearest) => (setup.config.tuning.nearest_answers, 0.0),
            (None, Prefer::Clearance) => (usize::MAX, 0.0),
        };
        self.rejections = 0;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut best: Option<(Attempt, Vec<f64>)> = None;
        let nearest = prefer == Prefer::Nearest && many.is_none();
        let mut found = Found {
            nearest,
            ..Found::default()
        };
        // Pool entries used so far, and (several answers) the starts tried.
        let mut pool_next = 0;
        // `nearest`: the pool entries tried before it ranks them by travel.
        let mut pooled_before = Vec::new();
        let mut starts: Vec<Vec<f64>> = Vec::new();
        self.pool_probed.clear();
        self.pool_kept = None;
        let (mut iterations, mut inner) = (0, 0);
        let mut attempts = 0;
        // Alike approximate attempts, and the pose error of the first of them.
        let mut imprecise = (0usize, f64::INFINITY);
        let mut warm_win = false;
        let redundant_goal = redundant(chain, goal);
        // Answers of isolated solutions reach their other branches by moves.
        let isolated_moves = !redundant_goal && setup.branch_moves && setup.config.polish;
        // A warm start polishes from the previous answer first; `nearest`
        // from the reference (its answer, if valid, one of those compared).
        if (warm || nearest) && self.setup.config.polish {
            self.q
                .copy_from_slice(if warm { start } else { reference.as_slice() });
            // Where the solutions are isolated, `nearest` probes from the
            // reference: its branch moves reach the branches near it.
            let polish = if nearest && !warm && isolated_moves {
                self.probe(&setup, goal)
            } else {
                self.polish(&setup, goal)
            };
            let a = self.verify(&setup, goal, None, 0.0, Some(polish));
            warm_win = a.failures.none() && warm;
            if a.failures.none() {
                // Its branches too, as for an attempt's first answer below
                // (which then skips them where it lands on this one).
                let moves = (nearest && isolated_moves).then_some((usize::MAX, false));
                let (r, sep) = (&reference, separation);
                self.keep_with_moves(&setup, goal, &a, r, sep, &mut found, isolated_moves, moves);
            }
            best = Some((a, self.q.clone()));
        }
        // Whether `nearest` has the answer `fast` returns: it makes at least
        // the attempts `fast` makes.
        let mut fast_found = warm_win;
        // Several answers of isolated solutions: attempts in a row since the
        // last that added an answer.
        let patience = match setup.config.tuning.many_patience {
            p if p > 0 && many.is_some() && !redundant_goal => p,
            _ => usize::MAX,
        };
        let mut fruitless = 0;
        // `nearest` of isolated solutions compares the branches that the
        // moves reach from its first answer.
        let wanted = if nearest && isolated_moves { 1 } else { wanted };
        while (found.answers.len() < wanted || (nearest && !fast_found))
            && attempts < self.options.max_attempts
        {
            if (warm_win && wanted == 1) || fruitless >= patience {
                break;
            }
            // The pool entry this attempt starts from.
            let mut entry = None;
            if attempts == 0 {
                self.q.copy_from_slice(start);
                self.clamp(chain);
            } else {
                // Two restarts from the pool for every random one: the pool's
                // nearest entries may all lie in one basin.
                let k = attempts - 1;
                let mut pooled = false;
                if k % 3 != 2 {
                    // `nearest` ranks the pool by travel from the reference
                    // too once it has an answer; until then it makes the
                    // restarts `fast` makes, so that its answers include
                    // the one `fast` returns.
                    let near = (nearest && fast_found).then_some(reference.as_slice());
                    while let Some(i) = self.pool_start(&setup, goal, pool_next == 0, near) {
                        pool_next += 1;
                        if pooled_before.contains(&i) {
                            continue;
                        }
                        // Several answers: skip entries near one found already
                        // (up to whole turns), which would most likely end there.
                        let close = |q: &Vec<f64>| self.wrapped_distance(q, &self.q) < POOL_SPREAD;
                        let near = many.is_some()
                            && (found.answers.iter().any(|(_, q)| close(q))
                                || starts.iter().any(close));
                        if nearest && !fast_found {
                            pooled_before.push(i);
                        }
                        if !near {
                            pooled = true;
                            entry = Some(i);
                            break;
                        }
                    }
                }
                if !pooled {
                    self.random_start(&setup, &mut rng);
                }
                self.clamp(chain);
                if many.is_some() {
                    starts.push(self.q.clone());
                }
            }
            attempts += 1;
            // Attempts of a redundant chain alternate: the free-space graph
            // first (cheap, and polish keeps the exact clearances), then the
            // one with the obstacle bounds, which steers the points around
            // obstacles.
            let with_obstacles = attempts % 2 == 0 && !setup.spheres.is_empty() && redundant_goal;
            // A warm start's previous answer is near the goal: no path.
            let path = !(warm && attempts == 1);
            // Once the search holds the answer `fast` returns, further
            // attempts look for more (several answers, `nearest`): each gets
            // the first attempt's iteration cap, not a doubled one; for
            // several answers of a chain with isolated solutions, in one run.
            let cap = match (fast_found, many.is_some() && !redundant_goal) {
                (false, _) => Cap::Attempt(attempts),
                (true, false) => Cap::Attempt(1),
                (true, true) => Cap::Explore,
            };
            // A warm start's first attempt, and `nearest`'s of isolated
            // solutions where the reference is its start (whose probe from
            // the reference is `fast`'s start probe), begin where polish or
            // that probe has just run; a restart from a pool entry, where the
            // first attempt probed from it with the same probes
            // (`local_probes` changes only those of isolated solutions). A
            // redundant chain's `nearest` polished from the reference with
            // the QP, which can miss what `fast`'s start probe reaches (a
            // probe slides along a limit, and takes more steps): its first
            // attempt makes that probe too.
            let polished = attempts == 1
                && (warm || (nearest && isolated_moves && reference.as_slice() == start));
            let probed = entry.is_some_and(|i| self.pool_probed.contains(&i))
                && (!self.local_probes || redundant_goal);
            // `nearest` keeps the pool probes' answer, that `fast` returns,
            // among its candidates, and goes on to the solve from its start;
            // not where its probe from the reference, `fast`'s start probe,
            // answered (then `fast` makes no pool probe).
            let fast_answered = polished && nearest && isolated_moves && !found.answers.is_empty();
            let pool = match (attempts == 1 && !warm && !self.window_on, nearest) {
                (false, _) => PoolProbes::Off,
                (true, false) => PoolProbes::Answer,
                (true, true) if fast_answered => PoolProbes::Off,
                (true, true) => PoolProbes::Keep,
            };
            let probes = Probes {
                start: !polished && !probed,
                pool,
            };
            let (a, report) = self.attempt(&setup, goal, with_obstacles, path, cap, probes);
            iterations += report.iterations;
            inner += report.inner_iterations;
            let k = if setup.obstacles.is_empty() {
                self.setup.config.tuning.imprecise_attempts
            } else {
                0
            };
            let error = a.position_error + a.orientation_error;
            if a.failures.pose_only() && error <= self.options.approximate_within {
                // The first error of the run again: one more alike attempt;
                // another error starts the count anew.
                let alike = (error - imprecise.1).abs() <= 0.1 * imprecise.1;
                imprecise = if imprecise.0 > 0 && alike {
                    (imprecise.0 + 1, imprecise.1)
                } else {
                    (1, error)
                };
            }
            let had = found.answers.len();
            if a.failures.none() {
                if nearest && !fast_found {
                    // The pool is ranked anew, by travel too.
                    pool_next = 0;
                }
                fast_found = true;
                self.local_probes = nearest;
                let moves = match many {
                    Some(_) => Some((wanted, true)),
                    None => nearest.then_some((usize::MAX, false)),
                };
                let (r, sep) = (&reference, separation);
                self.keep_with_moves(&setup, goal, &a, r, sep, &mut found, isolated_moves, moves);
            }
            // `nearest`: the answer `fast` returns from a pool probe, beside
            // this attempt's own, with its flips and branches as for that.
            if let Some((p, q)) = self.pool_kept.take() {
                if !fast_found {
                    fast_found = true;
                    self.local_probes = nearest;
                }
                let own = std::mem::replace(&mut self.q, q);
                let (r, sep, moves) = (&reference, separation, Some((usize::MAX, false)));
                self.keep_with_moves(&setup, goal, &p, r, sep, &mut found, isolated_moves, moves);
                self.q = own;
            }
            if found.answers.len() > had {
                fruitless = 0;
            } else if !found.answers.is_empty() {
                fruitless += 1;
            }
            if best.as_ref().is_none_or(|(b, _)| a.key() < b.key()) {
                best = Some((a, self.q.clone()));
            }
            let approximate = found.answers.is_empty() && k > 0 && imprecise.0 >= k;
            if approximate || self.deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
        }
        // Later calls that probe outside a search (a path's steps) do not
        // depend on how this one ended.
        self.local_probes = false;
        let time = t0.elapsed();
        let stats = |s: &mut Solution| {
            s.attempts = attempts;
            s.iterations = iterations;
            s.inner_iterations = inner;
            s.warm = warm_win && attempts == 0;
            s.time = time;
            s.setup_time = setup_time;
        };
        if found.answers.is_empty() {
            let (a, q) = best.expect("at least one attempt");
            let mut sol = self.answer(asked, goal, &reference, q, a.failures);
            let approximate = a.failures.pose_only()
                && a.position_error.max(a.orientation_error) <= self.options.approximate_within;
            sol.status = if approximate {
                Status::Approximate
            } else if a.failures.pose() == 0 && a.failures.collision {
                Status::NoCollisionFreeSolution
            } else if a.failures.pose() == 0 && a.failures.rejected {
                Status::Rejected
            } else {
                Status::NotConverged
            };
            self.fill(&mut sol, &a);
            stats(&mut sol);
            return vec![sol];
        }
        // Nearest first, or the most clearance first; `fast` keeps the order
        // found (a stable sort: ties keep it too).
        let travel = |s: &(Attempt, Vec<f64>)| self.distance(&s.1, &reference);
        let wanted_turns = wanted.saturating_sub(found.answers.len());
        let found: Vec<(Attempt, Vec<f64>)> = if many.is_some() {
            let turns = found.turns.into_iter().take(wanted_turns);
            found.answers.into_iter().chain(turns).collect()
        } else {
            found.answers
        };
        let mut order: Vec<usize> = (0..found.len()).collect();
        match prefer {
            Prefer::Fast => {}
            Prefer::Nearest => {
                order.sort_by(|&i, &j| travel(&found[i]).total_cmp(&travel(&found[j])))
            }
            Prefer::Clearance => order.sort_by(|&i, &j| {
                let c = |a: &Attempt| a.clearance.map_or(f64::INFINITY, |c| c.distance);
                c(&found[j].0).total_cmp(&c(&found[i].0))
            }),
        }
        order.truncate(if many.is_some() { wanted } else { 1 });
        let mut out = Vec::with_capacity(order.len());
        for i in order {
            let (a, q) = &found[i];
            let mut sol = self.answer(asked, goal, &reference, q.clone(), a.failures);
            sol.status = Status::Solved;
            self.fill(&mut sol, a);
            stats(&mut sol);
            out.push(sol);
        }
        out
    }

    /// [`Solver::keep`]s the valid answer `a` (in `self.q`) and, with
    /// `moves`, its flips and, where its solutions are `isolated`, its branch
    /// moves (`moves`: [`Solver::keep_branches`]' limit and `combined`); not
    /// those of an isolated answer found before (up to whole turns), which
    /// has had them tried.
    #[allow(clippy::too_many_arguments)]
    fn keep_with_moves(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        a: &Attempt,
        reference: &[f64],
        separation: f64,
        found: &mut Found,
        isolated: bool,
        moves: Option<(usize, bool)>,
    ) {
        let known = isolated && self.found_before(found);
        self.keep(setup, goal, a, reference, separation, found);
        let Some((limit, combined)) = moves.filter(|_| !known) else {
            return;
        };
        self.keep_flips(setup, goal, a, reference, separation, found);
        if isolated {
            self.keep_branches(
                setup, goal, a, reference, separation, found, limit, combined,
            );
        }
    }

    /// Keeps the valid answer `a` (in `self.q`), for [`Prefer::Nearest`]
    /// after sliding it towards the reference (and, where `found` asks, with
    /// each angle at its turn nearest the reference), unless it lies within
    /// `separation` of one found before: among `found.answers`, or where it
    /// is that close to one only up to whole turns of its joints, among
    /// `found.turns`.
    fn keep(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        a: &Attempt,
        reference: &[f64],
        separation: f64,
        found: &mut Found,
    ) {
        let mut a = *a;
        if self.options.prefer == Prefer::Nearest {
            if found.nearest {
                self.nearest_turns(&setup.chain, reference);
            }
            // `nearest` slides only an answer that may become the one
            // returned: sliding shortens the travel along one branch.
            let within = setup.config.tuning.nearest_slide_within;
            if !found.nearest
                || self.distance(&self.q, reference) <= within * self.least_travel(found, reference)
            {
                a = self.slide(setup, goal, a, reference);
            }
        }
        let sep = separation.max(1e-9);
        let all = found.answers.iter().chain(&found.turns);
        if all.clone().any(|(_, q)| self.distance(q, &self.q) < sep) {
            return;
        }
        let turn = separation > 0.0
            && found
                .answers
                .iter()
                .any(|(_, q)| self.wrapped_distance(q, &self.q) < sep);
        let list = if turn {
            &mut found.turns
        } else {
            &mut found.answers
        };
        list.push((a, self.q.clone()));
    }

    /// Slides the valid answer `a` (in `self.q`) of a redundant chain
    /// towards `reference` along the goal's solutions: the move towards the
    /// reference less its part that leaves the solutions to first order
    /// ([`Polisher::along_solutions`]), then a probe back onto the goal,
    /// kept while the answer stays valid and travels less, the move halved
    /// where it does not; at most [`Tuning::nearest_slide_steps`] probes.
    /// The answer, in `self.q`, is returned.
    fn slide(&mut self, setup: &Setup, goal: &Goal, a: Attempt, reference: &[f64]) -> Attempt {
        if !redundant(&setup.chain, goal) || !setup.config.polish {
            return a;
        }
        let mut a = a;
        let mut travel = self.distance(&self.q, reference);
        // A whole move first: along the solutions, to first order, it ends
        // at the least travel.
        let mut step = 1.0;
        let mut at = self.q.clone();
        let mut d = vec![0.0; at.len()];
        for _ in 0..setup.config.tuning.nearest_slide_steps {
            if travel < 1e-9 || step < 1.0 / 64.0 {
                break;
            }
            for ((d, &x), &r) in d.iter_mut().zip(&at).zip(reference) {
                *d = step * (r - x);
            }
            let w = self.options.joint_weights.as_deref();
            self.polisher
                .along_solutions(&setup.chain, goal, &at, w, &mut d);
            for ((q, &x), &d) in self.q.iter_mut().zip(&at).zip(&d) {
                *q = x + d;
            }
            self.clamp(&setup.chain);
            let p = self.probe(setup, goal);
            let f = self.verify(setup, goal, a.report, a.residual, Some(p));
            let t = self.distance(&self.q, reference);
            if f.failures.none() && t < travel {
                (a, travel) = (f, t);
                at.clone_from(&self.q);
            } else {
                step *= 0.5;
            }
        }
        self.q = at;
        a
    }

    /// [`Solver::keep`] for the flips of the valid answer `a` in `self.q`
    /// (which stays).
    fn keep_flips(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        a: &Attempt,
        reference: &[f64],
        separation: f64,
        found: &mut Found,
    ) {
        let answer = self.q.clone();
        self.try_flips(setup, goal, a, |s, f| {
            if f.failures.none() {
                s.keep(setup, goal, &f, reference, separation, found);
            }
            false
        });
        self.q = answer;
    }

    /// Where the goal's solutions are isolated: [`Solver::keep`], with their
    /// flips, for the answers that the branch moves
    /// ([`Tuning::branch_moves`]) reach from the valid answer `a` in
    /// `self.q` (which stays), and from each new answer they give, until
    /// `found` holds `limit` answers. The moves: each far flip and the
    /// mirror, and where `combined`, the mirror with each far flip (more
    /// branches near a singularity, for more probes). The probes step as
    /// wide as any search's.
    #[allow(clippy::too_many_arguments)]
    fn keep_branches(
        &mut self,
        setup: &Setup,
        goal: &Goal,
        a: &Attempt,
        reference: &[f64],
        separation: f64,
        found: &mut Found,
        limit: usize,
        combined: bool,
    ) {
        let answer = self.q.clone();
        let local = std::mem::replace(&mut self.local_probes, false);
        let chain = &setup.chain;
        let move_within = setup.config.tuning.nearest_move_within;
        let mut from = vec![answer.clone()];
        let mut next = 0;
        while next < from.len() && found.answers.len() < limit {
            let q = from[next].clone();
            next += 1;
            let mirrored = self.mirror_of(chain, &q);
            for m in setup.moves(combined) {
                if found.answers.len() >= limit {
                    break;
                }
                if !self.start_move(chain, &q, mirrored.as_deref(), m) {
                    continue;
                }
                self.clamp(chain);
                // `nearest` probes only a start that may win (a probe lands
                // near its start).
                if found.nearest
                    && self.wrapped_distance(&self.q, reference)
                        > move_within * self.least_travel(found, reference)
                {
                    continue;
                }
                let p = self.probe(setup, goal);
                if !p.converged || !self.within_limits(chain) || self.found_before(found) {
                    continue;
                }
                let f = self.verify(setup, goal, a.report, a.residual, Some(p));
                if !f.failures.none() {
                    continue;
                }
                // Only a kept answer gets the moves: one within the
                // separation of another is not kept, and a later probe may
                // land on it again.
                let had = found.answers.len() + found.turns.len();
                self.keep(setup, goal, &f, reference, separation, found);
                if found.answers.len() + found.turns.len() > had {
                    from.push(self.q.clone());
                    self.keep_flips(setup, goal, &f, reference, separation, found);
                }
            }
        }
        self.local_probes = local;
        self.q = answer;
    }

    /// `q` mirrored ([`Chain::mirror`]), where the chain has a mirror there.
    fn mirror_of(&mut self, chain: &Chain, q: &[f64]) -> Option<Vec<f64>> {
        let mut mirrored = q.to_vec();
        chain
            .mirror(&mut mirrored, &mut self.frames)
            .then_some(mirrored)
    }

    /// Sets `self.q` to the start of the branch move `m` from `q`, whose
    /// mirror is `mirrored`; false where the move does not exist.
    fn start_move(&mut self, chain: &Chain, q: &[f64], mirrored: Option<&[f64]>, m: Move) -> bool {
        let base = match (m.mirrored, mirrored) {
            (false, _) => q,
            (true, Some(b)) => b,
            (true, None) => return false,
        };
        self.q.copy_from_slice(base);
        m.flip
            .is_none_or(|j| chain.flip_off(&mut self.q, j, &mut self.frames).is_some())
    }

    /// The least travel from `reference` of `found.answers` (infinite where
    /// there are none).
    fn least_travel(&self, found: &Found, reference: &[f64]) -> f64 {
        let travel = found
            .answers
            .iter()
            .map(|(_, a)| self.distance(a, reference));
        travel.fold(f64::INFINITY, f64::min)
    }

    /// Whether `self.q` lies within [`SAME_BRANCH`] of an answer of `found`,
    /// up to whole turns of its joints.
    fn found_before(&self, found: &Found) -> bool {
        let mut all = found.answers.iter().chain(&found.turns);
        all.any(|(_, q)| self.wrapped_distance(q, &self.q) < SAME_BRANCH)
    }

    /// Takes each angle of `self.q`, of its values whole turns apart, as the
    /// one within the current solve's limits nearest to `reference`: the
    /// same configuration, the least travel.
    fn nearest_turns(&mut self, chain: &Chain, reference: &[f64]) {
        let chain = match &self.windowed {
            Some(w) if self.window_on => w,
            _ => chain,
        };
        for ((q, &r), joint) in self.q.iter_mut().zip(reference).zip(&chain.joints) {
            *q = nearest_turn(*q, r, joint.limits);
        }
    }

    /// Clamps `self.q` into the limits the current solve keeps.
    fn clamp(&mut self, chain: &Chain) {
        match &self.windowed {
            Some(w) if self.window_on => w.clamp(&mut self.q),
            _ => chain.clamp(&mut self.q),
        }
    }

    /// Whether `self.q` keeps the limits of the current solve.
    fn within_limits(&self, chain: &Chain) -> bool {
        let tol = self.setup.config.tuning.limit_tolerance;
        match &self.windowed {
            Some(w) if self.window_on => w.within_limits(&self.q, tol),
            _ => chain.within_limits(&self.q, tol),
        }
    }

    /// The graph for goals of `kind` with the obstacle bounds or without:
    /// the solver's own, or with consistency limits one built for them (once
    /// per solve).
    fn graph_for(&mut self, setup: &Setup, kind: GoalKind, obstacles: bool) -> GraphRef {
        if !self.window_on {
            return GraphRef::Shared;
        }
        if let Some((_, _, g)) = self
            .window_graphs
            .iter()
            .find(|(k, o, _)| *k == kind && *o == obstacles)
        {
            return GraphRef::Window(Arc::clone(g));
        }
        let spheres: &[Sphere] = if obstacles { &setup.spheres } else { &[] };
        let chain = self.windowed.as_ref().expect("a windowed chain");
        let g = Arc::new(Graph::new(chain, kind, spheres, &setup.graph_settings));
        self.window_graphs.push((kind, obstacles, Arc::clone(&g)));
        GraphRef::Window(g)
    }

    /// The answer for configuration `q`: errors against the `goal` solved
    /// and, with a free tool axis, the roll from the `asked` pose.
    fn answer(
        &self,
        asked: &Goal,
        goal: &Goal,
        reference: &[f64],
        q: Vec<f64>,
        failures: Failures,
    ) -> Solution {
        let tip = self.setup.chain.fk(&q);
        let (position_error, orientation_error) = goal.errors(&tip);
        let roll = match (asked, goal) {
            (Goal::Pose(g), Goal::Aim { .. }) => {
                // The tip's x axis in the goal frame, about the goal's z.
                let x = (g.rotation.inverse() * tip.rotation) * nalgebra::Vector3::x();
                Some(x.y.atan2(x.x))
            }
            _ => None,
        };
        Solution {
            status: Status::NotConverged,
            travel: self.distance(&q, reference),
            q,
            position_error,
            orientation_error,
            roll,
            failures,
            clearance: None,
            recovery_residual: 0.0,
            attempts: 0,
            rejections: self.rejections,
            iterations: 0,
            inner_iterations: 0,
            cost: f64::NAN,
            polish: None,
            warm: false,
            start_probe: false,
            pool_probe: None,
            time: std::time::Duration::ZERO,
            setup_time: std::time::Duration::ZERO,
            seed: self.options.seed,
        }
    }

    /// Copies what attempt `a` measured into `sol`.
    fn fill(&self, sol: &mut Solution, a: &Attempt) {
        sol.clearance = a.clearance;
        sol.recovery_residual = a.residual;
        sol.cost = a.report.map_or(0.0, |r| r.cost);
        sol.polish = a.polish;
        sol.start_probe = a.start_probe;
        sol.pool_probe = a.pool_probe;
    }

    /// [`Solver::distance`] with each difference taken up to whole turns,
    /// into (−π, π].
    fn wrapped_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.weighted(a, b, true)
    }

    /// Weighted joint-space distance `√Σ wᵢ (aᵢ − bᵢ)²`.
    pub(super) fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.weighted(a, b, false)
    }

    /// `√Σ wᵢ dᵢ²` of the differences `dᵢ = aᵢ − bᵢ`, up to whole turns
    /// where `wrap` asks.
    fn weighted(&self, a: &[f64], b: &[f64], wrap: bool) -> f64 {
        use std::f64::consts::{PI, TAU};
        let w = self.options.joint_weights.as_deref();
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(i, (x, y))| {
                let d = if wrap {
                    (x - y + PI).rem_euclid(TAU) - PI
                } else {
                    x - y
                };
                w.map_or(1.0, |w| w[i]) * d * d
            })
            .sum::<f64>()
            .sqrt()
    }
}

/// The joint limits within ±`delta` of `reference` (one value: for every
/// joint), intersected with `chain`'s own.
fn window(chain: &Chain, reference: &[f64], delta: &[f64]) -> Vec<Option<Limits>> {
    chain
        .joints
        .iter()
        .zip(reference)
        .enumerate()
        .map(|(i, (j, &r))| {
            let d = delta[if delta.len() == 1 { 0 } else { i }];
            let (mut lo, mut hi) = (r - d, r + d);
            if let Some(l) = j.limits {
                lo = lo.max(l.lower);
                hi = hi.min(l.upper);
            }
            Some(Limits {
                lower: lo,
                upper: hi.max(lo),
            })
        })
        .collect()
}

/// Whether `chain` has more joints than `goal` constrains: only then do its
/// solutions form families that obstacles can push along.
fn redundant(chain: &Chain, goal: &Goal) -> bool {
    let constrained = match (chain.kind, goal) {
        (ChainKind::Planar, Goal::Pose(_)) => 3,
        (ChainKind::Planar, _) => 2,
        (_, Goal::Pose(_)) => 6,
        (_, Goal::Aim { .. }) => 5,
        (_, Goal::Position(_)) => 3,
    };
    chain.dof() > constrained
}

/// How far (metres) `goal` lies beyond what the chain can reach; ≤ 0 when it
/// may be reachable. Beyond reach: farther from the shoulder than the chain
/// is long (for a pose goal, its last joint's origin farther than the links
/// after the first), or, for a planar chain, off its plane by `|z|`.
pub fn unreachable_by(chain: &Chain, goal: &Goal) -> f64 {
    let shoulder = chain.shoulder();
    let mut excess = (goal.point() - shoulder).norm() - chain.reach();
    if let Goal::Pose(g) = goal {
        // The last joint's origin is fixed by a pose goal.
        let last = g * chain.tip.inverse();
        let reach: f64 = chain
            .joints
            .iter()
            .skip(1)
            .map(|j| j.origin.translation.vector.norm())
            .sum();
        let d = (last.translation.vector - shoulder.coords).norm();
        excess = excess.max(d - reach);
    }
    if chain.kind == ChainKind::Planar {
        // A planar chain moves in its base's xy plane only.
        let z = goal.point().z.abs();
        if z > 1e-12 {
            excess = excess.max(z);
        }
    }
    excess
}

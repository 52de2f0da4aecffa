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
//! `attempt` (one attempt: solve, recover, polish, flips, verify); this file
//! holds the solver and its restart loop.

mod attempt;
mod config;
mod solution;
mod starts;

pub use config::{
    Anchors, Config, Continuation, GraphSettings, Options, PolishSettings, Preconditioner, QpMode,
    TrustRegionSettings, Tuning,
};
pub use solution::{Failures, Solution, Status};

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
use crate::robot::{Chain, ChainKind};

use attempt::Attempt;
use starts::Pool;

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
    /// The joints [`Chain::flip`] flips exactly, where an answer in
    /// collision gets its flips tried (none where there are more than
    /// [`MAX_FLIPS`] or without collision checks).
    flips: Vec<usize>,
}

/// Most flippable joints whose flips, alone and combined, are tried on an
/// answer in collision.
const MAX_FLIPS: usize = 3;

impl Setup {
    /// The graph for goals of `kind`, with the obstacle bounds or without.
    fn graph(&self, kind: GoalKind, obstacles: bool) -> &Graph {
        let slot = match kind {
            GoalKind::Pose => 0,
            GoalKind::Position => 1,
            GoalKind::Aim => 2,
        };
        let spheres: &[Sphere] = if obstacles { &self.spheres } else { &[] };
        self.graphs[slot][obstacles as usize]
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

    /// How far a tip pose is from a goal, for choosing starts: the position
    /// error plus [`Setup::closeness_weight`] per radian of orientation error.
    fn closeness(&self, goal: &Goal, tip: &Isometry3<f64>) -> f64 {
        let (pe, oe) = goal.errors(tip);
        pe + self.closeness_weight * oe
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
    /// Start pool entries by closeness to the current goal.
    pool_order: Vec<(f64, usize)>,
    polisher: Polisher,
}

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
        let mut flips = Vec::new();
        if tuning.flips && collision.is_some() {
            flips = chain.flippable();
            if flips.len() > MAX_FLIPS {
                flips.clear();
            }
        }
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
            flips,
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
            pool_order: Vec::new(),
            polisher,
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
    /// [validate](Options::validate); the options in force stay then.
    pub fn set_options(&mut self, options: Options) -> Result<()> {
        options.validate()?;
        self.options = options;
        Ok(())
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

    /// Builds the graphs for goals of `goal`'s kind, and with restarts the
    /// start pool, now rather than on the first solve (so that a timed solve
    /// does not include them).
    pub fn prepare(&self, goal: &Goal) {
        let kind = GoalKind::of(goal);
        self.setup.graph(kind, false);
        self.setup.graph(kind, true);
        if self.options.max_attempts > 1 {
            self.setup.pool();
        }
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

    fn run(&mut self, goal: &Goal, start: &[f64], warm: bool) -> Solution {
        let t0 = Instant::now();
        let setup = Arc::clone(&self.setup);
        let chain = &setup.chain;
        let seed = self.options.seed;
        let excess = unreachable_by(chain, goal);
        if excess > 0.0 {
            return Solution {
                status: Status::Unreachable { excess },
                q: start.to_vec(),
                position_error: f64::NAN,
                orientation_error: f64::NAN,
                failures: Failures {
                    position: true,
                    ..Failures::default()
                },
                clearance: None,
                recovery_residual: 0.0,
                attempts: 0,
                iterations: 0,
                inner_iterations: 0,
                cost: f64::NAN,
                polish: None,
                warm: false,
                time: t0.elapsed(),
                seed,
            };
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut best: Option<(Attempt, Vec<f64>)> = None;
        let (mut iterations, mut inner) = (0, 0);
        let mut attempts = 0;
        // Alike imprecise attempts, and the pose error of the first of them.
        let mut imprecise = (0usize, f64::INFINITY);
        let mut warm_win = false;
        if warm && self.setup.config.polish {
            self.q.copy_from_slice(start);
            let polish = self.polish(&setup, goal);
            let a = self.verify(&setup, goal, None, 0.0, Some(polish));
            warm_win = a.failures.none() && polish.converged;
            best = Some((a, self.q.clone()));
        }
        while !warm_win && attempts < self.options.max_attempts {
            if attempts == 0 {
                self.q.copy_from_slice(start);
                chain.clamp(&mut self.q);
            } else {
                // Two restarts from the pool for every random one: the pool's
                // nearest entries may all lie in one basin.
                let k = attempts - 1;
                if k % 3 == 2 || !self.pool_start(&setup, goal, k - k / 3) {
                    self.random_start(&setup, &mut rng);
                }
            }
            attempts += 1;
            // Attempts of a redundant chain alternate: the free-space graph
            // first (cheap, and polish keeps the exact clearances), then the
            // one with the obstacle bounds, which steers the points around
            // obstacles.
            let with_obstacles =
                attempts % 2 == 0 && !setup.spheres.is_empty() && redundant(chain, goal);
            // A warm start's previous answer is near the goal: no path.
            let path = !(warm && attempts == 1);
            let (a, report) = self.attempt(&setup, goal, with_obstacles, path);
            iterations += report.iterations;
            inner += report.inner_iterations;
            // With polish, keep trying until an answer is also precise, or
            // until enough attempts say it cannot be.
            let done = a.failures.none() && a.polish.is_none_or(|p| p.converged);
            let k = if setup.obstacles.is_empty() {
                self.setup.config.tuning.imprecise_attempts
            } else {
                0
            };
            let error = a.position_error + a.orientation_error;
            if a.failures.none() && !done {
                // The first error of the run again: one more alike attempt;
                // another error starts the count anew.
                let alike = (error - imprecise.1).abs() <= 0.1 * imprecise.1;
                imprecise = if imprecise.0 > 0 && alike {
                    (imprecise.0 + 1, imprecise.1)
                } else {
                    (1, error)
                };
            }
            let done = done || (k > 0 && imprecise.0 >= k);
            if best.as_ref().is_none_or(|(b, _)| a.key() < b.key()) {
                best = Some((a, self.q.clone()));
            }
            if done || self.options.time_budget.is_some_and(|b| t0.elapsed() >= b) {
                break;
            }
        }
        let (a, q) = best.expect("at least one attempt");
        let status = if a.failures.none() {
            Status::Solved
        } else if a.failures.pose() == 0 {
            Status::NoCollisionFreeSolution
        } else {
            Status::NotConverged
        };
        Solution {
            status,
            q,
            position_error: a.position_error,
            orientation_error: a.orientation_error,
            failures: a.failures,
            clearance: a.clearance,
            recovery_residual: a.residual,
            attempts,
            iterations,
            inner_iterations: inner,
            cost: a.report.map_or(0.0, |r| r.cost),
            polish: a.polish,
            warm: warm_win,
            time: t0.elapsed(),
            seed,
        }
    }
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

//! The pipeline: graph → Riemannian solve → recovery → checks, as one
//! reusable [`Solver`].
//!
//! A solver is built once per robot and obstacle set and reused for many
//! goals: its graphs are built on first use of a goal kind and shared between
//! clones (`Arc`), its buffers live in the solver, and a solve allocates
//! little. Numerical outcomes are a [`Status`], never an error.

use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::graph::{Edge, GoalKind, Graph, GraphSettings, Sphere};
use crate::recover;
use crate::riemannian::{self, Anchors, Cost, Report, TrustRegionSettings, Workspace};
use crate::robot::Chain;
use crate::scene::Goal;

/// Settings of the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Fixed or free anchors in the Riemannian solve.
    pub anchors: Anchors,
    /// The trust-region solver's settings.
    pub trust_region: TrustRegionSettings,
    /// The point model's settings.
    pub graph: GraphSettings,
    /// Largest position error of a success, metres.
    pub position_tolerance: f64,
    /// Largest orientation error of a success, radians.
    pub orientation_tolerance: f64,
    /// Slack allowed on joint limits, radians.
    pub limit_tolerance: f64,
    /// Most attempts per goal (the first from the start configuration, the
    /// others from random configurations within limits).
    pub max_attempts: usize,
    /// Wall-clock budget per goal over all attempts.
    pub time_budget: Option<Duration>,
    /// Seed of the random restarts.
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            anchors: Anchors::Fixed,
            trust_region: TrustRegionSettings::default(),
            graph: GraphSettings::default(),
            position_tolerance: 0.01,
            orientation_tolerance: 0.01,
            limit_tolerance: 1e-9,
            max_attempts: 1,
            time_budget: None,
            seed: 0,
        }
    }
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Every check passed.
    Solved,
    /// The goal is provably out of reach, by `excess` metres.
    Unreachable {
        /// How far beyond the chain's reach the goal lies.
        excess: f64,
    },
    /// The budget was spent without an answer that passes every check.
    NotConverged,
}

impl Status {
    /// The status as the CLI and JSON print it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::Unreachable { .. } => "unreachable",
            Status::NotConverged => "not_converged",
        }
    }
}

/// Which checks an answer failed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Failures {
    /// Position error above tolerance.
    pub position: bool,
    /// Orientation error above tolerance.
    pub orientation: bool,
    /// A joint outside its limits.
    pub limits: bool,
}

impl Failures {
    /// Whether every check passed.
    pub fn none(&self) -> bool {
        !(self.position || self.orientation || self.limits)
    }

    fn count(&self) -> usize {
        self.position as usize + self.orientation as usize + self.limits as usize
    }
}

/// The answer to one goal: the best attempt, checked by forward kinematics.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Outcome.
    pub status: Status,
    /// Joint angles of the best attempt.
    pub q: Vec<f64>,
    /// Position error by forward kinematics, metres.
    pub position_error: f64,
    /// Orientation error by forward kinematics (full rotation angle), radians.
    pub orientation_error: f64,
    /// Checks the best attempt failed.
    pub failures: Failures,
    /// Largest misfit of a body in the recovery, metres.
    pub recovery_residual: f64,
    /// Attempts made.
    pub attempts: usize,
    /// Trust-region iterations over all attempts.
    pub iterations: usize,
    /// Final cost of the best attempt's Riemannian solve.
    pub cost: f64,
    /// Wall-clock time of the whole solve.
    pub time: Duration,
    /// Seed of the random restarts.
    pub seed: u64,
}

struct Model {
    chain: Chain,
    spheres: Vec<Sphere>,
    graph_settings: GraphSettings,
    graphs: [OnceLock<Graph>; 3],
}

impl Model {
    fn graph(&self, kind: GoalKind) -> &Graph {
        let slot = match kind {
            GoalKind::Pose => 0,
            GoalKind::Position => 1,
            GoalKind::Aim => 2,
        };
        self.graphs[slot]
            .get_or_init(|| Graph::new(&self.chain, kind, &self.spheres, &self.graph_settings))
    }
}

/// Reusable inverse-kinematics solver for one chain (see the module docs).
#[derive(Clone)]
pub struct Solver {
    model: Arc<Model>,
    /// The pipeline's settings.
    pub settings: Settings,
    ws: Workspace,
    x: Vec<f64>,
    target: Vec<f64>,
    extra: Vec<Edge>,
    frames: Vec<Isometry3<f64>>,
    q: Vec<f64>,
}

impl Solver {
    /// A solver for `chain` in free space.
    pub fn new(chain: Chain, settings: Settings) -> Solver {
        let n = chain.dof();
        let model = Model {
            chain,
            spheres: Vec::new(),
            graph_settings: settings.graph.clone(),
            graphs: Default::default(),
        };
        Solver {
            model: Arc::new(model),
            settings,
            ws: Workspace::default(),
            x: Vec::new(),
            target: Vec::new(),
            extra: Vec::new(),
            frames: vec![Isometry3::identity(); n + 1],
            q: vec![0.0; n],
        }
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.model.chain
    }

    /// The distance graph for goals of `kind` (built on first use).
    pub fn graph(&self, kind: GoalKind) -> &Graph {
        self.model.graph(kind)
    }

    /// Builds the graph for goals of `goal`'s kind now rather than on the
    /// first solve (so that a timed solve does not include it).
    pub fn prepare(&self, goal: &Goal) {
        self.model.graph(GoalKind::of(goal));
    }

    /// Solves for `goal` starting from the zero configuration.
    pub fn solve(&mut self, goal: &Goal) -> Solution {
        let zero = vec![0.0; self.chain().dof()];
        self.solve_from(goal, &zero)
    }

    /// Solves for `goal`, the first attempt starting from `start`.
    pub fn solve_from(&mut self, goal: &Goal, start: &[f64]) -> Solution {
        let t0 = Instant::now();
        let model = Arc::clone(&self.model);
        let chain = &model.chain;
        let mut rng = ChaCha8Rng::seed_from_u64(self.settings.seed);
        let mut best: Option<Solution> = None;
        let mut iterations = 0;
        let excess = unreachable_by(chain, goal);
        if excess > 0.0 {
            return Solution {
                status: Status::Unreachable { excess },
                q: start.to_vec(),
                position_error: f64::NAN,
                orientation_error: f64::NAN,
                failures: Failures {
                    position: true,
                    orientation: false,
                    limits: false,
                },
                recovery_residual: 0.0,
                attempts: 0,
                iterations: 0,
                cost: f64::NAN,
                time: t0.elapsed(),
                seed: self.settings.seed,
            };
        }
        let mut attempt = 0;
        while attempt < self.settings.max_attempts.max(1) {
            if attempt == 0 {
                self.q.copy_from_slice(start);
                chain.clamp(&mut self.q);
            } else {
                chain.random_config_into(&mut rng, &mut self.q);
            }
            attempt += 1;
            let (report, residual) = self.attempt(&model, goal);
            iterations += report.iterations;
            let tip = chain.fk(&self.q);
            let (pe, oe) = goal.errors(&tip);
            let failures = Failures {
                position: !(pe <= self.settings.position_tolerance),
                orientation: !(oe <= self.settings.orientation_tolerance),
                limits: !chain.within_limits(&self.q, self.settings.limit_tolerance),
            };
            let better = best.as_ref().is_none_or(|b| {
                (failures.count(), pe + oe)
                    < (b.failures.count(), b.position_error + b.orientation_error)
            });
            if better {
                best = Some(Solution {
                    status: if failures.none() {
                        Status::Solved
                    } else {
                        Status::NotConverged
                    },
                    q: self.q.clone(),
                    position_error: pe,
                    orientation_error: oe,
                    failures,
                    recovery_residual: residual,
                    attempts: 0,
                    iterations: 0,
                    cost: report.cost,
                    time: Duration::ZERO,
                    seed: self.settings.seed,
                });
            }
            if failures.none() {
                break;
            }
            if self.settings.time_budget.is_some_and(|b| t0.elapsed() >= b) {
                break;
            }
        }
        let mut sol = best.expect("at least one attempt");
        sol.attempts = attempt;
        sol.iterations = iterations;
        sol.time = t0.elapsed();
        sol
    }

    /// One Riemannian solve from `self.q`, recovered into `self.q`.
    fn attempt(&mut self, model: &Model, goal: &Goal) -> (Report, f64) {
        let chain = &model.chain;
        let graph = model.graph(GoalKind::of(goal));
        let len = graph.len() * graph.dim;
        self.x.resize(len, 0.0);
        self.target.resize(len, 0.0);
        graph.points_at(chain, &self.q, &mut self.frames, &mut self.x);
        graph.place_anchors(chain, goal, &mut self.target);
        let anchors = self.settings.anchors;
        self.extra.clear();
        // Both variants start with the anchors at their known places.
        graph.place_anchors(chain, goal, &mut self.x);
        if anchors == Anchors::Free {
            graph.anchor_edges(&self.target, &mut self.extra);
        }
        let cost = Cost {
            graph,
            extra: &self.extra,
        };
        let report = riemannian::solve(
            &cost,
            anchors,
            &mut self.x,
            &mut self.ws,
            &self.settings.trust_region,
        );
        if anchors == Anchors::Free {
            recover::align_anchors(graph, &mut self.x, &self.target);
        }
        let residual = recover::recover(chain, graph, goal, &self.x, &mut self.q, &mut self.frames);
        // The bounds hold up to the solver's tolerance; the answer must hold
        // exactly (forward kinematics then judges the clamped angles).
        chain.clamp(&mut self.q);
        (report, residual)
    }
}

/// How far (metres) `goal` lies beyond what the chain can reach; ≤ 0 when it
/// may be reachable.
pub fn unreachable_by(chain: &Chain, goal: &Goal) -> f64 {
    let shoulder = chain.shoulder();
    let tip_excess = (goal.position() - shoulder).norm() - chain.reach();
    let mut excess = tip_excess;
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
    excess
}

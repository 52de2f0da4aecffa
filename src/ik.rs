//! The pipeline as one reusable [`Solver`]: graph → Riemannian solve →
//! recovery → polish → verification, restarting until an answer passes every
//! check or the budget is spent.
//!
//! A solver is built once per robot and obstacle set and reused for many
//! goals: its graphs are built on first use of a goal kind and shared between
//! clones (`Arc`), its buffers live in the solver. Cloning a solver for
//! another thread is cheap. Numerical outcomes are a [`Status`], never an
//! error; every reported success is checked by forward kinematics, the joint
//! limits and, with obstacles, parry's exact distances.

use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::collision::{self, Clearance, CollisionModel, CollisionSettings, Other};
use crate::continuation::GoalPath;
use crate::graph::{Edge, GoalKind, Graph, GraphSettings, Sphere};
use crate::polish::{ContactSource, PolishReport, PolishSettings, Polisher};
use crate::recover;
use crate::riemannian::{self, Anchors, Cost, Report, TrustRegionSettings, Workspace};
use crate::robot::{Chain, ChainKind};
use crate::scene::{Goal, Obstacle};

/// Settings of the pipeline. Graph, collision and start-pool settings (and
/// the margin the pool keeps) are read when the solver is built; the rest at
/// every solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Fixed or free anchors in the Riemannian solve.
    pub anchors: Anchors,
    /// The trust-region solver's settings.
    pub trust_region: TrustRegionSettings,
    /// The point model's settings.
    pub graph: GraphSettings,
    /// Put the obstacles into the distance model (lower bounds on link
    /// points); without it they are only checked afterwards. Used only where
    /// the chain has more joints than the goal constrains: a non-redundant
    /// arm's solutions are isolated, which the bounds cannot move, only
    /// surround with local minima (measured on the UR10 in the bundled
    /// icosahedron scene: 14.5 attempts a goal with the bounds, 8.9 without).
    pub obstacle_model: bool,
    /// Radius (metres) of the balls that cover boxes and capsules in the
    /// distance model, at the least.
    pub cover_radius: f64,
    /// Most balls covering one obstacle: a large box gets larger balls (the
    /// distance model is then more cautious near it; parry and polish stay
    /// exact).
    pub max_cover_balls: usize,
    /// Polish the recovered angles with the QP.
    pub polish: bool,
    /// With polish on, the Riemannian solve hands over once its cost (model
    /// units) is below this.
    pub polish_handoff: f64,
    /// With polish on, try recovery and polish every this many trust-region
    /// iterations, and stop the solve once that gives a precise answer
    /// (0: only at the end). Every iteration measured best in free space
    /// (against every fifth, both with limit weight 0.4: UR10 with random
    /// limits 83.7 → 85.0 % of goals, the Panda 84.0 → 86.6 %, one attempt,
    /// 1000 trials).
    pub polish_probe: usize,
    /// `polish_probe` among obstacles, where a probe also queries parry:
    /// every second iteration (against every iteration: 12 % less time on
    /// the reference scenes, as many goals solved).
    pub polish_probe_among_obstacles: usize,
    /// Most steps of such a probe (closed-form steps only, no QP).
    pub polish_probe_steps: usize,
    /// With probes and more than one attempt, an attempt in free space stops
    /// when `stall_window` iterations leave the cost above this fraction of
    /// what it was (a local minimum: the next start gets the budget; among
    /// obstacles [`Settings::stall_ratio_among_obstacles`]). A stalled
    /// attempt's angles get a probe, and the full polish only where the probe
    /// ends within [`Settings::stall_polish_within`] of the goal. Measured
    /// with callgrind against 0.9 and 5 iterations with the full polish on
    /// every stalled attempt: 47 % less work on six arms of the free-space
    /// suite, 35 % on the UR10 scenes and the reference scenes; one goal of
    /// the PUMA 560's 1000 (two joints within 0.07 rad of their limits) is no
    /// longer solved precisely.
    pub stall_ratio: f64,
    /// `stall_ratio` among obstacles, where a probe also queries parry:
    /// 0.75 (against 0.8, counted with callgrind: 7 % less work on the UR10
    /// and reference scenes, 6 % on the Panda and iiwa14 scenes, every goal
    /// solved within 50 attempts; 0.7 saves 9–11 % but leaves one goal of
    /// the reference Panda icosahedron unsolved in 50 attempts, 0.6 and 0.5
    /// more).
    pub stall_ratio_among_obstacles: f64,
    /// See `stall_ratio`.
    pub stall_window: usize,
    /// Pose error (metres, and radians) within which a stalled attempt's
    /// probe is followed by the full polish (see `stall_ratio`).
    pub stall_polish_within: f64,
    /// Try the flips of an answer that reaches the goal but collides (the
    /// elbow or wrist flipped: the same tip pose, another arm shape; see
    /// [`Chain::flip`]), on chains with at most three flippable joints, every
    /// combination of them. An answer's flips cost a few forward-kinematics
    /// and parry queries, an attempt a few hundred.
    pub flips: bool,
    /// Which chains follow a path of goals from the start's tip pose to the
    /// goal before they solve for the goal itself (see
    /// [`continuation`](crate::continuation)), in free space and not from a
    /// warm start's previous answer. Among obstacles the path's goals take no
    /// account of them; there the bundled and reference scenes solved every
    /// goal either way, the Panda's more slowly with the path.
    pub continuation: Continuation,
    /// Turn about the first joint's axis, from the start's tip to the goal,
    /// beyond which an attempt follows the path (radians; 0: wherever the tip
    /// turns at all and is more than one stage away — a tip or goal on the
    /// axis never turns). A start that faces its goal gains little from the
    /// path: with a gate of 0, the free-space suite's redundant arms (from
    /// the solver's own start, which faces the goal) solve a few more goals
    /// at the first attempt (the Panda 86.8 → 89.8 %) in 1.5–2.7 times the
    /// time.
    pub continuation_gate: f64,
    /// Most stages of that path (the goal itself is the last).
    pub continuation_stages: usize,
    /// Longest move of the goal's position per stage, as a fraction of the
    /// chain's reach.
    pub continuation_step: f64,
    /// Largest turn of the goal's orientation per stage, radians.
    pub continuation_turn: f64,
    /// Most trust-region iterations per stage before the goal moves on
    /// (they count towards the attempt's budget, of which all stages
    /// together take at most half).
    pub continuation_iterations: usize,
    /// Cost (model units) at which a stage ends and the goal moves on.
    pub continuation_tolerance: f64,
    /// The polish step's settings (its margin is replaced by `margin`).
    pub polish_settings: PolishSettings,
    /// Collision geometry settings.
    pub collision: CollisionSettings,
    /// Clearance every link must keep from every obstacle (metres).
    pub margin: f64,
    /// Largest position error of a success, metres.
    pub position_tolerance: f64,
    /// Largest orientation error of a success, radians.
    pub orientation_tolerance: f64,
    /// Slack allowed on joint limits, radians.
    pub limit_tolerance: f64,
    /// Most attempts per goal: the first from the start configuration, the
    /// others from the [start pool](Settings::start_pool), nearest to the
    /// goal first, with every third restart (and all once the pool is used
    /// up) from a random collision-free configuration within limits.
    pub max_attempts: usize,
    /// In free space with polish on, stop once this many attempts have
    /// passed every check but polish could not make them precise, each with
    /// a pose error (metres plus radians) within 10 % of the first of them —
    /// a goal just beyond reach or the limits, which no attempt reaches
    /// exactly; the best is the answer. Attempts that fail a check may come
    /// between; an imprecise attempt with another error starts the count
    /// anew. 0: try every attempt. Not among obstacles, where such an attempt
    /// is more often one that polish could not move past an obstacle, and
    /// another start does better.
    pub imprecise_attempts: usize,
    /// Size of the start pool: collision-free configurations within limits,
    /// drawn once per solver with a fixed seed (by [`Solver::prepare`], else
    /// on the first restart) and
    /// tried as restarts in order of how close their tip comes to the goal
    /// (0: random restarts only).
    pub start_pool: usize,
    /// Most random draws spent filling the start pool (where the free space
    /// is small, the pool stays smaller).
    pub start_pool_draws: usize,
    /// Wall-clock budget per goal over all attempts (`None`: attempts only).
    /// A budget that runs out makes the outcome depend on the machine's
    /// speed; attempts alone keep it deterministic.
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
            obstacle_model: true,
            cover_radius: 0.1,
            max_cover_balls: 24,
            polish: true,
            polish_handoff: 3e-3,
            polish_probe: 1,
            polish_probe_among_obstacles: 2,
            polish_probe_steps: 20,
            stall_ratio: 0.8,
            stall_ratio_among_obstacles: 0.75,
            stall_window: 3,
            stall_polish_within: 0.01,
            flips: true,
            continuation: Continuation::RedundantArms,
            continuation_gate: std::f64::consts::FRAC_PI_4,
            continuation_stages: 8,
            continuation_step: 0.2,
            continuation_turn: std::f64::consts::FRAC_PI_4,
            continuation_iterations: 25,
            continuation_tolerance: 1e-2,
            polish_settings: PolishSettings::default(),
            collision: CollisionSettings::default(),
            margin: 0.0,
            position_tolerance: 0.01,
            orientation_tolerance: 0.01,
            limit_tolerance: 1e-9,
            max_attempts: 20,
            imprecise_attempts: 3,
            start_pool: 256,
            start_pool_draws: 20_000,
            time_budget: None,
            seed: 0,
        }
    }
}

impl Settings {
    /// The Riemannian solve and recovery alone, one attempt: the paper's
    /// method.
    pub fn edm_only() -> Settings {
        Settings {
            polish: false,
            max_attempts: 1,
            ..Settings::default()
        }
    }
}

/// Which chains follow a [goal path](crate::continuation) from the start's
/// tip pose before they solve for the goal itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Continuation {
    /// None: every attempt solves for the goal straight away.
    Off,
    /// Revolute arms with more joints than the goal constrains (the Panda and
    /// the KUKA iiwa 14 with pose goals, any arm of four or more joints with
    /// a position goal).
    #[default]
    RedundantArms,
    /// Every chain with more joints than the goal constrains, the built-in
    /// planar and spherical chains too.
    Redundant,
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Every check passed: pose, limits and (with obstacles) clearance.
    Solved,
    /// The goal is provably out of reach, by `excess` metres.
    Unreachable {
        /// How far beyond the chain's reach the goal lies.
        excess: f64,
    },
    /// The budget was spent; the best attempt reaches the goal within limits
    /// but collides (its clearance is reported).
    NoCollisionFreeSolution,
    /// The budget was spent without an attempt that reaches the goal within
    /// limits.
    NotConverged,
}

impl Status {
    /// The status as the CLI and JSON print it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::Unreachable { .. } => "unreachable",
            Status::NoCollisionFreeSolution => "no_collision_free_solution",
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
    /// Clearance below the margin.
    pub collision: bool,
}

impl Failures {
    /// Whether every check passed.
    pub fn none(&self) -> bool {
        !(self.position || self.orientation || self.limits || self.collision)
    }

    /// The failed checks by name.
    pub fn names(&self) -> Vec<&'static str> {
        [
            (self.position, "position"),
            (self.orientation, "orientation"),
            (self.limits, "limits"),
            (self.collision, "collision"),
        ]
        .iter()
        .filter(|f| f.0)
        .map(|f| f.1)
        .collect()
    }

    /// Only the collision check failed.
    fn collision_only(&self) -> bool {
        self.collision && self.pose() == 0
    }

    fn pose(&self) -> usize {
        self.position as usize + self.orientation as usize + self.limits as usize
    }
}

/// The answer to one goal: the best attempt, checked by forward kinematics
/// (and parry, with obstacles).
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
    /// Smallest clearance of the best attempt and between what (`None`
    /// without obstacles).
    pub clearance: Option<Clearance>,
    /// Largest misfit of a body in the recovery, metres.
    pub recovery_residual: f64,
    /// Attempts made.
    pub attempts: usize,
    /// Trust-region iterations over all attempts.
    pub iterations: usize,
    /// Inner (conjugate-gradient) iterations over all attempts.
    pub inner_iterations: usize,
    /// Final cost of the best attempt's Riemannian solve (model units).
    pub cost: f64,
    /// What polish did on the best attempt, if it ran.
    pub polish: Option<PolishReport>,
    /// Whether the answer came from polishing the start alone (warm start).
    pub warm: bool,
    /// Wall-clock time of the whole solve.
    pub time: Duration,
    /// Seed of the random restarts.
    pub seed: u64,
}

struct Model {
    chain: Chain,
    obstacles: Vec<Obstacle>,
    spheres: Vec<Sphere>,
    collision: Option<CollisionModel>,
    warnings: Vec<String>,
    graph_settings: GraphSettings,
    /// Per goal kind: the graph with the obstacles, and the one without.
    graphs: [[OnceLock<Graph>; 2]; 3],
    /// Size and draw budget of the start pool, and the clearance its
    /// configurations keep (the margin when the solver was built).
    pool_size: (usize, usize),
    pool_margin: f64,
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

/// Collision-free configurations within limits and their tip poses.
struct Pool {
    /// `tips.len()` configurations of `dof` angles each, one after another.
    q: Vec<f64>,
    tips: Vec<Isometry3<f64>>,
}

impl Model {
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

    /// The start pool (drawn on first use; the same on every thread).
    fn pool(&self) -> &Pool {
        let margin = self.pool_margin;
        self.pool.get_or_init(|| {
            let chain = &self.chain;
            let (size, draws) = self.pool_size;
            let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_9001);
            let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
            let mut q = vec![0.0; chain.dof()];
            let mut pool = Pool {
                q: Vec::with_capacity(size * chain.dof()),
                tips: Vec::with_capacity(size),
            };
            for _ in 0..draws {
                if pool.tips.len() >= size {
                    break;
                }
                chain.random_config_into(&mut rng, &mut q);
                chain.body_frames(&q, &mut frames);
                if self.clear(&frames, margin) {
                    pool.q.extend_from_slice(&q);
                    pool.tips.push(chain.tip_pose(&frames));
                }
            }
            pool
        })
    }
}

impl Model {
    /// Whether the chain at body poses `frames` keeps `margin` from every
    /// obstacle (true without obstacles).
    fn clear(&self, frames: &[Isometry3<f64>], margin: f64) -> bool {
        self.collision.as_ref().is_none_or(|col| {
            col.clearance(&self.chain, frames)
                .is_none_or(|c| c.distance >= margin)
        })
    }

    /// How far a tip pose is from a goal, for choosing starts: the position
    /// error plus [`Model::closeness_weight`] per radian of orientation error.
    fn closeness(&self, goal: &Goal, tip: &Isometry3<f64>) -> f64 {
        let (pe, oe) = goal.errors(tip);
        pe + self.closeness_weight * oe
    }
}

/// Reusable inverse-kinematics solver for one chain and obstacle set (see the
/// module docs).
///
/// ```
/// use edmik::{Chain, Goal, Settings, Solver, Status};
/// let chain = Chain::planar(5);
/// let goal = Goal::Pose(chain.fk(&[0.3, -0.2, 0.5, 0.1, -0.4]));
/// let mut solver = Solver::new(chain, Settings::default());
/// let sol = solver.solve(&goal);
/// assert_eq!(sol.status, Status::Solved);
/// assert!(sol.position_error < 1e-6);
/// ```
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

/// What one attempt produced.
struct Attempt {
    failures: Failures,
    position_error: f64,
    orientation_error: f64,
    clearance: Option<Clearance>,
    report: Option<Report>,
    residual: f64,
    polish: Option<PolishReport>,
}

impl Attempt {
    /// Sort key: fewer pose failures, then no collision, then a converged
    /// polish, then smaller error, then more clearance.
    fn key(&self) -> (usize, bool, bool, f64, f64) {
        (
            self.failures.pose(),
            self.failures.collision,
            self.polish.is_some_and(|p| !p.converged),
            self.position_error + self.orientation_error,
            -self.clearance.map_or(0.0, |c| c.distance),
        )
    }
}

impl Solver {
    /// A solver for `chain` in free space.
    pub fn new(chain: Chain, settings: Settings) -> Solver {
        Solver::with_obstacles(chain, &[], settings)
    }

    /// A solver for `chain` among `obstacles` (base frame). Links without
    /// usable collision geometry get a capsule (see
    /// [`collision::resolve_colliders`]); [`Solver::warnings`] names them.
    pub fn with_obstacles(mut chain: Chain, obstacles: &[Obstacle], settings: Settings) -> Solver {
        let n = chain.dof();
        let checks = !obstacles.is_empty() || settings.collision.self_collision;
        let mut warnings = Vec::new();
        let mut collision = None;
        if checks {
            let fell_back = collision::resolve_colliders(&mut chain, &settings.collision);
            if !fell_back.is_empty() {
                warnings.push(format!(
                    "links without usable collision geometry were given a capsule of radius {} m: {}",
                    settings.collision.default_radius,
                    fell_back.join(", ")
                ));
            }
            collision = Some(CollisionModel::new(&chain, obstacles, &settings.collision));
        }
        let spheres = if settings.obstacle_model {
            obstacles
                .iter()
                .flat_map(|o| cover(o, settings.cover_radius, settings.max_cover_balls))
                .map(|(center, radius)| Sphere { center, radius })
                .collect()
        } else {
            Vec::new()
        };
        let polisher = Polisher::new(&chain);
        let mut flips = Vec::new();
        if settings.flips && collision.is_some() {
            flips = chain.flippable();
            if flips.len() > MAX_FLIPS {
                flips.clear();
            }
        }
        let mut graph_settings = settings.graph.clone();
        graph_settings.margin += settings.margin;
        let model = Model {
            obstacles: obstacles.to_vec(),
            spheres,
            collision,
            warnings,
            graph_settings,
            graphs: Default::default(),
            pool_size: (settings.start_pool, settings.start_pool_draws),
            pool_margin: settings.margin,
            pool: OnceLock::new(),
            closeness_weight: 0.3 * chain.reach() / std::f64::consts::PI,
            flips,
            chain,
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
            q_start: vec![0.0; n],
            x_aligned: Vec::new(),
            q_polish: Vec::new(),
            q_flip: Vec::new(),
            pool_order: Vec::new(),
            polisher,
        }
    }

    /// The chain (with its resolved collision geometry).
    pub fn chain(&self) -> &Chain {
        &self.model.chain
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.model.obstacles
    }

    /// Warnings from building the solver (links that fell back to capsules).
    pub fn warnings(&self) -> &[String] {
        &self.model.warnings
    }

    /// The distance graph for goals of `kind` (built on first use).
    pub fn graph(&self, kind: GoalKind) -> &Graph {
        self.model.graph(kind, !self.model.spheres.is_empty())
    }

    /// Builds the graphs for goals of `goal`'s kind, and with restarts the
    /// start pool, now rather than on the first solve (so that a timed solve
    /// does not include them).
    pub fn prepare(&self, goal: &Goal) {
        let kind = GoalKind::of(goal);
        self.model.graph(kind, false);
        self.model.graph(kind, true);
        if self.settings.max_attempts > 1 {
            self.model.pool();
        }
    }

    /// Names a clearance: `link ↔ obstacle i` or `link ↔ link`.
    pub fn describe(&self, c: &Clearance) -> String {
        let links = &self.model.chain.links;
        match c.other {
            Other::Obstacle(i) => format!("{} ↔ obstacle {i}", links[c.link].name),
            Other::Link(j) => format!("{} ↔ {}", links[c.link].name, links[j].name),
        }
    }

    /// Smallest clearance at configuration `q` (`None` with nothing to check).
    pub fn clearance(&mut self, q: &[f64]) -> Option<Clearance> {
        let model = &self.model;
        let col = model.collision.as_ref()?;
        model.chain.body_frames(q, &mut self.frames);
        col.clearance(&model.chain, &self.frames)
    }

    /// Solves for `goal`, starting from [`Solver::start_for`] it.
    pub fn solve(&mut self, goal: &Goal) -> Solution {
        let start = self.start_for(goal);
        self.solve_from(goal, &start)
    }

    /// The default first start for `goal`.
    ///
    /// In free space: of a few candidate configurations, the one whose tip
    /// pose comes closest to the goal. Every candidate has each limited joint
    /// at the middle of its range (others at 0), the second to fourth joints
    /// turned by −π/4, 0 or +π/4 (clamped into the limits; 27 candidates on
    /// arms), and the first joint turned so that the tip faces the goal.
    /// Closeness is the position error plus `0.3 · reach / π` per radian of
    /// orientation error. A few microseconds on a 7-joint arm; the joints
    /// beyond the fourth are not recomputed per candidate.
    ///
    /// Among obstacles: the [neutral](Chain::neutral) configuration with the
    /// first joint turned to face the goal (there the first attempt from the
    /// closest candidate solved fewer goals on most bundled and reference
    /// scenes).
    pub fn start_for(&self, goal: &Goal) -> Vec<f64> {
        let chain = self.chain();
        let n = chain.dof();
        let grid = self.model.obstacles.is_empty();
        let mut base: Vec<f64> = if grid {
            chain
                .joints
                .iter()
                .map(|j| j.limits.map_or(0.0, |l| l.mid()))
                .collect()
        } else {
            chain.neutral()
        };
        // Joints 0..varied change per candidate; the rest of the chain, from
        // the frame after joint `varied - 1` to the tip, does not.
        let varied = n.min(4);
        let mut frames = vec![Isometry3::identity(); n + 1];
        chain.body_frames(&base, &mut frames);
        let distal = frames[varied].inverse() * chain.tip_pose(&frames);
        let tip_at = |q: &[f64]| {
            let mut f = Isometry3::identity();
            for (j, &t) in chain.joints.iter().zip(&q[..varied]) {
                f = f * j.origin * UnitQuaternion::from_axis_angle(&j.axis, t);
            }
            f * distal
        };
        let first = &chain.joints[0];
        let axis = first.axis.into_inner();
        let perp = |v: Vector3<f64>| v - axis * axis.dot(&v);
        let target = perp((first.origin.inverse() * goal.position()).coords);
        let mut best = (f64::INFINITY, base.clone());
        let mid = base.clone();
        let candidates = if grid {
            3usize.pow(varied.saturating_sub(1) as u32)
        } else {
            1
        };
        for code in 0..candidates {
            base.copy_from_slice(&mid);
            let mut c = code;
            // Digits of `code`, base 3: 0, −π/4 or +π/4 (code 0: no turn).
            for t in &mut base[1..varied] {
                *t += [0.0, -1.0, 1.0][c % 3] * std::f64::consts::FRAC_PI_4;
                c /= 3;
            }
            chain.clamp(&mut base);
            // Face the goal: turn the first joint by the angle between the
            // tip and the goal about its axis.
            let tip = first.origin.inverse() * Point3::from(tip_at(&base).translation.vector);
            let now = perp(tip.coords);
            if now.norm() > 1e-9 && target.norm() > 1e-9 {
                base[0] += axis.dot(&now.cross(&target)).atan2(now.dot(&target));
                chain.clamp(&mut base);
            }
            let score = self.model.closeness(goal, &tip_at(&base));
            if score < best.0 {
                best = (score, base.clone());
            }
        }
        best.1
    }

    /// Solves for `goal`, the first attempt starting from `start` (one angle
    /// per joint; panics otherwise).
    pub fn solve_from(&mut self, goal: &Goal, start: &[f64]) -> Solution {
        self.run(goal, start, false)
    }

    /// Warm start for a planner tracking a moving goal: polishes `previous`
    /// (an earlier answer, for a nearby goal; one angle per joint) towards
    /// `goal` first, and runs the full pipeline from `previous` only if that
    /// answer fails a check or is not precise.
    pub fn track(&mut self, goal: &Goal, previous: &[f64]) -> Solution {
        self.run(goal, previous, true)
    }

    fn run(&mut self, goal: &Goal, start: &[f64], warm: bool) -> Solution {
        let t0 = Instant::now();
        let model = Arc::clone(&self.model);
        let chain = &model.chain;
        assert_eq!(start.len(), chain.dof(), "one start angle per joint");
        let seed = self.settings.seed;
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
        if warm && self.settings.polish {
            self.q.copy_from_slice(start);
            let polish = self.polish(&model, goal);
            let a = self.verify(&model, goal, None, 0.0, Some(polish));
            warm_win = a.failures.none() && polish.converged;
            best = Some((a, self.q.clone()));
        }
        while !warm_win && attempts < self.settings.max_attempts.max(1) {
            if attempts == 0 {
                self.q.copy_from_slice(start);
                chain.clamp(&mut self.q);
            } else {
                // Two restarts from the pool for every random one: the pool's
                // nearest entries may all lie in one basin.
                let k = attempts - 1;
                if k % 3 == 2 || !self.pool_start(&model, goal, k - k / 3) {
                    self.random_start(&model, &mut rng);
                }
            }
            attempts += 1;
            // Attempts of a redundant chain alternate: the free-space graph
            // first (cheap, and polish keeps the exact clearances), then the
            // one with the obstacle bounds, which steers the points around
            // obstacles.
            let with_obstacles =
                attempts % 2 == 0 && !model.spheres.is_empty() && redundant(chain, goal);
            // A warm start's previous answer is near the goal: no path.
            let path = !(warm && attempts == 1);
            let (a, report) = self.attempt(&model, goal, with_obstacles, path);
            iterations += report.iterations;
            inner += report.inner_iterations;
            // With polish, keep trying until an answer is also precise, or
            // until enough attempts say it cannot be.
            let done = a.failures.none() && a.polish.is_none_or(|p| p.converged);
            let k = if model.obstacles.is_empty() {
                self.settings.imprecise_attempts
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
            if done || self.settings.time_budget.is_some_and(|b| t0.elapsed() >= b) {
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

    /// A restart from the start pool into `self.q`: its `k`-th closest entry
    /// to `goal` (`k` from 0; the entries are ranked when `k` is 0). False
    /// once the pool is used up.
    fn pool_start(&mut self, model: &Model, goal: &Goal, k: usize) -> bool {
        if model.pool_size.0 == 0 {
            return false;
        }
        let pool = model.pool();
        if k == 0 {
            self.pool_order.clear();
            self.pool_order.extend(
                pool.tips
                    .iter()
                    .enumerate()
                    .map(|(i, tip)| (model.closeness(goal, tip), i)),
            );
            // Ties keep the pool's order: deterministic.
            self.pool_order.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let Some(&(_, i)) = self.pool_order.get(k) else {
            return false;
        };
        let n = model.chain.dof();
        self.q.copy_from_slice(&pool.q[i * n..(i + 1) * n]);
        true
    }

    /// A random configuration within limits into `self.q`: the first of a few
    /// draws that is collision-free, else the last draw.
    fn random_start(&mut self, model: &Model, rng: &mut ChaCha8Rng) {
        let chain = &model.chain;
        for _ in 0..16 {
            chain.random_config_into(rng, &mut self.q);
            if model.collision.is_none() {
                return;
            }
            chain.body_frames(&self.q, &mut self.frames);
            if model.clear(&self.frames, self.settings.margin) {
                return;
            }
        }
    }

    /// One attempt from `self.q`: the Riemannian solve, recovery, polish and
    /// verification, the answer left in `self.q`. With polish on, the solve
    /// runs in chunks of `polish_probe` iterations and hands over as soon as
    /// the recovered angles polish to a precise, verified answer. `path`:
    /// whether the solve may follow a goal path first.
    fn attempt(
        &mut self,
        model: &Model,
        goal: &Goal,
        obstacles: bool,
        path: bool,
    ) -> (Attempt, Report) {
        let chain = &model.chain;
        let graph = model.graph(GoalKind::of(goal), obstacles);
        let len = graph.len() * graph.dim;
        self.x.resize(len, 0.0);
        self.target.resize(len, 0.0);
        graph.points_at(chain, &self.q, &mut self.frames, &mut self.x);
        // Both variants start with the anchors at their known places.
        self.anchor_at(graph, chain, goal, true);
        let anchors = self.settings.anchors;
        self.q_start.clone_from(&self.q);
        let mut tr = self.settings.trust_region.clone();
        let polish = self.settings.polish;
        let strict = tr.cost_tolerance;
        if polish {
            tr.cost_tolerance = tr.cost_tolerance.max(self.settings.polish_handoff);
        }
        let budget = tr.max_iterations;
        let (probe, stall_ratio) = if model.obstacles.is_empty() {
            (self.settings.polish_probe, self.settings.stall_ratio)
        } else {
            (
                self.settings.polish_probe_among_obstacles,
                self.settings.stall_ratio_among_obstacles,
            )
        };
        let chunk = if polish && probe > 0 { probe } else { budget };
        let restarts = self.settings.max_attempts > 1;
        let give_up = restarts && !redundant(chain, goal);
        let mut total: Option<Report> = None;
        // Iterations and cost where the current stall window began.
        let mut mark = (0, f64::INFINITY);
        if let Some((path, stages)) = path.then(|| self.goal_path(model, goal)).flatten() {
            total = Some(self.follow(graph, chain, goal, &path, stages, &tr));
        }
        loop {
            let used = total.map_or(0, |t| t.iterations);
            tr.max_iterations = chunk.min(budget.saturating_sub(used));
            let cost = Cost {
                graph,
                extra: &self.extra,
            };
            let report = riemannian::solve(&cost, anchors, &mut self.x, &mut self.ws, &tr);
            tr.initial_radius = report.radius;
            let sum = total.map_or(report, |t| t.then(report));
            total = Some(sum);
            // A window of iterations that hardly lowers the cost is a local
            // minimum: give the budget to the next start instead.
            let mut stalled = false;
            if sum.iterations >= mark.0 + self.settings.stall_window.max(1) {
                stalled = chunk < budget && restarts && report.cost > stall_ratio * mark.1;
                mark = (sum.iterations, report.cost);
            }
            let finished =
                stalled || report.stop != riemannian::Stop::Iterations || sum.iterations >= budget;
            // Recover into a copy of the point set: with free anchors the
            // alignment must not disturb the solve's own coordinates.
            self.x_aligned.clone_from(&self.x);
            if anchors == Anchors::Free {
                recover::align_anchors(graph, &mut self.x_aligned, &self.target);
            }
            self.q.clone_from(&self.q_start);
            let residual = recover::recover(
                chain,
                graph,
                goal,
                &self.x_aligned,
                &mut self.q,
                &mut self.frames,
            );
            // The bounds hold up to the solver's tolerance; the answer must
            // hold exactly (forward kinematics then judges the clamped angles).
            chain.clamp(&mut self.q);
            // A probe is a cheap polish (no QP, few steps); the last try is
            // the full one.
            if !finished && polish {
                let saved = self.q.clone();
                let p = self.probe(model, goal);
                if p.converged {
                    let a = self.verify(model, goal, Some(sum), residual, Some(p));
                    let a = self.flipped(model, goal, a);
                    // A non-redundant chain's precise answer in collision
                    // ends the attempt too where another follows: the next
                    // start costs less than going on from here (a redundant
                    // one's solve may still move along its solutions).
                    if a.failures.none() || a.failures.collision_only() && give_up {
                        return (a, sum);
                    }
                }
                self.q = saved;
                continue;
            }
            // A stalled solve sits in a local minimum, and the next start
            // follows: a probe judges it, and the full polish runs only where
            // the probe comes near the goal (see `Settings::stall_ratio`).
            let near = self.settings.stall_polish_within;
            let polished = polish.then(|| match stalled.then(|| self.probe(model, goal)) {
                Some(p) if p.converged || p.position_error > near || p.orientation_error > near => {
                    p
                }
                _ => self.polish(model, goal),
            });
            let a = self.verify(model, goal, Some(sum), residual, polished);
            let a = self.flipped(model, goal, a);
            // Handed over too early: polish could not finish from there, so
            // the solve goes on to its own tolerance.
            let early = report.stop == riemannian::Stop::Cost
                && tr.cost_tolerance > strict
                && sum.iterations < budget;
            // An answer that only collides stays one there.
            let precise = a.failures.none() && polished.is_none_or(|p| p.converged);
            if early && !precise && !(a.failures.collision_only() && restarts) {
                tr.cost_tolerance = strict;
                continue;
            }
            return (a, sum);
        }
    }

    /// The goal path an attempt from `self.q` follows first, and its
    /// stages, if any: in free space where the settings ask for one, the
    /// start's tip must turn about the first joint's axis by more than the
    /// gate, and it is more than one stage away from `goal`.
    fn goal_path(&mut self, model: &Model, goal: &Goal) -> Option<(GoalPath, usize)> {
        let chain = &model.chain;
        let on = match self.settings.continuation {
            Continuation::Off => false,
            Continuation::RedundantArms => chain.kind == ChainKind::Arm && redundant(chain, goal),
            Continuation::Redundant => redundant(chain, goal),
        };
        if !on || !model.obstacles.is_empty() || self.settings.continuation_stages < 2 {
            return None;
        }
        chain.body_frames(&self.q, &mut self.frames);
        let first = &chain.joints[0];
        let path = GoalPath::new(
            Point3::from(first.origin.translation.vector),
            first.origin.rotation * first.axis,
            &chain.tip_pose(&self.frames),
            goal,
        );
        let s = &self.settings;
        let stages = path.stages(
            s.continuation_step * chain.reach(),
            s.continuation_turn,
            s.continuation_stages,
        );
        (path.turn().abs() > s.continuation_gate && stages > 1).then_some((path, stages))
    }

    /// Puts the anchors at `goal`: in `self.target`, in the free variant's
    /// anchor edges, and in the point set `self.x` with fixed anchors or
    /// where `into_x` asks.
    fn anchor_at(&mut self, graph: &Graph, chain: &Chain, goal: &Goal, into_x: bool) {
        let free = self.settings.anchors == Anchors::Free;
        graph.place_anchors(chain, goal, &mut self.target);
        if !free || into_x {
            graph.place_anchors(chain, goal, &mut self.x);
        }
        self.extra.clear();
        if free {
            graph.anchor_edges(&self.target, &mut self.extra);
        }
    }

    /// Solves for the goals of the first `stages - 1` of `stages` stages
    /// along `path`, each from the answer to the one before, and puts the
    /// anchors back at `goal`. The iterations spent, in a report.
    fn follow(
        &mut self,
        graph: &Graph,
        chain: &Chain,
        goal: &Goal,
        path: &GoalPath,
        stages: usize,
        tr: &TrustRegionSettings,
    ) -> Report {
        let anchors = self.settings.anchors;
        let mut stage_tr = tr.clone();
        stage_tr.cost_tolerance = self.settings.continuation_tolerance;
        // At most half the attempt's budget; the rest is the goal's own.
        let cap = tr.max_iterations / 2;
        let mut total: Option<Report> = None;
        for k in 1..stages {
            let used = total.map_or(0, |t| t.iterations);
            stage_tr.max_iterations = self.settings.continuation_iterations.min(cap - used);
            // Fixed anchors move with the stage's goal; free ones start there
            // and then follow their known distances.
            self.anchor_at(graph, chain, &path.at(k as f64 / stages as f64), k == 1);
            let cost = Cost {
                graph,
                extra: &self.extra,
            };
            let report = riemannian::solve(&cost, anchors, &mut self.x, &mut self.ws, &stage_tr);
            total = Some(total.map_or(report, |t| t.then(report)));
            if total.is_some_and(|t| t.iterations >= cap) {
                break;
            }
        }
        self.anchor_at(graph, chain, goal, false);
        total.expect("a path of at least two stages")
    }

    /// An answer `a` (in `self.q`) that reaches the goal but collides: its
    /// flips, single ones first, then pairs, then all three, and the first
    /// of them that passes every check replaces it (in `self.q`); else `a`
    /// stays. `self.frames` is left at the last flip tried.
    fn flipped(&mut self, model: &Model, goal: &Goal, a: Attempt) -> Attempt {
        if !a.failures.collision_only() || model.flips.is_empty() {
            return a;
        }
        self.q_flip.clone_from(&self.q);
        let all = 1usize << model.flips.len();
        let masks = (1..=model.flips.len())
            .flat_map(|k| (1..all).filter(move |m| m.count_ones() as usize == k));
        for mask in masks {
            self.q.clone_from(&self.q_flip);
            let mut exact = true;
            for (bit, &j) in model.flips.iter().enumerate() {
                if mask >> bit & 1 == 1 {
                    exact &= model.chain.flip(&mut self.q, j, &mut self.frames);
                }
            }
            // Limits first: they cost no parry query.
            if exact
                && model
                    .chain
                    .within_limits(&self.q, self.settings.limit_tolerance)
            {
                let f = self.verify(model, goal, a.report, a.residual, a.polish);
                if f.failures.none() {
                    return f;
                }
            }
        }
        self.q.clone_from(&self.q_flip);
        a
    }

    /// A cheap polish of `self.q`: the closed-form steps only, at most
    /// `polish_probe_steps` of them, without contact constraints (parry judges
    /// the answer; against probes with them: 10 % less work on the Panda and
    /// iiwa14 scenes, as many or fewer attempts).
    fn probe(&mut self, model: &Model, goal: &Goal) -> PolishReport {
        let mut ps = self.settings.polish_settings.clone();
        ps.qp = crate::polish::QpMode::Never;
        ps.max_steps = self.settings.polish_probe_steps;
        self.polish_with(model, goal, ps, false)
    }

    /// Polishes `self.q` towards `goal` with the QP. A non-redundant chain
    /// polishes without contacts first; where that lands in collision from a
    /// clear start, it polishes again with them, so that polish never trades
    /// a clear answer for one in collision (UR10 in the bundled cube,
    /// icosahedron and reference scenes: 2.5× less work for the same
    /// success than with contacts throughout).
    fn polish(&mut self, model: &Model, goal: &Goal) -> PolishReport {
        let ps = self.settings.polish_settings.clone();
        if model.collision.is_none() || redundant(&model.chain, goal) {
            return self.polish_with(model, goal, ps, true);
        }
        let (chain, margin) = (&model.chain, self.settings.margin);
        self.q_polish.clone_from(&self.q);
        let report = self.polish_with(model, goal, ps.clone(), false);
        chain.body_frames(&self.q, &mut self.frames);
        if model.clear(&self.frames, margin) {
            return report;
        }
        chain.body_frames(&self.q_polish, &mut self.frames);
        if !model.clear(&self.frames, margin) {
            return report;
        }
        self.q.clone_from(&self.q_polish);
        self.polish_with(model, goal, ps, true)
    }

    /// Polishes `self.q` with `ps` (its margin replaced by the solver's), the
    /// contacts as constraints or not. Probes and the first polish of a
    /// non-redundant chain leave them out: its solution is isolated, polish
    /// cannot steer it past an obstacle, and parry judges where it lands.
    fn polish_with(
        &mut self,
        model: &Model,
        goal: &Goal,
        mut ps: PolishSettings,
        contacts: bool,
    ) -> PolishReport {
        ps.margin = self.settings.margin;
        let contacts = model
            .collision
            .as_ref()
            .filter(|_| contacts)
            .map(|c| c as &dyn ContactSource);
        self.polisher
            .polish(&model.chain, goal, &mut self.q, contacts, &ps)
    }

    /// Checks `self.q` by forward kinematics, limits and parry.
    fn verify(
        &mut self,
        model: &Model,
        goal: &Goal,
        report: Option<Report>,
        residual: f64,
        polish: Option<PolishReport>,
    ) -> Attempt {
        let chain = &model.chain;
        chain.body_frames(&self.q, &mut self.frames);
        let (pe, oe) = goal.errors(&chain.tip_pose(&self.frames));
        let clearance = model
            .collision
            .as_ref()
            .and_then(|c| c.clearance(chain, &self.frames));
        // NaN fails every check.
        let above = |x: f64, tol: f64| x.is_nan() || x > tol;
        let failures = Failures {
            position: above(pe, self.settings.position_tolerance),
            orientation: above(oe, self.settings.orientation_tolerance),
            limits: !chain.within_limits(&self.q, self.settings.limit_tolerance),
            collision: clearance
                .is_some_and(|c| c.distance.is_nan() || c.distance < self.settings.margin),
        };
        Attempt {
            failures,
            position_error: pe,
            orientation_error: oe,
            clearance,
            report,
            residual,
            polish,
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

/// Balls covering `obstacle`: of radius `radius` or, where that would take
/// more than `most` balls, larger.
fn cover(obstacle: &Obstacle, radius: f64, most: usize) -> Vec<(nalgebra::Point3<f64>, f64)> {
    let mut r = radius;
    loop {
        let balls = obstacle.covering_spheres(r);
        if balls.len() <= most.max(1) || r > 1e3 {
            return balls;
        }
        r *= 1.25;
    }
}

/// How far (metres) `goal` lies beyond what the chain can reach; ≤ 0 when it
/// may be reachable.
pub fn unreachable_by(chain: &Chain, goal: &Goal) -> f64 {
    let shoulder = chain.shoulder();
    let mut excess = (goal.position() - shoulder).norm() - chain.reach();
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

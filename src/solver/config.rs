//! What a solver is built with ([`Config`], research knobs in [`Tuning`]) and
//! what each solve may change ([`Options`]).
//!
//! A [`Config`] is fixed when the [`Solver`](super::Solver) is built: the
//! distance graphs, the collision model and the start pool depend on it, so a
//! built solver only lends it out to read. [`Options`] may change between
//! solves through [`Solver::set_options`](super::Solver::set_options). Both
//! are validated: a value that makes no sense is an [`Error`] naming the
//! field, never clamped silently.
//!
//! Defaults: the library's [`Options::default`] makes up to 50 attempts with
//! no wall-clock budget, so answers do not depend on the machine's speed;
//! scene files (and the command line running them) make up to 50 attempts
//! within 50 ms a goal.

use std::time::Duration;

pub use crate::graph::GraphSettings;
pub use crate::polish::{PolishSettings, QpMode};
pub use crate::riemannian::{Anchors, Preconditioner, TrustRegionSettings};

use crate::collision::CollisionSettings;
use crate::error::{Error, MAX_LENGTH, Result};
use crate::goal::Goal;

/// What a solver is built with: fixed for its life.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Clearance every link keeps from every obstacle, metres. Default 0.
    pub margin: f64,
    /// Also keep non-adjacent links clear of each other. Default off.
    pub self_collision: bool,
    /// Radius of the capsule given to a link without usable collision
    /// geometry, metres. Default 0.05.
    pub fallback_link_radius: f64,
    /// Polish the recovered angles with the QP (exact pose, limits and
    /// linearised clearance). Default on.
    pub polish: bool,
    /// Put the obstacles into the distance model as lower bounds on link
    /// points (redundant chains only); off: they are only checked afterwards.
    /// Default on.
    pub obstacle_model: bool,
    /// Anchors (base, goal, obstacles) fixed, or free variables on the
    /// quotient manifold as in the paper. Default fixed.
    pub anchors: Anchors,
    /// Which chains follow a goal path from the start's tip pose before they
    /// solve for the goal (see [`goal_path`](crate::goal_path)). Default
    /// [`Continuation::RedundantArms`].
    pub continuation: Continuation,
    /// Size of the start pool: collision-free configurations within limits,
    /// drawn once per solver with a fixed seed and tried as restarts, nearest
    /// to the goal first (0: random restarts only). Default 256.
    pub start_pool: usize,
    /// Research knobs, with defaults measured on the project's suites.
    pub tuning: Tuning,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            margin: 0.0,
            self_collision: false,
            fallback_link_radius: 0.05,
            polish: true,
            obstacle_model: true,
            anchors: Anchors::Fixed,
            continuation: Continuation::RedundantArms,
            start_pool: 256,
            tuning: Tuning::default(),
        }
    }
}

impl Config {
    /// The paper's method alone: the Riemannian solve and recovery, without
    /// polish (pair it with one attempt, `Options { max_attempts: 1, .. }`).
    pub fn edm_only() -> Config {
        Config {
            polish: false,
            ..Config::default()
        }
    }

    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<()> {
        non_negative("config.margin", self.margin)?;
        if self.margin > MAX_LENGTH {
            return Err(invalid("config.margin", self.margin, "at most 1e6 m"));
        }
        positive("config.fallback_link_radius", self.fallback_link_radius)?;
        self.tuning.validate()
    }

    /// The collision geometry settings this config asks for.
    pub(crate) fn collision(&self) -> CollisionSettings {
        CollisionSettings {
            default_radius: self.fallback_link_radius,
            self_collision: self.self_collision,
        }
    }
}

/// Which chains follow a [goal path](crate::goal_path) from the start's tip
/// pose before they solve for the goal itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Continuation {
    /// None: every attempt solves for the goal straight away (after its
    /// probe from the start, [`Tuning::start_probe`]).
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

/// Research knobs of the pipeline. Their defaults are what the project's
/// suites measured best (`docs/method.md` gives the measurements); a user
/// rarely needs to change them.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuning {
    /// The trust-region solver's settings.
    pub trust_region: TrustRegionSettings,
    /// The point model's settings (axis length, sample spacing, limit
    /// weight and lever).
    pub graph: GraphSettings,
    /// The polish step's settings (its margin is replaced by
    /// [`Config::margin`]).
    pub polish: PolishSettings,
    /// Smallest radius of the balls covering boxes and capsules in the
    /// distance model, metres. Default 0.1.
    pub cover_radius: f64,
    /// Most balls covering one obstacle; a larger one gets larger balls.
    /// Default 24.
    pub max_cover_balls: usize,
    /// With polish on, the Riemannian solve hands over to polish once its
    /// cost (model units) is below this. Default 3e-3.
    pub polish_handoff: f64,
    /// With polish on, probe (recover and polish cheaply) every this many
    /// trust-region iterations in free space and stop once a probe gives a
    /// precise answer (0: only at the end; the probe from the start,
    /// [`Tuning::start_probe`], runs either way). Default 1.
    pub polish_probe: usize,
    /// `polish_probe` among obstacles. Default 2.
    pub polish_probe_among_obstacles: usize,
    /// Most closed-form steps of a probe (no QP). Default 25 (measured
    /// against 6–40 in docs/profile.md).
    pub polish_probe_steps: usize,
    /// Largest step of a probe on each joint (radians, the box trust region
    /// of [`PolishSettings::trust_radius`]) where the chain's solutions for
    /// the goal are isolated; a redundant chain's probes keep `polish`'s, as
    /// do those of [`Prefer::Nearest`]'s attempts once it holds the answer
    /// [`Prefer::Fast`] returns. Probes far from an answer walk at this
    /// step. Default 0.5 (against 0.2–1.6 in docs/profile.md).
    pub probe_trust_radius: f64,
    /// With probes and more than one attempt, an attempt in free space stops
    /// when `stall_window` iterations leave its cost above this fraction of
    /// what it was (a local minimum; the next start gets the budget).
    /// Default 0.8.
    pub stall_ratio: f64,
    /// `stall_ratio` among obstacles. Default 0.75.
    pub stall_ratio_among_obstacles: f64,
    /// With probes and more than one attempt, most trust-region iterations
    /// the first attempt in free space spends on its goal (after its goal
    /// path) before the next start gets the budget; each further attempt
    /// may spend twice as many as the one before, until the search has a
    /// valid answer: the attempts that look for more (several answers,
    /// `nearest`) get this cap each, and for several answers of a chain
    /// with isolated solutions spend it in one run, judged by one probe
    /// (0: no cap; why 4, and why so for those: docs/method.md, "Capped
    /// attempts"). Default 4.
    pub attempt_iterations: usize,
    /// `attempt_iterations` among obstacles, where an attempt's later
    /// iterations steer the points around them. Default 0 (no cap).
    pub attempt_iterations_among_obstacles: usize,
    /// Iterations over which the stall rule compares the cost. Default 3.
    pub stall_window: usize,
    /// Pose error (metres, and radians) within which a stalled attempt's
    /// probe is followed by the full polish. Default 0.01.
    pub stall_polish_within: f64,
    /// Try the flips of an answer that reaches the goal but collides (see
    /// [`Chain::flip`](crate::Chain::flip)), on chains with at most three
    /// flippable joints. Default on.
    pub flips: bool,
    /// Flips off by at most this fraction of the reach
    /// ([`Chain::flippable_within`](crate::Chain::flippable_within)) are
    /// tried too, each followed by a probe back onto the goal; 0: exact
    /// flips only. Default 0.01.
    pub flip_tolerance: f64,
    /// Where the chain's solutions for the goal are isolated,
    /// [`Solver::solve_many`](super::Solver::solve_many) and
    /// [`Prefer::Nearest`] look for an answer's other branches from the
    /// answer itself: each flip beyond `flip_tolerance`
    /// ([`Chain::flip`](crate::Chain::flip): a UR's wrist) and the
    /// [mirror](crate::Chain::mirror) (an arm's other shoulder), and for
    /// `solve_many` the mirror followed by each far flip, each followed by
    /// a probe back onto the goal, and so on from every new answer they
    /// give (with polish on); docs/method.md, "Branch moves". Default on.
    pub branch_moves: bool,
    /// An attempt that stalls or reaches its cap off the goal tries the
    /// branch moves of its recovered angles (each far flip, the mirror, and
    /// the mirror with each far flip, each followed by a probe) before the
    /// next start: most first attempts that end beside the goal with a
    /// stretched elbow on a UR arm then solve, and some that end at a joint
    /// limit (docs/profile.md, "Escape moves"). Default on.
    pub escape_moves: bool,
    /// Where the solutions are isolated, an answer that reaches the goal
    /// but collides, and none of whose flips is clear, tries its branch
    /// moves (each far flip, the mirror, the mirror with each far flip,
    /// each followed by a probe, and the flips of each answer they reach)
    /// before the next start: among the icosahedron's spheres, where most
    /// of a UR10 goal's branches collide, 98 of 100 goals are solved by
    /// the first attempt, 92 without (docs/profile.md, "Collision moves";
    /// the test `ur10_answers_in_collision_…` in tests/solver.rs). Needs
    /// `branch_moves`. Default on.
    pub collision_moves: bool,
    /// With polish on, an attempt that does not follow a goal path first
    /// probes from its start itself, and returns that answer, with no
    /// trust-region iteration, where it passes every check (parry's too): a
    /// start already in the goal's basin for polish needs no point model
    /// (docs/profile.md, "A probe from the start"). The paper table turns it
    /// off, to time the method itself. Default on.
    pub start_probe: bool,
    /// With polish and [`Tuning::start_probe`] on: where the first
    /// attempt's probe from its start finds no answer (or, for `nearest`,
    /// its polish from the reference), it probes from this many
    /// entries of the start pool, the nearest the goal by tip closeness
    /// first, and returns the first answer that passes every check, before
    /// its solve (which then runs from its start as before): one start's
    /// basin misses goals that a few others' catch (docs/profile.md, "Probes
    /// from the start pool"). Not in [`Solver::track`](super::Solver::track)'s
    /// search (its answer stays beside the previous one), nor within
    /// [`Options::consistency`](super::Options::consistency)'s window (the
    /// pool spans the whole joint ranges).
    /// [`Prefer::Nearest`](super::Prefer::Nearest) makes them and keeps
    /// their answer among its candidates (the one `fast` returns), but goes
    /// on to its solve: its first answer, whose branches it compares, comes
    /// from its reference's basin. The probes stop where
    /// [`Options::time_budget`] runs out. 0: none. Default 64.
    pub pool_probes: usize,
    /// Where the chain's solutions for the goal are isolated,
    /// [`Solver::solve_many`](super::Solver::solve_many) ends its search once
    /// this many attempts in a row after its first answer have added none (a
    /// pose with fewer branches than asked for; 0: every attempt of the
    /// budget). Default 8.
    pub many_patience: usize,
    /// Turn about the first joint's axis, from the start's tip to the goal,
    /// beyond which an attempt follows the goal path, radians (0: wherever
    /// the tip turns). Default π/4.
    pub continuation_gate: f64,
    /// Most stages of the goal path (the goal itself is the last). Default 8.
    pub continuation_stages: usize,
    /// Longest move of the goal's position per stage, as a fraction of the
    /// chain's reach. Default 0.2.
    pub continuation_step: f64,
    /// Largest turn of the goal's orientation per stage, radians. Default
    /// π/4.
    pub continuation_turn: f64,
    /// Most trust-region iterations per stage (all stages together take at
    /// most half an attempt's budget). Default 25.
    pub continuation_iterations: usize,
    /// Cost (model units) at which a stage ends. Default 1e-2.
    pub continuation_tolerance: f64,
    /// Slack allowed on joint limits, radians. Default 1e-9.
    pub limit_tolerance: f64,
    /// In free space with polish on, stop once this many attempts end
    /// within limits but outside the tolerance with alike pose errors
    /// (within 10 % of the first of them): a goal just beyond what the chain
    /// reaches exactly. The best is the answer, reported
    /// [`Approximate`](super::Status::Approximate) (0: try every attempt).
    /// Default 0.
    pub imprecise_attempts: usize,
    /// With [`Prefer::Nearest`], the valid answers collected (from a polish
    /// from the reference, the attempts [`Prefer::Fast`] makes, then the
    /// pool's entries nearest the reference; each answer's flips count)
    /// before the nearest of them is returned. Where the solutions are
    /// isolated and `branch_moves` is on, the answers the moves reach are
    /// compared instead. Default 3.
    pub nearest_answers: usize,
    /// With [`Prefer::Nearest`], most probes spent sliding each answer of a
    /// redundant chain towards the reference along the goal's solutions.
    /// Default 5.
    pub nearest_slide_steps: usize,
    /// With [`Prefer::Nearest`], an answer is slid only where its travel is
    /// at most this multiple of the least travel of the answers kept before
    /// it (the first always is; a large number: every one). Default 1.5.
    pub nearest_slide_within: f64,
    /// With [`Prefer::Nearest`] where the goal's solutions are isolated, a
    /// branch move is probed only where its start (up to whole turns) travels
    /// at most this multiple of the least travel of the answers kept before:
    /// a probe lands near its start. Default 1.2 (a large number: every
    /// move).
    pub nearest_move_within: f64,
    /// Most random draws spent filling the start pool. Default 20,000.
    pub start_pool_draws: usize,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            trust_region: TrustRegionSettings::default(),
            graph: GraphSettings::default(),
            polish: PolishSettings::default(),
            cover_radius: 0.1,
            max_cover_balls: 24,
            polish_handoff: 3e-3,
            polish_probe: 1,
            polish_probe_among_obstacles: 2,
            polish_probe_steps: 25,
            probe_trust_radius: 0.5,
            stall_ratio: 0.8,
            stall_ratio_among_obstacles: 0.75,
            stall_window: 3,
            attempt_iterations: 4,
            attempt_iterations_among_obstacles: 0,
            stall_polish_within: 0.01,
            flips: true,
            flip_tolerance: 0.01,
            branch_moves: true,
            escape_moves: true,
            collision_moves: true,
            start_probe: true,
            pool_probes: 64,
            many_patience: 8,
            continuation_gate: std::f64::consts::FRAC_PI_4,
            continuation_stages: 8,
            continuation_step: 0.2,
            continuation_turn: std::f64::consts::FRAC_PI_4,
            continuation_iterations: 25,
            continuation_tolerance: 1e-2,
            limit_tolerance: 1e-9,
            imprecise_attempts: 0,
            nearest_answers: 3,
            nearest_slide_steps: 5,
            nearest_slide_within: 1.5,
            nearest_move_within: 1.2,
            start_pool_draws: 20_000,
        }
    }
}

impl Tuning {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<()> {
        let tr = &self.trust_region;
        non_negative("tuning.trust_region.cost_tolerance", tr.cost_tolerance)?;
        non_negative(
            "tuning.trust_region.gradient_tolerance",
            tr.gradient_tolerance,
        )?;
        positive("tuning.trust_region.initial_radius", tr.initial_radius)?;
        positive("tuning.trust_region.max_radius", tr.max_radius)?;
        fraction("tuning.trust_region.accept_ratio", tr.accept_ratio)?;
        fraction("tuning.trust_region.shrink", tr.shrink)?;
        positive("tuning.trust_region.expand", tr.expand)?;
        positive("tuning.trust_region.cg_kappa", tr.cg_kappa)?;
        positive("tuning.trust_region.cg_theta", tr.cg_theta)?;
        non_negative(
            "tuning.trust_region.preconditioner_shift",
            tr.preconditioner_shift,
        )?;
        let g = &self.graph;
        if let Some(l) = g.axis_length {
            positive("tuning.graph.axis_length", l)?;
        }
        non_negative("tuning.graph.margin", g.margin)?;
        positive("tuning.graph.sample_spacing", g.sample_spacing)?;
        positive("tuning.graph.limit_weight", g.limit_weight)?;
        if let Some(l) = g.limit_lever {
            positive("tuning.graph.limit_lever", l)?;
        }
        let p = &self.polish;
        positive("tuning.polish.tolerance", p.tolerance)?;
        non_negative("tuning.polish.damping", p.damping)?;
        positive("tuning.polish.trust_radius", p.trust_radius)?;
        non_negative("tuning.polish.influence", p.influence)?;
        non_negative("tuning.polish.stall_progress", p.stall_progress)?;
        positive("tuning.probe_trust_radius", self.probe_trust_radius)?;
        positive("tuning.cover_radius", self.cover_radius)?;
        at_least_one("tuning.max_cover_balls", self.max_cover_balls)?;
        non_negative("tuning.polish_handoff", self.polish_handoff)?;
        fraction("tuning.stall_ratio", self.stall_ratio)?;
        fraction(
            "tuning.stall_ratio_among_obstacles",
            self.stall_ratio_among_obstacles,
        )?;
        at_least_one("tuning.stall_window", self.stall_window)?;
        non_negative("tuning.stall_polish_within", self.stall_polish_within)?;
        non_negative("tuning.continuation_gate", self.continuation_gate)?;
        positive("tuning.continuation_step", self.continuation_step)?;
        positive("tuning.continuation_turn", self.continuation_turn)?;
        non_negative("tuning.continuation_tolerance", self.continuation_tolerance)?;
        non_negative("tuning.limit_tolerance", self.limit_tolerance)?;
        non_negative("tuning.flip_tolerance", self.flip_tolerance)?;
        non_negative("tuning.nearest_slide_within", self.nearest_slide_within)?;
        non_negative("tuning.nearest_move_within", self.nearest_move_within)?;
        at_least_one("tuning.nearest_answers", self.nearest_answers)
    }
}

/// What a solve may change: attempts, budget, tolerance, what to prefer
/// among answers, consistency limits and seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Most attempts per goal: the first from the start configuration, the
    /// others from the start pool, nearest to the goal first, with every
    /// third restart (and all once the pool is used up) from a random
    /// collision-free configuration within limits. At least 1. Default 50
    /// (scene files and the CLI: 50 too).
    pub max_attempts: usize,
    /// Wall-clock budget per goal over all attempts (`None`: attempts only,
    /// which keeps answers independent of the machine's speed). Default
    /// `None` (scene files and the CLI: 50 ms).
    pub time_budget: Option<Duration>,
    /// How close an answer must come to the goal to be
    /// [`Solved`](super::Status::Solved). Default 1e-6 m and 1e-6 rad, what
    /// polish reaches.
    pub tolerance: Tolerance,
    /// Largest pose error (metres, and radians) of an answer reported
    /// [`Approximate`](super::Status::Approximate): within limits and clear,
    /// but outside the tolerance. Beyond it an answer is
    /// [`NotConverged`](super::Status::NotConverged). Default 0.01 (the
    /// paper's success criterion).
    pub approximate_within: f64,
    /// Which of the valid answers found to return. Default
    /// [`Prefer::Fast`].
    pub prefer: Prefer,
    /// The configuration [`Prefer::Nearest`] measures joint travel from and
    /// the consistency limits are centred on (`None`: the start of the
    /// solve, i.e. the seed of [`Solver::solve_from`](super::Solver::solve_from)
    /// or the previous answer of [`Solver::track`](super::Solver::track)).
    pub reference: Option<Vec<f64>>,
    /// Weight of each joint in the joint travel `√Σ wᵢ (qᵢ − rᵢ)²` that
    /// [`Prefer::Nearest`] and [`Solver::solve_many`](super::Solver::solve_many)'s
    /// separation measure (`None`: 1 for every joint).
    pub joint_weights: Option<Vec<f64>>,
    /// Consistency limits: every joint of an answer within ±δᵢ of the
    /// reference, radians (one value: the same for every joint). Enforced
    /// like joint limits — in the starts, the point model, recovery, polish
    /// and the checks. `None`: only the joint limits. Default `None`.
    pub consistency: Option<Vec<f64>>,
    /// Clearance beyond the margin that polish aims for where it can, metres,
    /// so that an answer does not touch an obstacle at rounding distance
    /// (the checks still use the margin alone). Default 1e-4.
    pub clearance_slack: f64,
    /// Seed of the random restarts. Default 0.
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_attempts: 50,
            time_budget: None,
            tolerance: Tolerance::default(),
            approximate_within: 0.01,
            prefer: Prefer::Fast,
            reference: None,
            joint_weights: None,
            consistency: None,
            clearance_slack: 1e-4,
            seed: 0,
        }
    }
}

impl Options {
    /// Checks every value; the error names the field. Lengths of the
    /// per-joint vectors are checked against the chain by
    /// [`Solver::set_options`](super::Solver::set_options).
    pub fn validate(&self) -> Result<()> {
        at_least_one("options.max_attempts", self.max_attempts)?;
        self.tolerance.validate()?;
        positive("options.approximate_within", self.approximate_within)?;
        non_negative("options.clearance_slack", self.clearance_slack)?;
        if self.clearance_slack > MAX_LENGTH {
            return Err(invalid(
                "options.clearance_slack",
                self.clearance_slack,
                "at most 1e6 m",
            ));
        }
        if let Some(r) = &self.reference {
            for (i, &x) in r.iter().enumerate() {
                finite(&format!("options.reference[{i}]"), x)?;
            }
        }
        if let Some(w) = &self.joint_weights {
            for (i, &x) in w.iter().enumerate() {
                positive(&format!("options.joint_weights[{i}]"), x)?;
            }
        }
        if let Some(c) = &self.consistency {
            if c.is_empty() {
                return Err(invalid(
                    "options.consistency",
                    "[]",
                    "one value, or one per joint",
                ));
            }
            for (i, &x) in c.iter().enumerate() {
                positive(&format!("options.consistency[{i}]"), x)?;
            }
        }
        Ok(())
    }
}

/// How close an answer must come to the goal: a ball or a box about the goal
/// position, and a bound on the rotation or a free rotation about the tool's
/// z axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Position tolerance. Default a ball of 1e-6 m.
    pub position: PositionTolerance,
    /// Orientation tolerance. Default 1e-6 rad.
    pub orientation: OrientationTolerance,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            position: PositionTolerance::Ball(1e-6),
            orientation: OrientationTolerance::Angle(1e-6),
        }
    }
}

impl Tolerance {
    /// A ball of `position` metres and a rotation of at most `orientation`
    /// radians.
    pub fn new(position: f64, orientation: f64) -> Tolerance {
        Tolerance {
            position: PositionTolerance::Ball(position),
            orientation: OrientationTolerance::Angle(orientation),
        }
    }

    /// This tolerance with the rotation about the tool's z axis free, the
    /// axis within `within` radians of the goal's.
    pub fn free_axis(self, within: f64) -> Tolerance {
        Tolerance {
            orientation: OrientationTolerance::FreeAxis { within },
            ..self
        }
    }

    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<()> {
        match self.position {
            PositionTolerance::Ball(r) => positive("options.tolerance.position", r)?,
            PositionTolerance::Box(b) => {
                for (i, &x) in b.iter().enumerate() {
                    positive(&format!("options.tolerance.position_box[{i}]"), x)?;
                }
            }
        }
        match self.orientation {
            OrientationTolerance::Angle(a) => positive("options.tolerance.orientation", a)?,
            OrientationTolerance::FreeAxis { within } => {
                positive("options.tolerance.free_axis", within)?
            }
        }
        Ok(())
    }

    /// The goal a solve with this tolerance solves for: with a free tool axis
    /// a pose goal becomes the [aim goal](crate::Goal::Aim) of its position
    /// and z axis; every other goal stays.
    pub fn solved_goal(&self, goal: &Goal) -> Goal {
        match (self.orientation, goal) {
            (OrientationTolerance::FreeAxis { .. }, Goal::Pose(p)) => Goal::Aim {
                position: nalgebra::Point3::from(p.translation.vector),
                direction: nalgebra::Unit::new_normalize(p.rotation * nalgebra::Vector3::z()),
            },
            _ => *goal,
        }
    }

    /// How far (metres) the tip may stay from the goal position at most: the
    /// ball's radius or the box's half-diagonal.
    pub fn reach_slack(&self) -> f64 {
        match self.position {
            PositionTolerance::Ball(r) => r,
            PositionTolerance::Box(b) => (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt(),
        }
    }

    /// Whether a tip pose meets `goal` (the goal solved for) within this
    /// tolerance: (position, orientation).
    pub fn meets(&self, goal: &Goal, tip: &nalgebra::Isometry3<f64>) -> (bool, bool) {
        self.meets_with(goal, tip, goal.errors(tip))
    }

    /// [`Tolerance::meets`] given the tip's [`Goal::errors`] already.
    pub(crate) fn meets_with(
        &self,
        goal: &Goal,
        tip: &nalgebra::Isometry3<f64>,
        (pe, oe): (f64, f64),
    ) -> (bool, bool) {
        let position = match self.position {
            PositionTolerance::Ball(r) => pe <= r,
            PositionTolerance::Box(b) => {
                let d = tip.translation.vector - goal.point().coords;
                match goal {
                    Goal::Pose(p) => {
                        let local = p.rotation.inverse() * d;
                        (0..3).all(|i| local[i].abs() <= b[i])
                    }
                    // Roll free: along the axis within z, across it within
                    // the smaller of x and y.
                    Goal::Aim { direction, .. } => {
                        let along = d.dot(direction);
                        along.abs() <= b[2]
                            && (d - direction.into_inner() * along).norm() <= b[0].min(b[1])
                    }
                    Goal::Position(_) => (0..3).all(|i| d[i].abs() <= b[i]),
                }
            }
        };
        let orientation = match self.orientation {
            OrientationTolerance::Angle(a) => oe <= a,
            OrientationTolerance::FreeAxis { within } => oe <= within,
        };
        (position, orientation)
    }

    /// The smallest of its bounds (metres or radians): what polish must
    /// reach to land within every one of them.
    pub fn tightest(&self) -> f64 {
        let p = match self.position {
            PositionTolerance::Ball(r) => r,
            PositionTolerance::Box(b) => b.iter().copied().fold(f64::INFINITY, f64::min),
        };
        let o = match self.orientation {
            OrientationTolerance::Angle(a) => a,
            OrientationTolerance::FreeAxis { within } => within,
        };
        p.min(o)
    }
}

/// Where the tip's position may be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PositionTolerance {
    /// Within this many metres of the goal position.
    Ball(f64),
    /// Within ± these half-widths (metres) along the goal frame's x, y and z
    /// axes (the base frame's for position goals; for aim goals and a free
    /// tool axis, within z along the axis and the smaller of x and y across
    /// it).
    Box([f64; 3]),
}

/// How the tip may be turned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OrientationTolerance {
    /// A rotation of at most this many radians from the goal's orientation
    /// (for an aim goal: between the tool's z axis and the goal direction).
    Angle(f64),
    /// Rotation about the tool's z axis free (a 5-D goal: position and
    /// approach direction), the z axis within `within` radians of the goal
    /// orientation's. A pose goal is then solved as [`Goal::Aim`](crate::Goal::Aim).
    FreeAxis {
        /// Largest angle between the tool's z axis and the goal's, radians.
        within: f64,
    },
}

/// Which valid answer a solve returns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Prefer {
    /// The first valid answer (fewest attempts).
    #[default]
    Fast,
    /// The answer of least weighted joint travel from the
    /// [reference](Options::reference), never more than [`Prefer::Fast`]'s:
    /// a polish from the reference, the attempts `Fast` makes, then starts
    /// nearest the reference; each answer with its exact flips, at the turns
    /// nearest the reference, slid towards it along the goal's solutions
    /// (see [`Tuning::nearest_answers`]; docs/queries.md).
    Nearest,
    /// The answer with the largest minimum clearance among those found
    /// within the budget (every attempt runs).
    Clearance,
}

impl Prefer {
    /// The name scene files and the CLI use: `fast`, `nearest`, `clearance`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Prefer::Fast => "fast",
            Prefer::Nearest => "nearest",
            Prefer::Clearance => "clearance",
        }
    }

    /// The preference named `name` (as [`Prefer::as_str`]).
    pub fn from_name(name: &str) -> Result<Prefer> {
        match name {
            "fast" => Ok(Prefer::Fast),
            "nearest" => Ok(Prefer::Nearest),
            "clearance" => Ok(Prefer::Clearance),
            _ => Err(Error::Invalid(format!(
                "prefer: {name:?} is not one of fast, nearest, clearance"
            ))),
        }
    }
}

fn invalid(field: &str, x: impl std::fmt::Display, allowed: &str) -> Error {
    Error::Invalid(format!("{field}: must be {allowed}, got {x}"))
}

fn positive(field: &str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, x, "a finite number > 0"))
    }
}

fn finite(field: &str, x: f64) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, x, "a finite number"))
    }
}

fn non_negative(field: &str, x: f64) -> Result<()> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, x, "a finite number ≥ 0"))
    }
}

fn fraction(field: &str, x: f64) -> Result<()> {
    if x > 0.0 && x <= 1.0 {
        Ok(())
    } else {
        Err(invalid(field, x, "in (0, 1]"))
    }
}

fn at_least_one(field: &str, n: usize) -> Result<()> {
    if n >= 1 {
        Ok(())
    } else {
        Err(invalid(field, n, "at least 1"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        Config::default().validate().unwrap();
        Options::default().validate().unwrap();
    }

    #[test]
    fn bad_values_name_their_field() {
        let config = |c: Config| c.validate().unwrap_err().to_string();
        let options = |o: Options| o.validate().unwrap_err().to_string();
        let c = Config {
            margin: f64::NAN,
            ..Config::default()
        };
        assert!(config(c).contains("config.margin"));
        let mut c = Config::default();
        c.tuning.stall_ratio = 1.5;
        assert!(config(c).contains("tuning.stall_ratio"));
        let mut c = Config::default();
        c.tuning.probe_trust_radius = 0.0;
        assert!(config(c).contains("tuning.probe_trust_radius"));
        let o = Options {
            max_attempts: 0,
            ..Options::default()
        };
        assert!(options(o).contains("options.max_attempts"));
        let o = Options {
            tolerance: Tolerance::new(-1.0, 0.1),
            ..Options::default()
        };
        assert!(options(o).contains("options.tolerance.position"));
    }
}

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
    /// precise answer (0: only at the end). Default 1.
    pub polish_probe: usize,
    /// `polish_probe` among obstacles. Default 2.
    pub polish_probe_among_obstacles: usize,
    /// Most closed-form steps of a probe (no QP). Default 20.
    pub polish_probe_steps: usize,
    /// With probes and more than one attempt, an attempt in free space stops
    /// when `stall_window` iterations leave its cost above this fraction of
    /// what it was (a local minimum; the next start gets the budget).
    /// Default 0.8.
    pub stall_ratio: f64,
    /// `stall_ratio` among obstacles. Default 0.75.
    pub stall_ratio_among_obstacles: f64,
    /// Iterations over which the stall rule compares the cost. Default 3.
    pub stall_window: usize,
    /// Pose error (metres, and radians) within which a stalled attempt's
    /// probe is followed by the full polish. Default 0.01.
    pub stall_polish_within: f64,
    /// Try the flips of an answer that reaches the goal but collides (see
    /// [`Chain::flip`](crate::Chain::flip)), on chains with at most three
    /// flippable joints. Default on.
    pub flips: bool,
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
    /// In free space with polish on, stop once this many attempts pass every
    /// check but stay imprecise with alike pose errors (within 10 % of the
    /// first of them); the best is the answer (0: try every attempt).
    /// Default 3.
    pub imprecise_attempts: usize,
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
            polish_probe_steps: 20,
            stall_ratio: 0.8,
            stall_ratio_among_obstacles: 0.75,
            stall_window: 3,
            stall_polish_within: 0.01,
            flips: true,
            continuation_gate: std::f64::consts::FRAC_PI_4,
            continuation_stages: 8,
            continuation_step: 0.2,
            continuation_turn: std::f64::consts::FRAC_PI_4,
            continuation_iterations: 25,
            continuation_tolerance: 1e-2,
            limit_tolerance: 1e-9,
            imprecise_attempts: 3,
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
        non_negative("tuning.limit_tolerance", self.limit_tolerance)
    }
}

/// What a solve may change: attempts, budget, tolerances and seed.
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
    /// Largest position error of a success, metres. Default 0.01 (the
    /// paper's criterion; polish reaches 1e-6 where it converges).
    pub position_tolerance: f64,
    /// Largest orientation error of a success, radians. Default 0.01.
    pub orientation_tolerance: f64,
    /// Seed of the random restarts. Default 0.
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_attempts: 50,
            time_budget: None,
            position_tolerance: 0.01,
            orientation_tolerance: 0.01,
            seed: 0,
        }
    }
}

impl Options {
    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<()> {
        at_least_one("options.max_attempts", self.max_attempts)?;
        positive("options.position_tolerance", self.position_tolerance)?;
        positive("options.orientation_tolerance", self.orientation_tolerance)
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
        let c = Config {
            margin: f64::NAN,
            ..Config::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("config.margin")
        );
        let mut c = Config::default();
        c.tuning.stall_ratio = 1.5;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("tuning.stall_ratio")
        );
        let o = Options {
            max_attempts: 0,
            ..Options::default()
        };
        assert!(
            o.validate()
                .unwrap_err()
                .to_string()
                .contains("options.max_attempts")
        );
        let o = Options {
            position_tolerance: -1.0,
            ..Options::default()
        };
        assert!(
            o.validate()
                .unwrap_err()
                .to_string()
                .contains("position_tolerance")
        );
    }
}

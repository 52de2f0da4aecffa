//! Evaluations, the outer ring behind the command line: the paper's Table 1
//! and the free-space suite ([`run_row`] over [`table_rows`]), and batch runs
//! over scenes ([`run_batch`]: goals drawn by index, solved in chunks, one
//! [`Record`] per goal, shards and their merge), the path benchmark
//! ([`run_lines`]: straight tool moves with known continuous paths), with
//! timing statistics.

mod batch;
mod paths;
mod table;

pub use batch::*;
pub use paths::*;
pub use table::*;

use std::time::Duration;

use serde::Serialize;

pub use crate::scene::GoalQuery;
use crate::scene::Scene;
use crate::solver::{
    Config, Options, OrientationTolerance, PositionTolerance, Prefer, Solution, Solver,
};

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
        Timing::of_ms(times.iter().map(|t| t.as_secs_f64() * 1e3).collect())
    }

    /// Statistics of times in milliseconds (empty: all zero).
    pub fn of_ms(mut ms: Vec<f64>) -> Timing {
        if ms.is_empty() {
            return Timing::default();
        }
        ms.sort_by(f64::total_cmp);
        let rank = |p: f64| ms[((p * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
        Timing {
            mean_ms: ms.iter().sum::<f64>() / ms.len() as f64,
            median_ms: rank(0.5),
            p95_ms: rank(0.95),
        }
    }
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
    /// Position tolerance, instead of the scene's and its goals'.
    pub position_tolerance: Option<PositionTolerance>,
    /// Orientation tolerance, instead of the scene's and its goals'.
    pub orientation_tolerance: Option<OrientationTolerance>,
    /// Preference, instead of the scene's and its goals'.
    pub prefer: Option<Prefer>,
    /// Clearance slack, instead of the scene's.
    pub clearance_slack: Option<f64>,
}

impl Overrides {
    /// `options` with what these set.
    pub fn apply(&self, mut options: Options) -> Options {
        if let Some(n) = self.max_attempts {
            options.max_attempts = n;
        }
        if let Some(budget) = self.time_budget {
            options.time_budget = budget;
        }
        if let Some(p) = self.position_tolerance {
            options.tolerance.position = p;
        }
        if let Some(o) = self.orientation_tolerance {
            options.tolerance.orientation = o;
        }
        if let Some(p) = self.prefer {
            options.prefer = p;
        }
        if let Some(c) = self.clearance_slack {
            options.clearance_slack = c;
        }
        options
    }
}

/// The config and options a scene asks for, on top of `base`, then
/// `overrides`.
pub fn scene_pipeline(
    scene: &Scene,
    (config, options): (&Config, &Options),
    overrides: &Overrides,
) -> (Config, Options) {
    let config = scene.options.config(config.clone());
    let options = overrides.apply(scene.options.options(options.clone()));
    (config, options)
}

/// A seed for goal `i` of a run seeded with `seed`.
pub fn goal_seed(seed: u64, i: usize) -> u64 {
    seed ^ (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// What `edmik table --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableReport {
    /// One row per robot and limit setting.
    pub rows: Vec<Row>,
    /// Rows skipped and why (a URDF not found).
    pub notes: Vec<String>,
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
    /// With several answers asked for: all of them, the first one included
    /// (empty otherwise, and then left out of the JSON).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub solutions: Vec<GoalAnswer>,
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
            solutions: Vec::new(),
        }
    }
}

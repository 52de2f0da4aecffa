//! Evaluations: the paper's Table 1 ([`table`]) and batch runs over scenes
//! ([`batch`](crate::eval::run_scene)), with timing statistics.

use std::path::{Path, PathBuf};
use std::time::Duration;

use nalgebra::{Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::ik::{Settings, Solver, Status};
use crate::robot::{Chain, ChainKind};
use crate::scene::Goal;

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

/// The tip goal of configuration `q`, of the kind the chain's point model
/// takes: a pose for arms and planar chains, position and last-link direction
/// for spherical chains.
pub fn goal_of(chain: &Chain, q: &[f64]) -> Goal {
    let tip = chain.fk(q);
    match chain.kind {
        ChainKind::Spherical => Goal::Aim {
            position: tip.translation.vector.into(),
            direction: Unit::new_normalize(tip.rotation * Vector3::z()),
        },
        _ => Goal::Pose(tip),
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
    /// Mean time per solve, ms.
    pub mean_ms: f64,
    /// Median time per solve, ms.
    pub median_ms: f64,
    /// 95th percentile time per solve, ms.
    pub p95_ms: f64,
    /// The paper's success rate for this row (0 … 1), if it has one.
    pub paper_success_rate: Option<f64>,
    /// The paper's mean time, ms, if it has one.
    pub paper_mean_ms: Option<f64>,
    /// Whether the row is an extra beyond the paper's table.
    pub extra: bool,
    /// Mean trust-region iterations per solve.
    pub mean_iterations: f64,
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

/// Runs one row of the table: `trials` goals from forward kinematics of random
/// configurations within limits, each solved once from the zero
/// configuration. Only the solve is timed (the graph of a row with random
/// limits is rebuilt for every trial, before its clock starts).
pub fn run_row(spec: &RowSpec, trials: usize, seed: u64, settings: &Settings) -> Row {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut chain = spec.chain.clone();
    let mut solver = Solver::new(chain.clone(), settings.clone());
    let mut times = Vec::with_capacity(trials);
    let (mut solved, mut iterations) = (0, 0);
    for _ in 0..trials {
        if spec.random_limits {
            let w: Vec<f64> = (0..chain.limitable_joints())
                .map(|_| rng.random_range(0.2..=std::f64::consts::PI))
                .collect();
            chain.set_symmetric_limits(&w);
            solver = Solver::new(chain.clone(), settings.clone());
        }
        let q = chain.random_config(&mut rng);
        let goal = goal_of(&chain, &q);
        solver.prepare(&goal);
        let sol = solver.solve(&goal);
        times.push(sol.time);
        iterations += sol.iterations;
        if sol.status == Status::Solved {
            solved += 1;
        }
    }
    let t = Timing::of(&times);
    Row {
        robot: spec.robot.clone(),
        limits: spec.random_limits || spec.extra,
        trials,
        success_rate: solved as f64 / trials.max(1) as f64,
        mean_ms: t.mean_ms,
        median_ms: t.median_ms,
        p95_ms: t.p95_ms,
        paper_success_rate: spec.paper.map(|p| p.0),
        paper_mean_ms: spec.paper.map(|p| p.1),
        extra: spec.extra,
        mean_iterations: iterations as f64 / trials.max(1) as f64,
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
    let ur10 = Chain::from_urdf_file(ur10, "world", "ee_link")?;
    let paper: [(&str, Chain); 5] = [
        ("planar-10", Chain::planar(10)),
        ("planar-100", Chain::planar(100)),
        ("spherical-10", Chain::spherical(10)),
        ("spherical-100", Chain::spherical(100)),
        ("ur10", ur10),
    ];
    for (name, chain) in paper {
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
    let extras = [
        ("panda", "panda.urdf", "panda_link0", "panda_link8"),
        ("iiwa14", "iiwa14.urdf", "base_link", "tool0"),
    ];
    for (name, file, base, tip) in extras {
        let path: Option<PathBuf> = robots_dir.map(|d| d.join(file)).filter(|p| p.exists());
        match path {
            Some(p) => rows.push(RowSpec {
                robot: name.to_string(),
                chain: Chain::from_urdf_file(&p, base, tip)?,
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

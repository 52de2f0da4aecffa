//! The paper's Table 1 and the free-space suite: rows of robots, each row's
//! trials, and the table of real arms.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::Timing;
use crate::goal::Goal;
use crate::robot::Chain;
use crate::solver::{Config, Options, Solver, Status};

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
    /// Fraction of trials answered by the first attempt's probe from its
    /// start, before any trust-region iteration (0 … 1; see
    /// [`Tuning::start_probe`](crate::Tuning::start_probe)).
    pub start_probe_rate: f64,
    /// Fraction of trials answered by the first attempt's probes from the
    /// start pool's entries, before any trust-region iteration (0 … 1; see
    /// [`Tuning::pool_probes`](crate::Tuning::pool_probes)).
    pub pool_probe_rate: f64,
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
    let (mut probed, mut pooled) = (0, 0);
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
            probed += (sol.start_probe && sol.attempts == 1) as usize;
            pooled += (sol.pool_probe.is_some() && sol.attempts == 1) as usize;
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
        start_probe_rate: probed as f64 / trials.max(1) as f64,
        pool_probe_rate: pooled as f64 / trials.max(1) as f64,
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

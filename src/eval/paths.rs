//! The path benchmark: straight tool moves made from known continuous
//! configuration paths ([`line_cases`]), followed by [`Solver::path`] from
//! their start and checked independently ([`run_lines`]).
//!
//! A case is drawn from its own random stream: a configuration within
//! limits and at least [`LINE_CLEARANCE`] clear, random directions from it, and the
//! line of `length` metres along it at constant orientation, in steps of
//! `step`. The known path follows the line by Newton steps on the tip
//! Jacobian (damped least squares), independent of edmik's solver; the line
//! is kept only where that path stays within the limits, at most
//! [`KNOWN_STEP`] radians a joint a waypoint, away from singularities
//! (smallest singular value of the Jacobian at least [`KNOWN_SIGMA`]), and
//! [`LINE_CLEARANCE`] clear at every waypoint and three points between: so a
//! continuous, collision-free answer exists.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, Unit, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{Timing, goal_seed};
use crate::goal::Goal;
use crate::solver::{PathSettings, Solver};

/// Clearance (metres) the known path keeps at and between its waypoints.
pub const LINE_CLEARANCE: f64 = 0.005;

/// Largest joint move (radians) of the known path between waypoints.
pub const KNOWN_STEP: f64 = 0.02;

/// Smallest singular value of the tip Jacobian along the known path.
pub const KNOWN_SIGMA: f64 = 0.02;

/// Configurations drawn for one case before it is given up.
pub const MAX_LINE_DRAWS: usize = 20_000;

/// Directions tried from each clear configuration drawn.
pub const LINE_DIRECTIONS: usize = 8;

/// Samples per step of the independent dense motion check.
pub const DENSE_SAMPLES: usize = 16;

/// A straight tool move with a known continuous configuration path.
#[derive(Clone, Debug, PartialEq)]
pub struct LineCase {
    /// The configuration the known path starts from.
    pub start: Vec<f64>,
    /// The waypoints, both ends included.
    pub waypoints: Vec<Goal>,
    /// Draws it took.
    pub draws: usize,
}

/// Case `index` of `seed`: a line of `length` metres in steps of `step`
/// (see the module docs), or `None` where [`MAX_LINE_DRAWS`] configurations
/// drawn, [`LINE_DIRECTIONS`] directions from each clear one, found none.
pub fn line_case(
    solver: &mut Solver,
    seed: u64,
    index: usize,
    length: f64,
    step: f64,
) -> Option<LineCase> {
    let mut rng = ChaCha8Rng::seed_from_u64(goal_seed(seed, index));
    let chain = solver.chain().clone();
    let n = chain.dof();
    let margin = solver.config().margin + LINE_CLEARANCE;
    let clear = |s: &mut Solver, q: &[f64]| s.clearance(q).is_none_or(|c| c.distance >= margin);
    let pieces = ((length / step) - 1e-9).ceil().max(1.0) as usize;
    let mut frames = vec![Isometry3::identity(); n + 1];
    let mut jac = Matrix6xX::zeros(n);
    for draws in 1..=MAX_LINE_DRAWS {
        let q0 = chain.random_config(&mut rng);
        if !clear(solver, &q0) {
            continue;
        }
        'direction: for _ in 0..LINE_DIRECTIONS {
            let v = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let Some(dir) = Unit::try_new(v, 1e-3) else {
                continue;
            };
            let from = chain.fk(&q0);
            let mut to = from;
            to.translation.vector += dir.into_inner() * length;
            let mut q = q0.clone();
            let mut prev = q0.clone();
            for k in 1..=pieces {
                let t = k as f64 / pieces as f64;
                let mut target = from;
                target.translation.vector += dir.into_inner() * (length * t);
                if !newton(&chain, &target, &mut q, &mut frames, &mut jac) {
                    continue 'direction;
                }
                let moved = q.iter().zip(&prev).map(|(a, b)| (a - b).abs());
                if !chain.within_limits(&q, 0.0) || moved.fold(0.0, f64::max) > KNOWN_STEP {
                    continue 'direction;
                }
                if smallest_singular(&jac) < KNOWN_SIGMA {
                    continue 'direction;
                }
                for j in 1..=4 {
                    let f = j as f64 / 4.0;
                    let mid: Vec<f64> = prev.iter().zip(&q).map(|(a, b)| a + f * (b - a)).collect();
                    if !clear(solver, &mid) {
                        continue 'direction;
                    }
                }
                prev.clone_from(&q);
            }
            let waypoints = Goal::line(&from, &to, step, 1.0).ok()?;
            return Some(LineCase {
                start: q0,
                waypoints,
                draws,
            });
        }
    }
    None
}

/// Newton steps (damped least squares on the tip Jacobian) from `q` to the
/// tip pose `target`; whether they converged to 1e-10 (m and rad). `jac`
/// holds the Jacobian at the answer.
fn newton(
    chain: &crate::robot::Chain,
    target: &Isometry3<f64>,
    q: &mut [f64],
    frames: &mut [Isometry3<f64>],
    jac: &mut Matrix6xX<f64>,
) -> bool {
    for _ in 0..30 {
        chain.body_frames(q, frames);
        let tip = chain.tip_pose(frames);
        let dp = target.translation.vector - tip.translation.vector;
        let dr = (target.rotation * tip.rotation.inverse()).scaled_axis();
        chain.tip_jacobian_into(frames, jac);
        if dp.norm() < 1e-10 && dr.norm() < 1e-10 {
            return true;
        }
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        let jjt = &*jac * jac.transpose() + nalgebra::Matrix6::identity() * 1e-12;
        let Some(chol) = jjt.cholesky() else {
            return false;
        };
        let dq = jac.transpose() * chol.solve(&e);
        for (x, d) in q.iter_mut().zip(dq.iter()) {
            *x += d;
        }
    }
    false
}

/// The smallest singular value of a 6 × n Jacobian.
fn smallest_singular(jac: &Matrix6xX<f64>) -> f64 {
    let m = DMatrix::from_iterator(6, jac.ncols(), jac.iter().copied());
    let s: DVector<f64> = m.singular_values();
    s.iter().copied().fold(f64::INFINITY, f64::min)
}

/// What [`run_lines`] measured (`edmik path --lines … --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinesReport {
    /// The chain's name.
    pub robot: String,
    /// Obstacles in the scene.
    pub obstacles: usize,
    /// Lines asked for.
    pub cases: usize,
    /// Lines drawn (those whose known path was found).
    pub drawn: usize,
    /// Line length, metres, and the step, metres.
    pub length: f64,
    /// Step between waypoints, metres.
    pub step: f64,
    /// Lines completed by [`Solver::path`].
    pub completed: usize,
    /// `completed / drawn`.
    pub completion_rate: f64,
    /// Why the others stopped: `(reason, count)`.
    pub stops: Vec<(String, usize)>,
    /// Steps of the answers where a joint moved more than the threshold.
    pub jumps_above_threshold: usize,
    /// Waypoints reached whose pose, by forward kinematics, misses the
    /// tolerance (position or orientation error above 1e-6).
    pub waypoints_off: usize,
    /// Dense samples of the answers' motion (each step at
    /// [`DENSE_SAMPLES`] points) in collision (clearance < 0).
    pub dense_collisions: usize,
    /// Dense samples closer than the margin.
    pub dense_below_margin: usize,
    /// Least clearance of all dense samples, metres (`None` without
    /// obstacles).
    pub least_dense_clearance: Option<f64>,
    /// Microseconds a waypoint, per line (`mean_ms`, `median_ms`,
    /// `p95_ms` here in µs).
    pub us_per_waypoint: Timing,
    /// Mean sweep queries a waypoint.
    pub sweep_queries_per_waypoint: f64,
    /// Mean points added by refinement a line.
    pub refined_per_line: f64,
}

/// Draws `count` lines ([`line_case`]) and follows each with
/// [`Solver::path`] from its start, then checks every answer
/// independently: forward kinematics at the waypoints, the joint steps,
/// and a dense collision check of the motion.
pub fn run_lines(
    solver: &mut Solver,
    count: usize,
    length: f64,
    step: f64,
    seed: u64,
    settings: &PathSettings,
) -> crate::Result<LinesReport> {
    let chain = solver.chain().clone();
    let margin = solver.config().margin;
    let mut report = LinesReport {
        robot: chain.name.clone(),
        obstacles: solver.obstacles().len(),
        cases: count,
        drawn: 0,
        length,
        step,
        completed: 0,
        completion_rate: 0.0,
        stops: Vec::new(),
        jumps_above_threshold: 0,
        waypoints_off: 0,
        dense_collisions: 0,
        dense_below_margin: 0,
        least_dense_clearance: None,
        us_per_waypoint: Timing::default(),
        sweep_queries_per_waypoint: 0.0,
        refined_per_line: 0.0,
    };
    let (mut us, mut queries, mut waypoints) = (Vec::new(), 0usize, 0usize);
    let mut refined = 0usize;
    let threshold = |j: usize| {
        let s = &settings.max_joint_step;
        s[if s.len() == 1 { 0 } else { j }]
    };
    for i in 0..count {
        let Some(case) = line_case(solver, seed, i, length, step) else {
            continue;
        };
        report.drawn += 1;
        solver.set_seed(goal_seed(seed, i));
        let answer = solver.path(&case.waypoints, Some(&case.start), settings)?;
        us.push(answer.time.as_secs_f64() * 1e6 / answer.waypoints as f64);
        queries += answer.sweep_queries;
        waypoints += answer.waypoints;
        refined += answer.refined;
        match &answer.failure {
            None => report.completed += 1,
            Some(f) => match report
                .stops
                .iter_mut()
                .find(|(r, _)| r == f.reason.as_str())
            {
                Some((_, n)) => *n += 1,
                None => report.stops.push((f.reason.as_str().to_string(), 1)),
            },
        }
        for p in &answer.points {
            if let Some(w) = p.waypoint {
                let (pe, oe) = case.waypoints[w].errors(&chain.fk(&p.q));
                if !(pe <= 1e-6 && oe <= 1e-6) {
                    report.waypoints_off += 1;
                }
            }
        }
        for pair in answer.points.windows(2) {
            let (a, b) = (&pair[0].q, &pair[1].q);
            if a.iter()
                .zip(b)
                .enumerate()
                .any(|(j, (x, y))| (x - y).abs() > threshold(j))
            {
                report.jumps_above_threshold += 1;
            }
            for k in 0..=DENSE_SAMPLES {
                let f = k as f64 / DENSE_SAMPLES as f64;
                let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + f * (y - x)).collect();
                if let Some(c) = solver.clearance(&q) {
                    let d = c.distance;
                    report.dense_collisions += (d < 0.0) as usize;
                    report.dense_below_margin += (d < margin) as usize;
                    let least = report.least_dense_clearance.get_or_insert(d);
                    *least = least.min(d);
                }
            }
        }
    }
    report.completion_rate = report.completed as f64 / report.drawn.max(1) as f64;
    // Timing holds milliseconds; these are microseconds.
    report.us_per_waypoint = Timing::of_ms(us);
    report.sweep_queries_per_waypoint = queries as f64 / waypoints.max(1) as f64;
    report.refined_per_line = refined as f64 / report.drawn.max(1) as f64;
    Ok(report)
}

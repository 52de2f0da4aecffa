//! Cartesian paths: the tool moved through waypoints with no joint jumps,
//! the motion between them checked for collisions ([`Solver::path`]).
//!
//! Each waypoint is solved from the one before by polish alone (the warm
//! start), or where that fails one attempt from it; a step is accepted when
//! its answer passes every check of a solve, no joint moves more than
//! [`PathSettings::max_joint_step`], the step's joint travel per unit of
//! path is at most [`PathSettings::jump_factor`] times the mean so far, and
//! the motion between the two configurations provably keeps the margin
//! ([`CollisionModel::sweep`](crate::collision::CollisionModel::sweep)).
//! A step that fails is halved (the pose between interpolated) up to
//! [`PathSettings::refinements`] times before the path stops there.

use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use serde::Serialize;

use super::{Attempt, Cap, Options, PoolProbes, Prefer, Probes, Setup, Solver, Status};
use crate::collision::{Clearance, Sweep};
use crate::error::{Error, Result};
use crate::goal::{Goal, GoalKind};

/// How a path is followed (defaults in [`PathSettings::default`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PathSettings {
    /// Largest move of a joint between consecutive points of the answer,
    /// radians: one value for every joint or one per joint. Default 0.1.
    pub max_joint_step: Vec<f64>,
    /// A step whose weighted joint travel per unit of path length (metres,
    /// plus `0.3 · reach / π` metres a radian of tool turn) exceeds this
    /// many times the mean of the steps before is a jump (MoveIt's relative
    /// jump threshold); 0 turns the check off. Default 10.
    pub jump_factor: f64,
    /// How many times a failing step is halved before the path stops.
    /// Default 6 (down to 1/64 of a step).
    pub refinements: u32,
    /// Without a start configuration: how many solutions of the first
    /// waypoint ([`Solver::solve_many`]) are tried as starts, the one that
    /// completes the most of the path kept. Default 8.
    pub start_candidates: usize,
    /// Least weighted joint-space distance between those start candidates,
    /// radians. Default 0.5.
    pub start_separation: f64,
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings {
            max_joint_step: vec![0.1],
            jump_factor: 10.0,
            refinements: 6,
            start_candidates: 8,
            start_separation: 0.5,
        }
    }
}

impl PathSettings {
    /// An error naming the field where a value is out of range or
    /// `max_joint_step` has neither one value nor one per joint (`dof`).
    pub fn validate(&self, dof: usize) -> Result<()> {
        let bad = |field: &str, why: String| Err(Error::Invalid(format!("path.{field}: {why}")));
        let steps = &self.max_joint_step;
        if steps.len() != 1 && steps.len() != dof {
            return bad(
                "max_joint_step",
                format!(
                    "{} values given, one or one per joint ({dof}) expected",
                    steps.len()
                ),
            );
        }
        if let Some(x) = steps.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return bad(
                "max_joint_step",
                format!("must be positive finite numbers, got {x}"),
            );
        }
        if !(self.jump_factor.is_finite() && self.jump_factor >= 0.0) {
            return bad(
                "jump_factor",
                format!("must be a finite number ≥ 0, got {}", self.jump_factor),
            );
        }
        if self.refinements > 30 {
            return bad(
                "refinements",
                format!("must be at most 30, got {}", self.refinements),
            );
        }
        if self.start_candidates == 0 {
            return bad("start_candidates", "must be at least 1, got 0".into());
        }
        if !(self.start_separation.is_finite() && self.start_separation >= 0.0) {
            return bad(
                "start_separation",
                format!("must be a finite number ≥ 0, got {}", self.start_separation),
            );
        }
        Ok(())
    }

    /// The largest move allowed for joint `j`.
    fn step_of(&self, j: usize) -> f64 {
        self.max_joint_step[if self.max_joint_step.len() == 1 { 0 } else { j }]
    }
}

/// One configuration of a path's answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathPoint {
    /// Where along the waypoints: `i` at waypoint `i`, fractions between
    /// (points added by refinement), −1 for a start configuration that does
    /// not reach the first waypoint.
    pub s: f64,
    /// The waypoint this point reaches (`None` for added points and the
    /// start).
    pub waypoint: Option<usize>,
    /// Joint angles.
    pub q: Vec<f64>,
    /// Position error against the waypoint (or the pose between), metres.
    pub position_error: f64,
    /// Orientation error, radians (with a free tool axis: of the axis).
    pub orientation_error: f64,
    /// Smallest clearance at this configuration (`None` without obstacles
    /// and self-collision checks).
    pub clearance: Option<f64>,
}

/// Why a path stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum PathStop {
    /// The waypoint is provably out of reach, by `excess` metres.
    Unreachable {
        /// How far beyond the chain's reach.
        excess: f64,
    },
    /// Joint `joint` rests on its limit where the path would take it on.
    Limit {
        /// Index of the joint.
        joint: usize,
    },
    /// The waypoint's answer, or the motion to it, comes closer than the
    /// margin: the nearest pair measured.
    Collision {
        /// The pair and its clearance.
        clearance: Clearance,
    },
    /// The step would move a joint farther than allowed (absolute), or the
    /// joints farther per unit of path than the jump factor allows (a branch
    /// change or a singularity).
    Jump {
        /// The joint that moved most.
        joint: usize,
        /// How far it moved (absolute check), or the step's weighted joint
        /// travel (relative check), radians.
        step: f64,
        /// The threshold it broke, radians.
        threshold: f64,
        /// Whether the relative check (the jump factor) broke, not the
        /// absolute one.
        relative: bool,
    },
    /// The validity check rejected the waypoint's answer.
    Rejected,
    /// No answer within the tolerance was found from the point before.
    NotConverged,
}

impl PathStop {
    /// The reason as the JSON prints it: `unreachable`, `limit`,
    /// `collision`, `jump`, `rejected` or `not_converged`.
    pub fn as_str(&self) -> &'static str {
        match self {
            PathStop::Unreachable { .. } => "unreachable",
            PathStop::Limit { .. } => "limit",
            PathStop::Collision { .. } => "collision",
            PathStop::Jump { .. } => "jump",
            PathStop::Rejected => "rejected",
            PathStop::NotConverged => "not_converged",
        }
    }
}

/// Where and why a path stopped.
#[derive(Clone, Debug, PartialEq)]
pub struct PathFailure {
    /// The waypoint not reached.
    pub waypoint: usize,
    /// Where along the waypoints the failing step ended (see
    /// [`PathPoint::s`]).
    pub s: f64,
    /// Why.
    pub reason: PathStop,
    /// The reason in words, with joint and link names.
    pub message: String,
}

/// The least clearance along a path's motion.
#[derive(Clone, Debug, PartialEq)]
pub struct PathClearance {
    /// Signed distance, metres.
    pub distance: f64,
    /// Where along the waypoints it was measured (see [`PathPoint::s`]).
    pub s: f64,
    /// Between what: `link ↔ obstacle i` or `link ↔ link`.
    pub between: String,
}

/// The answer to a Cartesian path ([`Solver::path`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PathAnswer {
    /// The joint path: the start (where given and not already at the first
    /// waypoint), then a point per waypoint reached and the points
    /// refinement added between.
    pub points: Vec<PathPoint>,
    /// Waypoints asked.
    pub waypoints: usize,
    /// Waypoints reached, in order from the first.
    pub reached: usize,
    /// `reached / waypoints`.
    pub fraction: f64,
    /// Where and why the path stopped (`None`: complete).
    pub failure: Option<PathFailure>,
    /// The least clearance measured along the motion (waypoints and the
    /// sweep's samples); `None` without collision checks.
    pub least_clearance: Option<PathClearance>,
    /// A proved lower bound on the clearance over the whole motion of the
    /// points answered ([`CollisionModel::sweep`](crate::collision::CollisionModel::sweep));
    /// `None` without collision checks.
    pub clearance_bound: Option<f64>,
    /// Largest move of any joint between consecutive points, radians.
    pub largest_joint_step: f64,
    /// Points added by refinement.
    pub refined: usize,
    /// Start configurations tried (1 with a given start).
    pub starts_tried: usize,
    /// Clearance queries of the motion checks, between points.
    pub sweep_queries: usize,
    /// Wall-clock time of the whole query, one-time setup excluded.
    pub time: Duration,
    /// One-time setup done first (see [`Solution::setup_time`](super::Solution::setup_time)).
    pub setup_time: Duration,
}

impl PathAnswer {
    /// Whether every waypoint was reached.
    pub fn complete(&self) -> bool {
        self.failure.is_none()
    }
}

impl Serialize for PathAnswer {
    /// The fields of `edmik path --json` (a contract: names never change,
    /// fields may be added): `status` (`complete` | `partial`), `fraction`,
    /// `waypoints`, `reached`, `stop` (`null`, or `waypoint`, `s`, `reason`,
    /// `message`), `min_clearance`, `min_clearance_s`,
    /// `min_clearance_between`, `clearance_bound`, `largest_joint_step`,
    /// `refined`, `starts_tried`, `sweep_queries`, `time_ms`, `setup_ms`,
    /// `us_per_waypoint`, `points` (each `s`, `waypoint`, `q`,
    /// `position_error`, `orientation_error`, `clearance`).
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Stop<'a> {
            waypoint: usize,
            s: f64,
            reason: &'static str,
            message: &'a str,
        }
        #[derive(Serialize)]
        struct Json<'a> {
            status: &'static str,
            fraction: f64,
            waypoints: usize,
            reached: usize,
            stop: Option<Stop<'a>>,
            min_clearance: Option<f64>,
            min_clearance_s: Option<f64>,
            min_clearance_between: Option<&'a str>,
            clearance_bound: Option<f64>,
            largest_joint_step: f64,
            refined: usize,
            starts_tried: usize,
            sweep_queries: usize,
            time_ms: f64,
            setup_ms: f64,
            us_per_waypoint: f64,
            points: &'a [PathPoint],
        }
        let least = self.least_clearance.as_ref();
        Json {
            status: if self.complete() {
                "complete"
            } else {
                "partial"
            },
            fraction: self.fraction,
            waypoints: self.waypoints,
            reached: self.reached,
            stop: self.failure.as_ref().map(|f| Stop {
                waypoint: f.waypoint,
                s: f.s,
                reason: f.reason.as_str(),
                message: &f.message,
            }),
            min_clearance: least.map(|c| c.distance),
            min_clearance_s: least.map(|c| c.s),
            min_clearance_between: least.map(|c| c.between.as_str()),
            clearance_bound: self.clearance_bound,
            largest_joint_step: self.largest_joint_step,
            refined: self.refined,
            starts_tried: self.starts_tried,
            sweep_queries: self.sweep_queries,
            time_ms: self.time.as_secs_f64() * 1e3,
            setup_ms: self.setup_time.as_secs_f64() * 1e3,
            us_per_waypoint: self.time.as_secs_f64() * 1e6 / self.waypoints.max(1) as f64,
            points: &self.points,
        }
        .serialize(s)
    }
}

/// A path being followed from one start.
struct Trace {
    points: Vec<PathPoint>,
    /// The clearance at each point, for the motion checks.
    clearances: Vec<Option<Clearance>>,
    reached: usize,
    /// Weighted joint travel and path length of the steps accepted.
    travel: f64,
    length: f64,
    least: Option<(Clearance, f64)>,
    bound: f64,
    largest: f64,
    refined: usize,
    queries: usize,
}

impl Trace {
    fn new() -> Trace {
        Trace {
            points: Vec::new(),
            clearances: Vec::new(),
            reached: 0,
            travel: 0.0,
            length: 0.0,
            least: None,
            bound: f64::INFINITY,
            largest: 0.0,
            refined: 0,
            queries: 0,
        }
    }

    /// Appends a point with its clearance.
    fn push(&mut self, point: PathPoint, clearance: Option<Clearance>) {
        if let Some(c) = clearance {
            self.note(c, point.s);
            self.bound = self.bound.min(c.distance);
        }
        if point.waypoint.is_some() {
            self.reached += 1;
        } else if point.s >= 0.0 {
            self.refined += 1;
        }
        self.points.push(point);
        self.clearances.push(clearance);
    }

    /// Keeps `c`, measured at `s`, where it is the least so far.
    fn note(&mut self, c: Clearance, s: f64) {
        if self.least.is_none_or(|(l, _)| c.distance < l.distance) {
            self.least = Some((c, s));
        }
    }
}

/// Why a step failed, and where.
type Failed = (PathStop, f64);

/// Angles of the joints closer than this to a limit rest on it (radians).
const AT_LIMIT: f64 = 1e-6;

impl Solver {
    /// Follows the tool through `waypoints` (all of one kind, in the base
    /// frame; [`Goal::line`] makes a straight move), each within
    /// [`Options::tolerance`] (a free tool axis: roll free), the joint
    /// limits and the clearance, no joint jumping between consecutive
    /// points, and the motion between them checked collision-free (see the
    /// module docs). From `start` (the robot's current configuration, its
    /// motion to the first waypoint checked like any other step), or
    /// without one from the solution of the first waypoint, of up to
    /// [`PathSettings::start_candidates`], that completes the most of the
    /// path. The options' tolerance, clearance slack and validity check
    /// apply to every point; their preference orders the start candidates;
    /// reference and consistency limits do not apply. A path that cannot be
    /// completed answers how far it got and why.
    ///
    /// An error where `waypoints` is empty, mixes goal kinds or holds a
    /// non-finite number, `start` does not hold one finite angle per joint,
    /// or `settings` do not [validate](PathSettings::validate).
    ///
    /// ```
    /// use edmik::{Chain, Config, Goal, PathSettings, Solver};
    /// use edmik::nalgebra::Vector3;
    /// let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")?;
    /// let q0 = [0.3, -1.2, 1.4, -1.8, -1.5, 0.2];
    /// let from = chain.fk(&q0);
    /// let mut to = from;
    /// to.translation.vector += Vector3::new(0.0, 0.0, 0.1); // 10 cm up
    /// let line = Goal::line(&from, &to, 0.001, 0.01)?;
    /// let mut solver = Solver::new(chain, Config::default())?;
    /// let path = solver.path(&line, Some(&q0), &PathSettings::default())?;
    /// assert!(path.complete());
    /// assert!(path.largest_joint_step <= 0.1);
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn path(
        &mut self,
        waypoints: &[Goal],
        start: Option<&[f64]>,
        settings: &PathSettings,
    ) -> Result<PathAnswer> {
        let dof = self.setup.chain.dof();
        settings.validate(dof)?;
        check_waypoints(waypoints)?;
        if let Some(q) = start {
            self.check_configuration("start", q)?;
        }
        let setup_time = self.prepare(&waypoints[0]);
        let t0 = Instant::now();
        let setup = Arc::clone(&self.setup);
        // The steps: polish and one attempt each, no reference or window.
        let asked = self.options.clone();
        let steps = Options {
            max_attempts: 1,
            time_budget: None,
            prefer: Prefer::Fast,
            reference: None,
            consistency: None,
            ..asked.clone()
        };
        let mut tries = 0;
        let mut best: Option<(Trace, Option<PathFailure>)> = None;
        if let Some(q0) = start {
            tries = 1;
            self.options = steps;
            best = Some(self.follow_from_start(&setup, waypoints, q0, settings));
        } else {
            let candidates = self.solve_many(
                &waypoints[0],
                &self.start_for(&waypoints[0]),
                settings.start_candidates,
                settings.start_separation,
            )?;
            self.options = steps;
            for sol in candidates {
                if sol.status != Status::Solved {
                    // No valid answer: the one element says why.
                    best = Some((Trace::new(), Some(self.failure_of_solution(&sol, 0.0))));
                    break;
                }
                tries += 1;
                let mut trace = Trace::new();
                let point = self.point_at(&waypoints[0], 0.0, Some(0), &sol.q, sol.clearance);
                trace.push(point, sol.clearance);
                let failure = self.follow_path(&setup, waypoints, &mut trace, settings);
                let better = best.as_ref().is_none_or(|(b, _)| trace.reached > b.reached);
                let done = failure.is_none();
                if better {
                    best = Some((trace, failure));
                }
                if done {
                    break;
                }
            }
        }
        self.options = asked;
        let (trace, failure) = best.expect("a start was tried");
        let checks = setup.collision.is_some();
        Ok(PathAnswer {
            waypoints: waypoints.len(),
            reached: trace.reached,
            fraction: trace.reached as f64 / waypoints.len() as f64,
            failure,
            least_clearance: trace.least.map(|(c, s)| PathClearance {
                distance: c.distance,
                s,
                between: self.describe(&c),
            }),
            clearance_bound: (checks && trace.bound.is_finite()).then_some(trace.bound),
            largest_joint_step: trace.largest,
            refined: trace.refined,
            starts_tried: tries,
            sweep_queries: trace.queries,
            points: trace.points,
            time: t0.elapsed(),
            setup_time,
        })
    }

    /// The trace from a given start configuration `q0`: the start itself
    /// where it already reaches the first waypoint, else the start and the
    /// step to it.
    fn follow_from_start(
        &mut self,
        setup: &Setup,
        waypoints: &[Goal],
        q0: &[f64],
        settings: &PathSettings,
    ) -> (Trace, Option<PathFailure>) {
        let mut trace = Trace::new();
        let first = self.options.tolerance.solved_goal(&waypoints[0]);
        self.q.copy_from_slice(q0);
        let a = self.verify(setup, &first, None, 0.0, None);
        let at_first = a.failures.none();
        let s = if at_first { 0.0 } else { -1.0 };
        let mut point = self.point_at(&waypoints[0], s, None, q0, a.clearance);
        if at_first {
            point.waypoint = Some(0);
        }
        let start_fails = a.failures.limits || a.failures.collision;
        trace.push(point, a.clearance);
        if start_fails {
            // The start itself breaks a limit or the clearance.
            let reason = if a.failures.collision {
                PathStop::Collision {
                    clearance: a.clearance.expect("a collision has a clearance"),
                }
            } else {
                PathStop::Limit {
                    joint: self.joint_outside(q0).unwrap_or(0),
                }
            };
            let failure = self.failure(0, s, reason, "the start configuration");
            return (trace, Some(failure));
        }
        if !at_first {
            let here = Goal::reached(&setup.chain, q0, GoalKind::of(&waypoints[0]));
            if let Err((reason, s)) = self.advance(
                setup,
                settings,
                &mut trace,
                (&here, -1.0),
                (&waypoints[0], 0.0),
                0,
            ) {
                return (trace, Some(self.failure(0, s, reason, "")));
            }
        }
        let failure = self.follow_path(setup, waypoints, &mut trace, settings);
        (trace, failure)
    }

    /// Follows `waypoints` from the trace's last point (at waypoint 0).
    fn follow_path(
        &mut self,
        setup: &Setup,
        waypoints: &[Goal],
        trace: &mut Trace,
        settings: &PathSettings,
    ) -> Option<PathFailure> {
        for i in 1..waypoints.len() {
            let (a, b) = (
                (&waypoints[i - 1], (i - 1) as f64),
                (&waypoints[i], i as f64),
            );
            if let Err((reason, s)) = self.advance(setup, settings, trace, a, b, 0) {
                return Some(self.failure(i, s, reason, ""));
            }
        }
        None
    }

    /// Moves the trace from its last point (reaching `from`) to `to`,
    /// halving the step where it fails, `depth` halvings deep already.
    fn advance(
        &mut self,
        setup: &Setup,
        settings: &PathSettings,
        trace: &mut Trace,
        from: (&Goal, f64),
        to: (&Goal, f64),
        depth: u32,
    ) -> std::result::Result<(), Failed> {
        let q_from = trace
            .points
            .last()
            .expect("a point to start from")
            .q
            .clone();
        let c_from = *trace.clearances.last().expect("one per point");
        let span = self.span(setup, from.0, to.0);
        let verdict = self.step(setup, settings, trace, to.0, &q_from, c_from, span);
        match verdict {
            Ok((a, q, sweep)) => {
                let waypoint = (to.1.fract() == 0.0 && to.1 >= 0.0).then_some(to.1 as usize);
                let point = self.point_at(to.0, to.1, waypoint, &q, a.clearance);
                if let Some(sweep) = sweep {
                    trace.queries += sweep.queries;
                    trace.note(sweep.least, from.1 + sweep.at * (to.1 - from.1));
                    trace.bound = trace.bound.min(sweep.bound);
                }
                let most = q.iter().zip(&q_from).map(|(a, b)| (a - b).abs());
                trace.largest = most.fold(trace.largest, f64::max);
                trace.travel += self.distance(&q, &q_from);
                trace.length += span;
                trace.push(point, a.clearance);
                Ok(())
            }
            Err(_) if depth < settings.refinements => {
                let mid_goal = from.0.between(to.0, 0.5).expect("one kind");
                let mid = (&mid_goal, 0.5 * (from.1 + to.1));
                self.advance(setup, settings, trace, from, mid, depth + 1)?;
                self.advance(setup, settings, trace, mid, to, depth + 1)
            }
            Err(stop) => Err((stop, to.1)),
        }
    }

    /// One step from `q_from` to `goal`, `span` long: the answer (in
    /// `self.q` too) and the motion check, or why it fails.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        setup: &Setup,
        settings: &PathSettings,
        trace: &Trace,
        asked: &Goal,
        q_from: &[f64],
        c_from: Option<Clearance>,
        span: f64,
    ) -> std::result::Result<(Attempt, Vec<f64>, Option<Sweep>), PathStop> {
        let chain = &setup.chain;
        let goal = self.options.tolerance.solved_goal(asked);
        // Polish from the point before, without contact constraints first
        // (a step rarely needs them, and they cost most of a step among
        // obstacles), then with them; where both fail, one attempt from it.
        self.q.copy_from_slice(q_from);
        let mut a = if setup.collision.is_some() {
            let ps = setup.config.tuning.polish.clone();
            let p = self.polish_with(setup, &goal, ps, false);
            self.verify(setup, &goal, None, 0.0, Some(p))
        } else {
            let p = self.polish(setup, &goal);
            self.verify(setup, &goal, None, 0.0, Some(p))
        };
        if setup.collision.is_some() && !a.failures.none() {
            self.q.copy_from_slice(q_from);
            let p = self.polish(setup, &goal);
            a = self.verify(setup, &goal, None, 0.0, Some(p));
        }
        let mut limit = None;
        if !a.failures.none() {
            if a.failures.pose_only() {
                limit = self.joint_at_limit(&self.q);
            }
            self.q.copy_from_slice(q_from);
            self.clamp(chain);
            // Polish from `q_from` failed just now: no probe from it again.
            let probes = Probes {
                start: false,
                pool: PoolProbes::Off,
            };
            (a, _) = self.attempt(setup, &goal, false, false, Cap::Off, probes);
        }
        if !a.failures.none() {
            if let Some(joint) = limit {
                return Err(PathStop::Limit { joint });
            }
            return Err(self.stop_of(&a));
        }
        let q = self.q.clone();
        // Jumps: absolute per joint, then relative to the mean step.
        let moves = q.iter().zip(q_from).map(|(a, b)| (a - b).abs());
        let absolute = moves
            .clone()
            .enumerate()
            .find(|&(j, m)| m > settings.step_of(j))
            .map(|(joint, step)| PathStop::Jump {
                joint,
                step,
                threshold: settings.step_of(joint),
                relative: false,
            });
        let relative = || {
            let travel = self.distance(&q, q_from);
            let allowed = settings.jump_factor * span * trace.travel / trace.length;
            let checked = settings.jump_factor > 0.0 && trace.length > 1e-12;
            let most = moves.clone().enumerate().max_by(|x, y| x.1.total_cmp(&y.1));
            (checked && travel > allowed).then(|| PathStop::Jump {
                joint: most.map_or(0, |m| m.0),
                step: travel,
                threshold: allowed,
                relative: true,
            })
        };
        if let Some(jump) = absolute.or_else(relative) {
            return Err(limit.map_or(jump, |joint| PathStop::Limit { joint }));
        }
        // The motion between the two configurations.
        let mut sweep = None;
        if let (Some(col), Some(c0), Some(c1)) = (setup.collision.as_ref(), c_from, a.clearance) {
            let margin = setup.config.margin;
            let s = col.sweep(chain, q_from, &q, [c0, c1], margin, &mut self.frames);
            if !s.clear {
                return Err(PathStop::Collision { clearance: s.least });
            }
            sweep = Some(s);
        }
        Ok((a, q, sweep))
    }

    /// Path length between two goals: metres of tip motion plus
    /// `0.3 · reach / π` metres a radian of turn.
    fn span(&self, setup: &Setup, a: &Goal, b: &Goal) -> f64 {
        let moved = (b.point() - a.point()).norm();
        let turned = match (a, b) {
            (Goal::Pose(x), Goal::Pose(y)) => x.rotation.angle_to(&y.rotation),
            (Goal::Aim { direction: x, .. }, Goal::Aim { direction: y, .. }) => x.angle(y),
            _ => 0.0,
        };
        moved + setup.closeness_weight * turned
    }

    /// The point of configuration `q`, whose clearance is `clearance`, for
    /// the goal `asked` at `s`.
    fn point_at(
        &mut self,
        asked: &Goal,
        s: f64,
        waypoint: Option<usize>,
        q: &[f64],
        clearance: Option<Clearance>,
    ) -> PathPoint {
        let goal = self.options.tolerance.solved_goal(asked);
        let chain = &self.setup.chain;
        chain.body_frames(q, &mut self.frames);
        let (position_error, orientation_error) = goal.errors(&chain.tip_pose(&self.frames));
        let clearance = clearance.map(|c| c.distance);
        PathPoint {
            s,
            waypoint,
            q: q.to_vec(),
            position_error,
            orientation_error,
            clearance,
        }
    }

    /// Why an attempt that failed a check fails the step.
    fn stop_of(&self, a: &Attempt) -> PathStop {
        let f = &a.failures;
        if f.pose() == 0 && f.collision {
            PathStop::Collision {
                clearance: a.clearance.expect("a collision has a clearance"),
            }
        } else if f.pose() == 0 && f.rejected {
            PathStop::Rejected
        } else {
            PathStop::NotConverged
        }
    }

    /// Why the first waypoint's solve fails the path.
    fn failure_of_solution(&self, sol: &super::Solution, s: f64) -> PathFailure {
        let reason = match sol.status {
            Status::Unreachable { excess } => PathStop::Unreachable { excess },
            Status::NoCollisionFreeSolution => match sol.clearance {
                Some(clearance) => PathStop::Collision { clearance },
                None => PathStop::NotConverged,
            },
            Status::Rejected => PathStop::Rejected,
            _ => match self.joint_at_limit(&sol.q) {
                Some(joint) if sol.failures.pose_only() => PathStop::Limit { joint },
                _ => PathStop::NotConverged,
            },
        };
        self.failure(0, s, reason, "")
    }

    /// A joint of `q` resting on one of its limits, if any.
    fn joint_at_limit(&self, q: &[f64]) -> Option<usize> {
        self.setup.chain.joints.iter().zip(q).position(|(j, &x)| {
            j.limits
                .is_some_and(|l| x - l.lower < AT_LIMIT || l.upper - x < AT_LIMIT)
        })
    }

    /// A joint of `q` outside its limits, if any.
    fn joint_outside(&self, q: &[f64]) -> Option<usize> {
        let tol = self.setup.config.tuning.limit_tolerance;
        self.setup
            .chain
            .joints
            .iter()
            .zip(q)
            .position(|(j, &x)| j.limits.is_some_and(|l| !l.contains(x, tol)))
    }

    /// The failure at `waypoint`, its message naming joints and links;
    /// `what` names the configuration where it is not the waypoint's.
    fn failure(&self, waypoint: usize, s: f64, reason: PathStop, what: &str) -> PathFailure {
        let joints = &self.setup.chain.joints;
        let at = if what.is_empty() {
            format!("waypoint {waypoint}")
        } else {
            what.to_string()
        };
        let message = match &reason {
            PathStop::Unreachable { excess } => {
                format!("{at} is out of reach, by {excess:.4} m")
            }
            PathStop::Limit { joint } => format!(
                "{at}: joint {} rests on its limit where the path would take it on",
                joints[*joint].name
            ),
            PathStop::Collision { clearance } => format!(
                "{at}: {} at {:.4} m, closer than the margin {} m",
                self.describe(clearance),
                clearance.distance,
                self.setup.config.margin
            ),
            PathStop::Jump {
                joint,
                step,
                threshold,
                relative: false,
            } => format!(
                "{at}: joint {} would move {step:.4} rad in one step, more than \
                 {threshold:.4} rad (a branch change or a singularity)",
                joints[*joint].name
            ),
            PathStop::Jump {
                joint,
                step,
                threshold,
                relative: true,
            } => format!(
                "{at}: the joints would travel {step:.3e} rad in one step, more than the \
                 jump factor allows ({threshold:.3e} rad, against the mean step so far; joint \
                 {} moves most): a singularity or a branch change",
                joints[*joint].name
            ),
            PathStop::Rejected => format!("{at}: the validity check rejected the answer"),
            PathStop::NotConverged => {
                format!("{at}: no answer within the tolerance from the point before")
            }
        };
        PathFailure {
            waypoint,
            s,
            reason,
            message,
        }
    }
}

/// An error where `waypoints` is empty, mixes goal kinds or holds a
/// non-finite number.
fn check_waypoints(waypoints: &[Goal]) -> Result<()> {
    let Some(first) = waypoints.first() else {
        return Err(Error::Invalid("path: no waypoints given".into()));
    };
    for (i, w) in waypoints.iter().enumerate() {
        if GoalKind::of(w) != GoalKind::of(first) {
            return Err(Error::Invalid(format!(
                "path: waypoint {i} is a {:?} goal, waypoint 0 a {:?} goal; a path has one kind",
                GoalKind::of(w),
                GoalKind::of(first)
            )));
        }
        let finite = match w {
            Goal::Pose(p) => finite_pose(p),
            Goal::Position(p) => p.iter().all(|x| x.is_finite()),
            Goal::Aim {
                position,
                direction,
            } => position
                .iter()
                .chain(direction.iter())
                .all(|x| x.is_finite()),
        };
        if !finite {
            return Err(Error::Invalid(format!(
                "path: waypoint {i} holds a number that is not finite"
            )));
        }
    }
    Ok(())
}

fn finite_pose(p: &Isometry3<f64>) -> bool {
    p.translation.vector.iter().all(|x| x.is_finite())
        && p.rotation.coords.iter().all(|x| x.is_finite())
}

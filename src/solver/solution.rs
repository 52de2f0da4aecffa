//! What a solve answers: a [`Solution`] with its [`Status`] and the checks
//! it failed.

use std::time::Duration;

use serde::{Serialize, Serializer};

use crate::collision::Clearance;
use crate::polish::PolishReport;

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Every check passed: pose within the tolerance, limits (and
    /// consistency limits), clearance with obstacles, and the validity check
    /// where one is set.
    Solved,
    /// The budget was spent, or alike attempts showed the goal lies just
    /// beyond what the chain reaches exactly; the best answer is within
    /// limits and clear but outside the tolerance, within
    /// [`Options::approximate_within`](super::Options::approximate_within)
    /// (its errors are reported).
    Approximate,
    /// The goal is provably out of reach, by `excess` metres.
    Unreachable {
        /// How far beyond the chain's reach the goal lies.
        excess: f64,
    },
    /// The budget was spent; the best attempt reaches the goal within limits
    /// but collides (its clearance is reported).
    NoCollisionFreeSolution,
    /// The budget was spent; the best answer reaches the goal within limits
    /// and clear of obstacles, but the validity check rejected it (and every
    /// other such answer).
    Rejected,
    /// The budget was spent without an attempt that reaches the goal within
    /// limits.
    NotConverged,
}

impl Status {
    /// The status as the CLI and JSON print it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::Approximate => "approximate",
            Status::Rejected => "rejected",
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
    /// The validity check rejected it.
    pub rejected: bool,
}

impl Failures {
    /// Whether every check passed.
    pub fn none(&self) -> bool {
        !(self.position || self.orientation || self.limits || self.collision || self.rejected)
    }

    /// The failed checks by name.
    pub fn names(&self) -> Vec<&'static str> {
        [
            (self.position, "position"),
            (self.orientation, "orientation"),
            (self.limits, "limits"),
            (self.collision, "collision"),
            (self.rejected, "rejected"),
        ]
        .iter()
        .filter(|f| f.0)
        .map(|f| f.1)
        .collect()
    }

    /// Only the collision check failed.
    pub(crate) fn collision_only(&self) -> bool {
        self.collision && self.pose() == 0 && !self.rejected
    }

    /// Only the pose checks (position, orientation) failed.
    pub(crate) fn pose_only(&self) -> bool {
        (self.position || self.orientation) && !self.limits && !self.collision && !self.rejected
    }

    /// The number of pose checks failed (position, orientation, limits).
    pub(crate) fn pose(&self) -> usize {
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
    /// Orientation error by forward kinematics, radians: the full rotation
    /// angle, or with a free tool axis (and for aim goals) the angle between
    /// the tool's z axis and the goal's.
    pub orientation_error: f64,
    /// With a free tool axis on a pose goal: the turn of the answer about the
    /// tool's z axis from the goal orientation, radians in (−π, π].
    pub roll: Option<f64>,
    /// Weighted joint travel from the reference configuration (the start, or
    /// [`Options::reference`](super::Options::reference)), radians.
    pub travel: f64,
    /// Checks the best attempt failed.
    pub failures: Failures,
    /// Smallest clearance of the best attempt and between what (`None`
    /// without obstacles).
    pub clearance: Option<Clearance>,
    /// Largest misfit of a body in the recovery, metres (0 where no
    /// Riemannian solve produced the answer: `warm`, `start_probe`,
    /// `pool_probe`).
    pub recovery_residual: f64,
    /// Attempts made.
    pub attempts: usize,
    /// Answers the validity check rejected.
    pub rejections: usize,
    /// Trust-region iterations over all attempts.
    pub iterations: usize,
    /// Inner (conjugate-gradient) iterations over all attempts.
    pub inner_iterations: usize,
    /// Final cost of the best attempt's Riemannian solve (model units; 0
    /// where none produced the answer: `warm`, `start_probe`, `pool_probe`).
    pub cost: f64,
    /// What polish did on the best attempt, if it ran.
    pub polish: Option<PolishReport>,
    /// Whether the answer came from polishing the previous answer alone
    /// ([`Solver::track`](super::Solver::track)'s warm start).
    pub warm: bool,
    /// Whether the answer came from an attempt's probe from its start (or a
    /// flip of that), with no Riemannian solve
    /// ([`Tuning::start_probe`](super::Tuning::start_probe)).
    pub start_probe: bool,
    /// Where the answer came from the first attempt's probe from a start-pool
    /// entry (or a flip of that), with no Riemannian solve: the entry's rank,
    /// 0 for the one nearest the goal
    /// ([`Tuning::pool_probes`](super::Tuning::pool_probes)).
    pub pool_probe: Option<usize>,
    /// Wall-clock time of the whole solve, one-time setup excluded.
    pub time: Duration,
    /// One-time setup this solve did first, outside its clock and budget:
    /// the graphs for the goal's kind and the start pool, where
    /// [`Solver::prepare`](super::Solver::prepare) had not built them (zero
    /// otherwise).
    pub setup_time: Duration,
    /// Seed of the random restarts.
    pub seed: u64,
}

impl Serialize for Status {
    /// As [`Status::as_str`].
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl Serialize for Solution {
    /// The fields of the CLI's `--json` per goal (a contract: names never
    /// change, fields may be added): `status`, `unreachable_by`, `q`,
    /// `position_error`, `orientation_error` (`null` when not finite),
    /// `roll` (free tool axis only), `travel`, `within_limits`, `failed`,
    /// `min_clearance`, `recovery_residual`, `attempts`, `rejections`,
    /// `iterations`, `inner_iterations`, `cost`, `polish_steps`, `warm`,
    /// `start_probe`, `pool_probe` (the entry's rank or `null`), `time_ms`,
    /// `setup_ms`, `seed`.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Json<'a> {
            status: Status,
            unreachable_by: Option<f64>,
            q: &'a [f64],
            position_error: Option<f64>,
            orientation_error: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            roll: Option<f64>,
            travel: Option<f64>,
            within_limits: bool,
            failed: Vec<&'static str>,
            min_clearance: Option<f64>,
            recovery_residual: f64,
            attempts: usize,
            rejections: usize,
            iterations: usize,
            inner_iterations: usize,
            cost: Option<f64>,
            polish_steps: Option<usize>,
            warm: bool,
            start_probe: bool,
            pool_probe: Option<usize>,
            time_ms: f64,
            setup_ms: f64,
            seed: u64,
        }
        let finite = |x: f64| x.is_finite().then_some(x);
        Json {
            status: self.status,
            unreachable_by: match self.status {
                Status::Unreachable { excess } => Some(excess),
                _ => None,
            },
            q: &self.q,
            position_error: finite(self.position_error),
            orientation_error: finite(self.orientation_error),
            roll: self.roll,
            travel: finite(self.travel),
            within_limits: !self.failures.limits,
            failed: self.failures.names(),
            min_clearance: self.clearance.map(|c| c.distance),
            recovery_residual: self.recovery_residual,
            attempts: self.attempts,
            rejections: self.rejections,
            iterations: self.iterations,
            inner_iterations: self.inner_iterations,
            cost: finite(self.cost),
            polish_steps: self.polish.map(|p| p.steps),
            warm: self.warm,
            start_probe: self.start_probe,
            pool_probe: self.pool_probe,
            time_ms: self.time.as_secs_f64() * 1e3,
            setup_ms: self.setup_time.as_secs_f64() * 1e3,
            seed: self.seed,
        }
        .serialize(s)
    }
}

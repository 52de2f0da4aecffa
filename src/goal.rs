//! What is asked of the tip: a [`Goal`] in the base link's frame, its
//! [kind](GoalKind), and the pose errors of a tip against it.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::robot::{Chain, ChainKind};

/// An end-effector goal for the tip link, in the base link's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// Full pose: position and orientation.
    Pose(Isometry3<f64>),
    /// Position only; any orientation will do.
    Position(Point3<f64>),
    /// Position, and the direction of the tip's z axis (rotation about it is
    /// free): the goal of `spherical-N` chains.
    Aim {
        /// Tip position.
        position: Point3<f64>,
        /// Direction of the tip's z axis.
        direction: Unit<Vector3<f64>>,
    },
}

impl Goal {
    /// Where the tip must be: the goal's position.
    pub fn point(&self) -> Point3<f64> {
        match self {
            Goal::Pose(p) => Point3::from(p.translation.vector),
            Goal::Position(p) => *p,
            Goal::Aim { position, .. } => *position,
        }
    }

    /// Position error (m) and orientation error (rad) of a tip pose: the
    /// full rotation angle for a pose goal, the angle between z axes for an
    /// aim goal, 0 for a position goal.
    pub fn errors(&self, tip: &Isometry3<f64>) -> (f64, f64) {
        let pos = (tip.translation.vector - self.point().coords).norm();
        let rot = match self {
            Goal::Pose(p) => {
                // atan2 keeps full precision near zero, where acos does not.
                let d = tip.rotation.inverse() * p.rotation;
                2.0 * d.imag().norm().atan2(d.w.abs())
            }
            Goal::Position(_) => 0.0,
            Goal::Aim { direction, .. } => {
                let z = tip.rotation * Vector3::z();
                z.cross(direction).norm().atan2(z.dot(direction))
            }
        };
        (pos, rot)
    }

    /// A full pose goal from a position and a quaternion `[x, y, z, w]`
    /// (normalised here). An error for non-finite numbers or a zero
    /// quaternion.
    ///
    /// ```
    /// let goal = edmik::Goal::pose([0.5, 0.1, 0.4], [1.0, 0.0, 0.0, 0.0])?;
    /// assert!((goal.point().x - 0.5).abs() < 1e-12);
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn pose(position: impl Into<Point3<f64>>, quaternion_xyzw: [f64; 4]) -> Result<Goal> {
        let position = finite_point("goal position", position.into())?;
        if !quaternion_xyzw.iter().all(|x| x.is_finite()) {
            return Err(Error::Invalid(format!(
                "goal quaternion must be finite numbers [x, y, z, w], got {quaternion_xyzw:?}"
            )));
        }
        let [x, y, z, w] = quaternion_xyzw;
        let q = Quaternion::new(w, x, y, z);
        if q.norm() < 1e-12 {
            return Err(Error::Invalid(
                "goal quaternion must not be zero ([x, y, z, w])".into(),
            ));
        }
        Ok(Goal::Pose(Isometry3::from_parts(
            Translation3::from(position.coords),
            UnitQuaternion::from_quaternion(q),
        )))
    }

    /// A full pose goal from a position and roll, pitch, yaw about the fixed
    /// x, y, z axes (the URDF convention), radians.
    pub fn from_rpy(position: impl Into<Point3<f64>>, rpy: [f64; 3]) -> Result<Goal> {
        let position = finite_point("goal position", position.into())?;
        if !rpy.iter().all(|x| x.is_finite()) {
            return Err(Error::Invalid(format!(
                "goal rpy must be finite numbers, got {rpy:?}"
            )));
        }
        Ok(Goal::Pose(Isometry3::from_parts(
            Translation3::from(position.coords),
            UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        )))
    }

    /// A position-only goal (any orientation will do). An error for
    /// non-finite numbers.
    pub fn position(position: impl Into<Point3<f64>>) -> Result<Goal> {
        finite_point("goal position", position.into()).map(Goal::Position)
    }

    /// The goal of `kind` that configuration `q` of `chain` reaches: the tip
    /// pose, its position, or its position and z axis.
    pub fn reached(chain: &Chain, q: &[f64], kind: GoalKind) -> Goal {
        let tip = chain.fk(q);
        match kind {
            GoalKind::Pose => Goal::Pose(tip),
            GoalKind::Position => Goal::Position(Point3::from(tip.translation.vector)),
            GoalKind::Aim => Goal::Aim {
                position: Point3::from(tip.translation.vector),
                direction: Unit::new_normalize(tip.rotation * Vector3::z()),
            },
        }
    }

    /// The goal configuration `q` reaches, of the kind the chain's point
    /// model takes in full: a pose for arms and planar chains, position and
    /// tip direction for spherical chains.
    pub fn reached_in_full(chain: &Chain, q: &[f64]) -> Goal {
        let kind = match chain.kind {
            ChainKind::Spherical => GoalKind::Aim,
            _ => GoalKind::Pose,
        };
        Goal::reached(chain, q, kind)
    }
}

fn finite_point(what: &str, p: Point3<f64>) -> Result<Point3<f64>> {
    if p.iter().all(|x| x.is_finite()) {
        Ok(p)
    } else {
        Err(Error::Invalid(format!(
            "{what} must be finite numbers, got [{}, {}, {}]",
            p.x, p.y, p.z
        )))
    }
}

/// Which kind of goal a graph is built for; the structure of the graph depends
/// on it, the goal's values do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GoalKind {
    /// Full pose.
    Pose,
    /// Position only.
    Position,
    /// Position and tip z direction.
    Aim,
}

impl GoalKind {
    /// The kind of a goal.
    pub fn of(goal: &Goal) -> GoalKind {
        match goal {
            Goal::Pose(_) => GoalKind::Pose,
            Goal::Position(_) => GoalKind::Position,
            Goal::Aim { .. } => GoalKind::Aim,
        }
    }
}

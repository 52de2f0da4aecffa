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
        (self.position_error(tip), self.orientation_error(tip))
    }

    /// Position error (m) of a tip pose: the first of [`Goal::errors`].
    pub fn position_error(&self, tip: &Isometry3<f64>) -> f64 {
        (tip.translation.vector - self.point().coords).norm()
    }

    /// Orientation error (rad) of a tip pose: the second of [`Goal::errors`].
    pub fn orientation_error(&self, tip: &Isometry3<f64>) -> f64 {
        match self {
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
        }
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

    /// The goal a fraction `t ∈ [0, 1]` of the way from `self` to `other`:
    /// positions interpolated linearly, orientations (and aim directions) by
    /// slerp. Goals of different kinds do not mix: `None`.
    ///
    /// ```
    /// use edmik::Goal;
    /// let a = Goal::from_rpy([0.4, 0.0, 0.3], [0.0, 0.0, 0.0])?;
    /// let b = Goal::from_rpy([0.6, 0.0, 0.3], [0.0, 0.0, 1.0])?;
    /// let Some(Goal::Pose(m)) = a.between(&b, 0.5) else { panic!() };
    /// assert!((m.translation.x - 0.5).abs() < 1e-12);
    /// assert!((m.rotation.angle() - 0.5).abs() < 1e-12);
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn between(&self, other: &Goal, t: f64) -> Option<Goal> {
        let lerp = |a: &Point3<f64>, b: &Point3<f64>| a + (b - a) * t;
        Some(match (self, other) {
            (Goal::Pose(a), Goal::Pose(b)) => {
                let (pa, pb) = (
                    Point3::from(a.translation.vector),
                    b.translation.vector.into(),
                );
                let rotation = a
                    .rotation
                    .try_slerp(&b.rotation, t, 1e-12)
                    .unwrap_or(if t < 0.5 { a.rotation } else { b.rotation });
                Goal::Pose(Isometry3::from_parts(
                    Translation3::from(lerp(&pa, &pb).coords),
                    rotation,
                ))
            }
            (Goal::Position(a), Goal::Position(b)) => Goal::Position(lerp(a, b)),
            (
                Goal::Aim {
                    position: pa,
                    direction: da,
                },
                Goal::Aim {
                    position: pb,
                    direction: db,
                },
            ) => Goal::Aim {
                position: lerp(pa, pb),
                direction: da
                    .try_slerp(db, t, 1e-12)
                    .unwrap_or(if t < 0.5 { *da } else { *db }),
            },
            _ => return None,
        })
    }

    /// The waypoints of a straight tool move from pose `from` to pose `to`:
    /// evenly spaced, at most `step` metres and `turn` radians apart (the
    /// orientation slerped), both ends included. An error where `step` or
    /// `turn` is not a positive finite number, or the move needs more than a
    /// million waypoints.
    ///
    /// ```
    /// use edmik::Goal;
    /// use edmik::nalgebra::{Isometry3, Vector3};
    /// let from = Isometry3::translation(0.5, 0.0, 0.3);
    /// let to = Isometry3::translation(0.5, 0.2, 0.3);
    /// let line = Goal::line(&from, &to, 0.001, 0.01)?;
    /// assert_eq!(line.len(), 201); // 20 cm at 1 mm
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn line(
        from: &Isometry3<f64>,
        to: &Isometry3<f64>,
        step: f64,
        turn: f64,
    ) -> Result<Vec<Goal>> {
        for (name, v) in [("step", step), ("turn", turn)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Invalid(format!(
                    "line {name}: must be a positive finite number, got {v}"
                )));
            }
        }
        for (name, p) in [("from", from), ("to", to)] {
            let finite = p.translation.vector.iter().all(|x| x.is_finite())
                && p.rotation.coords.iter().all(|x| x.is_finite());
            if !finite {
                return Err(Error::Invalid(format!(
                    "line {name}: the pose must be finite numbers"
                )));
            }
        }
        let length = (to.translation.vector - from.translation.vector).norm();
        let angle = from.rotation.angle_to(&to.rotation);
        // Rounding must not add a waypoint: 0.2 / 0.001 is 200.00000000000003.
        let pieces = ((length / step).max(angle / turn) - 1e-9).ceil().max(1.0);
        if pieces > 1e6 {
            return Err(Error::Invalid(format!(
                "line: {length:.3} m and {angle:.3} rad at {step} m and {turn} rad a step \
                 need {pieces} waypoints, more than a million"
            )));
        }
        let n = pieces as usize;
        let (a, b) = (Goal::Pose(*from), Goal::Pose(*to));
        Ok((0..=n)
            .map(|i| a.between(&b, i as f64 / n as f64).expect("two poses"))
            .collect())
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

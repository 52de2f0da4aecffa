//! What is asked: obstacles, goals, and scene files that bundle them with a
//! robot.

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};

/// An obstacle in the base link's frame (metres). Spheres enter the distance
/// model as they are; boxes and capsules are covered by spheres there and
/// checked exactly by parry.
#[derive(Clone, Debug, PartialEq)]
pub enum Obstacle {
    /// A ball.
    Sphere {
        /// Centre.
        center: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// A box.
    Box {
        /// Centre.
        center: Point3<f64>,
        /// Half side lengths along the box's own axes.
        half_extents: Vector3<f64>,
        /// Orientation of the box's axes.
        rotation: UnitQuaternion<f64>,
    },
    /// A capsule: the points within `radius` of the segment `a`–`b`.
    Capsule {
        /// First end of the segment.
        a: Point3<f64>,
        /// Second end of the segment.
        b: Point3<f64>,
        /// Radius.
        radius: f64,
    },
}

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
    /// The goal's position.
    pub fn position(&self) -> Point3<f64> {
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
        let pos = (tip.translation.vector - self.position().coords).norm();
        let rot = match self {
            Goal::Pose(p) => tip.rotation.angle_to(&p.rotation),
            Goal::Position(_) => 0.0,
            Goal::Aim { direction, .. } => {
                let z = tip.rotation * Vector3::z();
                z.angle(direction)
            }
        };
        (pos, rot)
    }
}

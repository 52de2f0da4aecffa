//! The goal path: a path of goals from a start's own tip pose to the
//! goal, for the solve to follow stage by stage.
//!
//! A redundant arm that starts far from its goal — the Panda from its zero
//! configuration, pointing straight up, for a goal behind it — often ends its
//! Riemannian solve in a local minimum: the whole arm has to swing round, and
//! the straight way through the point space folds it instead. Solving first
//! for goals along a path from where the start's tip is, each stage from the
//! answer to the one before, keeps every stage close to an answer.
//!
//! The path runs in cylinder coordinates about the first joint's axis, the
//! way an arm moves: the angle about the axis, the distance from it and the
//! height along it change linearly. The orientation turns with the angle
//! about the axis, and the rest of the way by a constant-speed rotation.
//!
//! ```
//! use edmik::goal_path::GoalPath;
//! use edmik::nalgebra::{Isometry3, Point3, Vector3};
//! use edmik::Goal;
//!
//! // From a tip at x = 1 to a goal at y = 1, about the z axis.
//! let from = Isometry3::translation(1.0, 0.0, 0.5);
//! let goal = Goal::Position(Point3::new(0.0, 1.0, 0.5));
//! let path = GoalPath::new(Point3::origin(), Vector3::z_axis(), &from, &goal);
//! // Half way: a quarter turn's half, at the same radius and height.
//! let half = path.at(0.5).point();
//! let s = std::f64::consts::FRAC_1_SQRT_2;
//! assert!((half - Point3::new(s, s, 0.5)).norm() < 1e-12);
//! // The arc is π/2 long: 0.25 a stage takes 7 stages.
//! assert_eq!(path.stages(0.25, 1.0, 10), 7);
//! ```

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::goal::Goal;

/// Radius below which a point counts as on the axis (metres): its angle
/// about the axis is then taken from the other end of the path.
const ON_AXIS: f64 = 1e-9;

/// A path of goals from a start's tip pose to a goal (see the
/// [module](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct GoalPath {
    origin: Point3<f64>,
    axis: Unit<Vector3<f64>>,
    from: Isometry3<f64>,
    goal: Goal,
    /// Unit direction from the axis towards the start's tip (or, with the
    /// tip on the axis, towards the goal).
    radial: Vector3<f64>,
    /// Distances from the axis: start, goal.
    rho: (f64, f64),
    /// Heights along the axis: start, goal.
    height: (f64, f64),
    /// Turn about the axis from the start's tip to the goal, radians.
    turn: f64,
    /// The rotation left after the turn about the axis: orientation (pose
    /// goals) or tip z direction (aim goals); identity for position goals.
    rest: UnitQuaternion<f64>,
}

impl GoalPath {
    /// The path from the tip pose `from` to `goal` about the axis through
    /// `origin` along `axis` (base frame).
    pub fn new(
        origin: Point3<f64>,
        axis: Unit<Vector3<f64>>,
        from: &Isometry3<f64>,
        goal: &Goal,
    ) -> GoalPath {
        let split = |p: Point3<f64>| {
            let v = p - origin;
            let h = axis.dot(&v);
            (v - axis.into_inner() * h, h)
        };
        let (ra, ha) = split(Point3::from(from.translation.vector));
        let (rb, hb) = split(goal.point());
        let (na, nb) = (ra.norm(), rb.norm());
        let (radial, turn) = match (na > ON_AXIS, nb > ON_AXIS) {
            (true, true) => {
                let (ea, eb) = (ra / na, rb / nb);
                (ea, axis.dot(&ea.cross(&eb)).atan2(ea.dot(&eb)))
            }
            (true, false) => (ra / na, 0.0),
            (false, true) => (rb / nb, 0.0),
            (false, false) => (Vector3::zeros(), 0.0),
        };
        let turned = UnitQuaternion::from_axis_angle(&axis, turn) * from.rotation;
        let rest = match goal {
            Goal::Pose(p) => p.rotation * turned.inverse(),
            Goal::Position(_) => UnitQuaternion::identity(),
            Goal::Aim { direction, .. } => {
                let d = turned * Vector3::z();
                if d.dot(direction) < 0.0 && d.cross(direction).norm() < 1e-6 {
                    // (Almost) opposite directions, whose cross product is
                    // too short to give an axis: half a turn about a normal.
                    let n = d.cross(&Vector3::x());
                    let n = if n.norm() > 0.1 {
                        n
                    } else {
                        d.cross(&Vector3::y())
                    };
                    UnitQuaternion::from_axis_angle(&Unit::new_normalize(n), std::f64::consts::PI)
                } else {
                    UnitQuaternion::rotation_between(&d, direction)
                        .unwrap_or_else(UnitQuaternion::identity)
                }
            }
        };
        GoalPath {
            origin,
            axis,
            from: *from,
            goal: *goal,
            radial,
            rho: (na, nb),
            height: (ha, hb),
            turn,
            rest,
        }
    }

    /// The goal at fraction `t` of the way (0: the start's tip pose, 1: the
    /// goal itself; `t` is clamped into 0 … 1), of the goal's kind.
    pub fn at(&self, t: f64) -> Goal {
        if t >= 1.0 || t.is_nan() {
            return self.goal;
        }
        let t = t.max(0.0);
        let lerp = |(a, b): (f64, f64)| a + t * (b - a);
        let about = UnitQuaternion::from_axis_angle(&self.axis, t * self.turn);
        let position = self.origin
            + self.axis.into_inner() * lerp(self.height)
            + about * self.radial * lerp(self.rho);
        let rotation = self.rest.powf(t) * about * self.from.rotation;
        match self.goal {
            Goal::Pose(_) => Goal::Pose(Isometry3::from_parts(
                Translation3::from(position.coords),
                rotation,
            )),
            Goal::Position(_) => Goal::Position(position),
            Goal::Aim { .. } => Goal::Aim {
                position,
                direction: Unit::new_normalize(rotation * Vector3::z()),
            },
        }
    }

    /// Turn about the axis from the start's tip to the goal, radians (in
    /// −π … π; 0 where either lies on the axis).
    pub fn turn(&self) -> f64 {
        self.turn
    }

    /// Stages the path takes when each moves the goal's position at most
    /// `step` (metres, along the path) and turns its orientation at most
    /// `turn` (radians): at least 1, at most `most` (which, where it binds,
    /// makes the stages longer).
    pub fn stages(&self, step: f64, turn: f64, most: usize) -> usize {
        // The speed along the path is at most this length: the turn sweeps
        // at most the larger radius.
        let length = ((self.rho.0.max(self.rho.1) * self.turn).powi(2)
            + (self.rho.1 - self.rho.0).powi(2)
            + (self.height.1 - self.height.0).powi(2))
        .sqrt();
        let rotation = match self.goal {
            Goal::Position(_) => 0.0,
            _ => self.turn.abs() + self.rest.angle(),
        };
        let n = (length / step).max(rotation / turn).ceil();
        (n as usize).clamp(1, most.max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn pose_error(a: &Goal, b: &Goal) -> f64 {
        match (a, b) {
            (Goal::Pose(p), Goal::Pose(q)) => {
                (p.translation.vector - q.translation.vector).norm()
                    + p.rotation.angle_to(&q.rotation)
            }
            (Goal::Aim { direction: d, .. }, Goal::Aim { direction: e, .. }) => {
                (a.point() - b.point()).norm() + d.angle(e)
            }
            _ => (a.point() - b.point()).norm(),
        }
    }

    fn tilted_axis() -> (Point3<f64>, Unit<Vector3<f64>>) {
        (
            Point3::new(0.1, -0.2, 0.3),
            Unit::new_normalize(Vector3::new(0.2, 0.1, 1.0)),
        )
    }

    #[test]
    fn the_path_runs_from_the_start_pose_to_the_goal() {
        let (origin, axis) = tilted_axis();
        let from = Isometry3::new(Vector3::new(0.8, 0.1, 0.4), Vector3::new(0.3, -0.5, 0.2));
        let target = Isometry3::new(Vector3::new(-0.6, -0.3, 0.9), Vector3::new(-1.0, 2.0, 0.5));
        let goals = [
            Goal::Pose(target),
            Goal::Position(Point3::from(target.translation.vector)),
            Goal::Aim {
                position: Point3::from(target.translation.vector),
                direction: Unit::new_normalize(Vector3::new(0.0, -1.0, -0.2)),
            },
        ];
        for goal in goals {
            let path = GoalPath::new(origin, axis, &from, &goal);
            assert!(pose_error(&path.at(1.0 - 1e-12), &goal) < 1e-9);
            let start = match goal {
                Goal::Pose(_) => Goal::Pose(from),
                Goal::Position(_) => Goal::Position(Point3::from(from.translation.vector)),
                Goal::Aim { .. } => Goal::Aim {
                    position: Point3::from(from.translation.vector),
                    direction: Unit::new_normalize(from.rotation * Vector3::z()),
                },
            };
            assert!(pose_error(&path.at(0.0), &start) < 1e-12, "{goal:?}");
        }
    }

    #[test]
    fn the_path_keeps_to_cylinder_coordinates_about_the_axis() {
        let (origin, axis) = tilted_axis();
        let from = Isometry3::new(Vector3::new(0.8, 0.1, 0.4), Vector3::zeros());
        let goal = Goal::Position(Point3::new(-0.7, -0.4, 1.1));
        let path = GoalPath::new(origin, axis, &from, &goal);
        let cylinder = |p: Point3<f64>| {
            let v = p - origin;
            let h = axis.dot(&v);
            let r = v - axis.into_inner() * h;
            (r, h)
        };
        let (ra, ha) = cylinder(from.translation.vector.into());
        let (rb, hb) = cylinder(goal.point());
        let angle = |r: Vector3<f64>| axis.dot(&ra.cross(&r)).atan2(ra.dot(&r));
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let (r, h) = cylinder(path.at(t).point());
            let lerp = |a: f64, b: f64| a + t * (b - a);
            assert!((r.norm() - lerp(ra.norm(), rb.norm())).abs() < 1e-12);
            assert!((h - lerp(ha, hb)).abs() < 1e-12);
            assert!((angle(r) - t * angle(rb)).abs() < 1e-12);
        }
    }

    #[test]
    fn the_orientation_turns_with_the_angle_then_the_rest_of_the_way() {
        // From x = 1 to y = 1 about z: a quarter turn about the axis, and the
        // goal's orientation tilted a quarter about y beyond that.
        let from = Isometry3::translation(1.0, 0.0, 0.0);
        let quarter = |axis: Unit<Vector3<f64>>| UnitQuaternion::from_axis_angle(&axis, PI / 2.0);
        let goal = Isometry3::from_parts(
            Translation3::new(0.0, 1.0, 0.0),
            quarter(Vector3::y_axis()) * quarter(Vector3::z_axis()),
        );
        let path = GoalPath::new(
            Point3::origin(),
            Vector3::z_axis(),
            &from,
            &Goal::Pose(goal),
        );
        let Goal::Pose(half) = path.at(0.5) else {
            panic!("a pose goal's path is of poses")
        };
        // Half way: an eighth about the axis, then an eighth of a tilt.
        let eighth = |axis| UnitQuaternion::from_axis_angle(&axis, PI / 4.0);
        let expected = eighth(Vector3::y_axis()) * eighth(Vector3::z_axis());
        assert!(half.rotation.angle_to(&expected) < 1e-12, "{half}");
        let s = std::f64::consts::FRAC_1_SQRT_2;
        assert!((half.translation.vector - Vector3::new(s, s, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn opposite_aim_directions_turn_half_round_a_normal() {
        let from = Isometry3::translation(1.0, 0.0, 0.0);
        for tilt in [0.0, 1e-14, 1e-9] {
            let direction = Unit::new_normalize(Vector3::new(tilt, 0.0, -1.0));
            let goal = Goal::Aim {
                position: Point3::new(1.0, 0.0, 1.0),
                direction,
            };
            let path = GoalPath::new(Point3::origin(), Vector3::z_axis(), &from, &goal);
            let Goal::Aim { direction: mid, .. } = path.at(0.5) else {
                panic!("an aim goal's path is of aims")
            };
            assert!(mid.z.abs() < 1e-6, "{tilt}: {mid:?}");
            let Goal::Aim { direction: end, .. } = path.at(1.0 - 1e-9) else {
                panic!("an aim goal's path is of aims")
            };
            assert!(end.angle(&direction) < 1e-6, "{tilt}: {end:?}");
        }
    }

    #[test]
    fn points_on_the_axis_make_straight_paths() {
        let z = Vector3::z_axis();
        let line = |a: Point3<f64>, b: Point3<f64>| {
            let path = GoalPath::new(
                Point3::origin(),
                z,
                &Isometry3::translation(a.x, a.y, a.z),
                &Goal::Position(b),
            );
            assert_eq!(path.turn(), 0.0);
            for k in 0..=4 {
                let t = k as f64 / 4.0;
                let p = path.at(t).point();
                assert!((p.coords - a.coords.lerp(&b.coords, t)).norm() < 1e-12);
            }
        };
        line(Point3::new(0.0, 0.0, 1.0), Point3::new(-1.0, 0.0, 0.0));
        line(Point3::new(0.5, 0.5, 1.0), Point3::new(0.0, 0.0, 2.0));
        line(Point3::new(0.0, 0.0, 1.0), Point3::new(0.0, 0.0, -1.0));
        // Outside 0 … 1, the ends.
        let path = GoalPath::new(
            Point3::origin(),
            z,
            &Isometry3::translation(1.0, 0.0, 0.0),
            &Goal::Position(Point3::new(0.0, 2.0, 0.0)),
        );
        assert_eq!(path.at(-1.0).point(), Point3::new(1.0, 0.0, 0.0));
        assert_eq!(path.at(2.0).point(), Point3::new(0.0, 2.0, 0.0));
    }

    #[test]
    fn stages_follow_the_length_and_the_turn() {
        let from = Isometry3::translation(1.0, 0.0, 0.0);
        let z = Vector3::z_axis();
        // Half a turn at radius 1: π long.
        let back = Goal::Position(Point3::new(-1.0, 0.0, 0.0));
        let path = GoalPath::new(Point3::origin(), z, &from, &back);
        assert_eq!(path.stages(1.0, 1.0, 8), 4);
        assert_eq!(path.stages(1.0, 1.0, 2), 2);
        assert_eq!(path.stages(10.0, 1.0, 8), 1);
        // Pose goals count their rotation too: no move, a half turn about x.
        let flipped = Isometry3::new(Vector3::x(), Vector3::new(PI, 0.0, 0.0));
        let path = GoalPath::new(Point3::origin(), z, &from, &Goal::Pose(flipped));
        assert_eq!(path.stages(1.0, 0.5, 10), 7);
        // Half round the axis, the orientation turned with it: π of turn.
        let round = Isometry3::new(-Vector3::x(), Vector3::new(0.0, 0.0, PI));
        let path = GoalPath::new(Point3::origin(), z, &from, &Goal::Pose(round));
        assert_eq!(path.stages(1.0, 0.5, 10), 7);
        assert_eq!(path.stages(1.0, 1.0, 10), 4);
        // The larger radius bounds the length: from radius 0.1 to 1, half a
        // turn is at most π long.
        let inner = Isometry3::translation(0.1, 0.0, 0.0);
        let path = GoalPath::new(Point3::origin(), z, &inner, &back);
        assert_eq!(path.stages(0.5, 1.0, 10), 7);
        // A tip on the axis: no turn about it, a straight path.
        let on_axis = Isometry3::translation(0.0, 0.0, 1.0);
        let path = GoalPath::new(Point3::origin(), z, &on_axis, &back);
        assert_eq!(path.turn, 0.0);
        assert!((path.at(0.5).point() - Point3::new(-0.5, 0.0, 0.5)).norm() < 1e-12);
    }
}

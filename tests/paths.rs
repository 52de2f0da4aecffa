//! Cartesian paths: completed where a continuous path exists, stopped with
//! the reason (collision, jump, limit, unreachable) where none does, and
//! the motion between waypoints checked, not only the waypoints.

mod common;

use common::{panda, ur10};
use edmik::eval::line_case;
use edmik::nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use edmik::{
    Body, Chain, Config, Goal, Limits, Obstacle, PathAnswer, PathSettings, PathStop, Scene, Solver,
};

/// Checks what every answer must hold: each reached waypoint within 1e-6 by
/// forward kinematics, no joint step above the threshold, every point
/// within the limits.
fn check_answer(chain: &Chain, waypoints: &[Goal], answer: &PathAnswer, threshold: f64) {
    for p in &answer.points {
        assert!(
            chain.within_limits(&p.q, 1e-9),
            "point at s = {} outside limits",
            p.s
        );
        if let Some(w) = p.waypoint {
            let (pe, oe) = waypoints[w].errors(&chain.fk(&p.q));
            assert!(
                pe <= 1e-6 && oe <= 1e-6,
                "waypoint {w}: errors {pe:e} m, {oe:e} rad"
            );
        }
    }
    for pair in answer.points.windows(2) {
        let most = pair[0]
            .q
            .iter()
            .zip(&pair[1].q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            most <= threshold,
            "a joint moved {most} rad at s = {}",
            pair[1].s
        );
    }
    let reached = answer
        .points
        .iter()
        .filter(|p| p.waypoint.is_some())
        .count();
    assert_eq!(reached, answer.reached);
}

#[test]
fn line_has_evenly_spaced_waypoints_with_both_ends() {
    let from = Isometry3::from_parts(
        Vector3::new(0.5, 0.0, 0.3).into(),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.0),
    );
    let to = Isometry3::from_parts(
        Vector3::new(0.5, 0.2, 0.3).into(),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
    );
    // 20 cm at 1 cm, but 0.5 rad at 0.01 rad needs 50 pieces.
    let line = Goal::line(&from, &to, 0.01, 0.01).unwrap();
    assert_eq!(line.len(), 51);
    let (Goal::Pose(a), Goal::Pose(b)) = (line[0], line[50]) else {
        panic!("pose waypoints")
    };
    assert!((a.translation.vector - from.translation.vector).norm() < 1e-12);
    assert!((b.translation.vector - to.translation.vector).norm() < 1e-12);
    assert!(b.rotation.angle_to(&to.rotation) < 1e-12);
    assert!(Goal::line(&from, &to, 0.0, 0.01).is_err());
    assert!(Goal::line(&from, &to, 0.01, f64::NAN).is_err());
}

#[test]
fn ur10_lines_with_known_paths_are_completed_from_their_start() {
    let mut solver = Solver::new(ur10(), Config::default()).unwrap();
    let settings = PathSettings::default();
    for i in 0..10 {
        let case = line_case(&mut solver, 3, i, 0.2, 0.001).expect("a line is drawn");
        let answer = solver
            .path(&case.waypoints, Some(&case.start), &settings)
            .unwrap();
        assert!(answer.complete(), "line {i}: {:?}", answer.failure);
        assert_eq!(answer.reached, 201);
        assert_eq!(answer.fraction, 1.0);
        // The start reaches the first waypoint: it is the first point.
        assert_eq!(answer.points[0].q, case.start);
        check_answer(solver.chain(), &case.waypoints, &answer, 0.1);
    }
}

#[test]
fn panda_lines_among_obstacles_keep_their_clearance_along_the_motion() {
    let scene = Scene::load(common::root().join("scenes/panda-cube.toml")).unwrap();
    let mut solver = Solver::from_scene(&scene).unwrap();
    let margin = solver.config().margin;
    for i in 0..5 {
        let case = line_case(&mut solver, 5, i, 0.2, 0.001).expect("a line is drawn");
        let answer = solver
            .path(&case.waypoints, Some(&case.start), &PathSettings::default())
            .unwrap();
        assert!(answer.complete(), "line {i}: {:?}", answer.failure);
        check_answer(solver.chain(), &case.waypoints, &answer, 0.1);
        let bound = answer.clearance_bound.expect("obstacles: a bound");
        let least = answer.least_clearance.as_ref().expect("obstacles: a least");
        assert!(bound >= margin && bound <= least.distance + 1e-12);
        // Dense samples of the motion never come closer than the bound.
        for pair in answer.points.windows(2) {
            for k in 1..8 {
                let f = k as f64 / 8.0;
                let q: Vec<f64> = pair[0]
                    .q
                    .iter()
                    .zip(&pair[1].q)
                    .map(|(a, b)| a + f * (b - a))
                    .collect();
                let c = solver.clearance(&q).unwrap();
                assert!(
                    c.distance >= bound - 1e-9,
                    "{} below the bound {bound}",
                    c.distance
                );
            }
        }
    }
}

#[test]
fn path_without_start_chooses_a_first_solution_and_completes() {
    let mut solver = Solver::new(panda(), Config::default()).unwrap();
    let case = line_case(&mut solver, 9, 0, 0.1, 0.002).unwrap();
    let answer = solver
        .path(&case.waypoints, None, &PathSettings::default())
        .unwrap();
    assert!(answer.complete(), "{:?}", answer.failure);
    assert!(answer.starts_tried >= 1);
    check_answer(solver.chain(), &case.waypoints, &answer, 0.1);
}

#[test]
fn path_answers_repeat_exactly() {
    let mut solver = Solver::new(ur10(), Config::default()).unwrap();
    let case = line_case(&mut solver, 4, 1, 0.1, 0.001).unwrap();
    let run = |s: &mut Solver| {
        s.path(&case.waypoints, None, &PathSettings::default())
            .unwrap()
            .points
    };
    let first = run(&mut solver);
    let mut clone = solver.clone();
    assert_eq!(first, run(&mut solver));
    assert_eq!(first, run(&mut clone));
}

/// A UR10 line of `length` metres along `dir` from configuration `q0` at 1 mm.
fn ur10_line(q0: &[f64], dir: Vector3<f64>, length: f64) -> Vec<Goal> {
    let chain = ur10();
    let from = chain.fk(q0);
    let mut to = from;
    to.translation.vector += dir * length;
    Goal::line(&from, &to, 0.001, 0.01).unwrap()
}

#[test]
fn path_through_an_obstacle_stops_before_it_naming_the_obstacle() {
    let q0 = [0.3, -1.2, 1.4, -1.8, -1.5, 0.2];
    // Along the tool's x axis (out of the flange).
    let dir = ur10().fk(&q0).rotation * Vector3::x();
    let line = ur10_line(&q0, dir, 0.2);
    // A ball of 2 cm on the line, 12 cm along.
    let Goal::Pose(at) = line[120] else { panic!() };
    let ball = Obstacle::Sphere {
        center: Point3::from(at.translation.vector),
        radius: 0.02,
    };
    let mut solver = Solver::with_obstacles(ur10(), &[ball], Config::default()).unwrap();
    let answer = solver
        .path(&line, Some(&q0), &PathSettings::default())
        .unwrap();
    let failure = answer.failure.as_ref().expect("the path stops");
    let PathStop::Collision { clearance } = failure.reason else {
        panic!("a collision, got {:?}", failure.reason)
    };
    assert_eq!(clearance.other, Body::Obstacle(0));
    assert!(
        failure.message.contains("obstacle 0"),
        "{}",
        failure.message
    );
    assert!(failure.waypoint < 120, "stopped at {}", failure.waypoint);
    assert!(answer.reached > 0 && answer.fraction < 1.0);
    assert_eq!(answer.reached, failure.waypoint);
    // Every point answered is clear.
    assert!(answer.points.iter().all(|p| p.clearance.unwrap() >= 0.0));
    check_answer(solver.chain(), &line, &answer, 0.1);
}

#[test]
fn path_near_a_singularity_reports_the_jump() {
    // A planar 3-link arm at constant heading: its wrist point passes 2 mm
    // from the base, where the first joint must spin half a turn.
    let chain = Chain::planar(3);
    let pose = |x: f64, y: f64| Isometry3::translation(x + 1.0, y, 0.0);
    let line = Goal::line(&pose(-0.3, 0.002), &pose(0.3, 0.002), 0.001, 0.01).unwrap();
    let mut solver = Solver::new(chain, Config::default()).unwrap();
    let answer = solver.path(&line, None, &PathSettings::default()).unwrap();
    let failure = answer.failure.as_ref().expect("the path stops");
    assert!(
        matches!(failure.reason, PathStop::Jump { joint: 0, .. }),
        "{:?}: {}",
        failure.reason,
        failure.message
    );
    assert!(
        (250..=300).contains(&failure.waypoint),
        "stopped at {}",
        failure.waypoint
    );
    check_answer(solver.chain(), &line, &answer, 0.1);
    // 5 cm from the base the same line is followed to its end.
    let line = Goal::line(&pose(-0.3, 0.05), &pose(0.3, 0.05), 0.001, 0.01).unwrap();
    let answer = solver.path(&line, None, &PathSettings::default()).unwrap();
    assert!(answer.complete(), "{:?}", answer.failure);
    check_answer(solver.chain(), &line, &answer, 0.1);
}

#[test]
fn path_into_a_joint_limit_reports_the_limit() {
    let mut chain = ur10();
    chain.joints[2].limits = Some(Limits {
        lower: 0.5,
        upper: 2.0,
    });
    // The elbow opens from 1.8 to 2.2 rad, the other joints still.
    let q0 = [0.3, -1.2, 1.8, -1.8, -1.5, 0.2];
    let waypoints: Vec<Goal> = (0..=100)
        .map(|k| {
            let mut q = q0;
            q[2] += 0.4 * k as f64 / 100.0;
            Goal::Pose(chain.fk(&q))
        })
        .collect();
    let mut solver = Solver::new(chain, Config::default()).unwrap();
    let answer = solver
        .path(&waypoints, Some(&q0), &PathSettings::default())
        .unwrap();
    let failure = answer.failure.as_ref().expect("the path stops");
    assert_eq!(
        failure.reason,
        PathStop::Limit { joint: 2 },
        "{}",
        failure.message
    );
    assert!(
        failure.message.contains("elbow_joint"),
        "{}",
        failure.message
    );
    assert_eq!(
        failure.waypoint, 51,
        "the limit is passed after waypoint 50"
    );
    check_answer(solver.chain(), &waypoints, &answer, 0.1);
}

#[test]
fn path_beyond_reach_reports_the_waypoint_out_of_reach() {
    let mut solver = Solver::new(ur10(), Config::default()).unwrap();
    let from = Isometry3::translation(0.8, 0.0, 0.5);
    let to = Isometry3::translation(3.0, 0.0, 0.5);
    let line = Goal::line(&from, &to, 0.5, 0.1).unwrap();
    let answer = solver.path(&line, None, &PathSettings::default()).unwrap();
    let failure = answer.failure.expect("the path stops");
    // The first waypoint solves; the path stops where the goal leaves the reach.
    assert!(failure.waypoint >= 1, "{}", failure.message);
    assert!(
        matches!(
            failure.reason,
            PathStop::NotConverged | PathStop::Unreachable { .. }
        ),
        "{:?}",
        failure.reason
    );
    // Entirely beyond reach: the first waypoint says so.
    let far = Goal::line(&to, &Isometry3::translation(3.5, 0.0, 0.5), 0.5, 0.1).unwrap();
    let answer = solver.path(&far, None, &PathSettings::default()).unwrap();
    let failure = answer.failure.expect("the path stops");
    assert_eq!(failure.waypoint, 0);
    assert!(matches!(failure.reason, PathStop::Unreachable { .. }));
    assert_eq!(answer.reached, 0);
}

/// A UR10 motion of the base joint by 0.6 rad, and a ball of 1 cm where
/// the tool passes halfway, clear of both ends.
fn swept_ball() -> (Vec<f64>, Vec<f64>, Obstacle) {
    let q0 = vec![0.0, -0.3, 0.3, -1.57, -1.57, 0.0];
    let mut q1 = q0.clone();
    q1[0] = 0.6;
    let mid: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| 0.5 * (a + b)).collect();
    let ball = Obstacle::Sphere {
        center: Point3::from(ur10().fk(&mid).translation.vector),
        radius: 0.01,
    };
    (q0, q1, ball)
}

#[test]
fn sweep_catches_a_link_passing_through_a_thin_obstacle_between_clear_ends() {
    let (q0, q1, ball) = swept_ball();
    let mut solver = Solver::with_obstacles(ur10(), &[ball], Config::default()).unwrap();
    let c0 = solver.clearance(&q0).unwrap();
    let c1 = solver.clearance(&q1).unwrap();
    assert!(c0.distance > 0.01 && c1.distance > 0.01, "{c0:?} {c1:?}");
    let mid: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| 0.5 * (a + b)).collect();
    assert!(
        solver.clearance(&mid).unwrap().distance < 0.0,
        "the ball is in the way"
    );
    // The sweep on the same model.
    let scene_model = edmik::collision::CollisionModel::new(
        solver.chain(),
        solver.obstacles(),
        &edmik::collision::CollisionSettings::default(),
    );
    let mut frames = vec![Isometry3::identity(); 7];
    let sweep = scene_model.sweep(solver.chain(), &q0, &q1, [c0, c1], 0.0, &mut frames);
    assert!(!sweep.clear);
    assert!(sweep.least.distance < 0.0 && sweep.least.other == Body::Obstacle(0));
    assert!(sweep.at > 0.0 && sweep.at < 1.0);
    // Through the path query: two clear waypoints, no refinement, a
    // threshold that lets the step through.
    let waypoints = [Goal::Pose(ur10().fk(&q0)), Goal::Pose(ur10().fk(&q1))];
    let settings = PathSettings {
        max_joint_step: vec![1.0],
        refinements: 0,
        ..PathSettings::default()
    };
    let answer = solver.path(&waypoints, Some(&q0), &settings).unwrap();
    let failure = answer.failure.expect("the motion collides");
    assert!(
        matches!(failure.reason, PathStop::Collision { .. }),
        "{:?}",
        failure.reason
    );
    assert_eq!(failure.waypoint, 1);
    assert_eq!(answer.reached, 1);
}

#[test]
fn sweep_proves_clear_motions_that_dense_samples_confirm() {
    let scene = Scene::load(common::root().join("scenes/panda-table.toml")).unwrap();
    let mut solver = Solver::from_scene(&scene).unwrap();
    let model = edmik::collision::CollisionModel::new(
        solver.chain(),
        solver.obstacles(),
        &edmik::collision::CollisionSettings::default(),
    );
    let mut rng = common::rng(21);
    let mut frames = vec![Isometry3::identity(); solver.chain().dof() + 1];
    let (mut proved, mut refuted) = (0, 0);
    for _ in 0..3000 {
        let q0 = solver.chain().random_config(&mut rng);
        let q1: Vec<f64> = q0
            .iter()
            .map(|x| x + rand::Rng::random_range(&mut rng, -1.0..1.0))
            .collect();
        let (Some(c0), Some(c1)) = (solver.clearance(&q0), solver.clearance(&q1)) else {
            panic!("obstacles: clearances")
        };
        if c0.distance < 0.0 || c1.distance < 0.0 {
            continue;
        }
        let sweep = model.sweep(solver.chain(), &q0, &q1, [c0, c1], 0.0, &mut frames);
        let dense = (0..=200)
            .map(|k| {
                let f = k as f64 / 200.0;
                let q: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| a + f * (b - a)).collect();
                solver.clearance(&q).unwrap().distance
            })
            .fold(f64::INFINITY, f64::min);
        if sweep.clear {
            proved += 1;
            assert!(
                dense >= sweep.bound - 1e-9,
                "dense {dense} below the bound {}",
                sweep.bound
            );
        } else {
            refuted += 1;
            assert!(sweep.least.distance < 0.0 || sweep.bound <= 0.0);
        }
    }
    assert!(
        proved > 20 && refuted > 5,
        "proved {proved}, refuted {refuted}"
    );
}

#[test]
fn path_rejects_bad_input_with_a_clear_error() {
    let mut solver = Solver::new(ur10(), Config::default()).unwrap();
    let goal = Goal::Pose(ur10().fk(&[0.3, -1.2, 1.4, -1.8, -1.5, 0.2]));
    let settings = PathSettings::default();
    let err = solver.path(&[], None, &settings).unwrap_err().to_string();
    assert!(err.contains("no waypoints"), "{err}");
    let mixed = [goal, Goal::Position(Point3::new(0.5, 0.0, 0.5))];
    let err = solver
        .path(&mixed, None, &settings)
        .unwrap_err()
        .to_string();
    assert!(err.contains("waypoint 1"), "{err}");
    let err = solver
        .path(&[goal], Some(&[0.0; 5]), &settings)
        .unwrap_err()
        .to_string();
    assert!(err.contains("start"), "{err}");
    let bad = PathSettings {
        max_joint_step: vec![0.1, 0.2],
        ..PathSettings::default()
    };
    let err = solver.path(&[goal], None, &bad).unwrap_err().to_string();
    assert!(err.contains("path.max_joint_step"), "{err}");
    let bad = PathSettings {
        jump_factor: -1.0,
        ..PathSettings::default()
    };
    let err = solver.path(&[goal], None, &bad).unwrap_err().to_string();
    assert!(err.contains("path.jump_factor"), "{err}");
}

#[test]
fn free_tool_axis_lets_the_roll_float_along_the_path() {
    use edmik::{Options, Tolerance};
    let chain = ur10();
    let q0 = [0.3, -1.2, 1.4, -1.8, -1.5, 0.2];
    let from = chain.fk(&q0);
    // 10 cm along the tool's z axis, turning 2 rad about it on the way.
    let z = from.rotation * Vector3::z();
    let mut to = from;
    to.translation.vector += z * 0.1;
    to.rotation = UnitQuaternion::from_axis_angle(&edmik::nalgebra::Unit::new_normalize(z), 2.0)
        * from.rotation;
    let line = Goal::line(&from, &to, 0.001, 0.01).unwrap();
    let mut solver = Solver::new(chain, Config::default()).unwrap();
    let turned = |answer: &PathAnswer| {
        let (a, b) = (&answer.points[0].q, &answer.points.last().unwrap().q);
        (b[5] - a[5]).abs()
    };
    let full = solver
        .path(&line, Some(&q0), &PathSettings::default())
        .unwrap();
    assert!(full.complete(), "{:?}", full.failure);
    solver
        .set_options(Options {
            tolerance: Tolerance::new(1e-6, 1e-6).free_axis(1e-6),
            ..Options::default()
        })
        .unwrap();
    let free = solver
        .path(&line, Some(&q0), &PathSettings::default())
        .unwrap();
    assert!(free.complete(), "{:?}", free.failure);
    // Every point keeps the axis; the roll is left where it was.
    for p in &free.points {
        assert!(
            p.position_error <= 1e-6 && p.orientation_error <= 1e-6,
            "{p:?}"
        );
    }
    assert!(
        turned(&full) > 1.9,
        "the full pose turns the wrist: {}",
        turned(&full)
    );
    assert!(
        turned(&free) < 0.1,
        "a free axis does not: {}",
        turned(&free)
    );
}

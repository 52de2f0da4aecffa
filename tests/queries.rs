//! The queries planners ask: honest precision, tolerances (a ball, a box, an
//! angle, a free tool axis), preferences, consistency limits, several
//! solutions (against the closed-form UR10 branches), the validity check,
//! goals in parallel and one-time setup outside the clock.

mod common;

use std::sync::Arc;

use edmik::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use edmik::{
    Chain, Config, Goal, Obstacle, Options, OrientationTolerance, PositionTolerance, Prefer,
    Solver, Status, Tolerance,
};
use rand::Rng;

use common::ur;

/// A solver for `chain` in free space with `options`.
fn solver(chain: &Chain, options: Options) -> Solver {
    let mut s = Solver::new(chain.clone(), Config::default()).unwrap();
    s.set_options(options).unwrap();
    s
}

/// A solver for `chain` in free space that prefers the nearest answer.
fn nearest_solver(chain: &Chain) -> Solver {
    solver(
        chain,
        Options {
            prefer: Prefer::Nearest,
            ..Options::default()
        },
    )
}

/// The UR10 to `tool0`, whose z axis is the flange normal.
fn ur10_tool0() -> Chain {
    common::robot("ur10.urdf", "world", "tool0")
}

#[test]
fn reachable_goals_are_solved_within_the_default_tolerance_never_outside_it() {
    // Goals from forward kinematics of configurations within the limits, as
    // a new user would make them: every answer reported solved is within
    // 1e-6 m and rad by forward kinematics, and none is left approximate.
    for chain in [common::panda(), common::ur10(), common::iiwa14()] {
        let mut s = solver(&chain, Options::default());
        let mut rng = common::rng(5);
        let (mut solved, mut approximate) = (0, 0);
        let trials = 200;
        for _ in 0..trials {
            let goal = Goal::reached_in_full(&chain, &chain.random_config(&mut rng));
            let sol = s.solve(&goal);
            let (pe, oe) = goal.errors(&chain.fk(&sol.q));
            match sol.status {
                Status::Solved => {
                    assert!(
                        pe <= 1e-6 && oe <= 1e-6,
                        "{}: solved at {pe:e} m, {oe:e} rad",
                        chain.name
                    );
                    assert!(chain.within_limits(&sol.q, 1e-9));
                    solved += 1;
                }
                Status::Approximate => {
                    assert!(pe > 1e-6 || oe > 1e-6);
                    approximate += 1;
                }
                other => panic!("{}: {other:?} for a reachable goal", chain.name),
            }
        }
        eprintln!(
            "{}: {solved} solved, {approximate} approximate of {trials}",
            chain.name
        );
        assert_eq!(solved, trials, "{}: {approximate} approximate", chain.name);
    }
}

#[test]
fn a_free_tool_axis_solves_a_pose_the_wrist_limit_forbids() {
    // The UR10's last joint turns about tool0's z axis. Held to ±0.1 rad, it
    // cannot give a goal turned 2 rad about that axis; with the roll free the
    // same goal's position and axis are reached, and the roll is reported.
    let mut chain = ur10_tool0();
    let limits = chain.joints[5].limits.as_mut().unwrap();
    (limits.lower, limits.upper) = (-0.1, 0.1);
    let q = [0.4, -1.2, 1.5, -0.8, 1.1, 0.0];
    let turned = chain.fk(&q) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.0);
    let goal = Goal::Pose(turned);
    let mut full = solver(&chain, common::attempts(30));
    let sol = full.solve(&goal);
    assert_ne!(sol.status, Status::Solved, "{sol:?}");
    let mut free = solver(
        &chain,
        Options {
            tolerance: Tolerance::default().free_axis(1e-6),
            ..common::attempts(30)
        },
    );
    let sol = free.solve(&goal);
    assert_eq!(sol.status, Status::Solved, "{sol:?}");
    let tip = chain.fk(&sol.q);
    assert!((tip.translation.vector - turned.translation.vector).norm() <= 1e-6);
    let (z, want) = (tip.rotation * Vector3::z(), turned.rotation * Vector3::z());
    assert!(z.angle(&want) <= 1e-6);
    assert!(chain.within_limits(&sol.q, 1e-9));
    // The roll is free, and reported: the turn of the tip's x axis about
    // the goal's z axis, which the limited wrist cannot undo.
    let roll = sol.roll.expect("a roll with a free axis");
    let x = turned.rotation.inverse() * tip.rotation * Vector3::x();
    assert!((roll - x.y.atan2(x.x)).abs() < 1e-9, "roll {roll}");
    assert!(roll.abs() > 0.1, "roll {roll}");
    assert!(sol.orientation_error <= 1e-6);
}

#[test]
fn a_free_tool_axis_works_where_the_tip_sits_off_its_own_z_axis() {
    // The UR10's ee_link sits on the flange with its x axis along the flange
    // normal: its z axis is across the wrist. Aim goals for that z axis
    // solve too (the model anchors a point ahead of the tip on its z axis).
    let chain = common::ur10();
    let mut s = solver(&chain, common::attempts(30));
    let mut rng = common::rng(8);
    for _ in 0..50 {
        let q = chain.random_config(&mut rng);
        let goal = Goal::reached(&chain, &q, edmik::GoalKind::Aim);
        let sol = s.solve(&goal);
        assert_eq!(sol.status, Status::Solved, "{sol:?}");
        let (pe, oe) = goal.errors(&chain.fk(&sol.q));
        assert!(pe <= 1e-6 && oe <= 1e-6);
    }
}

#[test]
fn a_box_tolerance_takes_what_a_ball_of_its_smallest_half_width_does_not() {
    // Planar-3 limited to ±1: the goal from the middle joint 0.003 rad past
    // its limit is a few millimetres off what the chain reaches.
    let mut chain = Chain::planar(3);
    chain.set_symmetric_limits(&[1.0, 1.0, 1.0]);
    let goal = Goal::Pose(chain.fk(&[0.2, 1.003, 0.3]));
    let tight = solver(&chain, common::attempts(20)).solve(&goal);
    assert_eq!(tight.status, Status::Approximate);
    let boxed = Tolerance {
        position: PositionTolerance::Box([0.02, 0.02, 0.02]),
        orientation: OrientationTolerance::Angle(0.02),
    };
    let sol = solver(
        &chain,
        Options {
            tolerance: boxed,
            ..common::attempts(20)
        },
    )
    .solve(&goal);
    assert_eq!(sol.status, Status::Solved, "{sol:?}");
    let tip = chain.fk(&sol.q);
    let Goal::Pose(g) = goal else { unreachable!() };
    let local = g.rotation.inverse() * (tip.translation.vector - g.translation.vector);
    assert!(local.iter().all(|x| x.abs() <= 0.02), "{local:?}");
    // The same box's check by hand: a tip 0.03 m off along x fails it.
    let off = Isometry3::from_parts(
        (g.translation.vector + g.rotation * Vector3::new(0.03, 0.0, 0.0)).into(),
        g.rotation,
    );
    assert_eq!(boxed.meets(&goal, &off), (false, true));
}

#[test]
fn nearest_holds_the_answer_of_fasts_start_probe_on_the_panda() {
    // Since probes slide along joint limits, `fast`'s start probe reaches
    // answers that the QP's polish from the same configuration, `nearest`'s
    // first step on a redundant chain, can miss. `nearest` skipped that
    // probe as made already, and here answered goal 40 5.08 rad from the
    // current configuration where `fast` answered 3.74 (one goal of
    // `examples/nearest_travel.rs`'s 100 alike: 3.34 against 2.57).
    let chain = common::panda();
    let mut rng = common::rng(21);
    let mut fast = solver(&chain, Options::default());
    let mut nearest = nearest_solver(&chain);
    for k in 0..100 {
        let current = chain.random_config(&mut rng);
        let goal = Goal::reached_in_full(&chain, &chain.random_config(&mut rng));
        let f = fast.solve_from(&goal, &current).unwrap();
        let n = nearest.solve_from(&goal, &current).unwrap();
        assert_eq!((f.status, n.status), (Status::Solved, Status::Solved));
        assert!(
            n.travel <= f.travel + 1e-9,
            "goal {k}: nearest {} > fast {}",
            n.travel,
            f.travel
        );
    }
}

#[test]
fn nearest_never_travels_farther_than_fast_and_comes_close_to_the_best_of_50_restarts() {
    // A planner's query: the current configuration is the reference and the
    // seed; the goal comes from another configuration.
    let chain = common::panda();
    let mut rng = common::rng(21);
    let mut fast = solver(&chain, Options::default());
    let mut nearest = nearest_solver(&chain);
    let mut single = solver(&chain, common::attempts(1));
    let (mut sum_nearest, mut sum_best, mut sum_fast) = (0.0, 0.0, 0.0);
    let (mut time_fast, mut time_nearest) = (0.0, 0.0);
    let trials = 30;
    for _ in 0..trials {
        let current = chain.random_config(&mut rng);
        let goal = Goal::reached_in_full(&chain, &chain.random_config(&mut rng));
        let t = std::time::Instant::now();
        let f = fast.solve_from(&goal, &current).unwrap();
        time_fast += t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let n = nearest.solve_from(&goal, &current).unwrap();
        time_nearest += t.elapsed().as_secs_f64();
        assert_eq!(f.status, Status::Solved);
        assert_eq!(n.status, Status::Solved);
        assert!(
            n.travel <= f.travel + 1e-9,
            "nearest {} > fast {}",
            n.travel,
            f.travel
        );
        let travel = |q: &[f64]| {
            q.iter()
                .zip(&current)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        assert!((n.travel - travel(&n.q)).abs() < 1e-12);
        // The least travel of 50 one-attempt solves from random starts (and
        // the two answers above), with the same checks.
        let mut best = n.travel.min(f.travel);
        for _ in 0..50 {
            let start = chain.random_config(&mut rng);
            let s = single.solve_from(&goal, &start).unwrap();
            if s.status == Status::Solved {
                best = best.min(travel(&s.q));
            }
        }
        sum_nearest += n.travel;
        sum_best += best;
        sum_fast += f.travel;
    }
    let (n, b, f) = (
        sum_nearest / trials as f64,
        sum_best / trials as f64,
        sum_fast / trials as f64,
    );
    eprintln!(
        "panda: mean travel fast {f:.4}, nearest {n:.4}, best of 50 restarts {b:.4} rad ({:+.1} %)",
        100.0 * (n / b - 1.0)
    );
    // Not asserted (timing belongs to the benchmarks): a hint for tuning.
    eprintln!("panda: time nearest / fast {:.2}", time_nearest / time_fast);
    assert!(n <= 1.05 * b, "nearest {n} vs best {b}");
}

#[test]
fn nearest_on_the_ur10_and_iiwa14_never_travels_farther_than_fast_and_takes_the_nearest_turns() {
    // The protocol of `examples/nearest_travel.rs` (whose 50 restarts a goal
    // are drawn and not solved here): `nearest` once answered a UR10 goal
    // with more travel than `fast`, and took angles of the UR10's ±2π joints
    // a whole turn away from the reference.
    for chain in [common::ur10(), common::iiwa14()] {
        let mut rng = common::rng(21);
        let mut fast = solver(&chain, Options::default());
        let mut nearest = nearest_solver(&chain);
        for _ in 0..100 {
            let current = chain.random_config(&mut rng);
            let goal = Goal::reached_in_full(&chain, &chain.random_config(&mut rng));
            for _ in 0..50 {
                chain.random_config(&mut rng);
            }
            let f = fast.solve_from(&goal, &current).unwrap();
            let n = nearest.solve_from(&goal, &current).unwrap();
            assert_eq!((f.status, n.status), (Status::Solved, Status::Solved));
            assert!(
                n.travel <= f.travel + 1e-9,
                "{}: nearest {} > fast {}",
                chain.name,
                n.travel,
                f.travel
            );
            for ((&q, &r), joint) in n.q.iter().zip(&current).zip(&chain.joints) {
                let l = joint.limits.unwrap();
                for other in [q - std::f64::consts::TAU, q + std::f64::consts::TAU] {
                    assert!(
                        !l.contains(other, 0.0) || (other - r).abs() >= (q - r).abs(),
                        "{}: {q} where {other} is nearer {r}",
                        chain.name
                    );
                }
            }
        }
    }
}

/// The UR10's least joint travel from `from` to `pose`: over the
/// closed-form branches of `tests/common/ur.rs`, each angle at every turn
/// within the limits.
fn ur10_least_travel(chain: &Chain, pose: &Isometry3<f64>, from: &[f64]) -> f64 {
    let travel = |q: &[f64]| {
        q.iter()
            .zip(from)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    ur::ur10_branches(chain, pose)
        .iter()
        .flat_map(|b| ur::within_limit_turns(chain, b))
        .map(|q| travel(&q))
        .fold(f64::INFINITY, f64::min)
}

/// `nearest` on the UR10 against the exact least travel: the closed-form
/// branches of `tests/common/ur.rs`, each angle at every turn within the
/// limits. Its branch moves (the far wrist flip and the mirror) reach the
/// branches that one attempt's answer and its elbow flip do not.
#[test]
fn nearest_on_the_ur10_comes_within_5_percent_of_the_closed_form_least_travel() {
    let chain = common::ur10();
    let mut rng = common::rng(21);
    let mut nearest = nearest_solver(&chain);
    let (mut sum_nearest, mut sum_least) = (0.0, 0.0);
    for _ in 0..100 {
        let current = chain.random_config(&mut rng);
        let pose = chain.fk(&chain.random_config(&mut rng));
        let n = nearest.solve_from(&Goal::Pose(pose), &current).unwrap();
        assert_eq!(n.status, Status::Solved);
        let least = ur10_least_travel(&chain, &pose, &current);
        // Within the tolerance of the pose, a little below the exact least.
        assert!(
            n.travel >= least - 1e-3,
            "{} below the least {least}",
            n.travel
        );
        sum_nearest += n.travel;
        sum_least += least;
    }
    eprintln!(
        "ur10: mean travel nearest {:.4}, closed-form least {:.4} rad ({:+.1} %)",
        sum_nearest / 100.0,
        sum_least / 100.0,
        100.0 * (sum_nearest / sum_least - 1.0)
    );
    assert!(
        sum_nearest <= 1.05 * sum_least,
        "nearest {sum_nearest} vs least {sum_least}"
    );
}

#[test]
fn consistency_limits_hold_in_every_answer() {
    let chain = common::panda();
    let mut rng = common::rng(33);
    let delta = 0.3;
    let mut s = solver(
        &chain,
        Options {
            consistency: Some(vec![delta]),
            ..Options::default()
        },
    );
    let mut solved = 0;
    let trials = 100;
    for _ in 0..trials {
        let reference = chain.random_config(&mut rng);
        // A goal from within the window, so an answer there exists.
        let mut q = reference.clone();
        for (t, j) in q.iter_mut().zip(&chain.joints) {
            *t += rng.random_range(-delta..delta);
            if let Some(l) = j.limits {
                *t = t.clamp(l.lower, l.upper);
            }
        }
        let goal = Goal::reached_in_full(&chain, &q);
        let sol = s.solve_from(&goal, &reference).unwrap();
        for (a, r) in sol.q.iter().zip(&reference) {
            assert!((a - r).abs() <= delta + 1e-9, "{sol:?}");
        }
        if sol.status == Status::Solved {
            solved += 1;
        }
    }
    eprintln!("panda, consistency ±{delta}: {solved} of {trials} solved");
    assert!(solved >= 95, "{solved} of {trials}");
}

#[test]
fn solve_many_finds_the_closed_form_branches_of_the_ur10() {
    let chain = common::ur10();
    let mut s = solver(&chain, Options::default());
    let mut rng = common::rng(44);
    let (mut total, mut found, mut answers) = (0, 0, 0);
    let mut attempts = Vec::new();
    let poses = 100;
    for _ in 0..poses {
        let pose = chain.fk(&chain.random_config(&mut rng));
        let branches = ur::ur10_branches(&chain, &pose);
        let goal = Goal::Pose(pose);
        let start = s.start_for(&goal);
        let sols = s.solve_many(&goal, &start, 8, SEP).unwrap();
        for sol in &sols {
            assert_eq!(sol.status, Status::Solved);
            let (pe, oe) = goal.errors(&chain.fk(&sol.q));
            assert!(pe <= 1e-6 && oe <= 1e-6);
        }
        for i in 0..sols.len() {
            for j in 0..i {
                let d: f64 = sols[i]
                    .q
                    .iter()
                    .zip(&sols[j].q)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(d >= SEP, "answers {i} and {j} only {d} apart");
            }
        }
        answers += sols.len();
        attempts.push((branches.len(), sols[0].attempts));
        total += branches.len();
        found += branches
            .iter()
            .filter(|b| sols.iter().any(|s| ur::angle_distance(&s.q, b) < 1e-3))
            .count();
    }
    eprintln!(
        "ur10: {found} of {total} closed-form branches found ({:.1} %), {answers} answers for {poses} poses",
        100.0 * found as f64 / total as f64
    );
    let mean = |b: bool| {
        let a: Vec<usize> = attempts
            .iter()
            .filter(|x| (x.0 == 8) == b)
            .map(|x| x.1)
            .collect();
        a.iter().sum::<usize>() as f64 / a.len().max(1) as f64
    };
    eprintln!(
        "ur10: mean attempts {:.1} on poses with 8 branches, {:.1} on the others",
        mean(true),
        mean(false)
    );
    assert!(found as f64 >= 0.99 * total as f64, "{found} of {total}");
    // The branch moves bring most of a pose's branches from one attempt's
    // answer (12.3 attempts without them), and the patience rule ends the
    // search on poses with fewer branches (all 50 attempts without it).
    assert!(
        mean(true) <= 3.0,
        "{:.1} attempts for eight branches",
        mean(true)
    );
    assert!(mean(false) <= 20.0, "{:.1} attempts for fewer", mean(false));
}

/// A separation wider than the distance between two branches: a move's
/// answer within it of a kept one is not kept, and once made it a start of
/// further moves, whose probes came back to it without end (seed-44 poses,
/// separations 0.3 and 1).
#[test]
fn solve_many_with_a_separation_wider_than_some_branches_ends() {
    let chain = common::ur10();
    let mut s = solver(&chain, Options::default());
    for sep in [0.3, 1.0] {
        let mut rng = common::rng(44);
        for _ in 0..30 {
            let goal = Goal::Pose(chain.fk(&chain.random_config(&mut rng)));
            let start = s.start_for(&goal);
            let sols = s.solve_many(&goal, &start, 8, sep).unwrap();
            assert!(sols.len() <= 8 && sols[0].attempts <= 50);
            for (i, a) in sols.iter().enumerate() {
                assert_eq!(a.status, Status::Solved);
                for b in &sols[..i] {
                    let d: f64 = a.q.iter().zip(&b.q).map(|(x, y)| (x - y).powi(2)).sum();
                    assert!(
                        d.sqrt() >= sep,
                        "answers {} apart, separation {sep}",
                        d.sqrt()
                    );
                }
            }
        }
    }
}

/// `nearest` from a start near one of the goal's branches: the polish from
/// the reference (the start) finds that branch first, and its flips and
/// branch moves count as an attempt's do (they were skipped once, as the
/// first attempt landed on the same answer): the least travel over the
/// closed-form branches and their turns, on every goal.
#[test]
fn nearest_from_near_a_branch_gets_that_answers_branches_too() {
    let chain = common::ur10();
    let mut rng = common::rng(23);
    let mut nearest = nearest_solver(&chain);
    for _ in 0..40 {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        let start: Vec<f64> = q.iter().map(|x| x + rng.random_range(-1.0..1.0)).collect();
        let mut start = start;
        chain.clamp(&mut start);
        let n = nearest.solve_from(&Goal::Pose(pose), &start).unwrap();
        assert_eq!(n.status, Status::Solved);
        let least = ur10_least_travel(&chain, &pose, &start);
        assert!(
            n.travel <= least + 1e-2,
            "travel {} where the least is {least}",
            n.travel
        );
    }
}

/// Once `solve_many` holds its first answer, each further attempt gets the
/// first attempt's iteration cap (`Tuning::attempt_iterations`, 4), not a
/// doubled one: on UR10 poses that `fast` solves in one attempt (the same
/// first attempt), the call's iterations are that attempt's plus at most 4
/// a later attempt. Without branch moves and the patience rule, so that
/// the search runs many later attempts (all 50 on poses with fewer than 8
/// branches); the iterations of the moves' probes are not counted.
#[test]
fn solve_many_gives_each_attempt_after_the_first_answer_the_first_attempts_cap() {
    let chain = common::ur10();
    let cap = Config::default().tuning.attempt_iterations;
    assert_eq!(cap, 4);
    let mut fast = solver(&chain, Options::default());
    let mut config = Config::default();
    (config.tuning.branch_moves, config.tuning.many_patience) = (false, 0);
    let mut many = Solver::new(chain.clone(), config).unwrap();
    let mut rng = common::rng(45);
    let (mut poses, mut later) = (0, 0);
    while poses < 30 {
        let goal = Goal::Pose(chain.fk(&chain.random_config(&mut rng)));
        let start = fast.start_for(&goal);
        let f = fast.solve_from(&goal, &start).unwrap();
        if f.attempts != 1 || f.status != Status::Solved {
            continue;
        }
        poses += 1;
        let sols = many.solve_many(&goal, &start, 8, SEP).unwrap();
        let (attempts, iterations) = (sols[0].attempts, sols[0].iterations);
        later += attempts - 1;
        assert!(
            iterations <= f.iterations + cap * (attempts - 1),
            "{iterations} iterations in {attempts} attempts, the first {}",
            f.iterations
        );
    }
    // Later attempts were made (poses with fewer than 8 branches run all 50).
    assert!(later > 100, "{later} later attempts");
}

/// The iiwa 14's shoulder and elbow flips are off by under a millimetre
/// (`Chain::flippable_within`): a probe from each takes it to the other
/// branch, so one attempt's answer comes with several distinct ones (its
/// exact wrist flip alone gives at most two).
#[test]
fn one_iiwa14_attempt_gives_the_branches_of_its_inexact_shoulder_and_elbow_flips() {
    let chain = common::iiwa14();
    let mut s = solver(&chain, common::attempts(1));
    let mut rng = common::rng(46);
    let (mut solved, mut answers, mut most) = (0, 0, 0);
    for _ in 0..50 {
        let goal = Goal::reached_in_full(&chain, &chain.random_config(&mut rng));
        let start = s.start_for(&goal);
        let sols = s.solve_many(&goal, &start, 8, SEP).unwrap();
        if sols[0].status != Status::Solved {
            continue;
        }
        solved += 1;
        for sol in &sols {
            assert_eq!(sol.status, Status::Solved);
            let (pe, oe) = goal.errors(&chain.fk(&sol.q));
            assert!(pe <= 1e-6 && oe <= 1e-6, "{pe} {oe}");
            assert!(chain.within_limits(&sol.q, 1e-9));
        }
        answers += sols.len();
        most = most.max(sols.len());
    }
    let mean = answers as f64 / solved as f64;
    eprintln!(
        "iiwa14: {solved} of 50 solved in one attempt, {mean:.2} answers each, at most {most}"
    );
    assert!(solved >= 40, "{solved}");
    assert!(
        mean >= 3.0 && most >= 5,
        "{mean} answers a goal, at most {most}"
    );
}

#[test]
fn a_rejecting_validity_check_makes_the_search_go_on_and_is_counted() {
    let chain = Chain::planar(3);
    let goal = Goal::Pose(chain.fk(&[0.3, 0.8, -0.2]));
    let mut s = solver(&chain, common::attempts(20));
    // Elbow-down answers only.
    s.set_validity(Some(Arc::new(|q: &[f64]| q[1] < 0.0)));
    let sol = s.solve_from(&goal, &[0.3, 0.8, -0.2]).unwrap();
    assert_eq!(sol.status, Status::Solved, "{sol:?}");
    assert!(sol.q[1] < 0.0);
    assert!(
        sol.rejections >= 1,
        "the elbow-up start's answer was rejected first"
    );
    // Everything rejected: the best answer is reported rejected.
    s.set_validity(Some(Arc::new(|_: &[f64]| false)));
    let sol = s.solve(&goal);
    assert_eq!(sol.status, Status::Rejected, "{sol:?}");
    assert!(sol.failures.rejected && sol.rejections >= 20);
    assert!(sol.position_error <= 1e-6);
}

#[test]
fn solve_all_gives_the_answers_of_one_by_one() {
    let chain = common::panda();
    let mut rng = common::rng(3);
    let goals: Vec<Goal> = (0..64)
        .map(|_| Goal::reached_in_full(&chain, &chain.random_config(&mut rng)))
        .collect();
    let mut s = solver(&chain, Options::default());
    let together = s.solve_all(&goals);
    let one_by_one: Vec<_> = goals.iter().map(|g| s.solve(g)).collect();
    assert_eq!(together.len(), goals.len());
    for (a, b) in together.iter().zip(&one_by_one) {
        assert_eq!(a.status, b.status);
        assert_eq!(a.q, b.q);
        assert_eq!(a.attempts, b.attempts);
    }
    // A built solver is shared across threads.
    fn shared<T: Send + Sync>(_: &T) {}
    shared(&s);
}

#[test]
fn one_time_setup_is_timed_apart_from_the_first_solve() {
    let chain = common::panda();
    let ball = Obstacle::Sphere {
        center: [0.5, 0.0, 0.5].into(),
        radius: 0.1,
    };
    let mut s = Solver::with_obstacles(
        chain.clone(),
        std::slice::from_ref(&ball),
        Config::default(),
    )
    .unwrap();
    let goal = Goal::reached_in_full(&chain, &[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7]);
    let first = s.solve(&goal);
    assert!(first.setup_time > std::time::Duration::ZERO);
    let again = s.solve(&goal);
    assert_eq!(again.setup_time, std::time::Duration::ZERO);
    assert_eq!(first.q, again.q, "{first:?}\n{again:?}");
    // Prepared ahead: nothing left for the solve.
    let mut fresh =
        Solver::with_obstacles(chain, std::slice::from_ref(&ball), Config::default()).unwrap();
    assert!(fresh.prepare(&goal) > std::time::Duration::ZERO);
    assert_eq!(fresh.solve(&goal).setup_time, std::time::Duration::ZERO);
}

#[test]
fn polish_keeps_the_clearance_slack_where_it_can() {
    // The bundled Panda scenes with margin 0: answers keep 1e-4 m where
    // polish can, never less than the margin.
    let scene = edmik::Scene::load(common::root().join("scenes/panda-cube.toml")).unwrap();
    let mut s = Solver::from_scene(&scene).unwrap();
    let mut o = s.options().clone();
    o.time_budget = None;
    s.set_options(o).unwrap();
    let mut d = eval_goals(&mut s, 100);
    d.sort_by(f64::total_cmp);
    let touching = d.iter().filter(|&&c| c < 1e-4).count();
    eprintln!(
        "panda-cube: {touching} of {} answers within 1e-4 m of an obstacle",
        d.len()
    );
    assert!(d.iter().all(|&c| c >= 0.0));
    assert!(touching <= d.len() / 50, "{touching}");
}

/// The clearances of the solved answers to `n` random goals of the solver's
/// scene.
fn eval_goals(s: &mut Solver, n: u64) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..n {
        let Ok((goal, _)) = edmik::eval::draw_goal(s, 7, i, 1000) else {
            continue;
        };
        let sol = s.solve(&goal);
        if sol.status == Status::Solved {
            out.push(sol.clearance.unwrap().distance);
        }
    }
    out
}

/// Least joint-space distance between the UR10 answers of `solve_many`.
const SEP: f64 = 0.05;

//! The pipeline on known goals: goals from FK of random configurations are
//! reached (checked independently by FK), and a goal beyond reach is a
//! status, not an error.

mod common;

use edmik::nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use edmik::riemannian::Anchors;
use edmik::{Chain, ChainKind, Continuation, Goal, Settings, Solver, Status};

/// The goal a configuration reaches, of the kind the chain's model takes.
fn goal_of(chain: &Chain, q: &[f64]) -> Goal {
    let tip = chain.fk(q);
    match chain.kind {
        ChainKind::Spherical => Goal::Aim {
            position: Point3::from(tip.translation.vector),
            direction: Unit::new_normalize(tip.rotation * Vector3::z()),
        },
        _ => Goal::Pose(tip),
    }
}

/// Independent check of an answer: FK of `q` against the goal, limits.
fn verify(chain: &Chain, goal: &Goal, q: &[f64]) -> Result<(), String> {
    let tip = chain.fk(q);
    let pe = (tip.translation.vector - goal.point().coords).norm();
    let oe = match goal {
        Goal::Pose(g) => {
            // Rotation angle from the rotation matrix difference.
            let r = g.rotation.to_rotation_matrix().inverse() * tip.rotation.to_rotation_matrix();
            let c = ((r.matrix().trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
            c.acos()
        }
        Goal::Aim { direction, .. } => {
            let z = tip.rotation * Vector3::z();
            z.dot(direction).clamp(-1.0, 1.0).acos()
        }
        Goal::Position(_) => 0.0,
    };
    if pe >= 0.01 || oe >= 0.01 {
        return Err(format!("FK error {pe:.3e} m, {oe:.3e} rad"));
    }
    if !chain.within_limits(q, 1e-9) {
        return Err(format!("outside limits: {q:?}"));
    }
    Ok(())
}

/// Solves `trials` goals from FK of random configurations; returns the
/// number solved. Every `Solved` answer is verified by FK here.
fn run(chain: &Chain, settings: Settings, trials: usize, seed: u64) -> usize {
    let mut rng = common::rng(seed);
    let mut solver = Solver::new(chain.clone(), settings);
    let mut solved = 0;
    let t0 = std::time::Instant::now();
    for t in 0..trials {
        let q = chain.random_config(&mut rng);
        let goal = goal_of(chain, &q);
        let sol = solver.solve(&goal);
        assert_eq!(sol.q.len(), chain.dof());
        assert!(sol.attempts >= 1);
        match sol.status {
            Status::Solved => {
                if let Err(e) = verify(chain, &goal, &sol.q) {
                    panic!(
                        "{} trial {t}: status Solved but {e} (q* = {q:?})",
                        chain.name
                    );
                }
                assert!(sol.position_error < 0.01 && sol.orientation_error < 0.01);
                solved += 1;
            }
            Status::NotConverged | Status::NoCollisionFreeSolution => {
                assert!(
                    !sol.failures.none(),
                    "{}: not converged but no failure",
                    chain.name
                );
                eprintln!(
                    "{} trial {t}: not converged after {} attempts, {} iterations (pos {:.2e} m, rot {:.2e} rad, cost {:.2e}, recovery residual {:.2e} m, failures {:?})",
                    chain.name,
                    sol.attempts,
                    sol.iterations,
                    sol.position_error,
                    sol.orientation_error,
                    sol.cost,
                    sol.recovery_residual,
                    sol.failures
                );
            }
            Status::Unreachable { excess } => {
                panic!(
                    "{} trial {t}: a goal FK reaches is `unreachable` by {excess} m",
                    chain.name
                )
            }
        }
    }
    eprintln!(
        "{}: {solved}/{trials} solved in {:.2?}",
        chain.name,
        t0.elapsed()
    );
    solved
}

#[test]
fn planar10_fixed_anchors() {
    let mut chain = Chain::planar(10);
    let mut rng = common::rng(61);
    common::random_symmetric_limits(&mut chain, &mut rng);
    let trials = 100;
    let solved = run(&chain, Settings::default(), trials, 1);
    assert_eq!(solved, trials, "planar-10 (fixed anchors)");
}

#[test]
fn planar10_free_anchors() {
    let mut chain = Chain::planar(10);
    let mut rng = common::rng(61);
    common::random_symmetric_limits(&mut chain, &mut rng);
    let settings = Settings {
        anchors: Anchors::Free,
        ..Settings::default()
    };
    let trials = 100;
    let solved = run(&chain, settings, trials, 1);
    assert_eq!(solved, trials, "planar-10 (free anchors)");
}

#[test]
fn planar10_unlimited() {
    let chain = Chain::planar(10);
    let trials = 100;
    assert_eq!(run(&chain, Settings::default(), trials, 2), trials);
}

#[test]
fn spherical10() {
    let mut chain = Chain::spherical(10);
    let mut rng = common::rng(67);
    common::random_symmetric_limits(&mut chain, &mut rng);
    let trials = 100;
    assert_eq!(
        run(&chain, Settings::default(), trials, 3),
        trials,
        "spherical-10"
    );
}

#[test]
fn iiwa14_single_attempt() {
    let Some(chain) = common::iiwa14() else {
        return;
    };
    let trials = 100;
    let one = Settings {
        max_attempts: 1,
        ..Settings::default()
    };
    let solved = run(&chain, one, trials, 4);
    // One attempt from the default start stops in a local minimum on a few
    // goals (99/100 solved at this seed): allow up to 10 %.
    assert!(solved * 10 >= trials * 9, "iiwa14: {solved}/{trials}");
}

#[test]
fn the_default_start_is_within_limits_and_beats_the_zero_configuration() {
    // On the Panda, one attempt from the zero configuration without the goal
    // path ends in a local minimum on about one goal in five; from the
    // default start (the candidate closest to the goal, facing it) on fewer
    // than one in ten.
    let Some(chain) = common::panda() else { return };
    let one = Settings {
        max_attempts: 1,
        continuation: Continuation::Off,
        ..Settings::default()
    };
    let mut solver = Solver::new(chain.clone(), one);
    let mut rng = common::rng(11);
    let (mut from_zero, mut from_default) = (0, 0);
    let trials = 200;
    for _ in 0..trials {
        let goal = goal_of(&chain, &chain.random_config(&mut rng));
        let start = solver.start_for(&goal);
        assert!(chain.within_limits(&start, 0.0), "{start:?}");
        for (q0, count) in [
            (chain.neutral(), &mut from_zero),
            (start, &mut from_default),
        ] {
            let sol = solver.solve_from(&goal, &q0);
            if sol.status == Status::Solved {
                verify(&chain, &goal, &sol.q).unwrap();
                *count += 1;
            }
        }
    }
    eprintln!(
        "panda, one attempt: zero {from_zero}/{trials}, default start {from_default}/{trials}"
    );
    assert!(from_default * 10 >= trials * 9, "{from_default}/{trials}");
    assert!(from_default > from_zero, "{from_default} vs {from_zero}");
}

#[test]
fn the_goal_path_takes_the_panda_round_from_its_zero_configuration() {
    // One attempt from the zero configuration (the paper's protocol): the
    // whole arm must swing round to goals behind it, which the direct solve
    // often does not; following the goal path from the start's tip pose, it
    // does. Goals whose tip must turn less than the gate about the first
    // axis take no path, so those solve alike.
    let Some(chain) = common::panda() else { return };
    let mut rng = common::rng(5);
    let trials = 200;
    let goals: Vec<Goal> = (0..trials)
        .map(|_| goal_of(&chain, &chain.random_config(&mut rng)))
        .collect();
    let solved = |continuation| {
        let mut solver = Solver::new(
            chain.clone(),
            Settings {
                max_attempts: 1,
                continuation,
                ..Settings::default()
            },
        );
        let mut solved = 0;
        for goal in &goals {
            let sol = solver.solve_from(goal, &chain.neutral());
            if sol.status == Status::Solved {
                verify(&chain, goal, &sol.q).unwrap();
                solved += 1;
            }
        }
        solved
    };
    let (with, without) = (
        solved(Continuation::RedundantArms),
        solved(Continuation::Off),
    );
    eprintln!("panda from zero, one attempt: path {with}/{trials}, none {without}/{trials}");
    assert!(with * 100 >= trials * 95, "{with}/{trials}");
    assert!(with >= without + trials / 20, "{with} vs {without}");
}

#[test]
fn an_iteration_budget_below_the_goal_path_is_kept() {
    // The path's stages take at most half the budget (a budget below them
    // once underflowed), and the attempt stays within it (random goals, most
    // of them far enough round the first axis from the zero configuration's
    // tip to take a path).
    let Some(chain) = common::panda() else { return };
    let mut rng = common::rng(5);
    for budget in [0, 1, 3, 8, 40] {
        let mut tight = Settings {
            max_attempts: 1,
            ..Settings::default()
        };
        tight.trust_region.max_iterations = budget;
        let mut solver = Solver::new(chain.clone(), tight);
        for _ in 0..10 {
            let goal = goal_of(&chain, &chain.random_config(&mut rng));
            let sol = solver.solve_from(&goal, &chain.neutral());
            assert!(sol.iterations <= budget, "{} of {budget}", sol.iterations);
        }
    }
}

#[test]
fn restarts_from_the_start_pool_need_fewer_attempts_than_random_ones() {
    // PUMA 560: about one goal in six needs a restart.
    let Some(chain) = common::arm("puma560.urdf", "link1", "link7") else {
        return;
    };
    let attempts = |start_pool: usize| {
        let settings = Settings {
            max_attempts: 50,
            start_pool,
            ..Settings::default()
        };
        let mut solver = Solver::new(chain.clone(), settings);
        let mut rng = common::rng(12);
        let mut total = 0;
        for _ in 0..300 {
            let goal = goal_of(&chain, &chain.random_config(&mut rng));
            let sol = solver.solve(&goal);
            assert_eq!(sol.status, Status::Solved);
            verify(&chain, &goal, &sol.q).unwrap();
            total += sol.attempts;
        }
        total
    };
    let (pool, random) = (attempts(256), attempts(0));
    eprintln!("puma560, 300 goals: {pool} attempts with the start pool, {random} without");
    assert!(pool < random, "{pool} vs {random}");
}

#[test]
fn iiwa14_with_restarts() {
    // The same goals with restarts: all of them.
    let Some(chain) = common::iiwa14() else {
        return;
    };
    let settings = Settings {
        max_attempts: 20,
        ..Settings::default()
    };
    let trials = 100;
    assert_eq!(run(&chain, settings, trials, 4), trials, "iiwa14");
}

#[test]
fn ur10_with_restarts() {
    let Some(chain) = common::ur10() else { return };
    let settings = Settings {
        max_attempts: 20,
        ..Settings::default()
    };
    let trials = 40;
    assert_eq!(run(&chain, settings, trials, 5), trials, "ur10");
}

#[test]
fn panda_with_restarts() {
    let Some(chain) = common::panda() else { return };
    let settings = Settings {
        max_attempts: 20,
        ..Settings::default()
    };
    let trials = 40;
    assert_eq!(run(&chain, settings, trials, 6), trials, "panda");
}

// ---------------------------------------------------------------------------
// 8. Statuses

#[test]
fn goal_beyond_reach_is_unreachable_not_an_error() {
    let mut chains = vec![Chain::planar(10), Chain::spherical(5)];
    chains.extend([common::ur10(), common::panda()].into_iter().flatten());
    for chain in chains {
        let mut solver = Solver::new(chain.clone(), Settings::default());
        let far =
            chain.shoulder() + Vector3::new(1.0, 1.0, 0.0).normalize() * (chain.reach() + 0.5);
        let goals = [
            Goal::Position(far),
            Goal::Pose(Isometry3::from_parts(
                Translation3::from(far.coords),
                UnitQuaternion::identity(),
            )),
        ];
        for goal in goals {
            let sol = solver.solve(&goal);
            match sol.status {
                Status::Unreachable { excess } => {
                    assert!(excess > 0.0, "{}: excess {excess}", chain.name);
                    // The goal is at least 0.5 m beyond the stated reach.
                    assert!(excess >= 0.5 - 1e-9, "{}: excess {excess}", chain.name);
                }
                other => panic!("{}: {goal:?} gave {other:?}", chain.name),
            }
            assert_eq!(sol.status.as_str(), "unreachable");
            assert_eq!(sol.q.len(), chain.dof());
        }
    }
}

#[test]
fn reachable_goals_are_not_called_unreachable() {
    // Fully stretched: the tip at the chain's reach (planar-10 at zero).
    let chain = Chain::planar(10);
    let mut solver = Solver::new(chain.clone(), Settings::default());
    let goal = Goal::Pose(chain.fk(&[0.0; 10]));
    let sol = solver.solve(&goal);
    assert!(
        !matches!(sol.status, Status::Unreachable { .. }),
        "{:?}",
        sol.status
    );
}

#[test]
fn solution_statuses_print() {
    assert_eq!(Status::Solved.as_str(), "solved");
    assert_eq!(Status::NotConverged.as_str(), "not_converged");
    assert_eq!(Status::Unreachable { excess: 1.0 }.as_str(), "unreachable");
}

#[test]
fn a_goal_just_beyond_the_limits_stops_after_a_few_alike_attempts() {
    // Planar-3 with every joint limited to ±1: a goal from the second joint
    // 0.003 rad beyond its limit is within the 1 cm tolerance of what the
    // chain can reach, but no attempt reaches it exactly.
    let mut chain = Chain::planar(3);
    chain.set_symmetric_limits(&[1.0, 1.0, 1.0]);
    let goal = Goal::Pose(chain.fk(&[0.2, 1.003, 0.3]));
    let solve = |imprecise_attempts: usize| {
        let settings = Settings {
            max_attempts: 20,
            imprecise_attempts,
            ..Settings::default()
        };
        Solver::new(chain.clone(), settings).solve(&goal)
    };
    let quick = solve(3);
    assert_eq!(quick.status, Status::Solved);
    verify(&chain, &goal, &quick.q).unwrap();
    assert!(quick.position_error + quick.orientation_error > 1e-6);
    // Three alike imprecise attempts, and perhaps a few that failed between.
    assert!((3..=6).contains(&quick.attempts), "{quick:?}");
    let every = solve(0);
    assert_eq!(every.attempts, 20);
    assert!(
        every.position_error + every.orientation_error
            >= 0.9 * (quick.position_error + quick.orientation_error),
        "the other 17 attempts found a better answer: {every:?}"
    );
}

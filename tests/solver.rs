//! The pipeline on known goals: goals from FK of random configurations are
//! reached (checked independently by FK), and a goal beyond reach is a
//! status, not an error.

mod common;

use edmik::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use edmik::solver::Anchors;
use edmik::{Chain, Config, Continuation, Goal, Options, Status};

/// The goal a configuration reaches, of the kind the chain's model takes.
fn goal_of(chain: &Chain, q: &[f64]) -> Goal {
    Goal::reached_in_full(chain, q)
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
fn run(chain: &Chain, (config, options): (Config, Options), trials: usize, seed: u64) -> usize {
    let mut rng = common::rng(seed);
    let mut solver = common::solver(chain.clone(), config, options);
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
                let tol = solver.options().tolerance;
                let (p, o) = tol.meets(&goal, &chain.fk(&sol.q));
                assert!(p && o, "solved outside the tolerance: {sol:?}");
                solved += 1;
            }
            Status::NotConverged
            | Status::NoCollisionFreeSolution
            | Status::Approximate
            | Status::Rejected => {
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
    let solved = run(&chain, (Config::default(), common::options()), trials, 1);
    assert_eq!(solved, trials, "planar-10 (fixed anchors)");
}

#[test]
fn planar10_free_anchors() {
    let mut chain = Chain::planar(10);
    let mut rng = common::rng(61);
    common::random_symmetric_limits(&mut chain, &mut rng);
    let config = Config {
        anchors: Anchors::Free,
        ..Config::default()
    };
    let trials = 100;
    let solved = run(&chain, (config, common::options()), trials, 1);
    assert_eq!(solved, trials, "planar-10 (free anchors)");
}

#[test]
fn planar10_unlimited() {
    let chain = Chain::planar(10);
    let trials = 100;
    assert_eq!(
        run(&chain, (Config::default(), common::options()), trials, 2),
        trials
    );
}

#[test]
fn spherical10() {
    let mut chain = Chain::spherical(10);
    let mut rng = common::rng(67);
    common::random_symmetric_limits(&mut chain, &mut rng);
    let trials = 100;
    assert_eq!(
        run(&chain, (Config::default(), common::options()), trials, 3),
        trials,
        "spherical-10"
    );
}

#[test]
fn iiwa14_single_attempt() {
    let chain = common::iiwa14();
    let trials = 100;
    let solved = run(&chain, (Config::default(), common::attempts(1)), trials, 4);
    // One attempt from the default start stops in a local minimum on a few
    // goals (99/100 solved at this seed): allow up to 10 %.
    assert!(solved * 10 >= trials * 9, "iiwa14: {solved}/{trials}");
}

#[test]
fn the_default_start_is_within_limits_and_beats_the_zero_configuration() {
    // On the Panda, one attempt from the zero configuration without the goal
    // path ends in a local minimum on about one goal in five; from the
    // default start (the candidate closest to the goal, facing it) on fewer
    // than one in ten. The start alone: no probes from the start pool.
    let chain = common::panda();
    let mut no_path = Config {
        continuation: Continuation::Off,
        ..Config::default()
    };
    no_path.tuning.pool_probes = 0;
    let mut solver = common::solver(chain.clone(), no_path, common::attempts(1));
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
            let sol = solver.solve_from(&goal, &q0).unwrap();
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
    // axis take no path, so those solve alike. No probes from the start
    // pool, which would answer most goals from elsewhere without the path.
    // Measured: 194 against 186 of 200 (since probes hold a joint at its
    // limit, which solves more goals without the path too).
    let chain = common::panda();
    let mut rng = common::rng(5);
    let trials = 200;
    let goals: Vec<Goal> = (0..trials)
        .map(|_| goal_of(&chain, &chain.random_config(&mut rng)))
        .collect();
    let solved = |continuation| {
        let mut config = Config {
            continuation,
            ..Config::default()
        };
        config.tuning.pool_probes = 0;
        let mut solver = common::solver(chain.clone(), config, common::attempts(1));
        let mut solved = 0;
        for goal in &goals {
            let sol = solver.solve_from(goal, &chain.neutral()).unwrap();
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
    assert!(with >= without + trials / 40, "{with} vs {without}");
}

#[test]
fn an_iteration_budget_below_the_goal_path_is_kept() {
    // The path's stages take at most half the budget (a budget below them
    // once underflowed), and the attempt stays within it (random goals, most
    // of them far enough round the first axis from the zero configuration's
    // tip to take a path).
    let chain = common::panda();
    let mut rng = common::rng(5);
    for budget in [0, 1, 3, 8, 40] {
        let mut tight = Config::default();
        tight.tuning.trust_region.max_iterations = budget;
        let mut solver = common::solver(chain.clone(), tight, common::attempts(1));
        for _ in 0..10 {
            let goal = goal_of(&chain, &chain.random_config(&mut rng));
            let sol = solver.solve_from(&goal, &chain.neutral()).unwrap();
            assert!(sol.iterations <= budget, "{} of {budget}", sol.iterations);
        }
    }
}

#[test]
fn an_attempt_that_another_follows_gets_a_few_iterations_each_restart_twice_as_many() {
    // UR10 (no goal path): attempt k spends at most c·2^(k−1) iterations, so
    // k attempts at most c·(2^k − 1); a lone attempt is not capped.
    let chain = common::ur10();
    let cap = Config::default().tuning.attempt_iterations;
    assert!(cap > 0, "the cap is on by default");
    // Without the escape moves and the pool probes, which solve nearly
    // every first attempt on the UR10 and would leave no restart to bound.
    let mut config = Config::default();
    config.tuning.escape_moves = false;
    config.tuning.pool_probes = 0;
    let mut capped = common::solver(chain.clone(), config.clone(), common::attempts(50));
    let mut lone = common::solver(chain.clone(), config, common::attempts(1));
    let mut rng = common::rng(31);
    let (mut restarted, mut longest_lone) = (0, 0);
    for _ in 0..100 {
        let goal = goal_of(&chain, &chain.random_config(&mut rng));
        let sol = capped.solve(&goal);
        assert_eq!(sol.status, Status::Solved);
        verify(&chain, &goal, &sol.q).unwrap();
        let bound = cap * ((1usize << sol.attempts.min(20)) - 1);
        assert!(
            sol.iterations <= bound,
            "{} iterations in {} attempts",
            sol.iterations,
            sol.attempts
        );
        restarted += usize::from(sol.attempts > 1);
        longest_lone = longest_lone.max(lone.solve(&goal).iterations);
    }
    assert!(restarted > 0, "no goal needed a restart");
    assert!(
        longest_lone > cap,
        "a lone attempt ran at most {longest_lone}"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn restarts_from_the_start_pool_need_fewer_attempts_than_random_ones() {
    // PUMA 560: about one goal in six needs a restart.
    let chain = common::shared_arm("puma560.urdf", "link1", "link7");
    let attempts = |start_pool: usize| {
        let config = Config {
            start_pool,
            ..Config::default()
        };
        let mut solver = common::solver(chain.clone(), config, common::attempts(50));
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
    let chain = common::iiwa14();
    let trials = 100;
    assert_eq!(
        run(&chain, (Config::default(), common::attempts(20)), trials, 4),
        trials,
        "iiwa14"
    );
}

#[test]
fn ur10_with_restarts() {
    let chain = common::ur10();
    let trials = 40;
    assert_eq!(
        run(&chain, (Config::default(), common::attempts(20)), trials, 5),
        trials,
        "ur10"
    );
}

#[test]
fn panda_with_restarts() {
    let chain = common::panda();
    let trials = 40;
    assert_eq!(
        run(&chain, (Config::default(), common::attempts(20)), trials, 6),
        trials,
        "panda"
    );
}

// ---------------------------------------------------------------------------
// 8. Statuses

#[test]
fn goal_beyond_reach_is_unreachable_not_an_error() {
    let chains = [
        Chain::planar(10),
        Chain::spherical(5),
        common::ur10(),
        common::panda(),
    ];
    for chain in chains {
        let mut solver = common::solver(chain.clone(), Config::default(), common::options());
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
    let mut solver = common::solver(chain.clone(), Config::default(), common::options());
    let goal = Goal::Pose(chain.fk(&[0.0; 10]));
    let sol = solver.solve(&goal);
    assert!(
        !matches!(sol.status, Status::Unreachable { .. }),
        "{:?}",
        sol.status
    );
}

#[test]
fn solutions_serialize_to_the_cli_json_fields() {
    // The CLI prints a `Solution` as it serializes; its field names and
    // status names are a contract.
    let chain = Chain::planar(4);
    let mut solver = common::solver(chain.clone(), Config::default(), common::options());
    let solved = solver.solve(&Goal::Pose(chain.fk(&[0.4, -0.3, 0.8, 0.2])));
    assert_eq!(solved.status, Status::Solved);
    let far = Goal::Position(chain.shoulder() + Vector3::new(chain.reach() + 1.0, 0.0, 0.0));
    let unreachable = solver.solve(&far);
    let (a, b) = (
        serde_json::to_value(&solved).unwrap(),
        serde_json::to_value(&unreachable).unwrap(),
    );
    for f in [
        "status",
        "unreachable_by",
        "q",
        "position_error",
        "orientation_error",
        "within_limits",
        "failed",
        "min_clearance",
        "recovery_residual",
        "attempts",
        "iterations",
        "inner_iterations",
        "cost",
        "polish_steps",
        "warm",
        "start_probe",
        "pool_probe",
        "time_ms",
        "seed",
    ] {
        assert!(
            a.get(f).is_some() && b.get(f).is_some(),
            "missing {f}: {a} {b}"
        );
    }
    assert_eq!(a["status"], "solved");
    assert!(a["unreachable_by"].is_null());
    assert_eq!(a["q"].as_array().unwrap().len(), 4);
    assert!(a["position_error"].as_f64().unwrap() < 1e-6);
    assert_eq!(a["failed"].as_array().unwrap().len(), 0);
    assert_eq!(b["status"], "unreachable");
    assert!(
        (b["unreachable_by"].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{b}"
    );
    // Not-a-number errors are null, not invalid JSON.
    assert!(b["position_error"].is_null() && b["cost"].is_null(), "{b}");
    assert_eq!(b["failed"], serde_json::json!(["position"]));
    // Every status serializes as its name, and the names are distinct.
    let statuses = [
        Status::Solved,
        Status::Approximate,
        Status::Unreachable { excess: 1.0 },
        Status::NoCollisionFreeSolution,
        Status::Rejected,
        Status::NotConverged,
    ];
    let names: Vec<serde_json::Value> = statuses
        .iter()
        .map(|s| serde_json::to_value(s).unwrap())
        .collect();
    for (s, n) in statuses.iter().zip(&names) {
        assert_eq!(n, s.as_str());
    }
    assert_eq!(
        names,
        [
            "solved",
            "approximate",
            "unreachable",
            "no_collision_free_solution",
            "rejected",
            "not_converged"
        ]
    );
}

#[test]
fn a_goal_just_beyond_the_limits_is_approximate_never_solved() {
    // Planar-3 with every joint limited to ±1: a goal from the second joint
    // 0.003 rad beyond its limit is within 1 cm of what the chain can reach,
    // but no attempt reaches it exactly.
    let mut chain = Chain::planar(3);
    chain.set_symmetric_limits(&[1.0, 1.0, 1.0]);
    let goal = Goal::Pose(chain.fk(&[0.2, 1.003, 0.3]));
    let solve = |imprecise_attempts: usize| {
        let mut config = Config::default();
        config.tuning.imprecise_attempts = imprecise_attempts;
        common::solver(chain.clone(), config, common::attempts(20)).solve(&goal)
    };
    // By default every attempt runs, and the best is approximate.
    let every = solve(Config::default().tuning.imprecise_attempts);
    assert_eq!(every.status, Status::Approximate, "{every:?}");
    assert_eq!(every.attempts, 20);
    let error = every.position_error.max(every.orientation_error);
    assert!(error > 1e-6 && error <= 0.01, "{every:?}");
    assert!(!every.failures.limits && !every.failures.names().is_empty());
    // With the stopping rule: three alike approximate attempts, and perhaps
    // a few that failed between, and no better answer was missed.
    let quick = solve(3);
    assert_eq!(quick.status, Status::Approximate);
    assert!((3..=6).contains(&quick.attempts), "{quick:?}");
    assert!(
        every.position_error + every.orientation_error
            >= 0.9 * (quick.position_error + quick.orientation_error),
        "the other attempts found a better answer: {every:?}"
    );
    // A tolerance of 1 cm takes it: solved, within that tolerance.
    let mut solver = common::solver(chain.clone(), Config::default(), common::attempts(20));
    let mut options = solver.options().clone();
    options.tolerance = edmik::Tolerance::new(0.01, 0.01);
    solver.set_options(options).unwrap();
    let loose = solver.solve(&goal);
    assert_eq!(loose.status, Status::Solved);
    assert!(loose.position_error <= 0.01 && loose.orientation_error <= 0.01);
}

#[test]
fn ur10_probes_with_the_wider_step_need_fewer_iterations() {
    // A probe far from the answer walks at its trust radius: on a chain with
    // isolated solutions, `Tuning::probe_trust_radius` (wider than polish's)
    // hands over sooner. One attempt from the zero configuration each, as
    // in the paper's protocol, and no probes from the start pool (which
    // answer these goals before any solve).
    let chain = common::ur10();
    let work = |probe_trust_radius: f64| {
        let mut config = Config::default();
        config.tuning.probe_trust_radius = probe_trust_radius;
        config.tuning.pool_probes = 0;
        let mut solver = common::solver(chain.clone(), config, common::attempts(1));
        let mut rng = common::rng(21);
        let zero = vec![0.0; chain.dof()];
        let (mut iterations, mut solved) = (0, 0);
        for _ in 0..300 {
            let goal = goal_of(&chain, &chain.random_config(&mut rng));
            let sol = solver.solve_from(&goal, &zero).unwrap();
            if sol.status == Status::Solved {
                verify(&chain, &goal, &sol.q).unwrap();
                solved += 1;
            }
            iterations += sol.iterations;
        }
        (iterations, solved)
    };
    let narrow = Config::default().tuning.polish.trust_radius;
    let wide = Config::default().tuning.probe_trust_radius;
    assert!(wide > narrow);
    let ((wide_iterations, wide_solved), (narrow_iterations, narrow_solved)) =
        (work(wide), work(narrow));
    eprintln!(
        "ur10, 300 goals, one attempt from zero: probe trust radius {wide}: \
         {wide_iterations} iterations, {wide_solved} solved; {narrow}: {narrow_iterations}, \
         {narrow_solved}"
    );
    assert!(
        3 * wide_iterations < 2 * narrow_iterations,
        "{wide_iterations} vs {narrow_iterations}"
    );
    assert!(
        wide_solved >= narrow_solved,
        "{wide_solved} vs {narrow_solved}"
    );
}

/// What a solver does on 300 goals from `chain`'s random configurations,
/// every one solved and checked by forward kinematics.
#[derive(Debug, Clone, Copy)]
struct FirstAttempts {
    /// Goals solved by their first attempt.
    first: usize,
    /// Trust-region iterations, summed.
    iterations: usize,
    /// Goals answered by the first attempt's probe from its start.
    probed: usize,
    /// Goals answered by the first attempt's probes from start-pool entries.
    pooled: usize,
}

/// [`FirstAttempts`] with a default configuration that `set` changes
/// (`true`) and with it unchanged (`false`), in that order.
fn first_attempts_with_and_without(
    chain: &Chain,
    name: &str,
    what: &str,
    set: impl Fn(&mut Config, bool),
) -> (FirstAttempts, FirstAttempts) {
    let run = |on: bool| {
        let mut config = Config::default();
        set(&mut config, on);
        let mut solver = common::solver(chain.clone(), config, edmik::Options::default());
        let mut rng = common::rng(31);
        let mut f = FirstAttempts {
            first: 0,
            iterations: 0,
            probed: 0,
            pooled: 0,
        };
        for _ in 0..300 {
            let goal = goal_of(chain, &chain.random_config(&mut rng));
            let sol = solver.solve(&goal);
            assert_eq!(sol.status, Status::Solved);
            verify(chain, &goal, &sol.q).unwrap();
            f.first += usize::from(sol.attempts == 1);
            f.iterations += sol.iterations;
            f.probed += usize::from(sol.start_probe && sol.attempts == 1);
            f.pooled += usize::from(sol.pool_probe.is_some() && sol.attempts == 1);
            // Such answers came from no trust-region iteration, and a pool
            // probe's from the first attempt alone.
            assert!(!sol.start_probe || sol.attempts > 1 || sol.iterations == 0);
            assert!(sol.pool_probe.is_none() || (sol.attempts, sol.iterations) == (1, 0));
        }
        f
    };
    let (with, without) = (run(true), run(false));
    eprintln!("{name}, 300 goals: {with:?} with {what}, {without:?} without");
    (with, without)
}

/// First attempts that solve of 300 goals, with the escape moves on and off
/// (and no pool probes, which answer many of these goals before the solve
/// whose end the escape moves start from).
fn first_attempts_with_and_without_escape_moves(chain: &Chain, name: &str) -> (usize, usize) {
    let (with, without) =
        first_attempts_with_and_without(chain, name, "the escape moves", |c, on| {
            c.tuning.escape_moves = on;
            c.tuning.pool_probes = 0;
        });
    (with.first, without.first)
}

#[test]
fn ur10_first_attempts_solve_with_the_escape_moves() {
    // A first attempt that stalls or reaches its cap beside the goal (on a
    // UR, mostly with the elbow pulled straight) tries the branch moves of
    // its recovered angles before the next start (`Tuning::escape_moves`).
    let (with, without) = first_attempts_with_and_without_escape_moves(&common::ur10(), "ur10");
    assert!(with >= 297, "{with} of 300");
    assert!(with >= without + 9, "{with} vs {without}");
}

#[test]
fn redundant_first_attempts_at_a_limit_solve_more_often_with_the_escape_moves() {
    // On the redundant arms first attempts fail mostly with a joint at its
    // limit; the branch moves of the recovered angles solve some of them
    // (measured, with the start probe: iiwa 14 297 with, 289 without; Panda
    // 279, 272).
    for (chain, name, gain) in [
        (common::iiwa14(), "iiwa14", 5),
        (common::panda(), "panda", 5),
    ] {
        let (with, without) = first_attempts_with_and_without_escape_moves(&chain, name);
        assert!(with >= without + gain, "{name}: {with} vs {without}");
    }
}

#[test]
fn starts_in_the_goals_basin_are_answered_by_their_probe_without_iterations() {
    // A start near the goal's configuration: its probe reaches the goal
    // (`Tuning::start_probe`), and no trust-region iteration runs; without
    // the start probe the solve runs first.
    let chain = common::ur10();
    let mut rng = common::rng(7);
    for start_probe in [true, false] {
        let mut config = Config::default();
        config.tuning.start_probe = start_probe;
        let mut solver = common::solver(chain.clone(), config, edmik::Options::default());
        for _ in 0..20 {
            let q = chain.random_config(&mut rng);
            let goal = goal_of(&chain, &q);
            let start: Vec<f64> = q.iter().map(|t| t + 0.05).collect();
            let sol = solver.solve_from(&goal, &start).unwrap();
            assert_eq!(sol.status, Status::Solved);
            verify(&chain, &goal, &sol.q).unwrap();
            assert_eq!(sol.attempts, 1);
            assert_eq!(sol.start_probe, start_probe, "{sol:?}");
            assert_eq!(sol.iterations == 0, start_probe, "{sol:?}");
        }
    }
}

#[test]
fn the_start_probe_answers_many_goals_and_loses_no_first_attempt() {
    // The default start's own probe answers most goals outright; the rest
    // go on to the solve as before (measured, 300 goals, no pool probes,
    // answered by the probe / first attempts / iterations with and without
    // it: UR10 264 / 300 / 113 against 300 / 394, Panda 218 / 279 / 1010
    // against 275 / 1390, iiwa 14 249 / 297 / 174 against 296 / 483).
    for (chain, name) in [
        (common::ur10(), "ur10"),
        (common::panda(), "panda"),
        (common::iiwa14(), "iiwa14"),
    ] {
        let (with, without) =
            first_attempts_with_and_without(&chain, name, "the start probe", |c, on| {
                c.tuning.start_probe = on;
                c.tuning.pool_probes = 0;
            });
        assert_eq!(without.probed, 0, "{name}");
        assert!(with.probed >= 60, "{name}: {with:?}");
        assert!(
            with.first >= without.first,
            "{name}: {with:?} vs {without:?}"
        );
        assert!(
            with.iterations < without.iterations,
            "{name}: {with:?} vs {without:?}"
        );
    }
}

#[test]
fn pool_probes_answer_first_attempts_that_the_start_misses() {
    // Where the start's own probe finds no answer, the first attempt probes
    // from the pool entries nearest the goal (`Tuning::pool_probes`) before
    // its solve: most of the goals its solve would miss are answered there,
    // with no trust-region iteration (measured, 300 goals, first attempts /
    // answered by a pool probe / iterations, with and without: Panda 299 /
    // 42 / 42 against 293 / 0 / 194, iiwa 14 300 / 14 / 0 against 299 / 0 /
    // 57; since probes hold a joint at its limit the start's probe misses
    // fewer, before that Panda 297 / 77 / 392 against 279 / 0 / 1010).
    for (chain, name, pooled, gain) in [
        (common::panda(), "panda", 30, 5),
        (common::iiwa14(), "iiwa14", 10, 1),
    ] {
        let (with, without) =
            first_attempts_with_and_without(&chain, name, "the pool probes", |c, on| {
                if !on {
                    c.tuning.pool_probes = 0;
                }
            });
        assert_eq!(without.pooled, 0, "{name}");
        assert!(with.pooled >= pooled, "{name}: {with:?}");
        assert!(
            with.first >= without.first + gain,
            "{name}: {with:?} vs {without:?}"
        );
        assert!(
            with.iterations < without.iterations,
            "{name}: {with:?} vs {without:?}"
        );
    }
}

#[test]
fn pool_probes_stop_with_the_time_budget() {
    // A spent budget stops the pool probes before the first (the search
    // still makes its first attempt, whose solve then runs); without one
    // they answer many of these goals.
    use std::time::Duration;
    let chain = common::panda();
    let pooled = |time_budget: Option<Duration>| {
        let options = edmik::Options {
            time_budget,
            ..edmik::Options::default()
        };
        let mut solver = common::solver(chain.clone(), Config::default(), options);
        let mut rng = common::rng(31);
        (0..100)
            .filter(|_| {
                let goal = goal_of(&chain, &chain.random_config(&mut rng));
                solver.solve(&goal).pool_probe.is_some()
            })
            .count()
    };
    let (unlimited, spent) = (pooled(None), pooled(Some(Duration::from_nanos(1))));
    assert!(unlimited >= 10, "{unlimited}");
    assert_eq!(spent, 0);
}

#[test]
fn a_start_probe_that_lands_in_collision_is_not_the_answer() {
    // A ball through the forearm of the goal's own configuration, and a
    // start beside it: the start's probe reaches that configuration, in
    // collision; the answer must be another one, clear by parry (here a
    // flip of the probe's answer, with no trust-region iteration).
    use edmik::collision::{CollisionModel, CollisionSettings};
    use edmik::nalgebra::Point3;
    let chain = common::ur10();
    let q = [0.3, -1.2, 1.4, -0.5, 1.0, 0.2];
    let goal = goal_of(&chain, &q);
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    chain.body_frames(&q, &mut frames);
    let (elbow, wrist) = (frames[3].translation.vector, frames[4].translation.vector);
    let ball = edmik::Obstacle::Sphere {
        center: Point3::from((elbow + wrist) / 2.0),
        radius: 0.05,
    };
    let mut solver = edmik::Solver::with_obstacles(
        chain.clone(),
        std::slice::from_ref(&ball),
        Config::default(),
    )
    .unwrap();
    // The solver's chain: its links' colliders resolved.
    let resolved = solver.chain().clone();
    let model = CollisionModel::new(
        &resolved,
        std::slice::from_ref(&ball),
        &CollisionSettings::default(),
    );
    let clearance = |q: &[f64]| {
        let mut f = vec![Isometry3::identity(); resolved.dof() + 1];
        resolved.body_frames(q, &mut f);
        model.clearance(&resolved, &f).unwrap().distance
    };
    assert!(clearance(&q) < 0.0, "the goal's own configuration collides");
    let start: Vec<f64> = q.iter().map(|t| t + 0.01).collect();
    let sol = solver.solve_from(&goal, &start).unwrap();
    assert_eq!(sol.status, Status::Solved);
    verify(&chain, &goal, &sol.q).unwrap();
    assert!(clearance(&sol.q) >= 0.0, "{sol:?}");
    let moved = sol
        .q
        .iter()
        .zip(&q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "{sol:?}");
    // A flip of the probe's answer is clear: the attempt ends there.
    assert_eq!((sol.attempts, sol.iterations), (1, 0), "{sol:?}");
    assert!(sol.start_probe, "{sol:?}");
}

#[test]
fn ur10_answers_in_collision_try_their_other_branches_before_the_next_start() {
    // Among the icosahedron's twelve spheres most of a UR10 goal's eight
    // branches collide; an answer that reaches the goal but collides, with
    // no clear flip, tries its branch moves (`Tuning::collision_moves`)
    // before the next start. Every answer is checked here by forward
    // kinematics and by a collision model of its own.
    use edmik::collision::{CollisionModel, CollisionSettings};
    let scene = edmik::Scene::load(common::root().join("scenes/ur10-icosahedron.toml")).unwrap();
    let seed = scene.random_goals.unwrap().seed;
    let goals = edmik::eval::random_goals(
        &edmik::Solver::from_scene(&scene).unwrap(),
        1000,
        seed,
        100_000,
    );
    assert_eq!(goals.len(), 1000);
    let first_attempts = |on: bool| {
        let mut config = scene.options.config(Config::default());
        config.tuning.collision_moves = on;
        let mut solver =
            edmik::Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config).unwrap();
        solver
            .set_options(scene.options.options(Options::default()))
            .unwrap();
        let chain = solver.chain().clone();
        let model = CollisionModel::new(&chain, &scene.obstacles, &CollisionSettings::default());
        let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
        let (mut first, mut attempts) = (0, 0);
        for goal in &goals {
            let sol = solver.solve(goal);
            assert_eq!(sol.status, Status::Solved, "{sol:?}");
            verify(&chain, goal, &sol.q).unwrap();
            chain.body_frames(&sol.q, &mut frames);
            let clear = model.clearance(&chain, &frames).unwrap().distance;
            assert!(clear >= scene.options.margin, "{clear} {sol:?}");
            first += usize::from(sol.attempts == 1);
            attempts += sol.attempts;
        }
        (first, attempts)
    };
    let (with, without) = (first_attempts(true), first_attempts(false));
    eprintln!(
        "ur10-icosahedron, 1000 goals: (first attempts, attempts) {with:?} with the moves, {without:?} without"
    );
    assert!(with.0 >= 990, "{with:?}");
    assert!(with.0 >= without.0 + 20, "{with:?} vs {without:?}");
    assert!(with.1 + 100 <= without.1, "{with:?} vs {without:?}");
}

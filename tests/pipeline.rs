//! The whole pipeline on bundled scenes: every reported success is checked
//! again here, independently, by forward kinematics, the joint limits and
//! parry; outcomes are statuses; answers are deterministic.

mod common;

use std::path::PathBuf;

use edmik::collision::{CollisionModel, CollisionSettings};
use edmik::eval::{self, goal_seed, solve_all};
use edmik::nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use edmik::{Chain, Config, Goal, Obstacle, Options, Scene, Solver, Status};

fn bundled() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir("scenes")
        .expect("scenes folder")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

/// The config and options `scene` asks for, without its clock: attempts
/// only, so that the outcome does not depend on the machine's load.
fn pipeline(scene: &Scene) -> (Config, Options) {
    let no_clock = eval::Overrides {
        time_budget: Some(None),
        ..eval::Overrides::default()
    };
    eval::scene_pipeline(scene, (&Config::default(), &Options::default()), &no_clock)
}

/// A solver for `scene`'s robot among its obstacles.
fn solver_for(scene: &Scene, (config, options): (Config, Options)) -> Solver {
    common::solver_among(scene.chain.clone(), &scene.obstacles, config, options)
}

/// Checks a solution independently of the solver's own verdict.
fn check(scene: &Scene, solver: &Solver, goal: &Goal, sol: &edmik::Solution) {
    let chain = solver.chain();
    let (pe, oe) = goal.errors(&chain.fk(&sol.q));
    assert!(
        pe < 0.01 && oe < 0.01,
        "{}: pose error {pe} / {oe}",
        scene.name
    );
    assert!(
        chain.within_limits(&sol.q, 1e-9),
        "{}: outside limits",
        scene.name
    );
    if !scene.obstacles.is_empty() {
        let model = CollisionModel::new(chain, &scene.obstacles, &CollisionSettings::default());
        let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
        chain.body_frames(&sol.q, &mut frames);
        let c = model.clearance(chain, &frames).expect("obstacles to check");
        assert!(
            c.distance >= scene.options.margin,
            "{}: clearance {} below margin",
            scene.name,
            c.distance
        );
    }
}

#[test]
fn explicit_goals_of_bundled_scenes_are_solved_or_provably_unreachable() {
    for path in bundled() {
        let scene = Scene::load(&path).unwrap();
        if scene.goals.is_empty() {
            continue;
        }
        // Attempts only, no clock: the outcome must not depend on the load.
        let solver = solver_for(&scene, pipeline(&scene));
        let sols = solve_all(&solver, &scene.goals, 0, 1);
        for (goal, sol) in scene.goals.iter().zip(&sols) {
            let excess = edmik::solver::unreachable_by(solver.chain(), goal);
            if excess > 0.0 {
                assert_eq!(sol.status, Status::Unreachable { excess }, "{}", scene.name);
                continue;
            }
            assert_eq!(
                sol.status,
                Status::Solved,
                "{}: {:?}",
                scene.name,
                sol.failures
            );
            check(&scene, &solver, goal, sol);
        }
    }
}

#[test]
fn random_goals_of_bundled_scenes_are_solved_and_verified() {
    // A sample of each scene's random goals (the full runs are `edmik batch`).
    for path in bundled() {
        let scene = Scene::load(&path).unwrap();
        let Some(rg) = scene.random_goals else {
            continue;
        };
        let solver = solver_for(&scene, pipeline(&scene));
        let goals = eval::random_goals(&solver, 10, rg.seed, 200_000);
        if scene.name == "panda-octahedron" {
            assert!(
                goals.is_empty(),
                "the Panda has no collision-free configuration there"
            );
            continue;
        }
        assert_eq!(goals.len(), 10, "{}", scene.name);
        let sols = solve_all(&solver, &goals, 0, 1);
        let solved = sols.iter().filter(|s| s.status == Status::Solved).count();
        for (goal, sol) in goals.iter().zip(&sols) {
            if sol.status == Status::Solved {
                check(&scene, &solver, goal, sol);
            }
        }
        assert!(solved >= 9, "{}: {solved}/10 solved", scene.name);
    }
}

#[test]
fn pool_probe_answers_among_obstacles_pass_every_check() {
    // The first attempt's probes from start-pool entries (`Tuning::pool_probes`)
    // answer some goals of the obstacle scenes before any solve (measured:
    // 137 answers, 30 goals a scene); each is checked here by forward
    // kinematics, the limits and parry.
    let mut pooled = 0;
    for path in bundled() {
        let scene = Scene::load(&path).unwrap();
        let Some(rg) = scene.random_goals else {
            continue;
        };
        if scene.obstacles.is_empty() {
            continue;
        }
        let solver = solver_for(&scene, pipeline(&scene));
        let goals = eval::random_goals(&solver, 30, rg.seed, 200_000);
        let sols = solve_all(&solver, &goals, 0, 1);
        for (goal, sol) in goals.iter().zip(&sols) {
            if sol.status == Status::Solved && sol.pool_probe.is_some() {
                assert_eq!((sol.attempts, sol.iterations), (1, 0), "{}", scene.name);
                check(&scene, &solver, goal, sol);
                pooled += 1;
            }
        }
    }
    eprintln!("{pooled} answers of pool probes");
    assert!(pooled >= 20, "{pooled} answers of pool probes");
}

#[test]
fn same_seed_same_answers_single_or_multi_threaded() {
    let scene = Scene::load("scenes/ur10-icosahedron.toml").unwrap();
    // The scene's pipeline, and the same without polish: with polish the
    // first attempt solves every one of these goals; without it (and so
    // without probes) many restart, and their restarts draw random starts.
    let full = pipeline(&scene);
    let mut unpolished = full.clone();
    unpolished.0.polish = false;
    for (settings, restarts) in [(full, false), (unpolished, true)] {
        // A new solver for each run, so that the start pool is also drawn
        // anew (on whichever thread solves first).
        let fresh = || solver_for(&scene, settings.clone());
        let goals = eval::random_goals(&fresh(), 100, 3, 100_000);
        let one = solve_all(&fresh(), &goals, 0, 1);
        let two = solve_all(&fresh(), &goals, 0, 2);
        let again = solve_all(&fresh(), &goals, 0, 1);
        let restarted = one.iter().filter(|s| s.attempts > 1).count();
        eprintln!("{restarted} of 100 goals restarted (polish {})", !restarts);
        if restarts {
            assert!(restarted >= 10, "{restarted} goals restarted");
        }
        for ((a, b), c) in one.iter().zip(&two).zip(&again) {
            assert_eq!(a.q, b.q);
            assert_eq!(a.q, c.q);
            assert_eq!(a.attempts, b.attempts);
            assert_eq!(a.status, b.status);
        }
    }
    assert_ne!(goal_seed(0, 1), goal_seed(0, 2));
}

#[test]
fn warm_start_tracks_a_moving_goal() {
    let chain = common::ur10();
    let mut solver = common::solver(chain.clone(), Config::default(), common::options());
    let mut q = vec![0.2, -1.0, 1.2, -0.4, 0.8, 0.1];
    let start = chain.fk(&q);
    let mut warm = 0;
    // A circle of radius 0.1 m, 1 cm a step, the tool tilting back and forth.
    for k in 1..=40 {
        let t = k as f64 * 0.1;
        let goal = Goal::Pose(Isometry3::from_parts(
            (start.translation.vector + Vector3::new(0.1 * (t.cos() - 1.0), 0.1 * t.sin(), 0.0))
                .into(),
            UnitQuaternion::from_euler_angles(0.3 * t.sin(), 0.0, 0.2 * t.sin()) * start.rotation,
        ));
        let sol = solver.track(&goal, &q).unwrap();
        assert_eq!(sol.status, Status::Solved, "step {k}");
        assert!(
            sol.position_error < 1e-6 && sol.orientation_error < 1e-6,
            "step {k}"
        );
        warm += sol.warm as usize;
        q = sol.q;
    }
    assert!(
        warm >= 38,
        "only {warm}/40 steps were answered by polish alone"
    );
}

#[test]
fn goals_whose_every_solution_collides_are_reported_as_such() {
    // planar-2 reaching (1, 1): the elbow is at (0, 1) or (1, 0); a ball on
    // each elbow leaves no collision-free answer.
    let chain = Chain::planar(2);
    let obstacles = [
        Obstacle::Sphere {
            center: Point3::new(0.0, 1.0, 0.0),
            radius: 0.2,
        },
        Obstacle::Sphere {
            center: Point3::new(1.0, 0.0, 0.0),
            radius: 0.2,
        },
    ];
    let mut solver =
        common::solver_among(chain, &obstacles, Config::default(), common::attempts(10));
    let sol = solver.solve(&Goal::Position(Point3::new(1.0, 1.0, 0.0)));
    assert_eq!(sol.status, Status::NoCollisionFreeSolution);
    assert!(sol.failures.collision && !sol.failures.position);
    assert!(sol.clearance.unwrap().distance < 0.0);
    assert_eq!(sol.attempts, 10);
}

#[test]
fn unreachable_goals_say_by_how_much() {
    let chain = common::ur10();
    let shoulder = chain.shoulder();
    let goal = Goal::Position(shoulder + Vector3::new(chain.reach() + 0.5, 0.0, 0.0));
    let mut solver = common::solver(chain, Config::default(), common::options());
    let sol = solver.solve(&goal);
    match sol.status {
        Status::Unreachable { excess } => assert!((excess - 0.5).abs() < 1e-9),
        other => panic!("expected unreachable, got {other:?}"),
    }
}

#[test]
fn polish_and_restarts_can_be_switched_off() {
    let chain = common::ur10();
    let goal = Goal::Pose(chain.fk(&[0.3, -1.1, 1.3, -0.6, 1.0, 0.4]));
    let mut edm = common::solver(chain.clone(), Config::edm_only(), common::attempts(1));
    let a = edm.solve(&goal);
    assert!(a.polish.is_none() && a.attempts == 1);
    let mut full = common::solver(chain, Config::default(), common::options());
    let b = full.solve(&goal);
    assert!(b.polish.is_some());
    if b.status == Status::Solved {
        assert!(b.position_error <= 1e-6);
    }
}

#[test]
fn polish_keeps_what_a_single_edm_attempt_solves_on_a_non_redundant_arm() {
    // The UR10 (isolated solutions) polishes without contact constraints,
    // and a probe's precise answer in collision ends an attempt only where
    // another attempt follows: with one attempt, adding polish must not
    // solve fewer goals than the EDM solve alone.
    let scene = Scene::load("scenes/ur10-cube.toml").unwrap();
    let rg = scene.random_goals.expect("random goals");
    let (config, options) = pipeline(&scene);
    let one = |polish: bool| {
        let config = Config {
            polish,
            ..config.clone()
        };
        let options = Options {
            max_attempts: 1,
            ..options.clone()
        };
        (config, options)
    };
    let edm = solver_for(&scene, one(false));
    let goals = eval::random_goals(&edm, 100, rg.seed, 200_000);
    let with_polish = solver_for(&scene, one(true));
    let solved = |solver: &Solver| {
        let sols = solve_all(solver, &goals, 0, 1);
        for (goal, sol) in goals.iter().zip(&sols) {
            if sol.status == Status::Solved {
                check(&scene, solver, goal, sol);
            }
        }
        sols.iter().filter(|s| s.status == Status::Solved).count()
    };
    let (a, b) = (solved(&edm), solved(&with_polish));
    assert!(a > 0, "some goals solved in one attempt");
    assert!(b >= a, "EDM {a}/100, EDM + polish {b}/100");
}

#[test]
fn an_answer_in_collision_gets_its_elbow_flipped() {
    // A ball on the elbow of one UR10 arm shape; the goal's other elbow shape
    // is clear. One attempt from the blocked shape lands on it, and its flip
    // is the answer; without flips the attempt stays in collision.
    let chain = common::ur10();
    let clear = [0.3, -1.0, 1.2, -0.5, 1.1, 0.2];
    let mut blocked = clear.to_vec();
    let mut frames = vec![Isometry3::identity(); 7];
    assert!(chain.flip(&mut blocked, 2, &mut frames));
    chain.body_frames(&blocked, &mut frames);
    let elbow = chain.joint_axis(&frames, 2).0;
    let obstacles = [Obstacle::Sphere {
        center: elbow,
        radius: 0.1,
    }];
    let goal = Goal::Pose(chain.fk(&clear));
    for flips in [true, false] {
        let mut config = Config::default();
        config.tuning.flips = flips;
        // The flips alone: no probes from the start pool, which find a
        // clear answer elsewhere.
        config.tuning.pool_probes = 0;
        let mut solver =
            common::solver_among(chain.clone(), &obstacles, config, common::attempts(1));
        let free = solver.clearance(&clear).unwrap().distance;
        assert!(free > 0.05, "the test's clear shape has clearance {free}");
        let sol = solver.solve_from(&goal, &blocked).unwrap();
        if flips {
            assert_eq!(sol.status, Status::Solved);
            assert!((sol.q[2] - clear[2]).abs() < 1e-6, "{:?}", sol.q);
            assert!(sol.clearance.unwrap().distance > 0.05);
            assert!(sol.position_error < 1e-6 && sol.orientation_error < 1e-6);
        } else {
            assert_eq!(sol.status, Status::NoCollisionFreeSolution);
        }
    }
}

#[test]
fn the_stall_ratio_among_obstacles_applies_there_only() {
    // A ratio of (next to) 0: every window that leaves any cost is a stall,
    // so each attempt among obstacles ends within two windows (the first sets
    // the mark), each rounded up to the probe chunks; in free space the
    // setting changes nothing. (The ratio must be in (0, 1]: the smallest
    // positive number stalls wherever a ratio of 0 did, on any cost above
    // 1e-300 of the window's first.)
    let chain = common::ur10();
    let obstacles = [Obstacle::Sphere {
        center: Point3::new(0.6, 0.6, 0.2),
        radius: 0.25,
    }];
    let mut eager = Config::default();
    eager.tuning.stall_ratio_among_obstacles = f64::MIN_POSITIVE;
    // Without the escape moves and the pool probes, which would solve most
    // goals before or after a stall and leave none that needs a second
    // attempt to show the stalls.
    eager.tuning.escape_moves = false;
    eager.tuning.pool_probes = 0;
    let t = &eager.tuning;
    let per_attempt = 2 * (t.stall_window + t.polish_probe_among_obstacles);
    let five = common::attempts(5);
    let mut among = common::solver_among(chain.clone(), &obstacles, eager.clone(), five.clone());
    let mut free_eager = common::solver(chain.clone(), eager, five.clone());
    let mut plain = Config::default();
    plain.tuning.escape_moves = false;
    plain.tuning.pool_probes = 0;
    let mut free = common::solver(chain.clone(), plain, five);
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    let mut stalled = 0;
    for _ in 0..30 {
        let goal = Goal::Pose(chain.fk(&chain.random_config(&mut rng)));
        let sol = among.solve(&goal);
        assert!(
            sol.iterations <= per_attempt * sol.attempts,
            "{} iterations in {} attempts",
            sol.iterations,
            sol.attempts
        );
        stalled += (sol.attempts > 1) as usize;
        let (a, b) = (free_eager.solve(&goal), free.solve(&goal));
        assert_eq!((a.q, a.iterations), (b.q, b.iterations));
    }
    assert!(stalled > 0, "no goal needed a second attempt");
}

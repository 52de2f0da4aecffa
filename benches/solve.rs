//! One solve of each table row (its protocol: one attempt from the zero
//! configuration, 32 goals in turn), forward kinematics, graph building, the
//! per-iteration cost of the Riemannian solver against the number of known
//! distances (planar-10/100/1000), a planner's warm start, the planner
//! queries (several solutions, `nearest` against `fast`), and Cartesian
//! paths (20 cm lines at 1 mm, per waypoint, free space and among
//! obstacles).
//!
//! `cargo bench --bench solve`; robots from the project's `scenes/robots/`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use edmik::graph::{Graph, GraphSettings};
use edmik::riemannian::{Cost, Linearization};
use edmik::{Chain, Config, Goal, GoalKind, Options, Prefer, Solver};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;

/// Goals from forward kinematics of random configurations within limits.
fn goals(chain: &Chain, n: usize, seed: u64) -> Vec<Goal> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| Goal::reached_in_full(chain, &chain.random_config(&mut rng)))
        .collect()
}

fn with_limits(mut chain: Chain, seed: u64) -> Chain {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let w: Vec<f64> = (0..chain.limitable_joints())
        .map(|_| rng.random_range(0.2..=std::f64::consts::PI))
        .collect();
    chain.set_symmetric_limits(&w);
    chain
}

fn rows() -> Vec<(String, Chain)> {
    let mut ur10 = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")
        .expect("bundled UR10 URDF");
    for j in &mut ur10.joints {
        j.limits = None;
    }
    let mut out = Vec::new();
    for (name, chain) in [
        ("planar-10", Chain::planar(10)),
        ("planar-100", Chain::planar(100)),
        ("spherical-10", Chain::spherical(10)),
        ("spherical-100", Chain::spherical(100)),
        ("ur10", ur10),
    ] {
        out.push((name.to_string(), chain.clone()));
        out.push((format!("{name}*"), with_limits(chain, 7)));
    }
    for (name, file, base, tip) in [
        ("panda", "panda.urdf", "panda_link0", "panda_link8"),
        ("iiwa14", "iiwa14.urdf", "base_link", "tool0"),
    ] {
        let chain = Chain::from_urdf_file(format!("scenes/robots/{file}"), base, tip)
            .expect("bundled URDF");
        out.push((name.to_string(), chain));
    }
    out
}

fn solve_rows(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3));
    for (name, chain) in rows() {
        let goals = goals(&chain, 32, 1);
        // The table's protocol: one attempt from the zero configuration, the
        // method itself (no probe from the start).
        let zero = chain.neutral();
        let mut config = Config::default();
        config.tuning.start_probe = false;
        let mut solver = Solver::new(chain, config).expect("default config");
        solver
            .set_options(Options {
                max_attempts: 1,
                ..Options::default()
            })
            .expect("one attempt");
        solver.prepare(&goals[0]);
        let mut i = 0;
        group.bench_function(BenchmarkId::new("row", &name), |b| {
            b.iter(|| {
                i = (i + 1) % goals.len();
                black_box(
                    solver
                        .solve_from(&goals[i], &zero)
                        .expect("a start per joint"),
                )
            })
        });
    }
    group.finish();
}

fn kinematics(c: &mut Criterion) {
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link").unwrap();
    let q = [0.3, -1.2, 1.4, -0.5, 0.9, 0.2];
    let mut frames = vec![edmik::nalgebra::Isometry3::identity(); chain.dof() + 1];
    c.bench_function("fk/ur10", |b| {
        b.iter(|| {
            chain.body_frames(black_box(&q), &mut frames);
            black_box(chain.tip_pose(&frames))
        })
    });
    let mut jac = edmik::nalgebra::Matrix6xX::zeros(chain.dof());
    c.bench_function("jacobian/ur10", |b| {
        b.iter(|| {
            chain.body_frames(black_box(&q), &mut frames);
            chain.tip_jacobian_into(&frames, &mut jac);
            black_box(jac[(0, 0)])
        })
    });
    for (name, chain) in [
        ("ur10", chain.clone()),
        ("planar-100", Chain::planar(100)),
        ("spherical-100", Chain::spherical(100)),
    ] {
        c.bench_function(&format!("graph/{name}"), |b| {
            b.iter(|| {
                black_box(Graph::new(
                    &chain,
                    GoalKind::Pose,
                    &[],
                    &GraphSettings::default(),
                ))
            })
        });
    }
}

/// Cost + gradient, linearisation and one Hessian-vector product on planar-10/100/1000 with
/// limits: time per known distance stays flat (linear cost per iteration).
fn per_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("iteration");
    for n in [10usize, 100, 1000] {
        let chain = with_limits(Chain::planar(n), 3);
        let graph = Graph::new(&chain, GoalKind::Pose, &[], &GraphSettings::default());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let q = chain.random_config(&mut rng);
        let mut frames = vec![edmik::nalgebra::Isometry3::identity(); chain.dof() + 1];
        let mut x = vec![0.0; graph.len() * graph.dim];
        graph.points_at(&chain, &q, &mut frames, &mut x);
        let xi: Vec<f64> = (0..x.len())
            .map(|i| ((i * 37) % 11) as f64 * 0.01)
            .collect();
        let mut g = vec![0.0; x.len()];
        let mut h = vec![0.0; x.len()];
        let cost = Cost {
            graph: &graph,
            extra: &[],
        };
        let terms = graph.edges.len() + graph.bounds.len();
        group.throughput(Throughput::Elements(terms as u64));
        group.bench_function(BenchmarkId::new("cost_grad/planar", n), |b| {
            b.iter(|| black_box(cost.eval(&x, Some(&mut g))))
        });
        // As in the solver: linearised once per point, then many products.
        let mut lin = Linearization::default();
        cost.linearize(&x, &mut lin);
        group.bench_function(BenchmarkId::new("linearize/planar", n), |b| {
            b.iter(|| {
                cost.linearize(&x, &mut lin);
                black_box(lin.active().len())
            })
        });
        group.bench_function(BenchmarkId::new("hess_vec/planar", n), |b| {
            b.iter(|| {
                cost.hess_vec_at(&x, &lin, &xi, &mut h);
                black_box(h[0])
            })
        });
    }
    group.finish();
}

/// A planner tracking a goal that moves 1 cm / 0.05 rad from the last answer.
fn warm_start(c: &mut Criterion) {
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut cases = Vec::new();
    while cases.len() < 64 {
        let q = chain.random_config(&mut rng);
        let axis = edmik::nalgebra::Unit::new_normalize(edmik::nalgebra::Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ));
        let dir = edmik::nalgebra::Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let pose = chain.fk(&q);
        let moved = edmik::nalgebra::Isometry3::from_parts(
            (pose.translation.vector + dir * 0.01).into(),
            edmik::nalgebra::UnitQuaternion::from_axis_angle(&axis, 0.05) * pose.rotation,
        );
        cases.push((q, Goal::Pose(moved)));
    }
    // Up to 20 attempts where polish alone does not do (the library's
    // default was 20 when the figures in docs/results.md were measured).
    let mut solver = Solver::new(chain, Config::default()).expect("default config");
    solver
        .set_options(Options {
            max_attempts: 20,
            ..Options::default()
        })
        .expect("20 attempts");
    let mut i = 0;
    c.bench_function("warm_start/ur10 1cm 0.05rad", |b| {
        b.iter(|| {
            i = (i + 1) % cases.len();
            black_box(
                solver
                    .track(&cases[i].1, &cases[i].0)
                    .expect("a start per joint"),
            )
        })
    });
}

/// The planner queries: the UR10's eight branches of a pose
/// (`solve_many(goal, 8, 0.05)`), and a goal from another configuration,
/// `fast` against `nearest` to the current one, on the Panda, the UR10 and
/// the iiwa 14; 64 goals in turn each, the library's defaults otherwise.
fn queries(c: &mut Criterion) {
    let ur10 = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link").unwrap();
    let poses = goals(&ur10, 64, 12);
    let mut solver = Solver::new(ur10, Config::default()).expect("default config");
    let mut i = 0;
    c.bench_function("queries/ur10 solve_many 8", |b| {
        b.iter(|| {
            i = (i + 1) % poses.len();
            let start = solver.start_for(&poses[i]);
            black_box(
                solver
                    .solve_many(&poses[i], &start, 8, 0.05)
                    .expect("k ≥ 1"),
            )
        })
    });
    for (name, file, base, tip) in [
        ("panda", "panda.urdf", "panda_link0", "panda_link8"),
        ("ur10", "ur10.urdf", "world", "ee_link"),
        ("iiwa14", "iiwa14.urdf", "base_link", "tool0"),
    ] {
        let chain = Chain::from_urdf_file(format!("scenes/robots/{file}"), base, tip)
            .expect("bundled URDF");
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let cases: Vec<(Vec<f64>, Goal)> = (0..64)
            .map(|_| {
                let current = chain.random_config(&mut rng);
                let goal = Goal::reached_in_full(&chain, &chain.random_config(&mut rng));
                (current, goal)
            })
            .collect();
        for prefer in [Prefer::Fast, Prefer::Nearest] {
            let mut solver = Solver::new(chain.clone(), Config::default()).expect("default config");
            solver
                .set_options(Options {
                    prefer,
                    ..Options::default()
                })
                .expect("valid options");
            let mut i = 0;
            c.bench_function(&format!("queries/{name} {}", prefer.as_str()), |b| {
                b.iter(|| {
                    i = (i + 1) % cases.len();
                    black_box(
                        solver
                            .solve_from(&cases[i].1, &cases[i].0)
                            .expect("a start per joint"),
                    )
                })
            });
        }
    }
}

/// Cartesian paths: 20 cm straight tool moves at 1 mm steps (201
/// waypoints) with known continuous configuration paths
/// ([`edmik::eval::line_case`]), followed from their start; 8 lines in turn
/// each, throughput in waypoints. The UR10 and the Panda in free space, and
/// in the bundled cube scenes (motion checks included).
fn paths(c: &mut Criterion) {
    let mut group = c.benchmark_group("paths");
    let scenes = [
        ("ur10 free", "scenes/ur10-cube.toml", false),
        ("panda free", "scenes/panda-cube.toml", false),
        ("ur10 cube", "scenes/ur10-cube.toml", true),
        ("panda cube", "scenes/panda-cube.toml", true),
    ];
    for (name, file, obstacles) in scenes {
        let scene = edmik::Scene::load(file).expect("bundled scene");
        let mut solver = if obstacles {
            Solver::from_scene(&scene).expect("bundled scene")
        } else {
            Solver::new(scene.chain.clone(), Config::default()).expect("default config")
        };
        let lines: Vec<_> = (0..8)
            .map(|i| edmik::eval::line_case(&mut solver, 11, i, 0.2, 0.001).expect("a line"))
            .collect();
        let settings = edmik::PathSettings::default();
        group.throughput(Throughput::Elements(lines[0].waypoints.len() as u64));
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % lines.len();
                let l = &lines[i];
                black_box(
                    solver
                        .path(&l.waypoints, Some(&l.start), &settings)
                        .expect("valid path"),
                )
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    solve_rows,
    kinematics,
    per_iteration,
    warm_start,
    queries,
    paths
);
criterion_main!(benches);

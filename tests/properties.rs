//! Properties, over random inputs: recovered angles reproduce the points'
//! frames; the TOML and the JSON of a scene load to the same scene;
//! `Chain::flip` keeps the tip pose; polish never leaves the joint limits;
//! a Cartesian path's answer keeps its invariants on any waypoints.

mod common;

use std::sync::OnceLock;

use edmik::graph::{Graph, GraphSettings};
use edmik::nalgebra::Isometry3;
use edmik::polish::{PolishSettings, Polisher};
use edmik::recover;
use edmik::scene::Scene;
use edmik::{Chain, ChainKind, Goal, GoalKind, Obstacle};
use proptest::prelude::*;

/// Built-in chains with limits and the project's arms.
fn chains() -> &'static [Chain] {
    static CHAINS: OnceLock<Vec<Chain>> = OnceLock::new();
    CHAINS.get_or_init(|| {
        let mut rng = common::rng(71);
        let mut planar = Chain::planar(6);
        common::random_asymmetric_limits(&mut planar, &mut rng);
        let mut spherical = Chain::spherical(4);
        common::random_symmetric_limits(&mut spherical, &mut rng);
        let mut ur10_limited = common::ur10();
        common::random_symmetric_limits(&mut ur10_limited, &mut rng);
        vec![
            planar,
            spherical,
            common::ur10(),
            ur10_limited,
            common::panda(),
            common::iiwa14(),
        ]
    })
}

/// Maps `u ∈ [0, 1)` into each joint's range widened by `beyond` radians on
/// either side (continuous joints: [−π, π)).
fn config(chain: &Chain, u: &[f64], beyond: f64) -> Vec<f64> {
    use std::f64::consts::PI;
    chain
        .joints
        .iter()
        .zip(u.iter().cycle())
        .map(|(j, &u)| match j.limits {
            Some(l) => l.lower - beyond + u * (l.width() + 2.0 * beyond),
            None => -PI + u * 2.0 * PI,
        })
        .collect()
}

fn unit() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0f64..1.0, 8)
}

/// The goal kind a chain's model takes in full.
fn full_kind(chain: &Chain) -> GoalKind {
    if chain.kind == ChainKind::Spherical {
        GoalKind::Aim
    } else {
        GoalKind::Pose
    }
}

fn graphs() -> &'static [Graph] {
    static GRAPHS: OnceLock<Vec<Graph>> = OnceLock::new();
    GRAPHS.get_or_init(|| {
        chains()
            .iter()
            .map(|c| Graph::new(c, full_kind(c), &[], &GraphSettings::default()))
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The points of a configuration within limits, anchors placed for the
    /// goal it reaches, give angles whose forward kinematics puts every
    /// point back where it was, within the limits; on arms and planar
    /// chains every body frame comes back too (a spherical chain's
    /// recovery may pick the other bending sign, which turns a body about
    /// its own axis and moves no point).
    #[test]
    fn recovered_angles_reproduce_the_points_frames(
        c in 0..6usize,
        u in unit(),
        start in unit(),
    ) {
        let chain = &chains()[c];
        let graph = &graphs()[c];
        let n = chain.dof();
        let k = graph.dim;
        let q_true = config(chain, &u, 0.0);
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut x = vec![0.0; graph.len() * k];
        graph.points_at(chain, &q_true, &mut frames, &mut x);
        let truth = frames.clone();
        let goal = Goal::reached(chain, &q_true, graph.goal_kind);
        graph.place_anchors(chain, &goal, &mut x);
        let mut q = config(chain, &start, 0.0);
        let residual = recover::recover(chain, graph, &goal, &x, &mut q, &mut frames);
        prop_assert!(residual < 1e-9, "{}: residual {residual}", chain.name);
        prop_assert!(chain.within_limits(&q, 1e-12), "{}: {q:?}", chain.name);
        let mut y = vec![0.0; x.len()];
        graph.points_at(chain, &q, &mut frames, &mut y);
        for i in 0..graph.len() {
            let d = (common::at(&x, k, i) - common::at(&y, k, i)).norm();
            prop_assert!(d < 1e-9, "{}: point {i} off by {d} (q = {q:?}, true {q_true:?})", chain.name);
        }
        if chain.kind != ChainKind::Spherical {
            for (b, (f, t)) in frames.iter().zip(&truth).enumerate() {
                let dp = (f.translation.vector - t.translation.vector).norm();
                let dr = f.rotation.angle_to(&t.rotation);
                prop_assert!(dp < 1e-9 && dr < 1e-7, "{}: body {b} off by {dp} m, {dr} rad", chain.name);
            }
        }
        let (pe, oe) = goal.errors(&chain.fk(&q));
        prop_assert!(pe < 1e-9 && oe < 1e-7, "{}: FK error {pe} m, {oe} rad", chain.name);
    }

    /// A flip moves one joint's axis, and keeps the tip where it was, in the
    /// same orientation, on every flippable joint of every chain.
    #[test]
    fn a_flip_keeps_the_tip_pose(c in 0..6usize, u in unit()) {
        let chain = &chains()[c];
        let q0 = config(chain, &u, 0.0);
        let tip = chain.fk(&q0);
        let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
        let flippable = chain.flippable();
        prop_assert!(!flippable.is_empty(), "{}", chain.name);
        for &j in &flippable {
            let mut q = q0.clone();
            prop_assert!(chain.flip(&mut q, j, &mut frames), "{} joint {j}", chain.name);
            let moved = chain.fk(&q);
            let dp = (moved.translation.vector - tip.translation.vector).norm();
            let dr = moved.rotation.angle_to(&tip.rotation);
            prop_assert!(dp < 1e-9 && dr < 1e-9, "{} joint {j}: tip moved {dp} m, {dr} rad", chain.name);
        }
    }

    /// Polish ends within the limits (exactly, no tolerance), from any start
    /// up to 0.3 rad beyond them, towards any goal kind, even one only a
    /// configuration beyond the limits reaches.
    #[test]
    fn polish_never_leaves_the_limits(
        c in 0..6usize,
        target in unit(),
        start in unit(),
        kind in 0..3usize,
    ) {
        let chain = &chains()[c];
        let kind = [GoalKind::Pose, GoalKind::Position, GoalKind::Aim][kind];
        let goal = Goal::reached(chain, &config(chain, &target, 0.3), kind);
        let mut q = config(chain, &start, 0.3);
        let mut polisher = Polisher::new(chain);
        let r = polisher.polish(chain, &goal, &mut q, None, &PolishSettings::default());
        prop_assert!(chain.within_limits(&q, 0.0), "{}: {q:?} ({r:?})", chain.name);
    }
}

// ---------------------------------------------------------------------------
// TOML and JSON of one scene

fn xyz(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

/// A rotation: none, `rpy` or a (non-zero, unnormalised) `quaternion`.
fn rotation() -> impl Strategy<Value = Option<(&'static str, Vec<f64>)>> {
    use std::f64::consts::PI;
    prop_oneof![
        Just(None),
        [-PI..PI, -PI..PI, -PI..PI].prop_map(|r| Some(("rpy", r.to_vec()))),
        ([-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64], 0.1..2.0f64)
            .prop_map(|(v, w)| Some(("quaternion", vec![v[0], v[1], v[2], w]))),
    ]
}

fn array(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x)).collect())
}

fn table(entries: Vec<(&str, toml::Value)>) -> toml::Value {
    toml::Value::Table(
        entries
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    )
}

/// An obstacle table: a sphere, a box (maybe turned) or a capsule.
fn obstacle() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        (xyz(2.0), 0.01..1.0f64).prop_map(|(c, r)| table(vec![
            ("center", array(&c)),
            ("radius", toml::Value::Float(r)),
        ])),
        (
            xyz(2.0),
            [0.01..1.0f64, 0.01..1.0f64, 0.01..1.0f64],
            rotation()
        )
            .prop_map(|(c, s, rot)| {
                let mut e = vec![
                    ("shape", toml::Value::String("box".into())),
                    ("center", array(&c)),
                    ("size", array(&s)),
                ];
                if let Some((key, v)) = rot {
                    e.push((key, array(&v)));
                }
                table(e)
            }),
        (xyz(2.0), xyz(2.0), 0.01..0.5f64).prop_map(|(a, b, r)| table(vec![
            ("shape", toml::Value::String("capsule".into())),
            ("a", array(&a)),
            ("b", array(&b)),
            ("radius", toml::Value::Float(r)),
        ])),
    ]
}

/// A scene as TOML tables: the UR10 (goals with or without an
/// orientation, a capsule on its forearm) or a planar chain (goals with or
/// without a heading), obstacles, goals, random goals and options.
fn scene() -> impl Strategy<Value = toml::Value> {
    let ur10_goal = (xyz(1.2), rotation()).prop_map(|(p, rot)| {
        let mut e = vec![("position", array(&p))];
        if let Some((key, v)) = rot {
            e.push((key, array(&v)));
        }
        table(e)
    });
    let planar_goal =
        ([-3.0..3.0f64, -3.0..3.0f64], prop::option::of(-3.0..3.0f64)).prop_map(|(p, heading)| {
            let mut e = vec![("position", array(&[p[0], p[1], 0.0]))];
            if let Some(h) = heading {
                e.push(("heading", toml::Value::Float(h)));
            }
            table(e)
        });
    let ur10 = (
        prop::collection::vec(ur10_goal, 0..4),
        prop::option::of((xyz(0.3), xyz(0.3), 0.01..0.2f64)),
    )
        .prop_map(|(goals, capsule)| {
            let mut robot = vec![
                ("urdf", toml::Value::String("robots/ur10.urdf".into())),
                ("base", toml::Value::String("world".into())),
                ("tip", toml::Value::String("ee_link".into())),
            ];
            if let Some((a, b, r)) = capsule {
                robot.push((
                    "capsules",
                    toml::Value::Array(vec![table(vec![
                        ("link", toml::Value::String("forearm_link".into())),
                        ("a", array(&a)),
                        ("b", array(&b)),
                        ("radius", toml::Value::Float(r)),
                    ])]),
                ));
            }
            (table(robot), goals)
        });
    let planar = (3..9usize, prop::collection::vec(planar_goal, 0..4)).prop_map(|(n, goals)| {
        let robot = table(vec![(
            "builtin",
            toml::Value::String(format!("planar-{n}")),
        )]);
        (robot, goals)
    });
    let options = (
        0.0..0.1f64,
        1..100i64,
        0.1..100.0f64,
        0..1000i64,
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(margin, attempts, budget, seed, self_collision, old_name)| {
                let name = if old_name { "restarts" } else { "attempts" };
                table(vec![
                    ("margin", toml::Value::Float(margin)),
                    (name, toml::Value::Integer(attempts)),
                    ("time_budget_ms", toml::Value::Float(budget)),
                    ("seed", toml::Value::Integer(seed)),
                    ("self_collision", toml::Value::Boolean(self_collision)),
                ])
            },
        );
    (
        prop_oneof![ur10, planar],
        prop::collection::vec(obstacle(), 0..5),
        prop::option::of((1..500i64, 0..1000i64)),
        prop::option::of(options),
        prop::option::of("[a-z][a-z0-9 -]{0,20}"),
    )
        .prop_map(
            |((robot, goals), obstacles, random, options, description)| {
                let mut e = vec![("robot", robot)];
                if !obstacles.is_empty() {
                    e.push(("obstacles", toml::Value::Array(obstacles)));
                }
                if !goals.is_empty() {
                    e.push(("goals", toml::Value::Array(goals)));
                }
                if let Some((count, seed)) = random {
                    e.push((
                        "random_goals",
                        table(vec![
                            ("count", toml::Value::Integer(count)),
                            ("seed", toml::Value::Integer(seed)),
                        ]),
                    ));
                }
                if let Some(o) = options {
                    e.push(("options", o));
                }
                if let Some(d) = description {
                    e.push(("description", toml::Value::String(d)));
                }
                table(e)
            },
        )
}

fn same_scene(a: &Scene, b: &Scene) -> Result<(), TestCaseError> {
    prop_assert_eq!(&a.name, &b.name);
    prop_assert_eq!(&a.description, &b.description);
    prop_assert_eq!(&a.obstacles, &b.obstacles);
    prop_assert_eq!(&a.goals, &b.goals);
    prop_assert_eq!(a.random_goals, b.random_goals);
    prop_assert_eq!(&a.options, &b.options);
    prop_assert_eq!(a.chain.dof(), b.chain.dof());
    prop_assert_eq!(&a.chain.name, &b.chain.name);
    for (ja, jb) in a.chain.joints.iter().zip(&b.chain.joints) {
        prop_assert_eq!(&ja.name, &jb.name);
        prop_assert_eq!(ja.origin, jb.origin);
        prop_assert_eq!(ja.axis, jb.axis);
        prop_assert_eq!(ja.limits, jb.limits);
    }
    prop_assert_eq!(a.chain.tip, b.chain.tip);
    prop_assert_eq!(a.chain.links.len(), b.chain.links.len());
    for (la, lb) in a.chain.links.iter().zip(&b.chain.links) {
        prop_assert_eq!(&la.name, &lb.name);
        prop_assert_eq!(&la.colliders, &lb.colliders);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The same tables written as TOML and as JSON load to equal scenes.
    #[test]
    fn toml_and_json_of_a_scene_load_equal(value in scene()) {
        let dir = common::root().join("scenes");
        let toml_text = toml::to_string(&value).unwrap();
        let json_text = serde_json::to_string_pretty(&value).unwrap();
        let a = Scene::from_toml_str(&toml_text, "random.toml", &dir);
        let b = Scene::from_json_str(&json_text, "random.json", &dir);
        match (a, b) {
            (Ok(a), Ok(b)) => same_scene(&a, &b)?,
            (a, b) => prop_assert!(false, "{:?}\n{:?}\nTOML:\n{toml_text}\nJSON:\n{json_text}", a.err(), b.err()),
        }
    }
}

#[test]
fn the_scene_strategy_makes_every_kind_of_obstacle_and_goal() {
    // The property above is only as good as what it draws: every obstacle
    // shape and goal kind occurs in a few dozen scenes.
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strategy = scene();
    let (mut spheres, mut boxes, mut capsules) = (0, 0, 0);
    let (mut poses, mut positions) = (0, 0);
    let dir = common::root().join("scenes");
    for _ in 0..64 {
        let value = strategy.new_tree(&mut runner).unwrap().current();
        let s = Scene::from_toml_str(&toml::to_string(&value).unwrap(), "r.toml", &dir).unwrap();
        for o in &s.obstacles {
            match o {
                Obstacle::Sphere { .. } => spheres += 1,
                Obstacle::Box { .. } => boxes += 1,
                Obstacle::Capsule { .. } => capsules += 1,
            }
        }
        for g in &s.goals {
            match g {
                Goal::Pose(_) => poses += 1,
                Goal::Position(_) => positions += 1,
                Goal::Aim { .. } => unreachable!("no spherical chain drawn"),
            }
        }
    }
    assert!(
        spheres > 0 && boxes > 0 && capsules > 0,
        "{spheres} {boxes} {capsules}"
    );
    assert!(poses > 0 && positions > 0, "{poses} {positions}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// On random waypoints (reachable or not, near each other or far), from
    /// a random start or none, with random settings: `Solver::path` answers
    /// without panicking, and its answer holds together — points in order
    /// along the waypoints, each reached waypoint once and by forward
    /// kinematics within the tolerance, every point within the limits, no
    /// joint step above the threshold, `fraction = reached / waypoints`, a
    /// failure exactly where the path is incomplete, at the first waypoint
    /// not reached.
    #[test]
    fn path_answers_hold_together(
        chain in 0usize..6,
        configs in prop::collection::vec(unit(), 1..4),
        offsets in prop::collection::vec(prop::collection::vec(-0.3f64..0.3, 3), 4),
        start in prop::option::of(unit()),
        step in 0.02f64..0.5,
        refinements in 0u32..4,
    ) {
        use edmik::{Config, PathSettings, Solver};
        let chain = &chains()[chain];
        let kind = full_kind(chain);
        // Goals reached by the configurations, some moved off (maybe out of
        // reach).
        let waypoints: Vec<Goal> = configs
            .iter()
            .zip(&offsets)
            .map(|(u, d)| match Goal::reached(chain, &config(chain, u, 0.0), kind) {
                Goal::Pose(mut p) => {
                    p.translation.vector += edmik::nalgebra::Vector3::new(d[0], d[1], d[2]);
                    Goal::Pose(p)
                }
                g => g,
            })
            .collect();
        let start = start.map(|u| config(chain, &u, 0.0));
        let mut solver = Solver::new(chain.clone(), Config::default()).unwrap();
        solver.set_options(edmik::Options { max_attempts: 5, ..common::options() }).unwrap();
        let settings = PathSettings {
            max_joint_step: vec![step],
            refinements,
            start_candidates: 2,
            ..PathSettings::default()
        };
        let answer = solver.path(&waypoints, start.as_deref(), &settings).unwrap();
        prop_assert_eq!(answer.waypoints, waypoints.len());
        prop_assert!((answer.fraction - answer.reached as f64 / waypoints.len() as f64).abs() < 1e-12);
        prop_assert_eq!(answer.complete(), answer.reached == waypoints.len());
        if let Some(f) = &answer.failure {
            prop_assert_eq!(f.waypoint, answer.reached);
            prop_assert!(!f.message.is_empty());
        }
        let reached: Vec<usize> = answer.points.iter().filter_map(|p| p.waypoint).collect();
        prop_assert_eq!(reached, (0..answer.reached).collect::<Vec<_>>());
        for pair in answer.points.windows(2) {
            prop_assert!(pair[0].s < pair[1].s, "s {} then {}", pair[0].s, pair[1].s);
            let most = pair[0].q.iter().zip(&pair[1].q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            prop_assert!(most <= step + 1e-12, "a joint moved {} > {}", most, step);
        }
        for p in &answer.points {
            prop_assert!(chain.within_limits(&p.q, 1e-9));
            if let Some(w) = p.waypoint {
                let (pe, oe) = waypoints[w].errors(&chain.fk(&p.q));
                prop_assert!(pe <= 1e-6 && oe <= 1e-6, "waypoint {}: {} {}", w, pe, oe);
            }
        }
    }
}

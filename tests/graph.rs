//! The distance graph against forward kinematics: known distances, chirality
//! terms and anchors hold at every configuration; joint-limit bounds hold
//! exactly inside the limits and fail just outside.

mod common;

use std::sync::OnceLock;

use edmik::graph::{BoundKind, Graph, GraphSettings, Sphere};
use edmik::nalgebra::{Isometry3, Point3};
use edmik::{Chain, ChainKind, Goal, GoalKind};
use proptest::prelude::*;

/// The chains of the property test: built-in chains and the project's arms.
fn chains() -> &'static Vec<Chain> {
    static CHAINS: OnceLock<Vec<Chain>> = OnceLock::new();
    CHAINS.get_or_init(|| {
        let mut rng = common::rng(5);
        let mut planar = Chain::planar(10);
        common::random_asymmetric_limits(&mut planar, &mut rng);
        let mut planar_sym = Chain::planar(10);
        common::random_symmetric_limits(&mut planar_sym, &mut rng);
        let mut spherical = Chain::spherical(5);
        common::random_symmetric_limits(&mut spherical, &mut rng);
        let mut ur10_limited = common::ur10();
        common::random_symmetric_limits(&mut ur10_limited, &mut rng);
        vec![
            planar,
            planar_sym,
            spherical,
            common::ur10(),
            ur10_limited,
            common::panda(),
            common::iiwa14(),
        ]
    })
}

fn kinds(chain: &Chain) -> &'static [GoalKind] {
    match chain.kind {
        ChainKind::Spherical => &[GoalKind::Pose, GoalKind::Position, GoalKind::Aim],
        _ => &[GoalKind::Pose, GoalKind::Position],
    }
}

/// Spheres near the chain's workspace, so the graph carries obstacle anchors
/// and sampled link points.
fn spheres_for(chain: &Chain) -> Vec<Sphere> {
    let r = chain.reach();
    let z = if chain.kind == ChainKind::Planar {
        0.0
    } else {
        0.3 * r
    };
    vec![
        Sphere {
            center: Point3::new(0.5 * r, 0.2 * r, z),
            radius: 0.1 * r,
        },
        Sphere {
            center: Point3::new(-0.3 * r, -0.4 * r, -z),
            radius: 0.05 * r,
        },
    ]
}

fn graphs() -> &'static Vec<(usize, Graph)> {
    static GRAPHS: OnceLock<Vec<(usize, Graph)>> = OnceLock::new();
    GRAPHS.get_or_init(|| {
        let mut v = Vec::new();
        for (c, chain) in chains().iter().enumerate() {
            for &kind in kinds(chain) {
                v.push((c, Graph::new(chain, kind, &[], &GraphSettings::default())));
                // With obstacles: capsules along the links carry sampled points.
                let mut covered = chain.clone();
                common::add_link_capsules(&mut covered, 0.02 * chain.reach());
                v.push((
                    c,
                    Graph::new(
                        &covered,
                        kind,
                        &spheres_for(chain),
                        &GraphSettings::default(),
                    ),
                ));
            }
        }
        v
    })
}

/// Maps `u ∈ [0, 1)` into joint `j`'s range (continuous: [−π, π)).
fn config(chain: &Chain, u: &[f64]) -> Vec<f64> {
    use std::f64::consts::PI;
    chain
        .joints
        .iter()
        .zip(u.iter().cycle())
        .map(|(j, &u)| match j.limits {
            Some(l) => l.lower + u * l.width(),
            None => -PI + u * 2.0 * PI,
        })
        .collect()
}

use common::{at, combo, det};

fn check_graph_at(chain: &Chain, graph: &Graph, q: &[f64]) -> Result<(), TestCaseError> {
    let k = graph.dim;
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    let mut x = vec![0.0; graph.len() * k];
    graph.points_at(chain, q, &mut frames, &mut x);
    let what = format!(
        "{} {:?} ({} spheres)",
        chain.name,
        graph.goal_kind,
        graph.spheres.len()
    );
    prop_assert!(!graph.edges.is_empty());
    for e in &graph.edges {
        let d2 = (at(&x, k, e.u as usize) - at(&x, k, e.v as usize)).norm_squared();
        prop_assert!(
            (d2 - e.d2).abs() < 1e-9 * (1.0 + e.d2),
            "{what}: edge {}–{}: FK gives {d2}, the graph says {} (q = {q:?})",
            e.u,
            e.v,
            e.d2
        );
    }
    for c in &graph.volumes {
        let v = det(k, &x, &c.idx);
        prop_assert!(
            (v - c.vol).abs() < 1e-9 * (1.0 + c.vol.abs()),
            "{what}: chirality {:?}: det at FK {v}, the graph says {}",
            c.idx,
            c.vol
        );
        prop_assert!(
            c.vol.abs() > 1e-9,
            "{what}: degenerate chirality simplex {:?}",
            c.idx
        );
    }
    // Anchors placed for the goal this configuration reaches are where FK
    // puts them.
    let goal = Goal::reached(chain, q, graph.goal_kind);
    let mut placed = x.clone();
    graph.place_anchors(chain, &goal, &mut placed);
    for i in 0..graph.len() {
        let d = (at(&placed, k, i) - at(&x, k, i)).norm();
        prop_assert!(
            d < 1e-9,
            "{what}: anchor {i} placed {d} model units away from FK ({:?})",
            graph.points[i].anchor
        );
    }
    // Within limits, every limit bound holds.
    for b in &graph.bounds {
        if let BoundKind::Limit(j) = b.kind {
            let d2 = (combo(&x, k, &b.u) - combo(&x, k, &b.v)).norm_squared();
            prop_assert!(
                d2 >= b.d2 - 1e-9,
                "{what}: limit bound of joint {j} fails inside the limits: {d2} < {}",
                b.d2
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn known_distances_and_chirality_hold_at_fk(u in prop::collection::vec(0.0f64..1.0, 20)) {
        for (c, graph) in graphs() {
            let chain = &chains()[*c];
            check_graph_at(chain, graph, &config(chain, &u))?;
        }
    }
}

#[test]
fn property_test_covers_the_arms() {
    // The project's arms are in the property test.
    let names: Vec<&str> = chains().iter().map(|c| c.name.as_str()).collect();
    assert!(names.len() >= 7, "{names:?}");
    for arm in ["ur10", "panda", "iiwa14"] {
        assert!(names.contains(&arm), "{arm} not in {names:?}");
    }
    // Pose graphs of arms carry chirality terms (the Panda's offset links).
    for (c, g) in graphs() {
        let chain = &chains()[*c];
        if chain.kind == ChainKind::Arm
            && chain.dof() == 7
            && chain.joints[3].limits.is_some_and(|l| l.upper < 0.0)
        {
            assert!(!g.volumes.is_empty(), "Panda graph without chirality terms");
        }
        if !g.spheres.is_empty() {
            assert!(
                g.bounds
                    .iter()
                    .any(|b| matches!(b.kind, BoundKind::Obstacle(_)))
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 3. Joint-limit bounds

/// Slack `‖u − v‖² − d2` of bound `b` at configuration `q`.
fn slack(chain: &Chain, graph: &Graph, b: usize, q: &[f64]) -> f64 {
    let k = graph.dim;
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    let mut x = vec![0.0; graph.len() * k];
    graph.points_at(chain, q, &mut frames, &mut x);
    let bd = &graph.bounds[b];
    (combo(&x, k, &bd.u) - combo(&x, k, &bd.v)).norm_squared() - bd.d2
}

fn check_limit_bounds(chain: &Chain, seed: u64) {
    use rand::Rng;
    let mut rng = common::rng(seed);
    for kind in [GoalKind::Pose, GoalKind::Position] {
        let graph = Graph::new(chain, kind, &[], &GraphSettings::default());
        let mut checked = 0;
        for (j, joint) in chain.joints.iter().enumerate() {
            let Some(l) = joint.limits else { continue };
            let bounds: Vec<usize> = (0..graph.bounds.len())
                .filter(|&b| graph.bounds[b].kind == BoundKind::Limit(j))
                .collect();
            if l.width() >= 2.0 * std::f64::consts::PI {
                assert!(
                    bounds.is_empty(),
                    "{}: joint {j} spans a full turn but has a bound",
                    chain.name
                );
                continue;
            }
            assert_eq!(
                bounds.len(),
                1,
                "{} {kind:?}: joint {j} `{}` with limits [{}, {}] has {} limit bounds",
                chain.name,
                joint.name,
                l.lower,
                l.upper,
                bounds.len()
            );
            let b = bounds[0];
            for _ in 0..4 {
                let mut q = chain.random_config(&mut rng);
                let what = |t: f64| {
                    format!(
                        "{} {kind:?}: joint {j} [{}, {}] at θ = {t}",
                        chain.name, l.lower, l.upper
                    )
                };
                for t in [l.lower, l.upper] {
                    q[j] = t;
                    let s = slack(chain, &graph, b, &q);
                    assert!(
                        s.abs() < 1e-9,
                        "{}: slack {s:e} at the limit (should be 0)",
                        what(t)
                    );
                }
                for _ in 0..5 {
                    let t = rng.random_range(l.lower..l.upper);
                    q[j] = t;
                    let s = slack(chain, &graph, b, &q);
                    assert!(s >= -1e-9, "{}: bound violated inside ({s:e})", what(t));
                }
                q[j] = l.mid();
                assert!(
                    slack(chain, &graph, b, &q) > 0.0,
                    "{}: no slack at mid",
                    what(l.mid())
                );
                for t in [l.upper + 1e-3, l.lower - 1e-3] {
                    q[j] = t;
                    let s = slack(chain, &graph, b, &q);
                    assert!(
                        s < -1e-10,
                        "{}: bound holds just outside the limits (slack {s:e})",
                        what(t)
                    );
                }
            }
            checked += 1;
        }
        assert!(checked > 0, "{}: no limited joint checked", chain.name);
    }
}

#[test]
fn panda_limit_bounds_are_exact() {
    let chain = common::panda();
    // The Panda's asymmetric joints are all there.
    assert!(chain.joints[3].limits.is_some_and(|l| l.upper < 0.0));
    assert!(
        chain.joints[5]
            .limits
            .is_some_and(|l| l.lower < 0.0 && l.upper > 3.0)
    );
    check_limit_bounds(&chain, 1);
}

#[test]
fn ur10_random_symmetric_limit_bounds_are_exact() {
    let chain = common::ur10();
    let mut rng = common::rng(2);
    for seed in 0..5 {
        let mut c = chain.clone();
        common::random_symmetric_limits(&mut c, &mut rng);
        check_limit_bounds(&c, 10 + seed);
    }
    // The file's own limits: ±2π joints get no bound, the elbow's ±π (a full
    // turn) gets none either.
    check_limit_bounds_or_none(&chain);
}

fn check_limit_bounds_or_none(chain: &Chain) {
    let graph = Graph::new(chain, GoalKind::Pose, &[], &GraphSettings::default());
    for b in &graph.bounds {
        let BoundKind::Limit(j) = b.kind else {
            continue;
        };
        let l = chain.joints[j].limits.expect("limited");
        assert!(
            l.width() < 2.0 * std::f64::consts::PI,
            "{}: bound on a full-turn joint {j}",
            chain.name
        );
    }
}

#[test]
fn planar10_random_asymmetric_limit_bounds_are_exact() {
    let mut rng = common::rng(4);
    for seed in 0..5 {
        let mut chain = Chain::planar(10);
        common::random_asymmetric_limits(&mut chain, &mut rng);
        check_limit_bounds(&chain, 20 + seed);
    }
}

#[test]
fn iiwa14_limit_bounds_are_exact() {
    let chain = common::iiwa14();
    check_limit_bounds(&chain, 7);
}

#[test]
fn spherical_bending_limits_are_exact() {
    let mut chain = Chain::spherical(5);
    let w = [0.3, 1.0, 2.0, 2.9, 0.7];
    chain.set_symmetric_limits(&w);
    let graph = Graph::new(&chain, GoalKind::Aim, &[], &GraphSettings::default());
    let mut rng = common::rng(8);
    for (i, &wi) in w.iter().enumerate() {
        let j = 2 * i + 1;
        let b: Vec<usize> = (0..graph.bounds.len())
            .filter(|&b| graph.bounds[b].kind == BoundKind::Limit(j))
            .collect();
        assert_eq!(b.len(), 1, "bending joint {j}");
        let mut q = chain.random_config(&mut rng);
        for t in [wi, -wi] {
            q[j] = t;
            assert!(
                slack(&chain, &graph, b[0], &q).abs() < 1e-9,
                "joint {j} at {t}"
            );
        }
        q[j] = 0.5 * wi;
        assert!(slack(&chain, &graph, b[0], &q) > 0.0);
        for t in [wi + 1e-3, -wi - 1e-3] {
            q[j] = t;
            assert!(slack(&chain, &graph, b[0], &q) < -1e-10, "joint {j} at {t}");
        }
    }
}

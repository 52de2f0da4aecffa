//! The virtual-point path of joint-limit bounds, checked against forward
//! kinematics with the "existing opposite pair" shortcut switched off
//! (`GraphSettings::limit_virtual_only`), so every limited revolute joint of
//! the real arms is encoded through virtual points: every bound is exact at
//! both limits and strictly slack inside, every edge and chirality term holds
//! at FK points, and every virtual point is rigid on its body.

mod common;

use edmik::graph::{AffinePoint, BoundKind, Graph, GraphSettings};
use edmik::nalgebra::{Isometry3, Point3, Vector3};
use edmik::{Chain, GoalKind};
use rand::Rng;

use common::{at, combo, det};

fn fk_points(chain: &Chain, graph: &Graph, q: &[f64]) -> (Vec<Isometry3<f64>>, Vec<f64>) {
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    let mut x = vec![0.0; graph.len() * graph.dim];
    graph.points_at(chain, q, &mut frames, &mut x);
    (frames, x)
}

/// The body whose points include every term of `c`.
fn body_of(graph: &Graph, c: &AffinePoint) -> usize {
    (0..graph.bodies.len())
        .find(|&b| {
            c.terms()
                .all(|(i, _)| graph.bodies[b].iter().any(|&(j, _)| j as usize == i))
        })
        .expect("a combo's terms lie on one body")
}

/// A combo point in its body's frame (model units) at FK points.
fn local_of(graph: &Graph, frames: &[Isometry3<f64>], x: &[f64], c: &AffinePoint) -> Vector3<f64> {
    let body = body_of(graph, c);
    let f = frames[body];
    let w = combo(x, graph.dim, c);
    let f = Isometry3::from_parts((f.translation.vector / graph.scale).into(), f.rotation);
    (f.inverse() * Point3::from(w)).coords
}

fn check(chain: &Chain, settings: &GraphSettings, seed: u64) {
    let mut rng = common::rng(seed);
    for kind in [GoalKind::Pose, GoalKind::Position] {
        let graph = Graph::new(chain, kind, &[], settings);
        let k = graph.dim;
        let what = format!("{} {kind:?}", chain.name);
        for _ in 0..20 {
            let q = chain.random_config(&mut rng);
            let (_, x) = fk_points(chain, &graph, &q);
            for e in &graph.edges {
                let d2 = (at(&x, k, e.u as usize) - at(&x, k, e.v as usize)).norm_squared();
                assert!(
                    (d2 - e.d2).abs() < 1e-9 * (1.0 + e.d2),
                    "{what}: edge {}–{} FK {d2} graph {}",
                    e.u,
                    e.v,
                    e.d2
                );
            }
            for c in &graph.volumes {
                let v = det(k, &x, &c.idx);
                assert!(
                    (v - c.vol).abs() < 1e-9 * (1.0 + c.vol.abs()),
                    "{what}: chirality {:?} FK {v} graph {}",
                    c.idx,
                    c.vol
                );
            }
        }
        let mut limited = 0;
        for (bi, b) in graph.bounds.iter().enumerate() {
            let BoundKind::Limit(j) = b.kind else {
                continue;
            };
            limited += 1;
            let l = chain.joints[j].limits.expect("limited joint");
            // Virtual points are rigid on their bodies: the same local place
            // at every configuration.
            let q0 = chain.random_config(&mut rng);
            let (f0, x0) = fk_points(chain, &graph, &q0);
            let (lu, lv) = (
                local_of(&graph, &f0, &x0, &b.u),
                local_of(&graph, &f0, &x0, &b.v),
            );
            for _ in 0..10 {
                let mut q = chain.random_config(&mut rng);
                let slack = |q: &[f64]| {
                    let (_, x) = fk_points(chain, &graph, q);
                    (combo(&x, k, &b.u) - combo(&x, k, &b.v)).norm_squared() - b.d2
                };
                let (f, x) = fk_points(chain, &graph, &q);
                let du = (local_of(&graph, &f, &x, &b.u) - lu).norm();
                let dv = (local_of(&graph, &f, &x, &b.v) - lv).norm();
                assert!(
                    du < 1e-9 && dv < 1e-9,
                    "{what}: bound {bi} of joint {j}: virtual points move on their bodies ({du:e}, {dv:e})"
                );
                for t in [l.lower, l.upper] {
                    q[j] = t;
                    let s = slack(&q);
                    assert!(
                        s.abs() < 1e-9 * (1.0 + b.d2),
                        "{what}: joint {j} [{}, {}] slack {s:e} at θ = {t} (d2 {}, {:?} {:?})",
                        l.lower,
                        l.upper,
                        b.d2,
                        b.u,
                        b.v
                    );
                }
                for _ in 0..10 {
                    let t = rng.random_range(l.lower..l.upper);
                    if t - l.lower < 1e-3 || l.upper - t < 1e-3 {
                        continue;
                    }
                    q[j] = t;
                    let s = slack(&q);
                    assert!(
                        s > 1e-12,
                        "{what}: joint {j} [{}, {}] slack {s:e} inside at θ = {t}",
                        l.lower,
                        l.upper
                    );
                }
            }
        }
        let want = chain
            .joints
            .iter()
            .filter(|j| {
                j.limits
                    .is_some_and(|l| l.width() < std::f64::consts::TAU - 1e-9)
            })
            .count();
        assert_eq!(limited, want, "{what}: one bound per limited joint");
    }
}

/// The project's arms, each with the number that picks its seeds: the Panda
/// and the iiwa 14 with their own limits, the UR10 with random symmetric
/// ones. (Number 2 is the PUMA 560's, below.)
fn arms() -> Vec<(u64, Chain)> {
    let mut v = vec![(0, common::panda()), (1, common::iiwa14())];
    let ur10 = common::ur10();
    let mut rng = common::rng(3);
    for i in 3..8 {
        let mut c = ur10.clone();
        common::random_symmetric_limits(&mut c, &mut rng);
        v.push((i, c));
    }
    v
}

/// Every check, on the virtual points alone, with the default shortcut and
/// with the farthest lever.
fn check_all(chains: &[(u64, Chain)]) {
    let virtual_only = GraphSettings {
        limit_virtual_only: true,
        ..GraphSettings::default()
    };
    for (i, chain) in chains {
        check(chain, &virtual_only, 100 + i);
        check(chain, &GraphSettings::default(), 200 + i);
        let farthest = GraphSettings {
            limit_lever: None,
            ..virtual_only.clone()
        };
        check(chain, &farthest, 300 + i);
    }
}

#[test]
fn virtual_limit_points_are_exact_on_real_arms() {
    check_all(&arms());
}

#[test]
#[ignore = "needs ../shared"]
fn virtual_limit_points_are_exact_on_the_puma560() {
    // Its limits (±π, ±π/2) come from its makers' file.
    check_all(&[(2, common::shared_arm("puma560.urdf", "link1", "link7"))]);
}

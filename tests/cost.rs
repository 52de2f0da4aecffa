//! The EDM cost's gradient and Hessian-vector product against central finite
//! differences, with active limit and obstacle bounds and chirality terms,
//! and with the anchor-pair edges of the free-anchor variant.

mod common;

use edmik::GoalKind;
use edmik::graph::{BoundKind, Edge, Graph, GraphSettings, Sphere};
use edmik::nalgebra::{Isometry3, Point3};
use edmik::riemannian::Cost;
use edmik::{Chain, ChainKind, Goal};
use rand::Rng;

use common::combo;

struct Case {
    name: String,
    chain: Chain,
    graph: Graph,
}

fn case(name: &str, mut chain: Chain, kind: GoalKind, spheres: &[Sphere]) -> Case {
    if !spheres.is_empty() {
        let r = 0.02 * chain.reach();
        common::add_link_capsules(&mut chain, r);
    }
    let graph = Graph::new(&chain, kind, spheres, &GraphSettings::default());
    Case {
        name: format!("{name} {kind:?} ({} spheres)", spheres.len()),
        chain,
        graph,
    }
}

fn cases() -> Vec<Case> {
    let mut rng = common::rng(17);
    let mut v = Vec::new();
    {
        let panda = common::panda();
        let r = panda.reach();
        let spheres = [
            Sphere {
                center: Point3::new(0.4 * r, 0.1 * r, 0.5 * r),
                radius: 0.15 * r,
            },
            Sphere {
                center: Point3::new(-0.2 * r, 0.3 * r, 0.3 * r),
                radius: 0.1 * r,
            },
        ];
        v.push(case("panda", panda.clone(), GoalKind::Pose, &[]));
        v.push(case("panda", panda.clone(), GoalKind::Pose, &spheres));
        v.push(case("panda", panda, GoalKind::Position, &spheres));
    }
    {
        let mut ur10 = common::ur10();
        common::random_symmetric_limits(&mut ur10, &mut rng);
        let s = [Sphere {
            center: Point3::new(0.5, 0.5, 0.3),
            radius: 0.3,
        }];
        v.push(case("ur10", ur10, GoalKind::Position, &s));
    }
    let mut planar = Chain::planar(10);
    common::random_asymmetric_limits(&mut planar, &mut rng);
    let s = [
        Sphere {
            center: Point3::new(3.0, 2.0, 0.0),
            radius: 1.0,
        },
        Sphere {
            center: Point3::new(-2.0, 4.0, 0.0),
            radius: 0.7,
        },
        // Over the base: the first link's points near the base are always
        // within its bound, so an obstacle term is active on this chain too.
        Sphere {
            center: Point3::new(0.3, 0.0, 0.0),
            radius: 0.5,
        },
    ];
    v.push(case("planar-10", planar.clone(), GoalKind::Pose, &s));
    v.push(case("planar-10", planar, GoalKind::Position, &[]));
    let mut spherical = Chain::spherical(5);
    common::random_symmetric_limits(&mut spherical, &mut rng);
    let s = [Sphere {
        center: Point3::new(1.0, 0.5, 2.0),
        radius: 0.8,
    }];
    v.push(case("spherical-5", spherical, GoalKind::Aim, &s));
    v
}

/// A point set near FK of a configuration outside the limits, with noise on
/// every coordinate (anchors included), so bounds are active and chirality
/// terms have residuals.
fn test_point(c: &Case, rng: &mut impl Rng, noise: f64) -> Vec<f64> {
    let chain = &c.chain;
    let mut q = chain.random_config(rng);
    for (t, j) in q.iter_mut().zip(&chain.joints) {
        if let Some(l) = j.limits
            && rng.random_bool(0.5)
        {
            *t = if rng.random_bool(0.5) {
                l.upper + 0.3
            } else {
                l.lower - 0.3
            };
        }
    }
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    let mut x = vec![0.0; c.graph.len() * c.graph.dim];
    c.graph.points_at(chain, &q, &mut frames, &mut x);
    for v in &mut x {
        *v += rng.random_range(-noise..noise);
    }
    x
}

/// Counts of active limit bounds, active obstacle bounds, chirality terms
/// with a residual.
fn activity(c: &Case, x: &[f64]) -> (usize, usize, usize) {
    let k = c.graph.dim;
    let (mut lim, mut obs) = (0, 0);
    for b in &c.graph.bounds {
        let d2 = (combo(x, k, &b.u) - combo(x, k, &b.v)).norm_squared();
        if d2 < b.d2 {
            match b.kind {
                BoundKind::Limit(_) => lim += 1,
                BoundKind::Obstacle(_) => obs += 1,
            }
        }
    }
    (lim, obs, c.graph.volumes.len())
}

fn check_derivatives(c: &Case, cost: &Cost<'_>, x: &[f64], rng: &mut impl Rng) {
    let n = x.len();
    let mut g = vec![0.0; n];
    let f = cost.eval(x, Some(&mut g));
    assert!(f.is_finite() && f > 0.0, "{}: cost {f}", c.name);
    assert_eq!(
        f,
        cost.eval(x, None),
        "{}: cost with and without gradient",
        c.name
    );
    // Gradient, coordinate by coordinate.
    let h = 1e-6;
    let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut xp = x.to_vec();
    for i in 0..n {
        xp[i] = x[i] + h;
        let fp = cost.eval(&xp, None);
        xp[i] = x[i] - h;
        let fm = cost.eval(&xp, None);
        xp[i] = x[i];
        let fd = (fp - fm) / (2.0 * h);
        assert!(
            (fd - g[i]).abs() < 1e-6 * (1.0 + gmax),
            "{}: gradient component {i} (point {}, coordinate {}): {} vs finite difference {fd} (ratio {})",
            c.name,
            i / c.graph.dim,
            i % c.graph.dim,
            g[i],
            g[i] / fd
        );
    }
    // Hessian-vector products along random directions and along single
    // points.
    let mut hv = vec![0.0; n];
    let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
    for trial in 0..6 {
        let mut v: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        if trial >= 3 {
            // Only the coordinates of one point move.
            let p = rng.random_range(0..c.graph.len());
            for (i, vi) in v.iter_mut().enumerate() {
                if i / c.graph.dim != p {
                    *vi = 0.0;
                }
            }
        }
        cost.hess_vec(x, &v, &mut hv);
        let h = 1e-6;
        let xp: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + h * b).collect();
        let xm: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a - h * b).collect();
        cost.eval(&xp, Some(&mut gp));
        cost.eval(&xm, Some(&mut gm));
        let scale = 1.0 + hv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            assert!(
                (fd - hv[i]).abs() < 1e-5 * scale,
                "{}: Hessian-vector product (trial {trial}) component {i} (point {}): {} vs finite difference {fd}",
                c.name,
                i / c.graph.dim,
                hv[i]
            );
        }
        // The Hessian is symmetric: u·Hv = v·Hu.
        let u: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut hu = vec![0.0; n];
        cost.hess_vec(x, &u, &mut hu);
        let uhv: f64 = u.iter().zip(&hv).map(|(a, b)| a * b).sum();
        let vhu: f64 = v.iter().zip(&hu).map(|(a, b)| a * b).sum();
        assert!(
            (uhv - vhu).abs() < 1e-9 * (1.0 + uhv.abs()),
            "{}: Hessian not symmetric: {uhv} vs {vhu}",
            c.name
        );
    }
}

#[test]
fn gradient_and_hessian_match_finite_differences() {
    let mut rng = common::rng(23);
    let mut saw = (0, 0, 0);
    for c in cases() {
        let cost = Cost {
            graph: &c.graph,
            extra: &[],
        };
        for _ in 0..3 {
            let x = test_point(&c, &mut rng, 0.05);
            let (lim, obs, chi) = activity(&c, &x);
            saw.0 += lim;
            saw.1 += obs;
            saw.2 += chi;
            check_derivatives(&c, &cost, &x, &mut rng);
        }
    }
    // The checks above exercised every kind of term (the built-in chains
    // alone carry all three, too).
    assert!(saw.0 > 0, "no active limit bound was checked");
    assert!(saw.1 > 0, "no active obstacle bound was checked");
    assert!(saw.2 > 0, "no chirality term was checked");
}

#[test]
fn free_anchor_variant_derivatives_match_finite_differences() {
    let mut rng = common::rng(29);
    let mut extra: Vec<Edge> = Vec::new();
    let mut checked = 0;
    for c in cases() {
        // Anchor-pair distances from the anchors placed for a goal FK reaches.
        let q = c.chain.random_config(&mut rng);
        let goal = Goal::reached(&c.chain, &q, c.graph.goal_kind);
        let mut target = vec![0.0; c.graph.len() * c.graph.dim];
        c.graph.place_anchors(&c.chain, &goal, &mut target);
        c.graph.anchor_edges(&target, &mut extra);
        let anchors = (0..c.graph.len()).filter(|&i| c.graph.is_anchor(i)).count();
        assert_eq!(extra.len(), anchors * (anchors - 1) / 2, "{}", c.name);
        let cost = Cost {
            graph: &c.graph,
            extra: &extra,
        };
        // The extra edges cost something when the anchors are off their
        // places, nothing when they are on them.
        let x = test_point(&c, &mut rng, 0.05);
        let without = Cost {
            graph: &c.graph,
            extra: &[],
        }
        .eval(&x, None);
        assert!(
            cost.eval(&x, None) > without,
            "{}: anchor edges add no cost",
            c.name
        );
        let mut on = x.clone();
        c.graph.place_anchors(&c.chain, &goal, &mut on);
        let only_extra = Cost {
            graph: &c.graph,
            extra: &extra,
        }
        .eval(&on, None)
            - Cost {
                graph: &c.graph,
                extra: &[],
            }
            .eval(&on, None);
        assert!(
            only_extra.abs() < 1e-12,
            "{}: anchor edges cost {only_extra} at the anchors",
            c.name
        );
        check_derivatives(&c, &cost, &x, &mut rng);
        checked += 1;
    }
    assert!(checked >= 3);
}

#[test]
fn cost_is_zero_at_fk_within_limits() {
    // The cost vanishes at FK points of a configuration within limits away
    // from obstacles (no sphere here), and its gradient with it.
    let mut rng = common::rng(31);
    for c in cases().into_iter().filter(|c| c.graph.spheres.is_empty()) {
        let q = c.chain.random_config(&mut rng);
        let mut frames = vec![Isometry3::identity(); c.chain.dof() + 1];
        let mut x = vec![0.0; c.graph.len() * c.graph.dim];
        c.graph.points_at(&c.chain, &q, &mut frames, &mut x);
        let mut g = vec![0.0; x.len()];
        let f = Cost {
            graph: &c.graph,
            extra: &[],
        }
        .eval(&x, Some(&mut g));
        assert!(f < 1e-20, "{}: cost {f} at FK", c.name);
        assert!(
            g.iter().all(|v| v.abs() < 1e-9),
            "{}: gradient at FK",
            c.name
        );
        // A mirrored body (reflect everything through a plane) keeps every
        // distance but flips the chirality terms: it must cost something when
        // there are any.
        if !c.graph.volumes.is_empty() && c.chain.kind != ChainKind::Planar {
            let mut m = x.clone();
            for p in m.chunks_mut(3) {
                p[2] = -p[2];
            }
            let fm = Cost {
                graph: &c.graph,
                extra: &[],
            }
            .eval(&m, None);
            assert!(fm > 1e-6, "{}: mirrored point set costs {fm}", c.name);
        }
    }
}

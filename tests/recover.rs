//! Recovery round trips: FK points of a configuration within limits give the
//! same angles back; anchors moved by a rigid motion are aligned back.

mod common;

use std::f64::consts::PI;

use edmik::graph::{Graph, GraphSettings};
use edmik::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use edmik::recover;
use edmik::{Chain, ChainKind, Goal, GoalKind, Limits};
use rand::Rng;

fn chains() -> Vec<Chain> {
    let mut rng = common::rng(41);
    let mut v = Vec::new();
    let mut planar = Chain::planar(10);
    v.push(planar.clone());
    common::random_asymmetric_limits(&mut planar, &mut rng);
    v.push(planar);
    let mut spherical = Chain::spherical(10);
    v.push(spherical.clone());
    common::random_symmetric_limits(&mut spherical, &mut rng);
    v.push(spherical);
    let ur10 = common::ur10();
    let mut limited = ur10.clone();
    common::random_symmetric_limits(&mut limited, &mut rng);
    // Continuous joints, and limits that exclude 0 (as on the Kinova Jaco2).
    let mut odd = ur10.clone();
    odd.name = "ur10 (continuous joints, limits off 0)".into();
    for (j, joint) in odd.joints.iter_mut().enumerate() {
        joint.limits = match j {
            1 => Some(Limits {
                lower: 0.8203,
                upper: 5.4629,
            }),
            2 => Some(Limits {
                lower: 0.3316,
                upper: 2.9516,
            }),
            4 => Some(Limits {
                lower: -5.7596,
                upper: -0.5,
            }),
            _ => None,
        };
    }
    v.extend([ur10, limited, odd, common::panda(), common::iiwa14()]);
    v
}

/// Makers' arms of `../shared/robots`: continuous joints, and limits that
/// exclude 0.
fn shared_chains() -> Vec<Chain> {
    vec![
        common::shared_arm("kinova_jaco2.urdf", "base", "j2s6s200_end_effector"),
        common::shared_arm("kuka_kr210l150.urdf", "base_link", "tool0"),
    ]
}

fn goal_of(chain: &Chain, q: &[f64], kind: GoalKind) -> Goal {
    Goal::reached(chain, q, kind)
}

/// The spherical chain's recovery reads bending angles as β ≥ 0; a
/// configuration with β < 0 is the same point set as (α + π, −β) with the
/// next α turned back by π. Returns that representative.
fn canonical_spherical(q: &[f64]) -> Vec<f64> {
    let mut out = q.to_vec();
    let mut carry = 0.0;
    for i in 0..q.len() / 2 {
        out[2 * i] += carry;
        if out[2 * i + 1] < 0.0 {
            out[2 * i] += PI;
            out[2 * i + 1] = -out[2 * i + 1];
            carry = -PI;
        } else {
            carry = 0.0;
        }
    }
    out
}

fn full_turn(chain: &Chain, j: usize) -> bool {
    chain.joints[j]
        .limits
        .is_none_or(|l| l.width() >= 2.0 * PI - 1e-9)
}

fn recover_round_trip_pose_goals_on(chains: Vec<Chain>) {
    let mut rng = common::rng(43);
    for chain in chains {
        let kind = if chain.kind == ChainKind::Spherical {
            GoalKind::Aim
        } else {
            GoalKind::Pose
        };
        let graph = Graph::new(&chain, kind, &[], &GraphSettings::default());
        let n = chain.dof();
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut x = vec![0.0; graph.len() * graph.dim];
        for trial in 0..20 {
            let q_true = chain.random_config(&mut rng);
            graph.points_at(&chain, &q_true, &mut frames, &mut x);
            let goal = goal_of(&chain, &q_true, kind);
            graph.place_anchors(&chain, &goal, &mut x);
            // Start as the solver does: from zero (or a random start).
            let mut q = if trial % 2 == 0 {
                vec![0.0; n]
            } else {
                chain.random_config(&mut rng)
            };
            let residual = recover::recover(&chain, &graph, &goal, &x, &mut q, &mut frames);
            assert!(
                residual < 1e-9,
                "{}: residual {residual} m on exact points",
                chain.name
            );
            let want = if chain.kind == ChainKind::Spherical {
                canonical_spherical(&q_true)
            } else {
                q_true.clone()
            };
            for j in 0..n {
                let d = if full_turn(&chain, j) {
                    common::wrap(q[j] - want[j])
                } else {
                    q[j] - want[j]
                };
                assert!(
                    d.abs() < 1e-9,
                    "{}: joint {j} `{}` (limits {:?}): recovered {}, true {} (from {q_true:?})",
                    chain.name,
                    chain.joints[j].name,
                    chain.joints[j].limits,
                    q[j],
                    want[j]
                );
            }
            assert!(
                chain.within_limits(&q, 1e-12),
                "{}: recovered angles outside the limits: {q:?}",
                chain.name
            );
            // And FK agrees, whatever representative was chosen (`Goal::errors`
            // takes an arccos: it resolves about 1.5e-8 rad, not 1e-9).
            let (pe, oe) = goal.errors(&chain.fk(&q));
            assert!(
                pe < 1e-9 && oe < 1e-7,
                "{}: FK error {pe} m {oe} rad",
                chain.name
            );
        }
    }
}

fn recover_round_trip_position_goals_on(chains: Vec<Chain>) {
    // A position goal leaves joints that do not move the tip free (an arm's
    // last joint when the tip lies on its axis): compare the point set and
    // the tip position rather than every angle.
    let mut rng = common::rng(47);
    for chain in chains {
        let graph = Graph::new(&chain, GoalKind::Position, &[], &GraphSettings::default());
        let n = chain.dof();
        let k = graph.dim;
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut x = vec![0.0; graph.len() * k];
        let mut y = x.clone();
        for _ in 0..10 {
            let q_true = chain.random_config(&mut rng);
            graph.points_at(&chain, &q_true, &mut frames, &mut x);
            let goal = goal_of(&chain, &q_true, GoalKind::Position);
            let mut q = vec![0.0; n];
            let residual = recover::recover(&chain, &graph, &goal, &x, &mut q, &mut frames);
            assert!(residual < 1e-9, "{}: residual {residual}", chain.name);
            graph.points_at(&chain, &q, &mut frames, &mut y);
            for i in 0..graph.len() {
                if graph.points[i].stiffener {
                    continue;
                }
                let d: f64 = (0..k)
                    .map(|c| (x[i * k + c] - y[i * k + c]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    d < 1e-9,
                    "{}: point {i} moved by {d} in the round trip",
                    chain.name
                );
            }
            let (pe, _) = goal.errors(&chain.fk(&q));
            assert!(pe < 1e-9, "{}: position error {pe}", chain.name);
        }
    }
}

fn a_torn_body_shows_in_the_residual_on(chains: Vec<Chain>) {
    let mut rng = common::rng(53);
    for chain in chains {
        if chain.kind == ChainKind::Spherical {
            continue;
        }
        let graph = Graph::new(&chain, GoalKind::Pose, &[], &GraphSettings::default());
        let n = chain.dof();
        let k = graph.dim;
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut x = vec![0.0; graph.len() * k];
        let q_true = chain.random_config(&mut rng);
        graph.points_at(&chain, &q_true, &mut frames, &mut x);
        let goal = goal_of(&chain, &q_true, GoalKind::Pose);
        // Move one free, non-stiffener point of a middle body by 0.2 units.
        let body = n / 2;
        let Some(&(i, _)) = graph.bodies[body]
            .iter()
            .find(|(i, _)| !graph.is_anchor(*i as usize) && !graph.points[*i as usize].stiffener)
        else {
            continue;
        };
        x[i as usize * k] += 0.2;
        let mut q = vec![0.0; n];
        let residual = recover::recover(&chain, &graph, &goal, &x, &mut q, &mut frames);
        assert!(
            residual > 0.01 * graph.scale,
            "{}: a point moved by 0.2 model units gives residual {residual} m",
            chain.name
        );
    }
}

fn align_anchors_undoes_a_rigid_motion_on(chains: Vec<Chain>) {
    let mut rng = common::rng(59);
    for chain in chains {
        let kind = if chain.kind == ChainKind::Spherical {
            GoalKind::Aim
        } else {
            GoalKind::Pose
        };
        let graph = Graph::new(&chain, kind, &[], &GraphSettings::default());
        let k = graph.dim;
        let n = chain.dof();
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut target = vec![0.0; graph.len() * k];
        let q = chain.random_config(&mut rng);
        graph.points_at(&chain, &q, &mut frames, &mut target);
        // A proper rigid motion (in the plane for planar chains).
        let motion = if k == 2 {
            Isometry3::from_parts(
                Translation3::new(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    0.0,
                ),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.random_range(-PI..PI)),
            )
        } else {
            Isometry3::from_parts(
                Translation3::new(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-3.0..3.0),
                ),
                UnitQuaternion::from_scaled_axis(Vector3::new(
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                )),
            )
        };
        let mut x = target.clone();
        for p in x.chunks_mut(k) {
            let mut v = Vector3::zeros();
            v.as_mut_slice()[..k].copy_from_slice(p);
            let w = motion * Point3::from(v);
            p.copy_from_slice(&w.coords.as_slice()[..k]);
        }
        recover::align_anchors(&graph, &mut x, &target);
        let worst = x
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "{}: aligned points off by {worst}",
            chain.name
        );
    }
}

#[test]
fn recover_round_trip_pose_goals() {
    recover_round_trip_pose_goals_on(chains());
}

#[test]
fn recover_round_trip_position_goals() {
    recover_round_trip_position_goals_on(chains());
}

#[test]
fn a_torn_body_shows_in_the_residual() {
    a_torn_body_shows_in_the_residual_on(chains());
}

#[test]
fn align_anchors_undoes_a_rigid_motion() {
    align_anchors_undoes_a_rigid_motion_on(chains());
}

#[test]
#[ignore = "needs ../shared"]
fn recovery_on_the_makers_arms() {
    recover_round_trip_pose_goals_on(shared_chains());
    recover_round_trip_position_goals_on(shared_chains());
    a_torn_body_shows_in_the_residual_on(shared_chains());
    align_anchors_undoes_a_rigid_motion_on(shared_chains());
}

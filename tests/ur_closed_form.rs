//! The closed-form UR10 inverse kinematics of `common::ur` (the reference for
//! counting the arm's IK branches): its DH model against the chain, its
//! solutions against forward kinematics and against the configurations that
//! made the poses, its two derivations against each other, how many branches
//! generic poses have, and the whole-turn variants within the limits.

mod common;

use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};

use common::ur::{
    POSE_TOL, SAME_TOL, angle_distance, dh_fk, pose_error, ur10_branches, ur10_branches_screw,
    ur10_dh, ur10_elbow_cosines, within_limit_turns,
};
use edmik::Chain;
use edmik::nalgebra::{Isometry3, Matrix6, Matrix6xX, UnitQuaternion, Vector3, Vector6};

/// Checks one set of solutions of `pose`: all distinct, wrapped into
/// (−π, π], within the limits, reproducing the pose by FK.
fn check_solutions(chain: &Chain, pose: &Isometry3<f64>, sols: &[Vec<f64>], what: &str) {
    for (i, q) in sols.iter().enumerate() {
        assert_eq!(q.len(), 6, "{what}: solution {i} {q:?}");
        assert!(
            q.iter().all(|&t| t > -PI && t <= PI),
            "{what}: solution {i} {q:?} not wrapped into (-π, π]"
        );
        assert!(
            chain.within_limits(q, 0.0),
            "{what}: solution {i} {q:?} beyond the limits"
        );
        let err = pose_error(&chain.fk(q), pose);
        assert!(
            err <= POSE_TOL,
            "{what}: solution {i} {q:?} is off the pose by {err:e}"
        );
        for (k, o) in sols[..i].iter().enumerate() {
            let d = angle_distance(q, o);
            assert!(
                d >= SAME_TOL,
                "{what}: solutions {k} and {i} are {d:e} apart"
            );
        }
    }
}

/// `counts[n]` = how many of the poses had `n` solutions, as a line.
fn distribution(counts: &BTreeMap<usize, usize>) -> String {
    counts
        .iter()
        .map(|(n, k)| format!("{n}: {k}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn the_chain_is_the_ur10_dh_model() {
    let chain = common::ur10();
    let dh = ur10_dh(&chain);
    eprintln!(
        "UR10 DH from the chain: d1 {} a2 {} a3 {} d4 {} d5 {} d6 {}\n  base {:?}\n  tool {:?}",
        dh.d1, dh.a2, dh.a3, dh.d4, dh.d5, dh.d6, dh.base, dh.tool
    );
    // The published UR10 parameters (Universal Robots' DH table, as in
    // ur_kinematics' UR10_PARAMS).
    for (name, got, want) in [
        ("d1", dh.d1, 0.1273),
        ("a2", dh.a2, -0.612),
        ("a3", dh.a3, -0.5723),
        ("d4", dh.d4, 0.163941),
        ("d5", dh.d5, 0.1157),
        ("d6", dh.d6, 0.0922),
    ] {
        assert!(
            (got - want).abs() < 1e-9,
            "{name} = {got}, the UR10's is {want}"
        );
    }
    // The DH base frame is the base link turned by π about z (the ROS-I
    // `base` frame), at the same origin.
    let base = Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
    );
    assert!(pose_error(&dh.base, &base) < 1e-12, "DH base {:?}", dh.base);
    // `ee_link` sits at the origin of DH frame 6, its x axis along DH z6
    // (axis 6, the flange normal), its y along −x6.
    assert!(dh.tool.translation.vector.norm() < 1e-12, "{:?}", dh.tool);
    assert!((dh.tool.rotation * Vector3::x() - Vector3::z()).norm() < 1e-12);
    assert!((dh.tool.rotation * Vector3::y() + Vector3::x()).norm() < 1e-12);
    // The model with the chain's own angles (no zero offsets, same senses)
    // is the chain.
    let mut rng = common::rng(11);
    for _ in 0..500 {
        let q = chain.random_config(&mut rng);
        let err = pose_error(&dh_fk(&dh, &q), &chain.fk(&q));
        assert!(err < 1e-12, "DH model off the chain by {err:e} at {q:?}");
    }
}

#[test]
fn random_configurations_are_among_their_branches() {
    let chain = common::ur10();
    let mut rng = common::rng(1);
    let mut counts = BTreeMap::new();
    for trial in 0..1000 {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        let sols = ur10_branches(&chain, &pose);
        let what = format!("trial {trial}, q {q:?}");
        assert!(
            (1..=8).contains(&sols.len()),
            "{what}: {} solutions",
            sols.len()
        );
        check_solutions(&chain, &pose, &sols, &what);
        let wrapped: Vec<f64> = q.iter().map(|&t| common::wrap(t)).collect();
        let nearest = sols
            .iter()
            .map(|s| angle_distance(s, &wrapped))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < SAME_TOL,
            "{what}: the generating configuration is {nearest:e} from the nearest of {sols:?}"
        );
        *counts.entry(sols.len()).or_insert(0) += 1;
    }
    eprintln!(
        "solutions per pose (1000 random configurations, seed 1): {}",
        distribution(&counts)
    );
}

#[test]
fn the_dh_and_screw_derivations_agree() {
    let chain = common::ur10();
    let mut rng = common::rng(2);
    for trial in 0..1000 {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        let dh = ur10_branches(&chain, &pose);
        let screw = ur10_branches_screw(&chain, &pose);
        let what = format!("trial {trial}, q {q:?}");
        check_solutions(&chain, &pose, &screw, &what);
        assert_eq!(dh.len(), screw.len(), "{what}: DH {dh:?}, screw {screw:?}");
        for s in &screw {
            assert!(
                dh.iter().any(|d| angle_distance(d, s) < SAME_TOL),
                "{what}: screw solution {s:?} not among the DH ones {dh:?}"
            );
        }
    }
}

/// Poses of configurations drawn uniformly within the limits: how many
/// solutions each has. Every shoulder × wrist pair exists for a reachable
/// pose, so a pose has fewer than eight exactly where the elbow of some pairs
/// cannot reach (the cosine of θ3 they need is beyond ±1): the count must be
/// twice the number of pairs whose elbow reaches. Eight is the most common
/// count, but about a fifth of such poses have fewer (their arm near full
/// stretch, where another shoulder or wrist pair would need a longer arm),
/// so the bar is three quarters, not nine tenths.
#[test]
fn generic_poses_have_eight_branches() {
    let chain = common::ur10();
    let mut rng = common::rng(3);
    let n = 2000;
    let mut counts = BTreeMap::new();
    let mut borderline = 0;
    let mut short: Vec<(usize, Vec<f64>, Vec<f64>)> = Vec::new();
    for trial in 0..n {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        let sols = ur10_branches(&chain, &pose);
        let cosines = ur10_elbow_cosines(&chain, &pose);
        *counts.entry(sols.len()).or_insert(0) += 1;
        assert_eq!(
            cosines.len(),
            4,
            "trial {trial}, q {q:?}: shoulder × wrist pairs {cosines:?}"
        );
        if cosines.iter().any(|c| (c.abs() - 1.0).abs() < 1e-9) {
            borderline += 1;
        } else {
            let reaching = cosines.iter().filter(|c| c.abs() < 1.0).count();
            assert_eq!(
                sols.len(),
                2 * reaching,
                "trial {trial}, q {q:?}: elbow cosines {cosines:?}, solutions {sols:?}"
            );
        }
        if sols.len() < 8 {
            short.push((sols.len(), q, cosines));
        }
    }
    eprintln!(
        "solutions per pose ({n} poses of random configurations, seed 3): {} ({borderline} with an elbow cosine within 1e-9 of ±1)",
        distribution(&counts)
    );
    for (k, q, c) in short.iter().take(6) {
        let w: Vec<String> = q
            .iter()
            .map(|t| format!("{:.3}", common::wrap(*t)))
            .collect();
        let c: Vec<String> = c.iter().map(|t| format!("{t:.3}")).collect();
        eprintln!(
            "  {k} solutions from q [{}]: elbow cosines [{}]",
            w.join(", "),
            c.join(", ")
        );
    }
    let eight = counts.get(&8).copied().unwrap_or(0);
    eprintln!("  8 solutions: {:.1} %", 100.0 * eight as f64 / n as f64);
    assert!(
        eight * 4 >= n * 3,
        "only {eight} of {n} poses have 8 solutions: {}",
        distribution(&counts)
    );
}

/// Damped Newton steps on the tip pose from `q`; the configuration (wrapped)
/// if it reaches `pose` to 1e-12.
fn newton(chain: &Chain, pose: &Isometry3<f64>, mut q: Vec<f64>) -> Option<Vec<f64>> {
    let mut frames = vec![Isometry3::identity(); 7];
    let mut jac = Matrix6xX::zeros(6);
    for _ in 0..200 {
        chain.body_frames(&q, &mut frames);
        let tip = chain.tip_pose(&frames);
        if pose_error(&tip, pose) < 1e-12 {
            return Some(q.iter().map(|&t| common::wrap(t)).collect());
        }
        let dp = pose.translation.vector - tip.translation.vector;
        let dr = (pose.rotation * tip.rotation.inverse()).scaled_axis();
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        chain.tip_jacobian_into(&frames, &mut jac);
        let j: Matrix6<f64> = jac.fixed_columns::<6>(0).into_owned();
        let step = (j.transpose() * j + Matrix6::identity() * 1e-10)
            .lu()
            .solve(&(j.transpose() * e))?;
        let len = step.norm();
        let scale = if len > 0.5 { 0.5 / len } else { 1.0 };
        for (t, s) in q.iter_mut().zip(step.iter()) {
            *t += s * scale;
        }
    }
    None
}

/// Numerical IK from many random starts finds no solution the closed form
/// lacks (and, on most poses, every one it has).
#[test]
fn numerical_ik_finds_no_other_branch() {
    let chain = common::ur10();
    let mut rng = common::rng(5);
    let (mut found_all, mut fewer, poses) = (0, 0, 60);
    for trial in 0..poses {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        let sols = ur10_branches(&chain, &pose);
        fewer += usize::from(sols.len() < 8);
        let mut seen = vec![false; sols.len()];
        for _ in 0..100 {
            let start = chain.random_config(&mut rng);
            let Some(r) = newton(&chain, &pose, start) else {
                continue;
            };
            let i = sols.iter().position(|s| angle_distance(s, &r) < SAME_TOL);
            let Some(i) = i else {
                panic!("trial {trial}, q {q:?}: numerical solution {r:?} not among {sols:?}");
            };
            seen[i] = true;
        }
        found_all += usize::from(seen.iter().all(|&s| s));
    }
    eprintln!(
        "numerical IK (100 starts) found every closed-form solution on {found_all} of {poses} poses ({fewer} with fewer than 8), and no other"
    );
    assert!(found_all * 10 >= poses * 9, "{found_all} of {poses}");
}

#[test]
fn within_limit_turns_stay_within_limits_and_keep_the_pose() {
    let chain = common::ur10();
    let mut rng = common::rng(4);
    for trial in 0..100 {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        for b in ur10_branches(&chain, &pose) {
            let turns = within_limit_turns(&chain, &b);
            let what = format!("trial {trial}, branch {b:?}");
            // No angle of a branch is exactly 0 (or the elbow exactly π)
            // here, so each ±2π joint has two variants and the elbow one.
            assert_eq!(turns.len(), 32, "{what}: {} variants", turns.len());
            for (i, t) in turns.iter().enumerate() {
                assert!(
                    chain.within_limits(t, 0.0),
                    "{what}: variant {t:?} beyond the limits"
                );
                for (x, y) in t.iter().zip(&b) {
                    let k = (x - y) / TAU;
                    assert!(
                        (k - k.round()).abs() < 1e-12,
                        "{what}: variant {t:?} not whole turns"
                    );
                }
                let err = pose_error(&chain.fk(t), &pose);
                assert!(
                    err <= POSE_TOL,
                    "{what}: variant {t:?} is off the pose by {err:e}"
                );
                for o in &turns[..i] {
                    assert!(o != t, "{what}: variant {t:?} twice");
                }
            }
        }
        // The generating configuration (within the limits, not wrapped) is a
        // turn variant of its wrapped self.
        let wrapped: Vec<f64> = q.iter().map(|&t| common::wrap(t)).collect();
        assert!(
            within_limit_turns(&chain, &wrapped)
                .iter()
                .any(|t| t.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-12)),
            "trial {trial}: {q:?} not among the turns of {wrapped:?}"
        );
    }
}

#[test]
fn within_limit_turns_at_the_limits() {
    let chain = common::ur10();
    // 0 is within ±2π as 0, 2π and −2π (the limits exactly); the elbow's ±π
    // holds only 0.
    let turns = within_limit_turns(&chain, &[0.0; 6]);
    assert_eq!(turns.len(), 3usize.pow(5));
    assert!(
        turns
            .iter()
            .all(|t| chain.within_limits(t, 0.0) && t[2] == 0.0)
    );
    // The elbow at π is also −π; a joint given beyond its limits comes back
    // within them; an elbow at 1.5π is −0.5π only.
    let q = [3.0 * PI, 1.0, PI, -1.0, 0.5, -0.5];
    let turns = within_limit_turns(&chain, &q);
    assert_eq!(turns.len(), 2 * 2 * 2 * 2 * 2 * 2);
    for t in &turns {
        assert!(chain.within_limits(t, 0.0), "{t:?}");
        assert!(
            (t[0] - PI).abs() < 1e-12 || (t[0] + PI).abs() < 1e-12,
            "{t:?}"
        );
    }
    assert!(turns.iter().any(|t| t[2] == PI) && turns.iter().any(|t| t[2] == -PI));
    let turns = within_limit_turns(&chain, &[0.5, 0.5, 1.5 * PI, 0.5, 0.5, 0.5]);
    assert_eq!(turns.len(), 32);
    assert!(turns.iter().all(|t| (t[2] + 0.5 * PI).abs() < 1e-12));
    // A pose beyond reach has no solution.
    let far = Isometry3::translation(3.0, 0.0, 0.5);
    assert!(ur10_branches(&chain, &far).is_empty());
    assert!(ur10_branches_screw(&chain, &far).is_empty());
}

/// The zero configuration (`chain.neutral()` on the UR10) is a wrist
/// singularity: θ5 = 0 puts axis 6 parallel to axes 2–4, θ4 and θ6 trade
/// off, and the solver returns one representative (θ6 = 0) per branch.
#[test]
fn the_home_pose_is_a_wrist_singularity() {
    let chain = common::ur10();
    let zero = vec![0.0; 6];
    assert_eq!(chain.neutral(), zero);
    let pose = chain.fk(&zero);
    let sols = ur10_branches(&chain, &pose);
    eprintln!("home pose: {} solutions {sols:?}", sols.len());
    check_solutions(&chain, &pose, &sols, "home pose");
    assert!(
        sols.iter().any(|s| angle_distance(s, &zero) < SAME_TOL),
        "the zero configuration is not among {sols:?}"
    );
}

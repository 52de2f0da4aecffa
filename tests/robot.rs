//! Robot model: forward kinematics against hand-computed poses, the geometric
//! Jacobian against finite differences, loading every bundled URDF, and the
//! errors of bad input.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use edmik::nalgebra::{Isometry3, Matrix3, Matrix4, Matrix6xX, Point3, Vector3};
use edmik::{Chain, Error};
use rand::Rng;

// ---------------------------------------------------------------------------
// Hand-written rotations and transforms (independent of nalgebra's
// axis-angle and Euler constructors, which the code under test uses).

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn rot_of(iso: &Isometry3<f64>) -> Matrix3<f64> {
    *iso.rotation.to_rotation_matrix().matrix()
}

fn assert_pose(
    what: &str,
    got: &Isometry3<f64>,
    pos: &Vector3<f64>,
    rot: Option<&Matrix3<f64>>,
    tol: f64,
) {
    let dp = (got.translation.vector - pos).norm();
    assert!(
        dp < tol,
        "{what}: position {:?}, expected {:?} (|Δ| = {dp:e})",
        got.translation.vector,
        pos
    );
    if let Some(r) = rot {
        let dr = (rot_of(got) - r).norm();
        assert!(
            dr < tol,
            "{what}: rotation\n{}\nexpected\n{r}\n(|Δ| = {dr:e})",
            rot_of(got)
        );
    }
}

// ---------------------------------------------------------------------------
// 1. Forward kinematics against closed forms

#[test]
fn planar3_fk_closed_form() {
    let chain = Chain::planar(3);
    let configs: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [FRAC_PI_2, 0.0, 0.0],
        [FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2],
        [0.3, -1.1, 2.5],
        [PI, PI, -0.7],
    ];
    for q in configs {
        let (a1, a2, a3) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
        let x = a1.cos() + a2.cos() + a3.cos();
        let y = a1.sin() + a2.sin() + a3.sin();
        assert_pose(
            &format!("planar-3 at {q:?}"),
            &chain.fk(&q),
            &Vector3::new(x, y, 0.0),
            Some(&rz(a3)),
            1e-12,
        );
    }
    // A few exact values, written out.
    let tip = chain.fk(&[FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2]);
    assert!((tip.translation.vector - Vector3::new(1.0, 2.0, 0.0)).norm() < 1e-12);
    let tip = chain.fk(&[PI, 0.0, 0.0]);
    assert!((tip.translation.vector - Vector3::new(-3.0, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn spherical2_fk_closed_form() {
    let chain = Chain::spherical(2);
    assert_eq!(chain.dof(), 4);
    // Direction of a unit link after Rz(α)·Ry(β): (sinβ cosα, sinβ sinα, cosβ).
    let configs: [[f64; 4]; 5] = [
        [0.0, 0.0, 0.0, 0.0],
        [0.0, FRAC_PI_2, 0.0, 0.0],
        [FRAC_PI_2, FRAC_PI_2, 0.0, -FRAC_PI_2],
        [0.4, -0.9, 1.7, 0.6],
        [-2.0, 2.5, -0.3, -1.2],
    ];
    for q in configs {
        let r1 = rz(q[0]) * ry(q[1]);
        let r2 = r1 * rz(q[2]) * ry(q[3]);
        let ez = Vector3::z();
        let p = r1 * ez + r2 * ez;
        assert_pose(
            &format!("spherical-2 at {q:?}"),
            &chain.fk(&q),
            &p,
            Some(&r2),
            1e-12,
        );
    }
    // Bent at the first joint by π/2, second link bent back by −π/2 about
    // the same axis: the tip is at (1, 0, 1).
    let tip = chain.fk(&[0.0, FRAC_PI_2, 0.0, -FRAC_PI_2]);
    assert!((tip.translation.vector - Vector3::new(1.0, 0.0, 1.0)).norm() < 1e-12);
}

/// The UR10's published (standard) DH model: A_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α).
fn ur10_dh(q: &[f64]) -> Matrix4<f64> {
    let d = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922];
    let a = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let mut t = Matrix4::identity();
    for i in 0..6 {
        let (st, ct) = q[i].sin_cos();
        let (sa, ca) = alpha[i].sin_cos();
        #[rustfmt::skip]
        let ai = Matrix4::new(
            ct, -st * ca,  st * sa, a[i] * ct,
            st,  ct * ca, -ct * sa, a[i] * st,
            0.0,      sa,       ca,      d[i],
            0.0,     0.0,      0.0,       1.0,
        );
        t *= ai;
    }
    t
}

/// The DH base frame is the URDF's `base` link, which `ur_description` puts
/// at `base_link` turned by π about z (its `base_link-base_fixed_joint`), and
/// the DH flange frame is its `tool0`; `ee_link` is `tool0` turned by
/// Rx(π/2)·Rz(π/2) (both hang off `wrist_3_link`: tool0 at Rx(−π/2), ee_link
/// at Rz(π/2)), which puts ee_link's x axis along the flange normal.
fn ur10_expected(q: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
    let t = ur10_dh(q);
    let r_dh: Matrix3<f64> = t.fixed_view::<3, 3>(0, 0).into();
    let p_dh: Vector3<f64> = t.fixed_view::<3, 1>(0, 3).into();
    let base = rz(PI);
    (base * p_dh, base * r_dh * rx(FRAC_PI_2) * rz(FRAC_PI_2))
}

#[test]
fn ur10_fk_against_dh() {
    let chain = common::ur10();
    assert_eq!(chain.dof(), 6);
    // At zero, by hand: x = −(a2 + a3), y = d4 + d6, z = d1 − d5 in base_link.
    let zero = [0.0; 6];
    let by_hand = Vector3::new(0.612 + 0.5723, 0.163941 + 0.0922, 0.1273 - 0.1157);
    // ur_description rounds π/2 to 1.57079632679 (error 5e-12 rad), the
    // project's copy does not: 1e-9 m is ample for either.
    assert_pose(
        "UR10 at zero (by hand)",
        &chain.fk(&zero),
        &by_hand,
        None,
        1e-9,
    );
    // ee_link at zero, by hand: x along the flange normal = world +y, y = world
    // +x, z = world −z.
    #[rustfmt::skip]
    let r_zero = Matrix3::new(
        0.0, 1.0,  0.0,
        1.0, 0.0,  0.0,
        0.0, 0.0, -1.0,
    );
    assert_pose(
        "UR10 at zero (by hand)",
        &chain.fk(&zero),
        &by_hand,
        Some(&r_zero),
        1e-9,
    );
    let configs: [[f64; 6]; 4] = [
        zero,
        [0.3, -1.2, 1.9, -0.4, 1.1, 2.2],
        [-2.5, 0.7, -2.8, 1.6, -0.9, -3.0],
        [FRAC_PI_2, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0],
    ];
    for q in configs {
        let (p, r) = ur10_expected(&q);
        assert_pose(&format!("UR10 at {q:?}"), &chain.fk(&q), &p, Some(&r), 1e-9);
    }
    // The DH flange normal (z of the DH tool frame) is ee_link's x axis.
    let q = configs[1];
    let t = ur10_dh(&q);
    let normal = rz(PI) * Vector3::new(t[(0, 2)], t[(1, 2)], t[(2, 2)]);
    let ee_x = chain.fk(&q).rotation * Vector3::x();
    assert!((normal - ee_x).norm() < 1e-9, "{normal:?} vs {ee_x:?}");
    // Upright ("candle") pose, by hand: shoulder lift −π/2 and wrist 1 −π/2
    // stand the upper arm, forearm and wrist-2 offset d5 on end along +z; the
    // offsets d4 and d6 lie along +y.
    let q = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0];
    let p = chain.fk(&q).translation.vector;
    let expected = Vector3::new(0.0, 0.163941 + 0.0922, 0.1273 + 0.612 + 0.5723 + 0.1157);
    assert!(
        (p - expected).norm() < 1e-9,
        "upright UR10 tip {p:?}, expected {expected:?}"
    );
}

// ---------------------------------------------------------------------------
// 1b. Geometric Jacobian against finite differences of FK

fn chains_for_jacobian() -> Vec<Chain> {
    vec![
        Chain::planar(5),
        Chain::spherical(3),
        common::ur10(),
        common::panda(),
        common::iiwa14(),
    ]
}

/// Rotation vector (world frame) of the small rotation `a · bᵀ`, from its
/// skew part (sin θ ≈ θ to 1e-13 relative for the steps used here; the
/// arccos of the trace would lose half the digits).
fn rotvec(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Vector3<f64> {
    let r = a * b.transpose();
    0.5 * Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}

#[test]
fn jacobian_matches_finite_differences() {
    jacobian_matches_finite_differences_on(chains_for_jacobian());
}

#[test]
#[ignore = "needs ../shared"]
fn jacobian_matches_finite_differences_on_the_jaco2() {
    // Continuous joints, limits that exclude 0.
    jacobian_matches_finite_differences_on(vec![common::shared_arm(
        "kinova_jaco2.urdf",
        "base",
        "j2s6s200_end_effector",
    )]);
}

fn jacobian_matches_finite_differences_on(chains: Vec<Chain>) {
    let mut rng = common::rng(11);
    let h = 1e-6;
    for chain in chains {
        let n = chain.dof();
        let mut frames = vec![Isometry3::identity(); n + 1];
        let mut jac = Matrix6xX::zeros(n);
        for _ in 0..5 {
            let q = chain.random_config(&mut rng);
            chain.body_frames(&q, &mut frames);
            // Tip.
            chain.tip_jacobian_into(&frames, &mut jac);
            for j in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[j] += h;
                qm[j] -= h;
                let (tp, tm) = (chain.fk(&qp), chain.fk(&qm));
                let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let w = rotvec(&rot_of(&tp), &rot_of(&tm)) / (2.0 * h);
                let col = jac.column(j);
                let dv = (col.fixed_rows::<3>(0) - v).norm();
                let dw = (col.fixed_rows::<3>(3) - w).norm();
                assert!(
                    dv < 1e-6 * (1.0 + v.norm()) && dw < 1e-6,
                    "{}: tip Jacobian column {j} at {q:?}: linear {} vs fd {v}, angular {} vs fd {w}",
                    chain.name,
                    col.fixed_rows::<3>(0).transpose(),
                    col.fixed_rows::<3>(3).transpose()
                );
            }
            // A point fixed to a middle body: columns past the body are zero.
            let body = 1 + rng.random_range(0..n);
            let local = Point3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            );
            let point = frames[body] * local;
            chain.jacobian_into(&frames, body, &point, &mut jac);
            let mut fr = frames.clone();
            for j in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[j] += h;
                qm[j] -= h;
                chain.body_frames(&qp, &mut fr);
                let (pp, rp) = (fr[body] * local, rot_of(&fr[body]));
                chain.body_frames(&qm, &mut fr);
                let (pm, rm) = (fr[body] * local, rot_of(&fr[body]));
                let v = (pp - pm) / (2.0 * h);
                let w = rotvec(&rp, &rm) / (2.0 * h);
                let col = jac.column(j);
                let dv = (col.fixed_rows::<3>(0) - v).norm();
                let dw = (col.fixed_rows::<3>(3) - w).norm();
                assert!(
                    dv < 1e-6 * (1.0 + v.norm()) && dw < 1e-6,
                    "{}: Jacobian of a point on body {body}, column {j}: linear {} vs fd {v}, angular {} vs fd {w}",
                    chain.name,
                    col.fixed_rows::<3>(0).transpose(),
                    col.fixed_rows::<3>(3).transpose()
                );
                if j >= body {
                    assert_eq!(
                        col.norm(),
                        0.0,
                        "{}: column {j} past body {body}",
                        chain.name
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// 7. Loading every bundled URDF, and clear errors

/// The table of `../shared/robots/SOURCES.md`: file, base, tip, DOF, and
/// the limits it lists (`None` = continuous), rounded as printed there.
type Row = (
    &'static str,
    &'static str,
    &'static str,
    usize,
    Vec<Option<(f64, f64)>>,
);

fn sym(w: f64) -> Option<(f64, f64)> {
    Some((-w, w))
}

/// The Panda's joint limits, as Franka publishes them.
fn panda_limits() -> Vec<Option<(f64, f64)>> {
    vec![
        sym(2.8973),
        sym(1.7628),
        sym(2.8973),
        Some((-3.0718, -0.0698)),
        sym(2.8973),
        Some((-0.0175, 3.7525)),
        sym(2.8973),
    ]
}

// The values are copied as SOURCES.md prints them (rounded), some of which
// clippy takes for π/3, π/4, π/6.
#[allow(clippy::approx_constant)]
fn sources_table() -> Vec<Row> {
    let tau = 2.0 * PI;
    let ur = vec![sym(tau), sym(tau), sym(PI), sym(tau), sym(tau), sym(tau)];
    let panda = panda_limits();
    let kr16 = vec![
        sym(3.2289),
        Some((-2.7053, 0.6109)),
        Some((-2.2689, 2.6878)),
        sym(6.1087),
        sym(2.2689),
        sym(6.1087),
    ];
    vec![
        ("ur10.urdf", "world", "ee_link", 6, ur.clone()),
        (
            "ur10_joint_limited.urdf",
            "world",
            "ee_link",
            6,
            vec![sym(PI); 6],
        ),
        ("ur5.urdf", "world", "ee_link", 6, ur.clone()),
        ("ur3.urdf", "world", "ee_link", 6, ur),
        ("panda.urdf", "panda_link0", "panda_link8", 7, panda.clone()),
        ("panda.urdf", "panda_link0", "panda_hand", 7, panda.clone()),
        (
            "panda_collision.urdf",
            "panda_link0",
            "panda_link8",
            7,
            panda,
        ),
        (
            "iiwa14.urdf",
            "base_link",
            "tool0",
            7,
            vec![
                sym(2.9668),
                sym(2.0942),
                sym(2.9668),
                sym(2.0942),
                sym(2.9668),
                sym(2.0942),
                sym(3.0541),
            ],
        ),
        (
            "iiwa7.urdf",
            "lbr_iiwa_link_0",
            "lbr_iiwa_link_7",
            7,
            vec![
                sym(2.9671),
                sym(2.0944),
                sym(2.9671),
                sym(2.0944),
                sym(2.9671),
                sym(2.0944),
                sym(3.0543),
            ],
        ),
        (
            "kinova_jaco2.urdf",
            "base",
            "j2s6s200_end_effector",
            6,
            vec![
                None,
                Some((0.8203, 5.4629)),
                Some((0.3316, 5.9516)),
                None,
                Some((0.5236, 5.7596)),
                None,
            ],
        ),
        (
            "abb_irb140.urdf",
            "base_link",
            "tool0",
            6,
            vec![
                sym(PI),
                Some((-1.7453, 1.9199)),
                Some((-1.0472, 1.1345)),
                sym(3.49),
                sym(2.0944),
                sym(6.9813),
            ],
        ),
        ("kuka_kr16_2.urdf", "base_link", "tool0", 6, kr16.clone()),
        ("kuka_kr120r2500pro.urdf", "base_link", "tool0", 6, kr16),
        (
            "kuka_kr210l150.urdf",
            "base_link",
            "tool0",
            6,
            vec![
                sym(3.2289),
                Some((-0.7854, 1.4835)),
                Some((-3.6652, 1.1345)),
                sym(6.1087),
                sym(2.1817),
                sym(6.1087),
            ],
        ),
        (
            "puma560.urdf",
            "link1",
            "link7",
            6,
            vec![
                sym(PI),
                sym(FRAC_PI_2),
                sym(FRAC_PI_2),
                sym(FRAC_PI_2),
                sym(FRAC_PI_2),
                sym(FRAC_PI_2),
            ],
        ),
    ]
}

#[test]
#[ignore = "needs ../shared"]
fn every_shared_urdf_loads_as_its_table_says() {
    check_table(&common::shared_robots(), sources_table(), "SOURCES.md");
}

/// The project's robots (`scenes/robots/`) with the limits their headers
/// give (the iiwa 14's in degrees).
fn project_table() -> Vec<Row> {
    let tau = 2.0 * PI;
    let panda = panda_limits();
    let iiwa = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0f64];
    vec![
        (
            "ur10.urdf",
            "world",
            "ee_link",
            6,
            vec![sym(tau), sym(tau), sym(PI), sym(tau), sym(tau), sym(tau)],
        ),
        (
            "ur10.urdf",
            "world",
            "tool0",
            6,
            vec![sym(tau), sym(tau), sym(PI), sym(tau), sym(tau), sym(tau)],
        ),
        ("panda.urdf", "panda_link0", "panda_link8", 7, panda),
        (
            "iiwa14.urdf",
            "base_link",
            "tool0",
            7,
            iiwa.iter().map(|d| sym(d.to_radians())).collect(),
        ),
    ]
}

#[test]
fn every_project_urdf_loads_as_its_header_says() {
    check_table(&common::robots(), project_table(), "the header");
}

/// Every URDF in `dir` is in `table`, and loads as the table says.
fn check_table(dir: &std::path::Path, table: Vec<Row>, source: &str) {
    // Every URDF in the folder is in the table (a new file needs a row).
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".urdf"))
        .collect();
    files.sort();
    for f in &files {
        assert!(
            table.iter().any(|r| r.0 == f),
            "{f} is not in the table of this test ({source})"
        );
    }
    for (file, base, tip, dof, limits) in table {
        let path = dir.join(file);
        let chain = Chain::from_urdf_file(&path, base, tip)
            .unwrap_or_else(|e| panic!("{file} {base}→{tip}: {e}"));
        assert_eq!(
            chain.dof(),
            dof,
            "{file}: joints {:?}",
            chain.joints.iter().map(|j| &j.name).collect::<Vec<_>>()
        );
        assert_eq!(chain.base_link, base);
        assert_eq!(chain.tip_link, tip);
        assert_eq!(chain.links.first().map(|l| l.name.as_str()), Some(base));
        assert_eq!(
            chain.links.last().map(|l| l.name.as_str()),
            Some(tip),
            "{file}"
        );
        for (j, (joint, want)) in chain.joints.iter().zip(&limits).enumerate() {
            assert!(
                (joint.axis.norm() - 1.0).abs() < 1e-12,
                "{file}: joint {j} axis"
            );
            match (joint.limits, want) {
                (None, None) => {}
                (Some(l), Some((lo, hi))) => assert!(
                    (l.lower - lo).abs() < 1e-4 && (l.upper - hi).abs() < 1e-4,
                    "{file}: joint {j} `{}` limits [{}, {}], {source} says [{lo}, {hi}]",
                    joint.name,
                    l.lower,
                    l.upper
                ),
                (got, want) => panic!(
                    "{file}: joint {j} `{}` limits {got:?}, {source} says {want:?}",
                    joint.name
                ),
            }
        }
        // FK is finite and the tip is within the chain's stated reach.
        let mut rng = common::rng(3);
        for _ in 0..10 {
            let q = chain.random_config(&mut rng);
            let tip = chain.fk(&q);
            assert!(tip.translation.vector.iter().all(|v| v.is_finite()));
            let d = (tip.translation.vector - chain.shoulder().coords).norm();
            assert!(
                d <= chain.reach() + 1e-9,
                "{file}: tip {d} m from the shoulder, reach {}",
                chain.reach()
            );
        }
    }
}

#[test]
#[ignore = "needs ../shared"]
fn panda_flange_and_hand_differ_by_the_hand_joint() {
    // panda_hand hangs off panda_link8 by a fixed joint (rpy 0 0 −π/4 in the
    // franka_description): same position, turned about z by −π/4. (The
    // project's Panda has no hand.)
    let f = common::shared_robots().join("panda.urdf");
    let flange = Chain::from_urdf_file(&f, "panda_link0", "panda_link8").unwrap();
    let hand = Chain::from_urdf_file(&f, "panda_link0", "panda_hand").unwrap();
    let q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, -0.6];
    let (a, b) = (flange.fk(&q), hand.fk(&q));
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    let rel = a.rotation.inverse() * b.rotation;
    let expected = edmik::nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -PI / 4.0);
    assert!(
        rel.angle_to(&expected) < 1e-9,
        "link8 → hand rotation {rel:?}"
    );
}

fn panda_path() -> std::path::PathBuf {
    common::robots().join("panda.urdf")
}

#[test]
fn missing_link_is_named() {
    let f = panda_path();
    for (base, tip) in [("panda_link0", "no_such_link"), ("nowhere", "panda_link8")] {
        let err = Chain::from_urdf_file(&f, base, tip).unwrap_err();
        let missing = if base == "nowhere" { base } else { tip };
        match &err {
            Error::MissingLink {
                link,
                path,
                available,
            } => {
                assert_eq!(link, missing);
                assert!(path.ends_with("panda.urdf"), "{path}");
                assert!(available.contains("panda_link3"), "{available}");
            }
            other => panic!("expected MissingLink, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(msg.contains(missing) && msg.contains("panda.urdf"), "{msg}");
    }
}

#[test]
fn tip_not_below_base_is_an_error() {
    // Reversed on the Panda, and two branches of the UR10 (`base` hangs off
    // `base_link`, `tool0` off `wrist_3_link`).
    let ur10 = common::robots().join("ur10.urdf");
    for (f, base, tip) in [
        (panda_path(), "panda_link8", "panda_link0"),
        (ur10.clone(), "base", "tool0"),
        (ur10, "tool0", "base"),
    ] {
        let err = Chain::from_urdf_file(&f, base, tip).unwrap_err();
        assert!(
            matches!(&err, Error::NotBelow { base: b, tip: t, .. } if b == base && t == tip),
            "{err:?}"
        );
        let msg = err.to_string();
        assert!(msg.contains(base) && msg.contains(tip), "{msg}");
    }
}

#[test]
#[ignore = "needs ../shared"]
fn prismatic_joint_on_the_chain_is_named() {
    // The makers' Panda, with its fingers (the project's has none; a
    // prismatic joint in a file of the test's own is checked below, in
    // `errors_from_text_name_the_item`).
    let f = common::shared_robots().join("panda.urdf");
    let err = Chain::from_urdf_file(&f, "panda_link0", "panda_leftfinger").unwrap_err();
    match &err {
        Error::UnsupportedJoint { joint, kind, .. } => {
            assert_eq!(joint, "panda_finger_joint1");
            assert_eq!(kind, "prismatic");
        }
        other => panic!("expected UnsupportedJoint, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("panda_finger_joint1") && msg.contains("prismatic"),
        "{msg}"
    );
}

const TINY: &str = r#"<?xml version="1.0"?>
<robot name="tiny">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="rev" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="b"/><child link="c"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"#;

#[test]
fn errors_from_text_name_the_item() {
    // A small URDF in the test.
    let ok = Chain::from_urdf_text(TINY, "a", "b", "<string>").unwrap();
    assert_eq!(ok.dof(), 1);
    assert!((ok.fk(&[0.5]).translation.vector - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
    let err = Chain::from_urdf_text(TINY, "a", "c", "<string>").unwrap_err();
    assert!(
        matches!(&err, Error::UnsupportedJoint { joint, .. } if joint == "slide"),
        "{err:?}"
    );
    let err = Chain::from_urdf_text(TINY, "a", "d", "tiny.urdf").unwrap_err();
    assert!(
        matches!(&err, Error::MissingLink { link, .. } if link == "d"),
        "{err:?}"
    );
    assert!(err.to_string().contains("tiny.urdf"), "{err}");
    let err = Chain::from_urdf_text(TINY, "b", "a", "<string>").unwrap_err();
    assert!(matches!(err, Error::NotBelow { .. }), "{err:?}");
    // A chain of fixed joints only has no revolute joint.
    let fixed = TINY.replace("type=\"revolute\"", "type=\"fixed\"");
    assert!(Chain::from_urdf_text(&fixed, "a", "b", "<string>").is_err());
}

#[test]
fn malformed_xml_names_the_file() {
    let dir = common::scratch("core-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken_robot.urdf");
    std::fs::write(&path, "<robot name=\"x\"><link name=\"a\"></robot").unwrap();
    let err = Chain::from_urdf_file(&path, "a", "b").unwrap_err();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(matches!(err, Error::Urdf { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("broken_robot.urdf"), "{msg}");
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let path = common::scratch("no-file").join("edmik-no-such-dir/no_such_robot.urdf");
    let err = Chain::from_urdf_file(&path, "a", "b").unwrap_err();
    assert!(matches!(err, Error::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("no_such_robot.urdf"), "{err}");
}

#[test]
fn builtin_names() {
    assert_eq!(Chain::builtin_by_name("planar-7").unwrap().dof(), 7);
    assert_eq!(Chain::builtin_by_name("spherical-4").unwrap().dof(), 8);
    for bad in ["planar-1", "planar-x", "cylindrical-3", "spherical-"] {
        assert!(Chain::builtin_by_name(bad).is_err(), "{bad}");
    }
}

/// World point of joint `j`'s origin and its unit axis at `q`.
fn axis_at(chain: &Chain, q: &[f64], j: usize) -> (Point3<f64>, Vector3<f64>) {
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    chain.body_frames(q, &mut frames);
    chain.joint_axis(&frames, j)
}

fn wrapped(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn a_flip_mirrors_one_axis_and_keeps_the_tip() {
    // The UR10's elbow (parallel neighbour axes) and the spherical chain's
    // joints (neighbour axes meeting in one point), the planar chain's.
    let ur10 = common::ur10();
    let mut rng = common::rng(31);
    for chain in [ur10, Chain::planar(5), Chain::spherical(3)] {
        let n = chain.dof();
        let mut frames = vec![Isometry3::identity(); n + 1];
        assert!(!chain.flippable().is_empty(), "{}", chain.name);
        for _ in 0..200 {
            let q0 = chain.random_config(&mut rng);
            for &j in &chain.flippable() {
                let mut q = q0.clone();
                assert!(
                    chain.flip(&mut q, j, &mut frames),
                    "{} joint {j}",
                    chain.name
                );
                let (a, b) = (chain.fk(&q0), chain.fk(&q));
                assert!((a.translation.vector - b.translation.vector).norm() < 1e-9);
                assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
                // Axis j is the mirror image of its old place in the plane
                // through axes j − 1 and j + 1, every other axis stays.
                let (p, u) = axis_at(&chain, &q0, j - 1);
                let (r, w) = axis_at(&chain, &q0, j + 1);
                let across = u.cross(&w);
                let normal = if across.norm() > 1e-6 {
                    across.normalize()
                } else {
                    u.cross(&(r - p)).normalize()
                };
                assert!(
                    normal.dot(&(r - p)).abs() < 1e-9,
                    "the neighbours are coplanar"
                );
                let (old, v) = axis_at(&chain, &q0, j);
                let mirror = old - normal * (2.0 * normal.dot(&(old - p)));
                let (new, v2) = axis_at(&chain, &q, j);
                let line_gap = (new - mirror).cross(&v2).norm();
                assert!(
                    line_gap < 1e-9,
                    "{} joint {j}: axis off its mirror",
                    chain.name
                );
                let v_mirror = v - normal * (2.0 * normal.dot(&v));
                assert!(v2.cross(&v_mirror).norm() < 1e-9);
                for k in (0..n).filter(|&k| k != j) {
                    let (x, y) = (axis_at(&chain, &q0, k), axis_at(&chain, &q, k));
                    assert!((x.0 - y.0).norm() < 1e-9 && (x.1 - y.1).norm() < 1e-9);
                }
                // Flipped twice: the same arm again.
                assert!(chain.flip(&mut q, j, &mut frames));
                for (x, y) in q.iter().zip(&q0) {
                    assert!(wrapped(x - y).abs() < 1e-9, "{q:?} against {q0:?}");
                }
            }
        }
    }
}

#[test]
fn an_exact_flip_moves_only_the_two_bodies_after_its_first_two_joints() {
    // Flipping joint j turns joints j − 1, j and j + 1 and leaves every body
    // but j and j + 1 where it was: the solver skips flips that move neither
    // body of an answer's colliding pair.
    let mut rng = common::rng(37);
    for chain in [
        common::ur10(),
        common::panda(),
        Chain::planar(5),
        Chain::spherical(3),
    ] {
        let n = chain.dof();
        let (mut before, mut after) = (
            vec![Isometry3::identity(); n + 1],
            vec![Isometry3::identity(); n + 1],
        );
        let mut scratch = before.clone();
        for _ in 0..200 {
            let q0 = chain.random_config(&mut rng);
            chain.body_frames(&q0, &mut before);
            for &j in &chain.flippable() {
                let mut q = q0.clone();
                assert!(
                    chain.flip(&mut q, j, &mut scratch),
                    "{} joint {j}",
                    chain.name
                );
                chain.body_frames(&q, &mut after);
                for b in (0..=n).filter(|&b| b != j && b != j + 1) {
                    let (x, y) = (&before[b], &after[b]);
                    let moved = (x.translation.vector - y.translation.vector).norm();
                    let turned = x.rotation.angle_to(&y.rotation);
                    assert!(
                        moved < 1e-9 && turned < 1e-9,
                        "{} joint {j}: body {b} moved {moved:.1e} m, {turned:.1e} rad",
                        chain.name
                    );
                }
                // And the two bodies do move.
                let moved = (before[j + 1].translation.vector - after[j + 1].translation.vector)
                    .norm()
                    + before[j + 1].rotation.angle_to(&after[j + 1].rotation);
                assert!(moved > 1e-6, "{} joint {j}", chain.name);
            }
        }
    }
}

#[test]
fn the_ur10_elbow_flip_negates_the_elbow_angle() {
    // With its arm straight at zero, the UR's elbow flip is the closed form
    // θ3 → −θ3, and the shoulder lift θ2 turns (by twice the angle between
    // the upper arm and the line from shoulder to wrist).
    let chain = common::ur10();
    assert_eq!(chain.flippable(), vec![2]);
    let mut frames = vec![Isometry3::identity(); 7];
    let mut rng = common::rng(32);
    for _ in 0..100 {
        let q0 = chain.random_config(&mut rng);
        let mut q = q0.clone();
        assert!(chain.flip(&mut q, 2, &mut frames));
        assert!(wrapped(q[2] + q0[2]).abs() < 1e-9, "{q:?} from {q0:?}");
        assert!(wrapped(q[1] - q0[1]).abs() > 1e-9, "{q:?} from {q0:?}");
        assert!(chain.within_limits(&q, 0.0));
    }
}

#[test]
fn a_flip_turns_angles_into_the_limits_where_a_whole_turn_can() {
    // The UR10 with ±π ranges (as in ur_description's joint-limited UR10):
    // an angle the flip pushes past π comes back a whole turn lower; only
    // where no whole turn fits does it stay outside.
    let mut chain = common::ur10();
    chain.set_symmetric_limits(&[PI; 6]);
    assert!(chain.joints.iter().all(|j| j.limits
        == Some(edmik::Limits {
            lower: -PI,
            upper: PI
        })));
    let mut frames = vec![Isometry3::identity(); 7];
    let mut rng = common::rng(33);
    let (mut turned, mut outside) = (0, 0);
    for _ in 0..500 {
        let q0 = chain.random_config(&mut rng);
        let mut q = q0.clone();
        assert!(chain.flip(&mut q, 2, &mut frames));
        for ((t, t0), joint) in q.iter().zip(&q0).zip(&chain.joints) {
            let Some(l) = joint.limits else { continue };
            let fits = |x: f64| l.contains(x, 0.0);
            // Where the nearest angle to the old one lies outside, the flip
            // must have turned it.
            if !fits(t0 + wrapped(t - t0)) && fits(*t) {
                turned += 1;
            }
            if !fits(*t) {
                outside += 1;
                assert!(!fits(t + 2.0 * PI) && !fits(t - 2.0 * PI), "{t} in {l:?}");
            }
        }
    }
    assert!(turned > 0, "no flipped angle needed a whole turn");
    eprintln!("flipped angles turned back into the ±π limits: {turned}, outside: {outside}");
}

#[test]
fn flippable_joints_of_the_project_arms() {
    assert_eq!(Chain::planar(5).flippable(), vec![1, 2, 3]);
    assert_eq!(Chain::planar(2).flippable(), Vec::<usize>::new());
    // The UR10's elbow (parallel neighbours); the iiwa's shoulder and elbow
    // axes miss each other by 0.44 mm (the project's copy keeps its makers'
    // offsets), so only its wrist flips exactly; the Panda's shoulder axes
    // meet, its elbow is offset.
    assert_eq!(common::ur10().flippable(), vec![2]);
    assert_eq!(common::iiwa14().flippable(), vec![5]);
    assert_eq!(common::panda().flippable(), vec![1]);
    // Within 1 % of the reach the iiwa's shoulder and elbow flip too; the
    // others' offset joints stay out.
    assert_eq!(common::iiwa14().flippable_within(0.01), vec![1, 3, 5]);
    assert_eq!(common::ur10().flippable_within(0.01), vec![2]);
    assert_eq!(common::panda().flippable_within(0.01), vec![1]);
}

#[test]
#[ignore = "needs ../shared"]
fn flippable_joints_of_the_makers_arms() {
    // Spherical wrists flip their fifth joint; the iiwa's shoulder and elbow
    // axes miss each other by 0.44 mm in its makers' file, so only its wrist
    // flips exactly; the Panda's shoulder axes meet, its elbow is offset.
    for (file, base, tip, flips) in [
        ("puma560.urdf", "link1", "link7", vec![4]),
        ("kuka_kr16_2.urdf", "base_link", "tool0", vec![4]),
        ("kuka_kr210l150.urdf", "base_link", "tool0", vec![4]),
        (
            "kinova_jaco2.urdf",
            "base",
            "j2s6s200_end_effector",
            vec![4],
        ),
        ("ur5.urdf", "world", "ee_link", vec![2]),
        ("iiwa14.urdf", "base_link", "tool0", vec![5]),
        ("panda.urdf", "panda_link0", "panda_link8", vec![1]),
    ] {
        let chain = common::shared_arm(file, base, tip);
        assert_eq!(chain.flippable(), flips, "{file}");
    }
}

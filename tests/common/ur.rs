//! An independent closed-form inverse kinematics of the project's UR10
//! ([`super::ur10`]: `world` → `ee_link`), for tests that count the arm's IK
//! branches.
//!
//! Nothing here is taken from the library's solver; the geometry is read off
//! the chain itself (its joint axes at the zero configuration and its tip
//! pose, through `Chain::body_frames`, i.e. the joints' `origin` and `axis`
//! and `chain.tip`), checked to have the UR structure (axis 1 across axes
//! 2–4 and meeting axis 2, axes 2–4 parallel in the same sense, axes 4–5 and
//! 5–6 meeting at right angles, the tip on axis 6), and every answer is
//! checked by the chain's own forward kinematics.
//!
//! Two derivations:
//!
//! - [`ur10_branches`]: the standard UR analytic solution (Hawkins, "Analytic
//!   inverse kinematics for the Universal Robots UR-5/UR-10 arms", 2013) in
//!   the UR's Denavit–Hartenberg model, with d1, a2, a3, d4, d5, d6 and the
//!   fixed frames world → DH base and DH frame 6 → `ee_link` derived from the
//!   chain ([`ur10_dh`]).
//! - [`ur10_branches_screw`]: the same decomposition written with the chain's
//!   own zero-configuration screw axes (product of exponentials), with no DH
//!   frames at all; the tests compare the two.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use edmik::Chain;
use edmik::nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use super::wrap;

/// How closely a returned solution reproduces the pose (metres, radians).
pub const POSE_TOL: f64 = 1e-9;

/// Solutions closer than this (largest wrapped angle difference, radians)
/// are one solution.
pub const SAME_TOL: f64 = 1e-6;

/// How closely the chain must have the UR structure (metres, or cosines).
const STRUCTURE_TOL: f64 = 1e-9;

/// Slack on a cosine before `acos` is refused (candidates near a boundary are
/// clamped, then judged by forward kinematics).
const ACOS_SLACK: f64 = 1e-9;

/// How close to ±1 a cosine has to be for the boundary angle to be tried as
/// well (see [`acos_checked`]).
const SNAP: f64 = 1e-12;

/// The larger of the translation error (m) and the rotation angle (rad)
/// between two poses. The angle is taken as `2 atan2(|v|, |w|)` of the
/// relative quaternion, which keeps its precision near 0 (`2 acos |w|`
/// resolves nothing below ~3e-8).
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    let dt = (a.translation.vector - b.translation.vector).norm();
    let d = a.rotation.inverse() * b.rotation;
    let dr = 2.0 * d.imag().norm().atan2(d.scalar().abs());
    dt.max(dr)
}

/// The largest difference between two configurations, each angle difference
/// wrapped into (−π, π].
pub fn angle_distance(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| wrap(x - y).abs())
        .fold(0.0, f64::max)
}

/// The chain at its zero configuration: what both derivations start from.
struct Zero {
    /// Unit axis of each joint, world frame.
    w: [Vector3<f64>; 6],
    /// A point on each joint axis (the joint origin), world frame.
    p: [Point3<f64>; 6],
    /// The tip pose, `chain.fk(&[0.0; 6])`.
    home: Isometry3<f64>,
    /// Where axes 5 and 6 meet (the wrist centre).
    wrist: Point3<f64>,
    /// Where axes 1 and 2 meet.
    shoulder: Point3<f64>,
    /// Where axes 4 and 5 meet.
    elbow_wrist: Point3<f64>,
}

/// The points of lines `(p, u)` and `(q, v)` (unit directions) closest to
/// each other; `None` for parallel lines.
fn closest(
    p: Point3<f64>,
    u: Vector3<f64>,
    q: Point3<f64>,
    v: Vector3<f64>,
) -> Option<(Point3<f64>, Point3<f64>)> {
    let r = p - q;
    let (b, d, e) = (u.dot(&v), u.dot(&r), v.dot(&r));
    let den = 1.0 - b * b;
    if den < 1e-12 {
        return None;
    }
    let s = (b * e - d) / den;
    let t = e + s * b;
    Some((p + u * s, q + v * t))
}

/// Where two axes of the chain meet, or a panic naming them.
fn meet(z: &([Vector3<f64>; 6], [Point3<f64>; 6]), i: usize, j: usize) -> Point3<f64> {
    let (w, p) = z;
    let (a, b) = closest(p[i], w[i], p[j], w[j])
        .unwrap_or_else(|| panic!("not a UR chain: axes {} and {} are parallel", i + 1, j + 1));
    assert!(
        (a - b).norm() < STRUCTURE_TOL,
        "not a UR chain: axes {} and {} miss each other by {:e} m",
        i + 1,
        j + 1,
        (a - b).norm()
    );
    Point3::from((a.coords + b.coords) * 0.5)
}

fn zero(chain: &Chain) -> Zero {
    assert_eq!(chain.dof(), 6, "a UR arm has 6 joints");
    let mut frames = vec![Isometry3::identity(); 7];
    chain.body_frames(&[0.0; 6], &mut frames);
    let mut w = [Vector3::zeros(); 6];
    let mut p = [Point3::origin(); 6];
    for j in 0..6 {
        (p[j], w[j]) = chain.joint_axis(&frames, j);
        w[j].normalize_mut();
    }
    let home = chain.tip_pose(&frames);
    let check = |ok: bool, what: &str| assert!(ok, "not a UR chain: {what}");
    check(
        w[0].dot(&w[1]).abs() < STRUCTURE_TOL,
        "axis 1 not across axis 2",
    );
    check(
        (w[1] - w[2]).norm() < STRUCTURE_TOL,
        "axes 2 and 3 not parallel (same sense)",
    );
    check(
        (w[1] - w[3]).norm() < STRUCTURE_TOL,
        "axes 2 and 4 not parallel (same sense)",
    );
    check(
        w[3].dot(&w[4]).abs() < STRUCTURE_TOL,
        "axis 5 not across axis 4",
    );
    check(
        w[4].dot(&w[5]).abs() < STRUCTURE_TOL,
        "axis 6 not across axis 5",
    );
    let z = (w, p);
    let wrist = meet(&z, 4, 5);
    let shoulder = meet(&z, 0, 1);
    let elbow_wrist = meet(&z, 3, 4);
    let tip = Point3::from(home.translation.vector);
    let off = (tip - wrist) - w[5] * w[5].dot(&(tip - wrist));
    check(off.norm() < STRUCTURE_TOL, "the tip is off axis 6");
    Zero {
        w,
        p,
        home,
        wrist,
        shoulder,
        elbow_wrist,
    }
}

/// The angles to try for `acos(x)`: `acos(x)` with `x` clamped into
/// [−1, 1] where it is at most [`ACOS_SLACK`] beyond (none beyond that, nor
/// for a non-finite `x`), and, where `x` is within [`SNAP`] of ±1, also the
/// boundary angle itself (0 or π). Next to ±1 `acos` keeps half the digits
/// (an error of 1e-16 in `x` is 1.5e-8 in the angle), so at a singular pose
/// (θ5 = 0 at the home pose) only the exact angle passes the FK check.
fn acos_checked(x: f64) -> Vec<f64> {
    if !(x.is_finite() && x.abs() <= 1.0 + ACOS_SLACK) {
        return Vec::new();
    }
    let mut out = vec![x.clamp(-1.0, 1.0).acos()];
    if 1.0 - x.abs() < SNAP {
        out.push(if x > 0.0 { 0.0 } else { PI });
    }
    out
}

/// Wraps every candidate into (−π, π], keeps those that reproduce `pose` by
/// the chain's forward kinematics to [`POSE_TOL`], and merges those closer
/// than [`SAME_TOL`].
fn finish(chain: &Chain, pose: &Isometry3<f64>, candidates: Vec<[f64; 6]>) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for c in candidates {
        if !c.iter().all(|t| t.is_finite()) {
            continue;
        }
        let q: Vec<f64> = c.iter().map(|&t| wrap(t)).collect();
        if pose_error(&chain.fk(&q), pose) > POSE_TOL {
            continue;
        }
        if out.iter().all(|o| angle_distance(o, &q) >= SAME_TOL) {
            out.push(q);
        }
    }
    out
}

// ---------------------------------------------------------------------------
// The DH model and the standard UR solution.

/// The UR's Denavit–Hartenberg model as found in a chain: link `i` is
/// `Rz(θi) Tz(di) Tx(ai) Rx(αi)` with α = (π/2, 0, 0, π/2, −π/2, 0), d2 = d3
/// = 0, a1 = a4 = a5 = a6 = 0, and `θi` the chain's own joint angle (no zero
/// offsets: the check is that [`dh_fk`] reproduces `chain.fk`).
#[derive(Clone, Copy, Debug)]
pub struct UrDh {
    /// Height of the shoulder (where axes 1 and 2 meet) along axis 1 from
    /// the point of axis 1 nearest the base origin.
    pub d1: f64,
    /// Upper arm, along the DH x axis (negative on a UR).
    pub a2: f64,
    /// Forearm, along the DH x axis (negative on a UR).
    pub a3: f64,
    /// Offset along axes 2–4 from the shoulder to axis 5.
    pub d4: f64,
    /// Offset along axis 5 from axis 4 to the wrist centre.
    pub d5: f64,
    /// Offset along axis 6 from the wrist centre to the tip.
    pub d6: f64,
    /// Pose of the DH base frame (frame 0) in the chain's base frame.
    pub base: Isometry3<f64>,
    /// Pose of the chain's tip link in DH frame 6.
    pub tool: Isometry3<f64>,
}

const ALPHA: [f64; 6] = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];

/// One DH link, `Rz(θ) Tz(d) Tx(a) Rx(α)`.
fn dh_link(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    ) * Isometry3::translation(a, 0.0, d)
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
        )
}

impl UrDh {
    fn d(&self) -> [f64; 6] {
        [self.d1, 0.0, 0.0, self.d4, self.d5, self.d6]
    }

    fn a(&self) -> [f64; 6] {
        [0.0, self.a2, self.a3, 0.0, 0.0, 0.0]
    }

    /// DH link `i` (0-based) turned by `theta`.
    fn link(&self, i: usize, theta: f64) -> Isometry3<f64> {
        dh_link(theta, self.d()[i], self.a()[i], ALPHA[i])
    }

    /// DH frame 6 in DH frame 0.
    fn t06(&self, q: &[f64]) -> Isometry3<f64> {
        (0..6).fold(Isometry3::identity(), |t, i| t * self.link(i, q[i]))
    }
}

/// The tip pose of the DH model, in the chain's base frame:
/// `base · T06(q) · tool`.
pub fn dh_fk(dh: &UrDh, q: &[f64]) -> Isometry3<f64> {
    assert_eq!(q.len(), 6);
    dh.base * dh.t06(q) * dh.tool
}

/// The UR DH parameters and fixed frames of `chain`, read off its joint
/// axes at the zero configuration. DH frame 0 sits on axis 1 at the point
/// nearest the base origin, z along axis 1, x along axis 1 × axis 2 (the
/// direction Hawkins' α1 = π/2 gives); `tool` is then whatever makes the
/// model's zero pose the chain's. Panics where the chain is not UR-shaped.
pub fn ur10_dh(chain: &Chain) -> UrDh {
    let z = zero(chain);
    let z0 = z.w[0];
    let x0 = z0.cross(&z.w[1]).normalize();
    let y0 = z0.cross(&x0);
    let o0 = z.p[0] - z0 * z0.dot(&z.p[0].coords);
    let tip = Point3::from(z.home.translation.vector);
    let mut dh = UrDh {
        d1: z0.dot(&(z.shoulder - o0)),
        a2: x0.dot(&(z.p[2] - z.p[1])),
        a3: x0.dot(&(z.p[3] - z.p[2])),
        d4: z.w[1].dot(&(z.elbow_wrist - z.shoulder)),
        d5: z.w[4].dot(&(z.wrist - z.elbow_wrist)),
        d6: z.w[5].dot(&(tip - z.wrist)),
        base: Isometry3::from_parts(
            Translation3::from(o0.coords),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x0, y0, z0])),
        ),
        tool: Isometry3::identity(),
    };
    dh.tool = (dh.base * dh.t06(&[0.0; 6])).inverse() * z.home;
    dh
}

/// Every closed-form solution of `pose` (the `ee_link` pose in `world`) for
/// the chain of [`super::ur10`]: shoulder left/right × wrist flip × elbow
/// up/down, up to 8, each angle wrapped into (−π, π], each reproducing the
/// pose by `chain.fk` to [`POSE_TOL`], none two closer than [`SAME_TOL`].
/// Empty for an unreachable pose. At a wrist singularity (sin θ5 = 0) θ6 is
/// free and is set to 0.
///
/// The standard UR solution in the DH model of [`ur10_dh`]: the pose is
/// taken into DH frames (`T06 = base⁻¹ · pose · tool⁻¹`); θ1 from the wrist
/// centre (its offset along axis 2 is d4), θ5 from the tool position (its
/// offset along axis 2 is d4 + d6 cos θ5), θ6 from the orientation, θ3 and
/// θ2 from the planar two-link arm a2, a3, and θ4 from what remains.
pub fn ur10_branches(chain: &Chain, pose: &Isometry3<f64>) -> Vec<Vec<f64>> {
    let (candidates, _) = dh_solve(chain, pose);
    finish(chain, pose, candidates)
}

/// For each shoulder × wrist pair (θ1, θ5) of `pose` that exists, in the
/// order [`ur10_branches`] tries them, the cosine of θ3 that the elbow needs:
/// the pair gives two solutions (elbow up and down) where it lies in
/// (−1, 1), none beyond. Four entries for every reachable pose (only the
/// elbow can fail to reach once the wrist centre is reachable).
pub fn ur10_elbow_cosines(chain: &Chain, pose: &Isometry3<f64>) -> Vec<f64> {
    dh_solve(chain, pose).1
}

/// The candidates of the standard UR solution (unchecked, unwrapped), and
/// the elbow cosine of each (θ1, θ5) pair.
fn dh_solve(chain: &Chain, pose: &Isometry3<f64>) -> (Vec<[f64; 6]>, Vec<f64>) {
    let dh = ur10_dh(chain);
    let t = dh.base.inverse() * pose * dh.tool.inverse();
    let m = *t.rotation.to_rotation_matrix().matrix();
    let p6 = t.translation.vector;
    let p5 = p6 - m.column(2) * dh.d6;
    let (mut candidates, mut cosines) = (Vec::new(), Vec::new());
    let psi = p5.y.atan2(p5.x);
    let phi1 = acos_checked(dh.d4 / p5.x.hypot(p5.y));
    for th1 in phi1
        .iter()
        .flat_map(|phi| [psi + phi + FRAC_PI_2, psi - phi + FRAC_PI_2])
    {
        let (s1, c1) = th1.sin_cos();
        let phi5 = acos_checked((p6.x * s1 - p6.y * c1 - dh.d4) / dh.d6);
        for th5 in phi5.iter().flat_map(|&phi| [phi, -phi]) {
            let s5 = th5.sin();
            // The axis 2 direction, (s1, −c1, 0) in frame 0, is
            // (s5 c6, −s5 s6, c5) in frame 6.
            let th6 = if s5.abs() < 1e-12 {
                0.0
            } else {
                let g = s5.signum();
                (g * (-m[(0, 1)] * s1 + m[(1, 1)] * c1))
                    .atan2(g * (m[(0, 0)] * s1 - m[(1, 0)] * c1))
            };
            let t14 = dh.link(0, th1).inverse() * t * (dh.link(4, th5) * dh.link(5, th6)).inverse();
            let (x, y) = (t14.translation.x, t14.translation.y);
            let c3 = (x * x + y * y - dh.a2 * dh.a2 - dh.a3 * dh.a3) / (2.0 * dh.a2 * dh.a3);
            cosines.push(c3);
            for th3 in acos_checked(c3).iter().flat_map(|&phi| [phi, -phi]) {
                let th2 = y.atan2(x) - (dh.a3 * th3.sin()).atan2(dh.a2 + dh.a3 * th3.cos());
                let t34 = (dh.link(1, th2) * dh.link(2, th3)).inverse() * t14;
                let x4 = t34.rotation * Vector3::x();
                let th4 = x4.y.atan2(x4.x);
                candidates.push([th1, th2, th3, th4, th5, th6]);
            }
        }
    }
    (candidates, cosines)
}

// ---------------------------------------------------------------------------
// The same decomposition with the chain's own screw axes.

/// The turn by `theta` about the line through `p` along unit `w`.
fn screw(w: &Vector3<f64>, p: &Point3<f64>, theta: f64) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(*w), theta);
    Isometry3::from_parts(Translation3::from(p.coords - r * p.coords), r)
}

/// The part of `v` across the unit `w`.
fn across(w: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    v - w * w.dot(v)
}

/// The angle about unit `w` that turns `from` onto `to` (their parts across
/// `w`).
fn angle_about(w: &Vector3<f64>, from: &Vector3<f64>, to: &Vector3<f64>) -> f64 {
    let (a, b) = (across(w, from), across(w, to));
    w.dot(&a.cross(&b)).atan2(a.dot(&b))
}

/// The solutions of `c cos θ + s sin θ = rhs`: `γ ± acos(rhs / ρ)`.
fn cos_sin(c: f64, s: f64, rhs: f64) -> Vec<f64> {
    let gamma = s.atan2(c);
    acos_checked(rhs / c.hypot(s))
        .iter()
        .flat_map(|phi| [gamma + phi, gamma - phi])
        .collect()
}

/// The same solutions as [`ur10_branches`], derived without DH frames: with
/// the chain's zero-configuration screw axes `(wi, pi)`, `pose · home⁻¹ =
/// e1 ⋯ e6` (product of exponentials). θ1 from the wrist centre (axes 2–4
/// keep its offset along their direction), θ5 from the direction of axis 6
/// (its component along axis 2 after θ1 depends on θ5 only), θ6 from the
/// orientation, θ3 from the distance of axis 4 to axis 2, θ2 and then
/// θ2 + θ3 + θ4 as turns about axis 2.
pub fn ur10_branches_screw(chain: &Chain, pose: &Isometry3<f64>) -> Vec<Vec<f64>> {
    let z = zero(chain);
    let (w, p) = (&z.w, &z.p);
    let g = pose * z.home.inverse();
    let centre = g * z.wrist;
    let mut candidates = Vec::new();
    let v = centre - p[0];
    let q1s = cos_sin(
        w[1].dot(&v),
        w[0].cross(&w[1]).dot(&v),
        w[1].dot(&(z.wrist - p[0])),
    );
    for q1 in q1s {
        let h = screw(&w[0], &p[0], q1).inverse() * g; // e2 ⋯ e6
        let along = w[1].dot(&(h.rotation * w[5]));
        for q5 in cos_sin(w[1].dot(&w[5]), w[1].dot(&w[4].cross(&w[5])), along) {
            let from = h.rotation.inverse() * w[1];
            let to = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(w[4]), -q5) * w[1];
            let q6 = if across(&w[5], &from).norm() < 1e-12 {
                0.0
            } else {
                angle_about(&w[5], &from, &to)
            };
            // e2 e3 e4
            let k = h * screw(&w[5], &p[5], q6).inverse() * screw(&w[4], &p[4], q5).inverse();
            let target = k * p[3] - p[1];
            let a = across(&w[1], &(p[2] - p[1]));
            let b = across(&w[1], &(p[3] - p[2]));
            let reach = across(&w[1], &target).norm_squared();
            let rhs = 0.5 * (reach - a.norm_squared() - b.norm_squared());
            for q3 in cos_sin(a.dot(&b), a.dot(&w[1].cross(&b)), rhs) {
                let q2 = angle_about(&w[1], &(screw(&w[2], &p[2], q3) * p[3] - p[1]), &target);
                let q234 = angle_about(&w[1], &a, &(k.rotation * a));
                candidates.push([q1, q2, q3, q234 - q2 - q3, q5, q6]);
            }
        }
    }
    finish(chain, pose, candidates)
}

// ---------------------------------------------------------------------------

/// Every configuration equal to `q` up to whole turns (±2π multiples) of each
/// joint that lies within the chain's joint limits (exactly, no slack), in
/// lexicographic order of the turns (first joint slowest). A continuous
/// joint (no limits) keeps its angle as given. Empty where some joint has no
/// turn of its angle within its limits. On the UR10 (±2π, the elbow ±π) a
/// configuration wrapped into (−π, π] has 2⁵ = 32 variants, more where an
/// angle is exactly 0 (0 and ±2π) or the elbow exactly π (±π).
pub fn within_limit_turns(chain: &Chain, q: &[f64]) -> Vec<Vec<f64>> {
    assert_eq!(q.len(), chain.dof(), "one angle per joint");
    let per_joint: Vec<Vec<f64>> = chain
        .joints
        .iter()
        .zip(q)
        .map(|(j, &t)| match j.limits {
            None => vec![t],
            Some(l) => {
                let lo = ((l.lower - t) / TAU).floor() as i64 - 1;
                let hi = ((l.upper - t) / TAU).ceil() as i64 + 1;
                (lo..=hi)
                    .map(|k| t + TAU * k as f64)
                    .filter(|&x| l.contains(x, 0.0))
                    .collect()
            }
        })
        .collect();
    per_joint.iter().fold(vec![Vec::new()], |acc, options| {
        acc.iter()
            .flat_map(|prefix| {
                options.iter().map(move |&x| {
                    let mut v = prefix.clone();
                    v.push(x);
                    v
                })
            })
            .collect()
    })
}

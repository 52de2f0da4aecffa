//! Recovery: joint angles from a solved point set.
//!
//! With free anchors the point set is first moved onto the anchors' known
//! places by the proper rigid motion that fits them best ([`align_anchors`],
//! Kabsch). Then the angles are read down the chain ([`recover`]): θ_j is the
//! signed angle about axis j that carries the points of the body after joint
//! j from their θ = 0 place to their solved place, in the closed form of the
//! one-dimensional Procrustes problem over all of that body's points. The last
//! joint of a pose goal is read from the goal itself. The largest RMS misfit
//! of a body is reported: a mirrored or torn body shows up there.

use nalgebra::{Isometry3, Matrix3, Point3, UnitQuaternion, Vector3};

use crate::goal::Goal;
use crate::graph::Graph;
use crate::robot::{Chain, ChainKind, best_turn, nearest_turn};

/// Moves the point set `x` (model units) by the rigid motion that best
/// carries its anchors onto `target` (same layout as `x`; only anchor rows are
/// read). Without chirality terms a mirrored point set costs the same as the
/// true one, so a reflection is allowed then; with them, only proper motions.
pub fn align_anchors(graph: &Graph, x: &mut [f64], target: &[f64]) {
    let reflect = graph.volumes.is_empty();
    let k = graph.dim;
    let get = |v: &[f64], i: usize| {
        let mut p = Vector3::zeros();
        p.as_mut_slice()[..k].copy_from_slice(&v[i * k..(i + 1) * k]);
        p
    };
    let anchors: Vec<usize> = (0..graph.len()).filter(|&i| graph.is_anchor(i)).collect();
    if anchors.is_empty() {
        return;
    }
    let m = anchors.len() as f64;
    let cs = anchors.iter().map(|&i| get(x, i)).sum::<Vector3<f64>>() / m;
    let ct = anchors
        .iter()
        .map(|&i| get(target, i))
        .sum::<Vector3<f64>>()
        / m;
    let r = if k == 2 {
        // In the plane the best rotation has a closed form.
        let (mut c, mut s) = (0.0, 0.0);
        for &i in &anchors {
            let (a, b) = (get(x, i) - cs, get(target, i) - ct);
            c += a.x * b.x + a.y * b.y;
            s += a.x * b.y - a.y * b.x;
        }
        let rot = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), s.atan2(c)).matrix();
        if reflect {
            // Best reflection: flip y first, then rotate.
            let flip = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
            let (mut c2, mut s2) = (0.0, 0.0);
            for &i in &anchors {
                let (a, b) = (flip * (get(x, i) - cs), get(target, i) - ct);
                c2 += a.x * b.x + a.y * b.y;
                s2 += a.x * b.y - a.y * b.x;
            }
            if c2.hypot(s2) > c.hypot(s) {
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), s2.atan2(c2)).matrix()
                    * flip
            } else {
                rot
            }
        } else {
            rot
        }
    } else {
        let mut h = Matrix3::zeros();
        for &i in &anchors {
            h += (get(x, i) - cs) * (get(target, i) - ct).transpose();
        }
        let svd = h.svd(true, true);
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
            return;
        };
        let mut d = Matrix3::identity();
        if !reflect && (vt.transpose() * u.transpose()).determinant() < 0.0 {
            d[(2, 2)] = -1.0;
        }
        vt.transpose() * d * u.transpose()
    };
    for i in 0..graph.len() {
        let p = r * (get(x, i) - cs) + ct;
        x[i * k..(i + 1) * k].copy_from_slice(&p.as_slice()[..k]);
    }
}

/// Reads joint angles from the solved point set `x` (model units, base frame)
/// into `q`. `q` holds the start configuration on entry: it breaks ties
/// (angles equal modulo 2π, joints the points do not fix). `frames` is a
/// buffer of `dof() + 1` body frames. Returns the largest RMS misfit of a
/// body, in metres.
pub fn recover(
    chain: &Chain,
    graph: &Graph,
    goal: &Goal,
    x: &[f64],
    q: &mut [f64],
    frames: &mut [Isometry3<f64>],
) -> f64 {
    let k = graph.dim;
    let s = graph.scale;
    let world = |i: usize| {
        let mut p = Vector3::zeros();
        p.as_mut_slice()[..k].copy_from_slice(&x[i * k..(i + 1) * k]);
        Point3::from(p * s)
    };
    let n = chain.dof();
    frames[0] = Isometry3::identity();
    let mut worst: f64 = 0.0;
    if chain.kind == ChainKind::Spherical {
        for j in 0..n / 2 {
            let t = frames[2 * j] * chain.joints[2 * j].origin;
            let next = graph.bodies[2 * j + 2]
                .iter()
                .max_by(|a, b| a.1.norm().total_cmp(&b.1.norm()))
                .map(|m| world(m.0 as usize));
            let Some(w) = next else { continue };
            let v = t.inverse_transform_vector(&(w - Point3::from(t.translation.vector)));
            let len = v.norm();
            worst = worst.max((len - 1.0).abs());
            let d = if len > 0.0 { v / len } else { Vector3::z() };
            let beta = d.z.clamp(-1.0, 1.0).acos();
            let alpha = if beta.sin().abs() < 1e-12 {
                q[2 * j]
            } else {
                d.y.atan2(d.x)
            };
            q[2 * j] = nearest_turn(alpha, q[2 * j], chain.joints[2 * j].limits);
            q[2 * j + 1] = beta;
            frames[2 * j + 1] =
                t * UnitQuaternion::from_axis_angle(&chain.joints[2 * j].axis, q[2 * j]);
            frames[2 * j + 2] = frames[2 * j + 1]
                * chain.joints[2 * j + 1].origin
                * UnitQuaternion::from_axis_angle(&chain.joints[2 * j + 1].axis, beta);
        }
        return worst;
    }
    let mut pairs: Vec<(Vector3<f64>, Vector3<f64>)> = Vec::with_capacity(8);
    for j in 0..n {
        let joint = &chain.joints[j];
        let t = frames[j] * joint.origin;
        let axis = joint.axis.into_inner();
        pairs.clear();
        for &(i, local) in &graph.bodies[j + 1] {
            if graph.points[i as usize].stiffener {
                continue;
            }
            let v = t.inverse_transform_point(&world(i as usize)).coords;
            pairs.push((local * s, v));
        }
        let members = pairs.len();
        if j + 1 == n {
            // The goal fixes the last body.
            let tip = chain.tip;
            let ell = s;
            match goal {
                Goal::Pose(g) => {
                    for e in [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()] {
                        let c = (tip * Point3::from(e * ell)).coords;
                        let v = t
                            .inverse_transform_point(&(g * Point3::from(e * ell)))
                            .coords;
                        pairs.push((c, v));
                    }
                }
                Goal::Position(p) => {
                    pairs.push((tip.translation.vector, t.inverse_transform_point(p).coords));
                }
                Goal::Aim {
                    position,
                    direction,
                } => {
                    pairs.push((
                        tip.translation.vector,
                        t.inverse_transform_point(position).coords,
                    ));
                    let c = (tip * Point3::from(Vector3::z() * ell)).coords;
                    let p = position + direction.into_inner() * ell;
                    pairs.push((c, t.inverse_transform_point(&p).coords));
                }
            }
        }
        let theta = best_turn(&axis, pairs.iter().copied(), 1e-12 * s * s).unwrap_or(q[j]);
        q[j] = nearest_turn(theta, q[j], joint.limits);
        let turn = UnitQuaternion::from_axis_angle(&joint.axis, q[j]);
        if members > 0 {
            let rms = (pairs[..members]
                .iter()
                .map(|(c, v)| (turn * c - v).norm_squared())
                .sum::<f64>()
                / members as f64)
                .sqrt();
            worst = worst.max(rms);
        }
        frames[j + 1] = t * turn;
    }
    worst
}

//! Helpers shared by the core-engine integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use edmik::Chain;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `../shared/robots` relative to the crate root, when it is there (it is not
/// on a fresh clone: callers skip with a printed note).
pub fn robots() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/robots");
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!("note: {} is absent; skipping this test", p.display());
        None
    }
}

/// A chain from `../shared/robots/<file>`, or `None` (with a note) when the
/// folder is absent.
pub fn arm(file: &str, base: &str, tip: &str) -> Option<Chain> {
    let dir = robots()?;
    let path = dir.join(file);
    Some(
        Chain::from_urdf_file(&path, base, tip)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
}

pub fn ur10() -> Option<Chain> {
    arm("ur10.urdf", "world", "ee_link")
}

pub fn panda() -> Option<Chain> {
    arm("panda.urdf", "panda_link0", "panda_link8")
}

pub fn iiwa14() -> Option<Chain> {
    arm("iiwa14.urdf", "base_link", "tool0")
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Random symmetric limits `±w`, `w` in [0.2, π) (the seed's protocol), on
/// every limitable joint.
pub fn random_symmetric_limits(chain: &mut Chain, rng: &mut impl Rng) {
    let w: Vec<f64> = (0..chain.limitable_joints())
        .map(|_| rng.random_range(0.2..std::f64::consts::PI))
        .collect();
    chain.set_symmetric_limits(&w);
}

/// Random asymmetric limits `[lo, hi]` with `lo < hi`, width in
/// [0.3, 2π − 0.3), not necessarily containing 0, on every joint.
pub fn random_asymmetric_limits(chain: &mut Chain, rng: &mut impl Rng) {
    use std::f64::consts::{PI, TAU};
    for j in &mut chain.joints {
        let width = rng.random_range(0.3..TAU - 0.3);
        let mid = rng.random_range(-PI..PI);
        j.limits = Some(edmik::Limits {
            lower: mid - 0.5 * width,
            upper: mid + 0.5 * width,
        });
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

/// Gives every moving body of `chain` a capsule collider of `radius` along
/// its segment (body origin to the next joint origin, or to the tip), on the
/// first link of that body. Built-in chains have no collision geometry, and
/// obstacle bounds are sampled along colliders.
pub fn add_link_capsules(chain: &mut Chain, radius: f64) {
    let n = chain.dof();
    for body in 1..=n {
        let end = if body < n {
            chain.joints[body].origin.translation.vector
        } else {
            chain.tip.translation.vector
        };
        let Some(link) = chain.links.iter_mut().find(|l| l.body == body) else {
            continue;
        };
        let inv = link.offset.inverse();
        let a = inv * edmik::nalgebra::Point3::origin();
        let b = inv * edmik::nalgebra::Point3::from(end);
        link.colliders.push(edmik::Collider {
            origin: edmik::nalgebra::Isometry3::identity(),
            shape: edmik::Shape::Segment {
                a: a.coords.into(),
                b: b.coords.into(),
                radius,
            },
        });
    }
}

/// Point `i` of a flat point array with `k` coordinates per point.
pub fn at(x: &[f64], k: usize, i: usize) -> edmik::nalgebra::Vector3<f64> {
    let mut p = edmik::nalgebra::Vector3::zeros();
    p.as_mut_slice()[..k].copy_from_slice(&x[i * k..(i + 1) * k]);
    p
}

/// The position of an affine combination of points.
pub fn combo(x: &[f64], k: usize, c: &edmik::graph::AffinePoint) -> edmik::nalgebra::Vector3<f64> {
    c.terms().map(|(i, w)| at(x, k, i) * w).sum()
}

/// The signed volume (area in 2-D) of a chirality simplex.
pub fn det(k: usize, x: &[f64], idx: &[u32; 4]) -> f64 {
    let o = at(x, k, idx[0] as usize);
    let a = at(x, k, idx[1] as usize) - o;
    let b = at(x, k, idx[2] as usize) - o;
    if k == 2 {
        a.x * b.y - a.y * b.x
    } else {
        let c = at(x, k, idx[3] as usize) - o;
        a.dot(&b.cross(&c))
    }
}

//! Helpers shared by the integration tests.
//!
//! Robots come from the project's own `scenes/robots/` (UR10, Panda, KUKA
//! iiwa 14), so the tests run on a fresh clone. A test that needs one of the
//! other robots or reference scenes of `../shared` is marked
//! `#[ignore = "needs ../shared"]` (`.ci/run` runs those where `../shared`
//! exists) and gets it through [`shared`], which fails the test, rather than
//! skip it, where `../shared` is absent.
#![allow(dead_code)]

pub mod ur;

use std::path::{Path, PathBuf};

use edmik::{Chain, Config, Obstacle, Options, Solver};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The crate root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The project's own robots: `scenes/robots/`.
pub fn robots() -> PathBuf {
    root().join("scenes/robots")
}

/// A chain from the project's `scenes/robots/<file>`.
pub fn robot(file: &str, base: &str, tip: &str) -> Chain {
    let path = robots().join(file);
    Chain::from_urdf_file(&path, base, tip).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The project's UR10 (`world` → `ee_link`).
pub fn ur10() -> Chain {
    robot("ur10.urdf", "world", "ee_link")
}

/// The project's Panda (`panda_link0` → `panda_link8`, the flange).
pub fn panda() -> Chain {
    robot("panda.urdf", "panda_link0", "panda_link8")
}

/// The project's KUKA iiwa 14 (`base_link` → `tool0`).
pub fn iiwa14() -> Chain {
    robot("iiwa14.urdf", "base_link", "tool0")
}

/// `../shared` beside the checkout, for the tests marked
/// `#[ignore = "needs ../shared"]`. Panics (the test fails, it does not skip)
/// where it is absent.
pub fn shared() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared");
    assert!(
        p.join("robots").is_dir(),
        "this test needs ../shared (robots and reference scenes beside the checkout): {} is absent",
        p.display()
    );
    p
}

/// `../shared/robots` (panics where it is absent, see [`shared`]).
pub fn shared_robots() -> PathBuf {
    shared().join("robots")
}

/// A chain from `../shared/robots/<file>` (panics where it is absent).
pub fn shared_arm(file: &str, base: &str, tip: &str) -> Chain {
    let path = shared_robots().join(file);
    Chain::from_urdf_file(&path, base, tip).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The options the solver tests were written against: up to 20 attempts (the
/// library's default was 20 then; it is 50 now), no clock.
pub fn options() -> Options {
    Options {
        max_attempts: 20,
        ..Options::default()
    }
}

/// Options with `max_attempts` attempts, everything else at its default.
pub fn attempts(max_attempts: usize) -> Options {
    Options {
        max_attempts,
        ..Options::default()
    }
}

/// A free-space solver built with `config`, solving with `options`.
pub fn solver(chain: Chain, config: Config, options: Options) -> Solver {
    solver_among(chain, &[], config, options)
}

/// A solver among `obstacles` built with `config`, solving with `options`.
pub fn solver_among(
    chain: Chain,
    obstacles: &[Obstacle],
    config: Config,
    options: Options,
) -> Solver {
    let mut s = Solver::with_obstacles(chain, obstacles, config).expect("a valid config");
    s.set_options(options).expect("valid options");
    s
}

/// A fresh folder for the files a test writes, under the build's `target/`
/// (Cargo's `CARGO_TARGET_TMPDIR`): the tests write nothing outside the
/// checkout.
pub fn scratch(tag: &str) -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("edmik-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Random symmetric limits `±w`, `w` in [0.2, π) (the seed's protocol), on
/// every limitable joint. (The library's `eval` draws `w` in [0.2, π]; the
/// tests keep their own range so that their draws stay what they were.)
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

/// The signed volume (area in 2-D) of a signed-volume simplex.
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

//! A planner's loop: warm-starting each solve from the previous answer.
//!
//! 1. A UR10 goal moving along a circle (5 mm and up to 0.01 rad a step).
//! 2. Jumps of 1 cm and 0.05 rad from answers at random configurations within
//!    the limits (the warm-start case).
//!
//! `cargo run --release --example track`

use edmik::nalgebra::{Isometry3, Unit, UnitQuaternion, Vector3};
use edmik::{Chain, Config, Goal, Options, Solver, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn summary(label: &str, mut times: Vec<f64>, warm: usize, total: usize) {
    times.sort_by(f64::total_cmp);
    println!(
        "{label}: {}/{total} solved, {warm} by polish alone; time median {:.1} µs, p95 {:.1} µs, max {:.1} µs",
        times.len(),
        times[times.len() / 2],
        times[times.len() * 95 / 100],
        times[times.len() - 1]
    );
}

fn main() -> edmik::Result<()> {
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")?;
    let mut solver = Solver::new(chain.clone(), Config::default())?;
    // Up to 20 attempts where polish alone does not do (the library's
    // default was 20 when the figures in docs/results.md were measured).
    solver.set_options(Options {
        max_attempts: 20,
        ..Options::default()
    })?;

    let mut q = vec![0.2, -1.0, 1.2, -0.4, 0.8, 0.1];
    let start = chain.fk(&q);
    let (mut times, mut warm) = (Vec::new(), 0);
    for k in 1..=200 {
        let t = k as f64 * 0.05;
        let goal = Goal::Pose(Isometry3::from_parts(
            (start.translation.vector + Vector3::new(0.1 * (t.cos() - 1.0), 0.1 * t.sin(), 0.0))
                .into(),
            UnitQuaternion::from_euler_angles(0.2 * t.sin(), 0.0, 0.0) * start.rotation,
        ));
        let sol = solver.track(&goal, &q)?;
        if sol.status == Status::Solved {
            times.push(sol.time.as_secs_f64() * 1e6);
            warm += sol.warm as usize;
            q = sol.q;
        }
    }
    summary("circle", times, warm, 200);

    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut times, mut warm) = (Vec::new(), 0);
    let n = 1000;
    for _ in 0..n {
        let q = chain.random_config(&mut rng);
        let pose = chain.fk(&q);
        let unit = |rng: &mut ChaCha8Rng| {
            Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize()
        };
        let axis = Unit::new_normalize(unit(&mut rng));
        let goal = Goal::Pose(Isometry3::from_parts(
            (pose.translation.vector + unit(&mut rng) * 0.01).into(),
            UnitQuaternion::from_axis_angle(&axis, 0.05) * pose.rotation,
        ));
        let sol = solver.track(&goal, &q)?;
        if sol.status == Status::Solved {
            times.push(sol.time.as_secs_f64() * 1e6);
            warm += sol.warm as usize;
        }
    }
    summary("1 cm / 0.05 rad jumps", times, warm, n);
    Ok(())
}

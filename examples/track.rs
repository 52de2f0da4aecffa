//! A planner's loop: track a goal moving along a circle, warm-starting each
//! solve from the previous answer.
//!
//! `cargo run --release --example track`

use edmik::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use edmik::{Chain, Goal, Settings, Solver, Status};

fn main() -> edmik::Result<()> {
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")?;
    let mut q = vec![0.2, -1.0, 1.2, -0.4, 0.8, 0.1];
    let start = chain.fk(&q);
    let mut solver = Solver::new(chain, Settings::default());
    let mut times = Vec::new();
    for k in 1..=200 {
        let t = k as f64 * 0.05;
        let goal = Goal::Pose(Isometry3::from_parts(
            (start.translation.vector + Vector3::new(0.1 * (t.cos() - 1.0), 0.1 * t.sin(), 0.0))
                .into(),
            UnitQuaternion::from_euler_angles(0.2 * t.sin(), 0.0, 0.0) * start.rotation,
        ));
        let sol = solver.track(&goal, &q);
        if sol.status != Status::Solved {
            println!("step {k}: {}", sol.status.as_str());
            continue;
        }
        times.push(sol.time.as_secs_f64() * 1e6);
        q = sol.q;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{} steps solved; warm-start time median {:.1} µs, max {:.1} µs",
        times.len(),
        times[times.len() / 2],
        times[times.len() - 1]
    );
    Ok(())
}

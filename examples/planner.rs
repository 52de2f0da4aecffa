//! Goal sampling for a bidirectional planner with edmik: several goal
//! configurations for one grasp (distinct branches), the one nearest the
//! start, and a grasp with a free tool axis; then the same queries for a batch
//! of grasps in parallel.
//!
//! `cargo run --release --example planner`

use std::sync::Arc;

use edmik::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use edmik::{Chain, Config, Goal, Obstacle, Options, Prefer, Solver, Status, Tolerance};

fn main() -> edmik::Result<()> {
    // The UR10 to tool0 (z out of the flange), a table top below the grasps.
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "tool0")?;
    let table = Obstacle::Box {
        center: [0.7, 0.0, -0.05].into(),
        half_extents: Vector3::new(0.4, 0.6, 0.05),
        rotation: UnitQuaternion::identity(),
    };
    let mut solver = Solver::with_obstacles(chain.clone(), &[table], Config::default())?;
    let goal = Goal::Pose(Isometry3::from_parts(
        Translation3::new(0.7, 0.1, 0.25),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.4),
    ));
    let start = [0.0, -1.6, 1.6, -1.6, -1.6, 0.0];
    println!("setup: {:.2} ms", solver.prepare(&goal).as_secs_f64() * 1e3);

    // Several goal configurations for the backward tree.
    let many = solver.solve_many(&goal, &start, 8, 0.1)?;
    println!("{} distinct answers for one grasp:", many.len());
    for s in &many {
        println!(
            "  {:?}  clearance {:.3} m  travel {:.2} rad",
            round(&s.q),
            s.clearance.map_or(f64::NAN, |c| c.distance),
            s.travel
        );
    }

    // The answer nearest the start, with the planner's own check: keep the
    // wrist away from its singularity (|q5| > 0.2).
    let mut options = solver.options().clone();
    options.prefer = Prefer::Nearest;
    solver.set_options(options.clone())?;
    solver.set_validity(Some(Arc::new(|q: &[f64]| q[4].abs() > 0.2)));
    let near = solver.solve_from(&goal, &start)?;
    println!(
        "nearest to the start: {} after {} attempts, travel {:.2} rad, {} rejected, {:.3} ms",
        near.status.as_str(),
        near.attempts,
        near.travel,
        near.rejections,
        near.time.as_secs_f64() * 1e3
    );

    // A grasp with the roll about the tool axis free (a 5-D goal).
    solver.set_options(Options {
        tolerance: Tolerance::default().free_axis(1e-6),
        prefer: Prefer::Fast,
        ..options
    })?;
    let free = solver.solve_from(&goal, &start)?;
    println!(
        "free tool axis: {}, roll {:+.3} rad, axis error {:.1e} rad",
        free.status.as_str(),
        free.roll.unwrap_or(f64::NAN),
        free.orientation_error
    );

    // A batch of grasps along the table, in parallel, as one by one.
    let grasps: Vec<Goal> = (0..32)
        .map(|i| {
            Goal::Pose(Isometry3::from_parts(
                Translation3::new(0.5 + 0.01 * i as f64, -0.3 + 0.02 * i as f64, 0.25),
                UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.05 * i as f64),
            ))
        })
        .collect();
    let answers = solver.solve_all(&grasps);
    let solved = answers
        .iter()
        .filter(|s| s.status == Status::Solved)
        .count();
    println!("{solved} of {} grasps solved in parallel", grasps.len());
    Ok(())
}

fn round(q: &[f64]) -> Vec<f64> {
    q.iter().map(|x| (x * 100.0).round() / 100.0).collect()
}

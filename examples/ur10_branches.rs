//! Issue 14's several-solutions query on the bundled UR10:
//! `solve_many(goal, 8, 0.05)` on random poses (forward kinematics of random
//! configurations within the limits), each pose's answers compared with the
//! closed-form branches of `tests/common/ur.rs` (an independent UR
//! solution). Prints the branches found, the attempts and the time a pose,
//! split by poses with eight branches and the others.
//!
//! `cargo run --release --example ur10_branches [--poses N] [--seed S]
//! [--patience P] [--misses]`: default 100 poses, seed 44 (the test's),
//! the default `Tuning::many_patience` (0: the whole budget); `--misses`
//! prints each pose with a branch not found, its branches marked `+`
//! (found) or `-`. The work of the calls alone:
//! `valgrind --tool=callgrind --toggle-collect='edmik::solver::Solver::solve_many'
//! target/release/examples/ur10_branches`.

#[allow(dead_code)]
#[path = "../tests/common/ur.rs"]
mod ur;

use std::time::{Duration, Instant};

use edmik::rand::SeedableRng;
use edmik::{Chain, Config, Goal, Solver, Status};
use rand_chacha::ChaCha8Rng;

/// An angle in (−π, π] (for `ur`).
fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

fn main() -> edmik::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str, default: u64| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |s| s.parse().expect("a whole number"))
    };
    let poses = value("--poses", 100) as usize;
    let seed = value("--seed", 44);
    let misses = args.iter().any(|a| a == "--misses");
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")?;
    let mut config = Config::default();
    config.tuning.many_patience = value("--patience", config.tuning.many_patience as u64) as usize;
    let mut solver = Solver::new(chain.clone(), config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // (poses, branches, found, attempts, time) for eight-branch poses and others.
    let mut rows = [(0, 0, 0, 0, Duration::ZERO); 2];
    for _ in 0..poses {
        let pose = chain.fk(&chain.random_config(&mut rng));
        let branches = ur::ur10_branches(&chain, &pose);
        let goal = Goal::Pose(pose);
        let start = solver.start_for(&goal);
        let t = Instant::now();
        let sols = solver.solve_many(&goal, &start, 8, 0.05)?;
        let time = t.elapsed();
        let hit = |b: &Vec<f64>| {
            sols.iter()
                .any(|s| s.status == Status::Solved && ur::angle_distance(&s.q, b) < 1e-3)
        };
        let found = branches.iter().filter(|b| hit(b)).count();
        if misses && found < branches.len() {
            println!(
                "pose {:?}: {found} of {} found",
                pose.translation.vector.as_slice(),
                branches.len()
            );
            for b in &branches {
                let angles: Vec<String> = b.iter().map(|x| format!("{x:6.3}")).collect();
                println!(
                    "  {} [{}]",
                    if hit(b) { '+' } else { '-' },
                    angles.join(", ")
                );
            }
        }
        let row = &mut rows[usize::from(branches.len() != 8)];
        row.0 += 1;
        row.1 += branches.len();
        row.2 += found;
        row.3 += sols[0].attempts;
        row.4 += time;
    }
    println!("poses  branches  found  attempts/pose  ms/pose");
    for (name, r) in ["8 branches", "others"].iter().zip(rows) {
        let n = r.0.max(1) as f64;
        println!(
            "{name:>10}: {} poses, {} of {} found, {:.1} attempts, {:.2} ms",
            r.0,
            r.2,
            r.1,
            r.3 as f64 / n,
            r.4.as_secs_f64() * 1e3 / n
        );
    }
    let all: (usize, usize, usize, Duration) =
        rows.iter().fold((0, 0, 0, Duration::ZERO), |s, r| {
            (s.0 + r.0, s.1 + r.1, s.2 + r.2, s.3 + r.4)
        });
    println!(
        "all: {} of {} branches ({:.1} %), {:.2} ms a pose",
        all.2,
        all.1,
        100.0 * all.2 as f64 / all.1.max(1) as f64,
        all.3.as_secs_f64() * 1e3 / all.0.max(1) as f64
    );
    Ok(())
}

//! Issue 19's item 2, one idea measured: the first attempt started from a
//! precomputed table of configurations, the entry whose tip pose comes
//! closest to the goal (position error plus `0.3 · reach / π` metres a
//! radian of orientation error, the solver's own closeness), against the
//! solver's default start (`Solver::start_for`). One attempt each, 1000
//! goals an arm (forward kinematics of random configurations within the
//! limits, seed 11), tables of 256, 4096 and 32 768 random configurations
//! (seed 5), the bundled UR10, Panda and iiwa14 in free space.
//!
//! `cargo run --release --example first_starts`

use edmik::rand::SeedableRng;
use edmik::{Chain, Config, Goal, Options, Solver, Status};
use rand_chacha::ChaCha8Rng;

/// The solver's closeness of a tip pose to a goal.
fn closeness(chain: &Chain, goal: &Goal, tip: &edmik::nalgebra::Isometry3<f64>) -> f64 {
    let (pe, oe) = goal.errors(tip);
    pe + 0.3 * chain.reach() / std::f64::consts::PI * oe
}

fn main() -> edmik::Result<()> {
    let arms = [
        ("ur10", "scenes/robots/ur10.urdf", "world", "ee_link"),
        (
            "panda",
            "scenes/robots/panda.urdf",
            "panda_link0",
            "panda_link8",
        ),
        ("iiwa14", "scenes/robots/iiwa14.urdf", "base_link", "tool0"),
    ];
    println!(
        "first-attempt success, 1000 goals: default start | nearest of a table of 256 | 4096 | 32768"
    );
    for (name, urdf, base, tip) in arms {
        let chain = Chain::from_urdf_file(urdf, base, tip)?;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let goals: Vec<Goal> = (0..1000)
            .map(|_| Goal::reached_in_full(&chain, &chain.random_config(&mut rng)))
            .collect();
        // Each start's own attempt: no probes from the start pool.
        let mut config = Config::default();
        config.tuning.pool_probes = 0;
        let mut solver = Solver::new(chain.clone(), config)?;
        solver.set_options(Options {
            max_attempts: 1,
            ..Options::default()
        })?;
        let mut rates = Vec::new();
        let solved = |solver: &mut Solver, start: &dyn Fn(&Goal, &Solver) -> Vec<f64>| {
            goals
                .iter()
                .filter(|g| {
                    let s = start(g, solver);
                    solver.solve_from(g, &s).expect("a start per joint").status == Status::Solved
                })
                .count()
        };
        rates.push(solved(&mut solver, &|g, s| s.start_for(g)));
        for size in [256, 4096, 32768] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let table: Vec<(Vec<f64>, _)> = (0..size)
                .map(|_| {
                    let q = chain.random_config(&mut rng);
                    let tip = chain.fk(&q);
                    (q, tip)
                })
                .collect();
            let nearest = |g: &Goal, _: &Solver| {
                let best = table
                    .iter()
                    .min_by(|a, b| {
                        closeness(&chain, g, &a.1).total_cmp(&closeness(&chain, g, &b.1))
                    })
                    .expect("a non-empty table");
                best.0.clone()
            };
            rates.push(solved(&mut solver, &nearest));
        }
        let pct: Vec<String> = rates
            .iter()
            .map(|n| format!("{:.1} %", *n as f64 / 10.0))
            .collect();
        println!("{name:8} {}", pct.join(" | "));
    }
    Ok(())
}

//! Where the paper's single attempt from the zero configuration fails:
//! success binned by the angle about the base between each goal and the
//! start's tip, for the table's planar-10* and Panda rows (the same 1000
//! goals as `edmik table`; the Panda with and without the goal path), and
//! the Panda from other fixed starts.
//!
//! `cargo run --release --example start_direction`

use std::f64::consts::PI;
use std::path::Path;

use edmik::eval::{self, RowSpec};
use edmik::{Chain, Config, Continuation, Goal, Options, Solver, Status};

/// Solved and all goals per 30° bin of the angle about the base z axis
/// between the goal's position and the tip of `start`.
fn by_direction(
    spec: &RowSpec,
    continuation: Continuation,
    start: &dyn Fn(&Chain) -> Vec<f64>,
) -> [(usize, usize); 6] {
    let config = Config {
        continuation,
        ..Config::default()
    };
    let build = |chain: &Chain| {
        let mut solver = Solver::new(chain.clone(), config.clone()).expect("a valid config");
        solver
            .set_options(Options {
                max_attempts: 1,
                ..Options::default()
            })
            .expect("one attempt");
        solver
    };
    let mut solver = build(&spec.chain);
    let mut bins = [(0, 0); 6];
    let seed = eval::row_seed(0, spec);
    eval::for_each_trial(spec, 1000, seed, |chain, new_limits, goal: &Goal| {
        if new_limits {
            solver = build(chain);
        }
        let q0 = start(chain);
        let tip = chain.fk(&q0).translation.vector;
        let p = goal.point();
        let turn = (p.y.atan2(p.x) - tip.y.atan2(tip.x)).rem_euclid(2.0 * PI);
        let angle = turn.min(2.0 * PI - turn);
        let bin = &mut bins[((angle / PI * 6.0) as usize).min(5)];
        let sol = solver.solve_from(goal, &q0).expect("a start per joint");
        bin.0 += usize::from(sol.status == Status::Solved);
        bin.1 += 1;
    });
    bins
}

fn print(label: &str, bins: &[(usize, usize); 6]) {
    let (solved, all) = bins.iter().fold((0, 0), |s, b| (s.0 + b.0, s.1 + b.1));
    println!("{label}: {solved}/{all} solved");
    for (k, (s, n)) in bins.iter().enumerate() {
        println!("  {:>3}–{:>3}°: {s}/{n}", 30 * k, 30 * (k + 1));
    }
}

fn main() -> edmik::Result<()> {
    // The project's Panda: the same model and limits as the makers' file in
    // `../shared/robots` (so the same goals as `edmik table`).
    let robots = Path::new("scenes/robots");
    let (rows, notes) = eval::table_rows(Path::new("scenes/robots/ur10.urdf"), Some(robots))?;
    for note in notes {
        eprintln!("note: {note}");
    }
    let row = |name: &str, random_limits: bool| {
        rows.iter()
            .find(|r| r.robot == name && r.random_limits == random_limits)
    };
    let path = Continuation::RedundantArms;
    if let Some(spec) = row("planar-10", true) {
        print(
            "planar-10*, zero start",
            &by_direction(spec, path, &|c| c.neutral()),
        );
    }
    if let Some(spec) = row("panda", false) {
        for (label, continuation) in [("goal path", path), ("no goal path", Continuation::Off)] {
            let bins = by_direction(spec, continuation, &|c| c.neutral());
            print(&format!("panda, zero start, {label}"), &bins);
        }
        for (j, angle) in [
            (5, 0.3),
            (5, 1.0),
            (5, 1.87),
            (3, -1.0),
            (3, -2.0),
            (1, 0.3),
            (0, 0.5),
        ] {
            let start = move |c: &Chain| {
                let mut q = c.neutral();
                q[j] = angle;
                q
            };
            let solved = |continuation| -> usize {
                let bins = by_direction(spec, continuation, &start);
                bins.iter().map(|b| b.0).sum()
            };
            println!(
                "panda, zero start with joint {} at {angle}: {}/1000 with the goal path, {}/1000 without",
                j + 1,
                solved(path),
                solved(Continuation::Off),
            );
        }
    }
    Ok(())
}

//! Issue 19's "mean ≤ 2× median": where the free-space suite's mean goes.
//! The 1000 goals of `edmik table --suite free-space --seed 11` for each
//! arm, solved as the table solves them (the default pipeline from
//! `Solver::start_for`), grouped by how each goal was answered: the probe
//! from the start, a probe from the start pool (and those at pool rank 8 or
//! more), the first attempt's solve, or a restart. For each group: its
//! goals and its share of the suite's summed solve time; then the goals
//! of the slowest solves and restarts (goal, µs, attempts, iterations).
//!
//! `cargo run --release --example free_space_tail [ARM …]` (default: all
//! twelve; the URDFs from `../shared/robots`).

use std::path::Path;

use edmik::{Config, Options, Solver, eval};

/// One goal's solve: µs, attempts, answered by the start probe, pool rank
/// of the probe that answered, trust-region iterations.
struct Record {
    us: f64,
    attempts: usize,
    start_probe: bool,
    pool_rank: Option<usize>,
    iterations: usize,
}

/// A group of goals: its name and which records belong to it.
type Group<'a> = (&'a str, &'a dyn Fn(&Record) -> bool);

fn main() -> edmik::Result<()> {
    let (rows, notes) = eval::free_space_rows(Path::new("../shared/robots"))?;
    for note in notes {
        eprintln!("{note}");
    }
    let want: Vec<String> = std::env::args().skip(1).collect();
    for spec in rows
        .iter()
        .filter(|s| want.is_empty() || want.contains(&s.robot))
    {
        let mut solver = Solver::new(spec.chain.clone(), Config::default())?;
        solver.set_options(Options::default())?;
        let mut records = Vec::with_capacity(1000);
        let mut error = None;
        eval::for_each_trial(spec, 1000, eval::row_seed(11, spec), |_, _, goal| {
            solver.prepare(goal);
            let start = solver.start_for(goal);
            match solver.solve_from(goal, &start) {
                Ok(s) => records.push(Record {
                    us: s.time.as_secs_f64() * 1e6,
                    attempts: s.attempts,
                    start_probe: s.start_probe,
                    pool_rank: s.pool_probe,
                    iterations: s.iterations,
                }),
                Err(e) => error = Some(e),
            }
        });
        if let Some(e) = error {
            return Err(e);
        }
        let total: f64 = records.iter().map(|r| r.us).sum();
        let mut times: Vec<f64> = records.iter().map(|r| r.us).collect();
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!(
            "{}: mean {:.1} µs, median {:.1} µs",
            spec.robot,
            total / records.len() as f64,
            median
        );
        let first = |r: &Record| r.attempts == 1;
        let groups: [Group; 5] = [
            ("start probe", &|r| first(r) && r.start_probe),
            ("pool probe", &|r| first(r) && r.pool_rank.is_some()),
            ("  of rank ≥ 8", &|r| {
                first(r) && r.pool_rank.is_some_and(|k| k >= 8)
            }),
            ("first solve", &|r| {
                first(r) && !r.start_probe && r.pool_rank.is_none()
            }),
            ("restarts", &|r| r.attempts > 1),
        ];
        for (name, member) in groups {
            let (n, t) = records
                .iter()
                .filter(|r| member(r))
                .fold((0, 0.0), |(n, t), r| (n + 1, t + r.us));
            println!(
                "  {name:14} {n:4} goals, {:5.1} % of the time",
                100.0 * t / total
            );
        }
        let mut slow: Vec<(usize, &Record)> = records
            .iter()
            .enumerate()
            .filter(|(_, r)| !r.start_probe && r.pool_rank.is_none())
            .collect();
        slow.sort_by(|a, b| b.1.us.total_cmp(&a.1.us));
        let slow: Vec<String> = slow
            .iter()
            .take(8)
            .map(|(i, r)| format!("{i}: {:.0} µs, {}, {}", r.us, r.attempts, r.iterations))
            .collect();
        println!("  slowest solves: {}", slow.join("; "));
    }
    Ok(())
}

//! Issue 14's `nearest` query against `fast` and against the least travel of
//! 50 one-attempt solves from random starts, on the bundled Panda, KUKA
//! iiwa 14 and UR10, the protocol of `tests/queries.rs`: the current
//! configuration is the seed and the reference, the goal comes from another
//! random configuration within the limits. Travel is the joint-space distance
//! from the current configuration, each angle of a restart's answer taken at
//! its turn within the limits nearest the current one (as `nearest` takes
//! its own), so that the UR10's ±2π joints do not count a whole turn.
//!
//! `cargo run --release --example nearest_travel [panda|iiwa14|ur10]
//! [--goals N] [--only fast|nearest] [--time R]`: default all three arms, 100 goals.
//! With `--only`, only that query is solved (no restarts), for counting its
//! work, e.g. under `valgrind --tool=callgrind
//! --toggle-collect='edmik::solver::Solver::solve_from'`. With `--time R`,
//! the same goals (no restarts) are solved by both queries in turn, goal by
//! goal, R rounds, and their wall-clock means and ratio are printed: the
//! machine's slow spells fall on both alike.

use std::f64::consts::TAU;
use std::time::{Duration, Instant};

use edmik::rand::SeedableRng;
use edmik::{Chain, Config, Goal, Options, Prefer, Solver, Status};
use rand_chacha::ChaCha8Rng;

fn main() -> edmik::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
    };
    let goals = value("--goals").map_or(100, |s| s.parse().expect("--goals N"));
    let only = value("--only").map(String::as_str);
    let rounds: Option<usize> = value("--time").map(|s| s.parse().expect("--time R"));
    let named: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| ["panda", "iiwa14", "ur10"].contains(a))
        .collect();
    let robots = if named.is_empty() {
        vec!["panda", "iiwa14", "ur10"]
    } else {
        named
    };
    for robot in robots {
        let (file, base, tip) = match robot {
            "panda" => ("panda.urdf", "panda_link0", "panda_link8"),
            "iiwa14" => ("iiwa14.urdf", "base_link", "tool0"),
            _ => ("ur10.urdf", "world", "ee_link"),
        };
        let chain = Chain::from_urdf_file(format!("scenes/robots/{file}"), base, tip)?;
        match rounds {
            Some(r) => time(robot, &chain, goals, r)?,
            None => measure(robot, &chain, goals, only)?,
        }
    }
    Ok(())
}

/// A free-space solver for `chain` with `options`.
fn solver(chain: &Chain, options: Options) -> edmik::Result<Solver> {
    let mut s = Solver::new(chain.clone(), Config::default())?;
    s.set_options(options)?;
    Ok(s)
}

/// Wall clock of `fast` and `nearest` on the goals of `--only`, solved in
/// turn goal by goal (which goes first alternates by round), `rounds` times.
fn time(robot: &str, chain: &Chain, goals: usize, rounds: usize) -> edmik::Result<()> {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let cases: Vec<(Vec<f64>, Goal)> = (0..goals)
        .map(|_| {
            let current = chain.random_config(&mut rng);
            (
                current,
                Goal::reached_in_full(chain, &chain.random_config(&mut rng)),
            )
        })
        .collect();
    let nearest_options = Options {
        prefer: Prefer::Nearest,
        ..Options::default()
    };
    let mut solvers = [
        solver(chain, Options::default())?,
        solver(chain, nearest_options)?,
    ];
    let mut total = [Duration::ZERO; 2];
    let mut ratios = Vec::with_capacity(rounds);
    for round in 0..rounds {
        let mut this = [Duration::ZERO; 2];
        for (current, goal) in &cases {
            for k in [round % 2, 1 - round % 2] {
                let t = Instant::now();
                std::hint::black_box(solvers[k].solve_from(goal, current)?);
                this[k] += t.elapsed();
            }
        }
        ratios.push(this[1].as_secs_f64() / this[0].as_secs_f64());
        total[0] += this[0];
        total[1] += this[1];
    }
    let per = |d: Duration| 1e6 * d.as_secs_f64() / (rounds * goals) as f64;
    let (lo, hi) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    println!(
        "{robot}: {goals} goals × {rounds} rounds: fast {:.1} µs, nearest {:.1} µs a solve, \
         nearest / fast {:.2} (rounds {lo:.2}–{hi:.2})",
        per(total[0]),
        per(total[1]),
        total[1].as_secs_f64() / total[0].as_secs_f64(),
    );
    Ok(())
}

fn measure(robot: &str, chain: &Chain, goals: usize, only: Option<&str>) -> edmik::Result<()> {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut fast = solver(chain, Options::default())?;
    let nearest_options = Options {
        prefer: Prefer::Nearest,
        ..Options::default()
    };
    let mut nearest = solver(chain, nearest_options)?;
    let mut single = solver(
        chain,
        Options {
            max_attempts: 1,
            ..Options::default()
        },
    )?;
    let (mut sum_fast, mut sum_nearest, mut sum_best) = (0.0, 0.0, 0.0);
    let (mut attempts_fast, mut attempts_nearest, mut farther) = (0, 0, 0);
    for _ in 0..goals {
        let current = chain.random_config(&mut rng);
        let goal = Goal::reached_in_full(chain, &chain.random_config(&mut rng));
        match only {
            Some("fast") => {
                fast.solve_from(&goal, &current)?;
                continue;
            }
            Some(_) => {
                nearest.solve_from(&goal, &current)?;
                continue;
            }
            None => {}
        }
        let f = fast.solve_from(&goal, &current)?;
        let n = nearest.solve_from(&goal, &current)?;
        assert_eq!((f.status, n.status), (Status::Solved, Status::Solved));
        attempts_fast += f.attempts;
        attempts_nearest += n.attempts;
        farther += usize::from(n.travel > f.travel + 1e-9);
        let travel = |q: &[f64]| {
            q.iter()
                .zip(&current)
                .zip(&chain.joints)
                .map(|((&a, &b), joint)| {
                    (-3..=3)
                        .map(|k| a + TAU * k as f64)
                        .filter(|&t| joint.limits.is_none_or(|l| l.contains(t, 1e-9)))
                        .map(|t| (t - b).powi(2))
                        .fold(f64::INFINITY, f64::min)
                })
                .sum::<f64>()
                .sqrt()
        };
        let mut best = n.travel.min(f.travel);
        for _ in 0..50 {
            let start = chain.random_config(&mut rng);
            let s = single.solve_from(&goal, &start)?;
            if s.status == Status::Solved {
                best = best.min(travel(&s.q));
            }
        }
        sum_fast += f.travel;
        sum_nearest += n.travel;
        sum_best += best;
    }
    if only.is_none() {
        let k = goals as f64;
        println!(
            "{robot}: mean travel fast {:.3}, nearest {:.3}, best of 50 restarts {:.3} rad (nearest {:+.1} %); \
             attempts fast {:.2}, nearest {:.2}; nearest farther than fast on {farther} of {goals}",
            sum_fast / k,
            sum_nearest / k,
            sum_best / k,
            100.0 * (sum_nearest / sum_best - 1.0),
            attempts_fast as f64 / k,
            attempts_nearest as f64 / k,
        );
    }
    Ok(())
}

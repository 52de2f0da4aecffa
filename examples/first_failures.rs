//! Issue 19's item 2: what makes first attempts fail. For each arm of the
//! free-space suite, the 1000 goals of `edmik table --suite free-space
//! --seed 11` (forward kinematics of random configurations within the
//! limits), one attempt from the default start
//! (`Solver::start_for`), and for the goals it does not solve:
//!
//! - **at a limit**: the failed answer has a joint within 1e-6 rad of a
//!   bound;
//! - **straight**: the failed answer has a joint within 0.005 rad of 0 or
//!   ±π (a stretched or folded elbow, a wrist with two axes in line), the
//!   joint named where one joint holds most of them, with the failure rate
//!   by the size of that joint's angle in the goal's own configuration
//!   (π/8 bins from 0 to π);
//! - **flips**: one attempt from each inner joint's `Chain::flip` of the
//!   failed answer (the joint's axis mirrored in the plane of its
//!   neighbours, exact or not), against the solver's own second attempt
//!   (`max_attempts = 2`: the first attempt capped, then the start pool),
//!   and from the one flip whose tip comes closest to the goal.
//!
//! `cargo run --release --example first_failures [ROBOTS_DIR]` (default
//! `../shared/robots`, the suite's URDFs).

use std::f64::consts::PI;
use std::path::Path;

use edmik::eval::{self, RowSpec};
use edmik::rand::SeedableRng;
use edmik::{Config, Goal, Options, Solver, Status};
use rand_chacha::ChaCha8Rng;

fn main() -> edmik::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/robots".into());
    let (rows, notes) = eval::free_space_rows(Path::new(&dir))?;
    for note in notes {
        eprintln!("{note}");
    }
    for spec in &rows {
        report(spec)?;
    }
    Ok(())
}

/// Whether `q` is within `tol` of 0 or ±π.
fn straight(q: f64, tol: f64) -> bool {
    let r = q.rem_euclid(PI);
    r < tol || PI - r < tol
}

fn report(spec: &RowSpec) -> edmik::Result<()> {
    let (name, chain) = (&spec.robot, &spec.chain);
    let n = chain.dof();
    // The table's goals: its row seed, one configuration a goal (as
    // `eval::for_each_trial` draws them for a row with the URDF's limits).
    let mut rng = ChaCha8Rng::seed_from_u64(eval::row_seed(11, spec));
    let goals: Vec<(Vec<f64>, Goal)> = (0..1000)
        .map(|_| {
            let q = chain.random_config(&mut rng);
            let g = Goal::reached_in_full(chain, &q);
            (q, g)
        })
        .collect();
    // The start's own attempt: no probes from the start pool (which now
    // answer most of these goals before the solve).
    let mut config = Config::default();
    config.tuning.pool_probes = 0;
    let solver_with = |attempts| -> edmik::Result<Solver> {
        let mut s = Solver::new(chain.clone(), config.clone())?;
        s.set_options(Options {
            max_attempts: attempts,
            ..Options::default()
        })?;
        Ok(s)
    };
    let (mut one, mut two) = (solver_with(1)?, solver_with(2)?);
    let mut frames = vec![Default::default(); n + 1];
    let (mut failed, mut at_limit, mut second, mut closest) = (0, 0, 0, 0);
    let mut singular = vec![0usize; n];
    let mut by_flip = vec![0usize; n];
    let mut failed_goals = Vec::new();
    for (i, (_, g)) in goals.iter().enumerate() {
        let s = one.solve(g);
        if s.status == Status::Solved {
            continue;
        }
        failed += 1;
        failed_goals.push(i);
        let limited = chain.joints.iter().zip(&s.q).any(|(j, &q)| {
            j.limits
                .is_some_and(|l| q - l.lower < 1e-6 || l.upper - q < 1e-6)
        });
        at_limit += usize::from(limited);
        for (count, &q) in singular.iter_mut().zip(&s.q) {
            *count += usize::from(straight(q, 0.005));
        }
        // Each flip's attempt; and whether the flip whose tip comes closest
        // to the goal solved (the solver's closeness of starts: metres plus
        // `0.3 · reach / π` a radian).
        let mut nearest = (f64::INFINITY, false);
        for (j, count) in by_flip.iter_mut().enumerate().take(n - 1).skip(1) {
            let mut b = s.q.clone();
            chain.flip(&mut b, j, &mut frames);
            chain.clamp(&mut b);
            let solved = one.solve_from(g, &b)?.status == Status::Solved;
            *count += usize::from(solved);
            let (pe, oe) = g.errors(&chain.fk(&b));
            let c = pe + 0.3 * chain.reach() / PI * oe;
            if c < nearest.0 {
                nearest = (c, solved);
            }
        }
        closest += usize::from(nearest.1);
        second += usize::from(two.solve(g).status == Status::Solved);
    }
    let pct = |k: usize| 100.0 * k as f64 / failed.max(1) as f64;
    println!(
        "{name}: {failed} of 1000 first attempts fail; at a limit {:.0} %; straight joint {:?} %",
        pct(at_limit),
        singular.iter().map(|&k| pct(k).round()).collect::<Vec<_>>()
    );
    println!(
        "  one attempt from the failed answer's flip of joint 1..{} solves {:?} %; the flip whose tip comes closest {:.0} %; the solver's second attempt {:.0} %",
        n - 2,
        by_flip[1..n - 1]
            .iter()
            .map(|&k| pct(k).round())
            .collect::<Vec<_>>(),
        pct(closest),
        pct(second)
    );
    // Where one joint ends straight in most failed answers: the failure
    // rate by its angle in the goal's own configuration.
    let (j, &most) = singular
        .iter()
        .enumerate()
        .max_by_key(|(_, k)| **k)
        .expect("a joint");
    if most * 2 > failed {
        let mut bins = [(0usize, 0usize); 8];
        for (i, (q, _)) in goals.iter().enumerate() {
            // The goal's angle of joint j turned into (−π, π], by π/8 bins
            // of its size: 0 is straight, the last bin folded.
            let wrapped = (q[j] + PI).rem_euclid(2.0 * PI) - PI;
            let b = ((wrapped.abs() / (PI / 8.0)) as usize).min(7);
            bins[b].0 += 1;
            bins[b].1 += usize::from(failed_goals.contains(&i));
        }
        let rates: Vec<String> = bins
            .iter()
            .map(|(all, f)| format!("{:.0}", 100.0 * *f as f64 / (*all).max(1) as f64))
            .collect();
        println!(
            "  joint {j} ends straight in {:.0} %: failure rate (%) by |joint {j}| in the goal's configuration, π/8 bins from 0: {}",
            pct(most),
            rates.join(" ")
        );
    }
    Ok(())
}

//! Issue 19's item 2: what makes first attempts fail. For each arm of the
//! free-space suite, 1000 goals by forward kinematics of random
//! configurations within the limits (seed 11, as `edmik table --suite
//! free-space --seed 11` draws them), one attempt from the default start
//! (`Solver::start_for`), and for the goals it does not solve:
//!
//! - **at a limit**: the failed answer has a joint within 1e-6 rad of a
//!   bound;
//! - **straight**: the failed answer has a joint within 0.005 rad of 0 or
//!   ±π (a stretched or folded elbow, a wrist with two axes in line), the
//!   joint named where one joint holds most of them, with the failure rate
//!   by the size of that joint's angle in the goal's own configuration
//!   (π/8 bins from 0 to π);
//! - **flips**: one attempt from each inner joint's [`Chain::flip`] of the
//!   failed answer (the joint's axis mirrored in the plane of its
//!   neighbours, exact or not), against the solver's own second attempt
//!   (`max_attempts = 2`: the first attempt capped, then the start pool).
//!
//! `cargo run --release --example first_failures [ROBOTS_DIR]` (default
//! `../shared/robots`, the suite's URDFs).

use std::f64::consts::PI;

use edmik::rand::SeedableRng;
use edmik::{Chain, Config, Goal, Options, Solver, Status};
use rand_chacha::ChaCha8Rng;

fn main() -> edmik::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/robots".into());
    let arms = [
        ("ur10", "ur10.urdf", "world", "ee_link"),
        ("ur5", "ur5.urdf", "world", "ee_link"),
        ("ur3", "ur3.urdf", "world", "ee_link"),
        ("panda", "panda.urdf", "panda_link0", "panda_link8"),
        ("iiwa14", "iiwa14.urdf", "base_link", "tool0"),
        ("iiwa7", "iiwa7.urdf", "lbr_iiwa_link_0", "lbr_iiwa_link_7"),
        (
            "jaco2",
            "kinova_jaco2.urdf",
            "base",
            "j2s6s200_end_effector",
        ),
        ("irb140", "abb_irb140.urdf", "base_link", "tool0"),
        ("kr16", "kuka_kr16_2.urdf", "base_link", "tool0"),
        ("kr120", "kuka_kr120r2500pro.urdf", "base_link", "tool0"),
        ("kr210", "kuka_kr210l150.urdf", "base_link", "tool0"),
        ("puma560", "puma560.urdf", "link1", "link7"),
    ];
    for (name, file, base, tip) in arms {
        let chain = Chain::from_urdf_file(format!("{dir}/{file}"), base, tip)?;
        report(name, &chain)?;
    }
    Ok(())
}

/// Whether `q` is within `tol` of 0 or ±π.
fn straight(q: f64, tol: f64) -> bool {
    let r = q.rem_euclid(PI);
    r < tol || PI - r < tol
}

fn report(name: &str, chain: &Chain) -> edmik::Result<()> {
    let n = chain.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let goals: Vec<(Vec<f64>, Goal)> = (0..1000)
        .map(|_| {
            let q = chain.random_config(&mut rng);
            let g = Goal::reached_in_full(chain, &q);
            (q, g)
        })
        .collect();
    let solver_with = |attempts| -> edmik::Result<Solver> {
        let mut s = Solver::new(chain.clone(), Config::default())?;
        s.set_options(Options {
            max_attempts: attempts,
            ..Options::default()
        })?;
        Ok(s)
    };
    let (mut one, mut two) = (solver_with(1)?, solver_with(2)?);
    let mut frames = vec![Default::default(); n + 1];
    let (mut failed, mut at_limit, mut second) = (0, 0, 0);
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
        for (j, count) in by_flip.iter_mut().enumerate().take(n - 1).skip(1) {
            let mut b = s.q.clone();
            chain.flip(&mut b, j, &mut frames);
            chain.clamp(&mut b);
            *count += usize::from(one.solve_from(g, &b)?.status == Status::Solved);
        }
        second += usize::from(two.solve(g).status == Status::Solved);
    }
    let pct = |k: usize| 100.0 * k as f64 / failed.max(1) as f64;
    println!(
        "{name}: {failed} of 1000 first attempts fail; at a limit {:.0} %; straight joint {:?} %",
        pct(at_limit),
        singular.iter().map(|&k| pct(k).round()).collect::<Vec<_>>()
    );
    println!(
        "  one attempt from the failed answer's flip of joint 1..{} solves {:?} %; the solver's second attempt {:.0} %",
        n - 2,
        by_flip[1..n - 1]
            .iter()
            .map(|&k| pct(k).round())
            .collect::<Vec<_>>(),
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

//! Polish from a perturbed solution (about 1 cm / 0.05 rad off): the
//! closed-form fast path (`QpMode::Auto`) against clarabel on every step
//! (`QpMode::Always`).

use criterion::{Criterion, criterion_group, criterion_main};
use edmik::polish::{PolishSettings, Polisher, QpMode};
use edmik::{Chain, Goal};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Goal configurations in the inner part of the limits, and starts perturbed
/// so the tip is about 1 cm / 0.05 rad off.
fn cases(chain: &Chain, count: usize) -> Vec<(Goal, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut out = Vec::new();
    while out.len() < count {
        let target: Vec<f64> = chain
            .joints
            .iter()
            .map(|j| match j.limits {
                Some(l) => {
                    let h = 0.35 * l.width();
                    rng.random_range(l.mid() - h..=l.mid() + h)
                }
                None => rng.random_range(-3.0..3.0),
            })
            .collect();
        let pose = chain.fk(&target);
        let mut start: Vec<f64> = target
            .iter()
            .map(|t| t + rng.random_range(-0.02..0.02))
            .collect();
        chain.clamp(&mut start);
        let (p, o) = Goal::Pose(pose).errors(&chain.fk(&start));
        // About 1 cm / 0.05 rad off.
        if (0.005..0.015).contains(&p) && o < 0.06 {
            out.push((Goal::Pose(pose), start));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let robots = [
        ("ur10", "ur10.urdf", "world", "ee_link"),
        ("panda", "panda.urdf", "panda_link0", "panda_link8"),
    ];
    for (name, file, base, tip) in robots {
        let path = format!("../shared/robots/{file}");
        let Ok(chain) = Chain::from_urdf_file(&path, base, tip) else {
            eprintln!("note: {path} not found, skipping {name}");
            continue;
        };
        let cases = cases(&chain, 64);
        let mut polisher = Polisher::new(&chain);
        for (mode, label) in [(QpMode::Auto, "fast"), (QpMode::Always, "qp")] {
            let settings = PolishSettings {
                qp: mode,
                ..PolishSettings::default()
            };
            let mut i = 0;
            let mut q = vec![0.0; chain.dof()];
            c.bench_function(&format!("polish/{name}/{label}"), |b| {
                b.iter(|| {
                    let (goal, start) = &cases[i % cases.len()];
                    i += 1;
                    q.copy_from_slice(start);
                    black_box(polisher.polish(&chain, goal, &mut q, None, &settings))
                })
            });
            // Steps and QP solves per polish, for the record.
            let (mut steps, mut qp, mut conv) = (0, 0, 0);
            for (goal, start) in &cases {
                q.copy_from_slice(start);
                let r = polisher.polish(&chain, goal, &mut q, None, &settings);
                steps += r.steps;
                qp += r.qp_solves;
                conv += usize::from(r.converged);
            }
            let n = cases.len() as f64;
            eprintln!(
                "polish/{name}/{label}: {:.2} steps, {:.2} QP solves per polish, {conv}/{} converged",
                steps as f64 / n,
                qp as f64 / n,
                cases.len()
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

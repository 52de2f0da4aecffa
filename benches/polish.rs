//! Polish from a perturbed solution: about 1 cm / 0.05 rad off, where the
//! closed-form fast path (`QpMode::Auto`) takes every step, and about 0.3 rad
//! off per joint, where the trust box holds steps back and `Auto` solves them
//! on a guessed active set; each against clarabel on every step
//! (`QpMode::Always`). Robots from the project's `scenes/robots/`.

use criterion::{Criterion, criterion_group, criterion_main};
use edmik::polish::{PolishSettings, Polisher, QpMode};
use edmik::{Chain, Goal};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Goal configurations in the inner part of the limits, and starts perturbed
/// by up to `noise` rad a joint whose tip errors (metres, radians) `keep`
/// accepts.
fn cases(
    chain: &Chain,
    count: usize,
    noise: f64,
    keep: impl Fn(f64, f64) -> bool,
) -> Vec<(Goal, Vec<f64>)> {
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
            .map(|t| t + rng.random_range(-noise..noise))
            .collect();
        chain.clamp(&mut start);
        let (p, o) = Goal::Pose(pose).errors(&chain.fk(&start));
        if keep(p, o) {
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
        let path = format!("scenes/robots/{file}");
        let chain = Chain::from_urdf_file(&path, base, tip).expect("bundled URDF");
        let near = cases(&chain, 64, 0.02, |p, o| {
            (0.005..0.015).contains(&p) && o < 0.06
        });
        let far = cases(&chain, 64, 0.3, |_, o| o > 0.3);
        let mut polisher = Polisher::new(&chain);
        for (cases, mode, label) in [
            (&near, QpMode::Auto, "fast"),
            (&near, QpMode::Always, "qp"),
            (&far, QpMode::Auto, "far/guess"),
            (&far, QpMode::Always, "far/qp"),
        ] {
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
            // Steps, clarabel calls and guessed steps per polish, for the record.
            let (mut steps, mut qp, mut guessed, mut conv) = (0, 0, 0, 0);
            for (goal, start) in cases {
                q.copy_from_slice(start);
                let r = polisher.polish(&chain, goal, &mut q, None, &settings);
                steps += r.steps;
                qp += r.qp_solves;
                guessed += r.active_set_solves;
                conv += usize::from(r.converged);
            }
            let n = cases.len() as f64;
            eprintln!(
                "polish/{name}/{label}: {:.2} steps, {:.2} clarabel calls and {:.2} guessed \
                 steps per polish, {conv}/{} converged",
                steps as f64 / n,
                qp as f64 / n,
                guessed as f64 / n,
                cases.len()
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

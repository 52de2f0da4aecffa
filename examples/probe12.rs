use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let chain = Chain::from_urdf_file(format!("../shared/robots/{}", a[1]), &a[2], &a[3]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut st = Settings::default(); if let Ok(h) = std::env::var("HANDOFF") { st.polish_handoff = h.parse().unwrap(); } if let Ok(h) = std::env::var("ELL") { st.graph.axis_length = Some(h.parse().unwrap()); } if let Ok(h) = std::env::var("KAPPA") { st.trust_region.cg_kappa = h.parse().unwrap(); } if let Ok(h) = std::env::var("INNER") { st.trust_region.max_inner = h.parse().unwrap(); } if let Ok(h) = std::env::var("R0") { st.trust_region.initial_radius = h.parse().unwrap(); } if let Ok(h) = std::env::var("MAXR") { st.trust_region.max_radius = h.parse().unwrap(); } if let Ok(h) = std::env::var("PROBE") { st.polish_probe = h.parse().unwrap(); } if let Ok(h) = std::env::var("PSTEPS") { st.polish_probe_steps = h.parse().unwrap(); } if let Ok(h) = std::env::var("STEPS") { st.polish_settings.max_steps = h.parse().unwrap(); }
    let mut s = Solver::new(chain.clone(), st);
    let (mut it, mut inner, mut t, mut att, mut pol) = (0, 0, 0.0, 0, 0);
    let n = 300;
    for _ in 0..n {
        let q = chain.random_config(&mut rng);
        let goal = Goal::Pose(chain.fk(&q));
        let sol = s.solve(&goal);
        it += sol.iterations; inner += sol.inner_iterations; t += sol.time.as_secs_f64(); att += sol.attempts;
        pol += sol.polish.map_or(0, |p| p.steps);
    }
    println!("{}: attempts {:.2} outer/attempt {:.1} inner/outer {:.1} polish steps/goal {:.1} mean {:.3} ms", a[1], att as f64 / n as f64, it as f64 / att as f64, inner as f64 / it as f64, pol as f64 / n as f64, t / n as f64 * 1e3);
}

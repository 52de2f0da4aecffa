use edmik::*;
use rand::SeedableRng;
fn run(name: &str, mut chain: Chain, limits: bool, trials: usize, anchors: edmik::riemannian::Anchors) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (mut ok, mut total_t, mut iters) = (0, 0.0, 0);
    let mut fails = std::collections::HashMap::new();
    for _ in 0..trials {
        if limits {
            use rand::Rng;
            let w: Vec<f64> = (0..chain.limitable_joints()).map(|_| rng.random_range(0.2..std::f64::consts::PI)).collect();
            chain.set_symmetric_limits(&w);
        }
        let q = chain.random_config(&mut rng);
        let tip = chain.fk(&q);
        let goal = match chain.kind { ChainKind::Spherical => Goal::Aim { position: tip.translation.vector.into(), direction: nalgebra::Unit::new_normalize(tip.rotation * nalgebra::Vector3::z()) }, _ => Goal::Pose(tip) };
        let mut s = Solver::new(chain.clone(), Settings { anchors, ..Default::default() });
        let _ = s.graph(edmik::graph::GoalKind::of(&goal));
        let sol = s.solve(&goal);
        total_t += sol.time.as_secs_f64();
        iters += sol.iterations;
        if sol.status == Status::Solved { ok += 1 } else { *fails.entry(format!("{:?}", sol.failures)).or_insert(0) += 1; }
    }
    println!("{name} lim={limits} {anchors:?}: {ok}/{trials} mean {:.3} ms iters {:.1} {:?}", total_t / trials as f64 * 1e3, iters as f64 / trials as f64, fails);
}
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let trials: usize = a.get(1).map(|s| s.parse().unwrap()).unwrap_or(100);
    for anchors in [edmik::riemannian::Anchors::Fixed, edmik::riemannian::Anchors::Free] {
    for lim in [false, true] {
        run("planar-10", Chain::planar(10), lim, trials, anchors);
        run("spherical-10", Chain::spherical(10), lim, trials, anchors);
        run("ur10", Chain::from_urdf_file("../shared/robots/ur10.urdf", "world", "ee_link").unwrap(), lim, trials, anchors);
        run("panda", Chain::from_urdf_file("../shared/robots/panda.urdf", "panda_link0", "panda_link8").unwrap(), false, trials, anchors);
    }
    }
}

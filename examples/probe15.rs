use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let chain = Chain::from_urdf_file(format!("../shared/robots/{}", a[1]), &a[2], &a[3]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut st = Settings::default(); st.max_attempts = 1;
    if let Ok(h) = std::env::var("STEPS") { st.polish_settings.max_steps = h.parse().unwrap(); }
    if let Ok(h) = std::env::var("TRUST") { st.polish_settings.trust_radius = h.parse().unwrap(); }
    let mut s = Solver::new(chain.clone(), st);
    let mut hist = std::collections::BTreeMap::new();
    let mut ok = 0;
    for _ in 0..300 {
        let q = chain.random_config(&mut rng);
        let goal = Goal::Pose(chain.fk(&q));
        let sol = s.solve(&goal);
        if sol.status == Status::Solved && sol.polish.unwrap().converged { ok += 1; continue; }
        let bucket = if sol.cost < 1e-2 { "edm cost<1e-2" } else if sol.cost < 1e-1 { "edm cost<1e-1" } else { "edm cost>=1e-1" };
        *hist.entry((bucket, sol.polish.map(|p| p.converged))).or_insert(0) += 1;
    }
    println!("{}: ok {ok}/300 failures {:?}", a[1], hist);
}

use edmik::*;
use rand::{Rng, SeedableRng};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut chain = Chain::builtin_by_name(&a[1]).unwrap();
    let iters: usize = a[2].parse().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut ok = 0;
    let mut stops = std::collections::HashMap::new();
    for _ in 0..40 {
        let w: Vec<f64> = (0..chain.limitable_joints()).map(|_| rng.random_range(0.2..=std::f64::consts::PI)).collect();
        chain.set_symmetric_limits(&w);
        let q = chain.random_config(&mut rng);
        let goal = edmik::eval::goal_of(&chain, &q);
        let mut st = Settings::default(); st.trust_region.max_iterations = iters;
        let mut s = Solver::new(chain.clone(), st);
        let sol = s.solve(&goal);
        if sol.status == Status::Solved { ok += 1 } else { *stops.entry(format!("it{} c{:.0e}", sol.iterations/100*100, sol.cost)).or_insert(0) += 1; }
    }
    println!("{ok}/40 {:?}", stops);
}

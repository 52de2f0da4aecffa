use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let chain = Chain::from_urdf_file(format!("../shared/robots/{}", a[1]), &a[2], &a[3]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut s = Solver::new(chain.clone(), Settings::default());
    let (mut ok, mut it, mut t) = (0, 0, 0.0);
    for _ in 0..100 {
        let q = chain.random_config(&mut rng);
        let goal = Goal::Position(chain.fk(&q).translation.vector.into());
        let sol = s.solve(&goal);
        it += sol.iterations; t += sol.time.as_secs_f64();
        if sol.status == Status::Solved { ok += 1; }
    }
    println!("{}: {ok}/100 iters {} ms {:.3}", a[1], it / 100, t * 10.0);
}

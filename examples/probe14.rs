use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let chain = Chain::from_urdf_file(format!("../shared/robots/{}", a[1]), &a[2], &a[3]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut rng2 = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let mut st = Settings::default(); st.max_attempts = 1;
    let mut s = Solver::new(chain.clone(), st);
    let (mut ok_zero, mut ok_rand, mut ok_mid, mut it0, mut it1) = (0, 0, 0, 0, 0);
    let mid: Vec<f64> = chain.joints.iter().map(|j| j.limits.map_or(0.0, |l| if l.width() < 6.0 { l.mid() } else { 0.0 })).collect();
    let n = 300;
    for _ in 0..n {
        let q = chain.random_config(&mut rng);
        let goal = Goal::Pose(chain.fk(&q));
        let a = s.solve(&goal); if a.status == Status::Solved { ok_zero += 1; } it0 += a.iterations;
        let r = chain.random_config(&mut rng2);
        let b = s.solve_from(&goal, &r); if b.status == Status::Solved { ok_rand += 1; } it1 += b.iterations;
        let c = s.solve_from(&goal, &mid); if c.status == Status::Solved { ok_mid += 1; }
    }
    println!("{}: zero-aimed {ok_zero} ({} it) random {ok_rand} ({} it) mid {ok_mid} / {n}", a[1], it0 / n, it1 / n);
}

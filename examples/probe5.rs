use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut chain = Chain::from_urdf_file(format!("../shared/robots/{}", a[1]), &a[2], &a[3]).unwrap();
    let mode = a[4].clone();
    let orig = chain.clone();
    for (j, jt) in chain.joints.iter_mut().enumerate() { if mode == "nolim" || (mode.starts_with("only") && mode != format!("only{j}")) { jt.limits = None; } }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut s = Solver::new(chain.clone(), Settings::default());
    let mut ok = 0; let mut okl = 0;
    for _ in 0..100 {
        let q = orig.random_config(&mut rng);
        let goal = Goal::Pose(chain.fk(&q));
        let mid: Vec<f64> = orig.joints.iter().map(|j| j.limits.map_or(0.0, |l| if std::env::var("MID").is_ok() { l.mid() } else { 0.0 })).collect(); let sol = s.solve_from(&goal, &mid);
        if sol.status == Status::Solved { ok += 1; if orig.within_limits(&sol.q, 1e-9) { okl += 1; } }
    }
    println!("{mode}: {ok} (within real limits {okl})");
}

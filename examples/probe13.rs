use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let chain = Chain::from_urdf_file(format!("../shared/robots/{}", a[1]), &a[2], &a[3]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for _ in 0..3 {
        let q = chain.random_config(&mut rng);
        let goal = Goal::Pose(chain.fk(&q));
        let mut line = String::new();
        for k in [1, 2, 3, 5, 8, 12, 16, 20, 25, 30, 40, 50, 60, 80] {
            let mut st = Settings::edm_only();
            st.trust_region.max_iterations = k;
            let mut s = Solver::new(chain.clone(), st);
            let sol = s.solve(&goal);
            line += &format!("{k}:{:.0e}/{:.0e} ", sol.cost, sol.position_error);
        }
        println!("{line}");
    }
}

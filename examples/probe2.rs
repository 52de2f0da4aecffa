use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let f = a.get(1).cloned().unwrap_or("ur10.urdf".into());
    let (b, t) = (a[2].clone(), a[3].clone());
    let n: usize = a.get(4).map(|s| s.parse().unwrap()).unwrap_or(100);
    let chain = Chain::from_urdf_file(format!("../shared/robots/{f}"), &b, &t).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut s = Solver::new(chain.clone(), Settings::default());
    let g = s.graph(edmik::graph::GoalKind::Pose).clone();
    println!("points {} free {} edges {} bounds {} chirals {} scale {}", g.len(), (0..g.len()).filter(|&i| !g.is_anchor(i)).count(), g.edges.len(), g.bounds.len(), g.chirals.len(), g.scale);
    for _ in 0..n {
        let q = chain.random_config(&mut rng);
        let goal = Goal::Pose(chain.fk(&q));
        let sol = s.solve(&goal);
        if sol.status != Status::Solved {
        println!("{:?} it {} cost {:.2e} pe {:.2e} oe {:.2e} res {:.2e}", sol.status, sol.iterations, sol.cost, sol.position_error, sol.orientation_error, sol.recovery_residual);
        }
    }
}

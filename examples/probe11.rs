use edmik::*;
use rand::SeedableRng;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let scene = Scene::load(&a[1]).unwrap();
    for h in [1e-6, 1e-4, 1e-3, 1e-2] {
        let mut st = edmik::eval::scene_settings(&scene, &Settings::default());
        st.polish_handoff = h;
        st.time_budget = None;
        let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, st);
        let goals = if scene.goals.is_empty() { edmik::eval::random_goals(&mut solver, 100, 1, 1_000_000) } else { scene.goals.clone() };
        let sols = edmik::eval::solve_all(&solver, &goals, 1);
        let ok = sols.iter().filter(|s| s.status == Status::Solved).count();
        let t: f64 = sols.iter().map(|s| s.time.as_secs_f64()).sum::<f64>() / sols.len() as f64 * 1e3;
        let att: f64 = sols.iter().map(|s| s.attempts as f64).sum::<f64>() / sols.len() as f64;
        let it: f64 = sols.iter().map(|s| s.iterations as f64).sum::<f64>() / sols.len() as f64;
        println!("{} handoff {h:e}: {ok}/{} mean {t:.3} ms attempts {att:.2} iters {it:.1}", scene.name, goals.len());
    }
    let _ = rand_chacha::ChaCha8Rng::seed_from_u64(0);
}

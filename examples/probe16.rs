use edmik::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let scene = Scene::load(&a[1]).unwrap();
    let attempts: usize = a[2].parse().unwrap();
    let mut st = edmik::eval::scene_settings(&scene, &Settings::default());
    st.time_budget = None; st.max_attempts = attempts;
    if a.len() > 3 { st.obstacle_model = false; }
    let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, st);
    let goals = edmik::eval::random_goals(&mut solver, 30, 1, 2_000_000);
    let sols = edmik::eval::solve_all(&solver, &goals, 1);
    let ok = sols.iter().filter(|s| s.status == Status::Solved).count();
    let t: f64 = sols.iter().map(|s| s.time.as_secs_f64()).sum::<f64>() / sols.len() as f64 * 1e3;
    let att: f64 = sols.iter().map(|s| s.attempts as f64).sum::<f64>() / sols.len() as f64;
    let mut st = std::collections::BTreeMap::new();
    for s in &sols { *st.entry(format!("{:?}", s.failures.names())).or_insert(0) += 1; }
    println!("{}: {ok}/{} mean {t:.2} ms attempts {att:.1} {:?}", scene.name, goals.len(), st);
}

use edmik::*;
fn main() {
    for f in std::env::args().skip(1) {
        let scene = Scene::load(&f).unwrap();
        let s = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, Settings::default());
        let g = s.graph(edmik::graph::GoalKind::Pose);
        let gp = s.graph(edmik::graph::GoalKind::Position);
        println!("{f}: spheres {} points {} edges {} bounds {} (position graph bounds {})", g.spheres.len(), g.len(), g.edges.len(), g.bounds.len(), gp.bounds.len());
    }
}

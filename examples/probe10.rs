use edmik::*;
use edmik::nalgebra::*;
fn main() {
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link").unwrap();
    let mut solver = Solver::new(chain.clone(), Settings::default());
    let mut q = vec![0.2, -1.0, 1.2, -0.4, 0.8, 0.1];
    let start = chain.fk(&q);
    for k in 1..=40 {
        let t = k as f64;
        let goal = Goal::Pose(Isometry3::from_parts(
            (start.translation.vector + Vector3::new(0.01 * t, 0.005 * t, -0.004 * t)).into(),
            UnitQuaternion::from_euler_angles(0.02 * t, -0.01 * t, 0.015 * t) * start.rotation,
        ));
        let sol = solver.track(&goal, &q);
        println!("{k} {:?} warm {} att {} pe {:.1e} oe {:.1e} polish {:?} q {:?}", sol.status, sol.warm, sol.attempts, sol.position_error, sol.orientation_error, sol.polish.map(|p| (p.steps, p.converged)), sol.q.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>());
        if sol.status == Status::Solved { q = sol.q; }
    }
}

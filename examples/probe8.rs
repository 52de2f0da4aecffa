use edmik::*;
use rand::{Rng, SeedableRng};
fn main() {
    let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link").unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut solver = Solver::new(chain.clone(), Settings::default());
    let mut times = vec![];
    let mut warm = 0;
    for _ in 0..200 {
        let q = chain.random_config(&mut rng);
        let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)));
        let dir = nalgebra::Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)).normalize();
        let pose = chain.fk(&q);
        let moved = nalgebra::Isometry3::from_parts((pose.translation.vector + dir * 0.01).into(), nalgebra::UnitQuaternion::from_axis_angle(&axis, 0.05) * pose.rotation);
        let s = solver.track(&Goal::Pose(moved), &q);
        if s.warm { warm += 1; } else { println!("{:?} {:?} {:?}", s.status, s.polish, s.time); }
        times.push(s.time.as_secs_f64()*1e6);
    }
    times.sort_by(f64::total_cmp);
    println!("warm {warm}/200 median {:.1} us", times[100]);
}

use edmik::*;
use edmik::graph::*;
fn main() {
    let chain = Chain::from_urdf_file("../shared/robots/panda.urdf", "panda_link0", "panda_link8").unwrap();
    let g = Graph::new(&chain, GoalKind::Pose, &[], &GraphSettings::default());
    println!("points {} bounds {} chirals {}", g.len(), g.bounds.len(), g.chirals.len());
    let mut frames = vec![nalgebra::Isometry3::identity(); chain.dof() + 1];
    let mut x = vec![0.0; g.len() * 3];
    for b in &g.bounds {
        let BoundKind::Limit(j) = b.kind else { continue };
        let l = chain.joints[j].limits.unwrap();
        let mut out = vec![];
        for t in [l.lower - 1e-3, l.lower + 1e-3, l.mid(), l.upper - 1e-3, l.upper + 1e-3] {
            let mut q = vec![0.3; chain.dof()];
            q[j] = t;
            g.points_at(&chain, &q, &mut frames, &mut x);
            let p = |c: &Combo| { let mut v = [0.0; 3]; for (i, w) in c.terms() { for k in 0..3 { v[k] += w * x[i*3+k]; } } v };
            let (u, v) = (p(&b.u), p(&b.v));
            let d2: f64 = (0..3).map(|k| (u[k]-v[k]).powi(2)).sum();
            out.push(format!("{:+.2e}", d2 - b.d2));
        }
        println!("joint {j} [{:.3},{:.3}] {:?} u{} v{}", l.lower, l.upper, out, b.u.len, b.v.len);
    }
    // edges consistent?
    let mut maxerr: f64 = 0.0;
    let q = vec![0.4, -0.3, 0.2, -1.0, 0.5, 1.0, -0.5];
    g.points_at(&chain, &q, &mut frames, &mut x);
    for e in &g.edges { let d2: f64 = (0..3).map(|k| (x[e.u as usize*3+k]-x[e.v as usize*3+k]).powi(2)).sum(); maxerr = maxerr.max((d2-e.d2).abs()); }
    println!("edge err {maxerr:e}");
    for c in &g.chirals { println!("chiral {:?} {}", c.idx, c.vol); }
}

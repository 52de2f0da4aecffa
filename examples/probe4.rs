use edmik::*;
use rand::SeedableRng;
fn main() {
    let chain = Chain::planar(4);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut s = Solver::new(chain.clone(), Settings { anchors: edmik::riemannian::Anchors::Free, ..Default::default() });
    let g = s.graph(edmik::graph::GoalKind::Pose).clone();
    for p in &g.points { println!("{:?}", p); }
    for e in &g.edges { println!("{:?}", e); }
    let q = chain.random_config(&mut rng);
    let goal = Goal::Pose(chain.fk(&q));
    let sol = s.solve(&goal);
    println!("{:?} {:?} q {:?} sol {:?}", goal, sol.status, q, sol);
    // FD check of grad and hess at a random point with anchor edges
    let mut x: Vec<f64> = (0..g.len()*2).map(|i| ((i*7919 % 13) as f64)/5.0 - 1.0).collect();
    let mut ex = vec![]; g.anchor_edges(&x, &mut ex);
    for e in ex.iter_mut() { e.d2 *= 1.3; }
    let c = edmik::riemannian::Cost { graph: &g, extra: &ex, };
    let mut gr = vec![0.0; x.len()];
    let f0 = c.eval(&x, Some(&mut gr));
    let xi: Vec<f64> = (0..x.len()).map(|i| ((i*31 % 7) as f64)/3.0 - 1.0).collect();
    let h = 1e-6;
    let mut xp = x.clone(); for i in 0..x.len() { xp[i] += h*xi[i]; }
    let mut xm = x.clone(); for i in 0..x.len() { xm[i] -= h*xi[i]; }
    let fd = (c.eval(&xp, None) - c.eval(&xm, None))/(2.0*h);
    let an: f64 = gr.iter().zip(&xi).map(|(a,b)| a*b).sum();
    println!("f0 {f0} grad fd {fd} an {an}");
    let mut gp = vec![0.0; x.len()]; let mut gm = vec![0.0; x.len()];
    c.eval(&xp, Some(&mut gp)); c.eval(&xm, Some(&mut gm));
    let mut hv = vec![0.0; x.len()]; c.hess_vec(&x, &xi, &mut hv);
    let err: f64 = (0..x.len()).map(|i| ((gp[i]-gm[i])/(2.0*h) - hv[i]).abs()).fold(0.0, f64::max);
    println!("hess err {err}");
    x[0] += 0.0;
}
#[allow(dead_code)]
fn fd() {}

//! Per-row failure breakdown: `cargo run --release --example diag -- ROW [trials] [max_it]`.
use edmik::eval::{goal_of, table_rows};
use edmik::*;
use rand::{Rng, SeedableRng};
use std::path::Path;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let row = a[1].clone();
    let trials: usize = a.get(2).map_or(200, |s| s.parse().unwrap());
    let max_it: usize = a.get(3).map_or(500, |s| s.parse().unwrap());
    let (want, lim) = match row.strip_suffix('*') {
        Some(r) => (r.to_string(), true),
        None => (row.clone(), false),
    };
    let (rows, _) = table_rows(
        Path::new("../shared/robots/ur10.urdf"),
        Some(Path::new("../shared/robots")),
    )
    .unwrap();
    let (idx, spec) = rows
        .into_iter()
        .enumerate()
        .find(|(_, r)| r.robot == want && (r.random_limits == lim || r.extra))
        .unwrap();
    let mut settings = Settings::default();
    settings.trust_region.max_iterations = max_it;
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("MAXR") {
        settings.trust_region.max_radius = v;
    }
    if let Some(v) = env("R0") {
        settings.trust_region.initial_radius = v;
    }
    if env("PC").is_some() {
        settings.trust_region.preconditioner = edmik::riemannian::Preconditioner::BlockJacobi;
    }
    let tr = &mut settings.trust_region;
    for (k, f) in [
        ("ACCEPT", &mut tr.accept_ratio),
        ("SHRINK", &mut tr.shrink),
        ("EXPAND", &mut tr.expand),
        ("KAPPA", &mut tr.cg_kappa),
        ("THETA", &mut tr.cg_theta),
    ] {
        if let Some(v) = env(k) {
            *f = v;
        }
    }
    if let Some(v) = env("SHIFT") {
        settings.trust_region.preconditioner_shift = v;
    }
    if let Some(v) = env("INNER") {
        settings.trust_region.max_inner = v as usize;
    }
    if let Some(f) = env("AXIS") {
        let c = &spec.chain;
        settings.graph.axis_length = Some(f * (c.reach() / c.dof() as f64).max(0.05));
    }
    if let Some(v) = env("LW") {
        settings.graph.limit_weight = v;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(idx as u64);
    let mut chain = spec.chain.clone();
    let nolim = std::env::var_os("NOLIM").is_some();
    let strip = |c: &Chain| {
        let mut c = c.clone();
        if nolim {
            for j in &mut c.joints {
                j.limits = None;
            }
        }
        c
    };
    let mut solver = Solver::new(strip(&chain), settings.clone());
    let (mut ok, mut capped, mut localmin, mut lowcost_fail, mut its) = (0, 0, 0, 0, 0);
    let mut lim_fail = 0;
    for t in 0..trials {
        if spec.random_limits {
            let w: Vec<f64> = (0..chain.limitable_joints())
                .map(|_| rng.random_range(0.2..=std::f64::consts::PI))
                .collect();
            chain.set_symmetric_limits(&w);
            solver = Solver::new(strip(&chain), settings.clone());
        }
        let q = chain.random_config(&mut rng);
        let goal = goal_of(&chain, &q);
        let only = std::env::var("ONLY")
            .ok()
            .and_then(|v| v.parse::<usize>().ok());
        if only == Some(t) {
            unsafe { std::env::set_var("EDMIK_TRACE", "1") };
        }
        let sol = solver.solve(&goal);
        if only == Some(t) {
            unsafe { std::env::remove_var("EDMIK_TRACE") };
        }
        its += sol.iterations;
        if sol.status == Status::Solved && chain.within_limits(&sol.q, 1e-9) {
            ok += 1;
            continue;
        }
        if sol.failures.limits {
            lim_fail += 1;
        }
        let kind = if sol.iterations >= max_it {
            capped += 1;
            "cap"
        } else if sol.cost > 1e-10 {
            localmin += 1;
            "localmin"
        } else {
            lowcost_fail += 1;
            "lowcost"
        };
        if std::env::var("V2").is_ok() {
            // Redo the solve by hand and split the final cost.
            let kind = edmik::graph::GoalKind::of(&goal);
            let g = solver.graph(kind).clone();
            let sc = solver.chain().clone();
            let mut q0 = vec![0.0; sc.dof()];
            sc.clamp(&mut q0);
            let mut x = vec![0.0; g.len() * g.dim];
            let mut frames = vec![nalgebra::Isometry3::identity(); sc.dof() + 1];
            g.points_at(&sc, &q0, &mut frames, &mut x);
            g.place_anchors(&sc, &goal, &mut x);
            let cost = edmik::riemannian::Cost {
                graph: &g,
                extra: &[],
            };
            let mut ws = edmik::riemannian::Workspace::new(&g);
            let rep = edmik::riemannian::solve(
                &cost,
                edmik::riemannian::Anchors::Fixed,
                &mut x,
                &mut ws,
                &settings.trust_region,
            );
            let only_edges = edmik::graph::Graph {
                bounds: vec![],
                chirals: vec![],
                ..g.clone()
            };
            let fe = edmik::riemannian::Cost {
                graph: &only_edges,
                extra: &[],
            }
            .eval(&x, None);
            let only_b = edmik::graph::Graph {
                edges: vec![],
                chirals: vec![],
                ..g.clone()
            };
            let fb = edmik::riemannian::Cost {
                graph: &only_b,
                extra: &[],
            }
            .eval(&x, None);
            let only_c = edmik::graph::Graph {
                edges: vec![],
                bounds: vec![],
                ..g.clone()
            };
            let fc = edmik::riemannian::Cost {
                graph: &only_c,
                extra: &[],
            }
            .eval(&x, None);
            // Active bounds by joint.
            let mut act = vec![];
            for b in &g.bounds {
                let k = g.dim;
                let at = |c: &edmik::graph::Combo| {
                    let mut p = [0.0; 3];
                    for (i, w) in c.terms() {
                        for m in 0..k {
                            p[m] += w * x[i * k + m];
                        }
                    }
                    p
                };
                let (pu, pv) = (at(&b.u), at(&b.v));
                let d2: f64 = (0..k).map(|m| (pu[m] - pv[m]).powi(2)).sum();
                if d2 < b.d2 {
                    act.push(format!("{:?}:{:.1e}", b.kind, b.d2 - d2));
                }
            }
            let lims: Vec<String> = sc
                .joints
                .iter()
                .map(|j| j.limits.map_or("-".into(), |l| format!("{:.2}", l.upper)))
                .collect();
            let qs: Vec<String> = q.iter().map(|v| format!("{v:.2}")).collect();
            let qr: Vec<String> = sol.q.iter().map(|v| format!("{v:.2}")).collect();
            println!(
                "t{t} it {} f {:.2e} edges {fe:.2e} bounds {fb:.2e} chiral {fc:.2e} active {act:?}\n   lim {lims:?}\n   q   {qs:?}\n   sol {qr:?}",
                rep.iterations, rep.cost
            );
        }
        if std::env::var("V").is_ok() {
            println!(
                "t{t} {kind} it {} cost {:.3e} pe {:.3e} oe {:.3e} {:?} res {:.2e}",
                sol.iterations,
                sol.cost,
                sol.position_error,
                sol.orientation_error,
                sol.failures,
                sol.recovery_residual
            );
        }
    }
    println!(
        "{row}: ok {ok}/{trials} cap {capped} localmin {localmin} lowcost-fail {lowcost_fail} (limit-fails {lim_fail}) mean it {:.1}",
        its as f64 / trials as f64
    );
}

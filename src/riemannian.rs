//! Riemannian trust-region solver for the EDM completion cost of a
//! [`Graph`].
//!
//! The cost of a point set `P` (N × K) is
//!
//! ```text
//! f(P) = ½ Σ_Ω (‖p_u − p_v‖² − d̃_uv)²  +  ½ Σ_Ψ w_uv max(0, l_uv − ‖p_u − p_v‖²)²
//!      + ½ Σ_chiral (det[p1 − p0, p2 − p0, p3 − p0] − V)²
//! ```
//!
//! over the edge lists of the graph (Ω known distances, Ψ lower bounds whose
//! end points may be affine combinations of points), so cost, gradient and
//! Hessian-vector product are O(|E|·K).
//!
//! Two ways to treat the anchors ([`Anchors`]):
//! - **Fixed** (the default): anchor rows are constants at their known
//!   places, the free rows are optimised on the flat space R^{N_free×K}; no
//!   gauge symmetry is left.
//! - **Free** (the paper's): all rows are variables, anchor–anchor distances
//!   join Ω, and the problem lives on the quotient R_*^{N×K}/O(K) with
//!   translations projected out: the Riemannian Hessian is the Euclidean
//!   Hessian-vector product projected onto the horizontal space
//!   {ξ : Pᵀξ symmetric, Σ ξ_i = 0} through the K × K Sylvester equation
//!   (PᵀP)Ω + Ω(PᵀP) = PᵀZ − ZᵀP, solved from the eigen-decomposition of PᵀP.
//!   The caller aligns the anchors afterwards.
//!
//! The step is a trust-region step (Absil–Baker–Gallivan) with a truncated
//! conjugate-gradient inner solver (Steihaug–Toint), the retraction `P + ξ`.
//! It stops when the cost falls below `cost_tolerance`, the gradient norm
//! below `gradient_tolerance`, or the iteration or time budget is spent.
//! All buffers live in a [`Workspace`]; a solve allocates nothing.

use std::time::{Duration, Instant};

use nalgebra::{Matrix2, Matrix3};

use crate::graph::{Edge, Graph};

/// How the anchors (base, goal, obstacle points) are treated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Anchors {
    /// Anchors are constants; only free points move (flat manifold).
    #[default]
    Fixed,
    /// Anchors move too, on the quotient manifold; align them afterwards.
    Free,
}

/// Settings of the trust-region solver.
#[derive(Clone, Debug, PartialEq)]
pub struct TrustRegionSettings {
    /// Stop when the cost is below this (model units⁴). Default 1e-12.
    pub cost_tolerance: f64,
    /// Stop when the gradient norm is below this. Default 1e-12.
    pub gradient_tolerance: f64,
    /// Most outer iterations. Default 500.
    pub max_iterations: usize,
    /// Most inner (conjugate-gradient) iterations per outer iteration.
    /// Default 100.
    pub max_inner: usize,
    /// Wall-clock budget for one solve. Default none.
    pub time_budget: Option<Duration>,
    /// Initial trust-region radius (model units). Default 1.
    pub initial_radius: f64,
    /// Largest trust-region radius. Default 20.
    pub max_radius: f64,
    /// Smallest ratio of actual to predicted decrease at which a step is
    /// taken. Default 0.1.
    pub accept_ratio: f64,
    /// Factor on the radius after a poor step (ratio < 0.25). Default 0.25.
    pub shrink: f64,
    /// Factor on the radius after a good step (ratio > 0.75) that reached the
    /// boundary. Default 2.
    pub expand: f64,
    /// Inner stopping rule: stop when ‖r‖ ≤ ‖r₀‖·min(‖r₀‖^θ, κ); this is κ.
    /// Default 0.1.
    pub cg_kappa: f64,
    /// The θ of the inner stopping rule. Default 1.
    pub cg_theta: f64,
    /// Preconditioner of the inner solver (fixed anchors only; the trust
    /// region is then measured in the preconditioner's norm). Default none.
    pub preconditioner: Preconditioner,
    /// Isotropic share of each block-Jacobi block: a point's block is its
    /// Gauss–Newton block plus this times its mean eigenvalue (keeps the
    /// block positive definite where a point's edges are collinear). Default
    /// 1.
    pub preconditioner_shift: f64,
}

/// Preconditioner of the truncated conjugate-gradient inner solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Preconditioner {
    /// None: the trust region is Euclidean.
    None,
    /// The K × K diagonal blocks of the Gauss–Newton Hessian, one per point,
    /// shifted and normalised to unit mean eigenvalue.
    #[default]
    BlockJacobi,
}

impl Default for TrustRegionSettings {
    fn default() -> Self {
        TrustRegionSettings {
            cost_tolerance: 1e-12,
            gradient_tolerance: 1e-12,
            max_iterations: 500,
            max_inner: 100,
            time_budget: None,
            initial_radius: 1.0,
            max_radius: 20.0,
            accept_ratio: 0.1,
            shrink: 0.25,
            expand: 2.0,
            cg_kappa: 0.1,
            cg_theta: 1.0,
            preconditioner: Preconditioner::None,
            preconditioner_shift: 1.0,
        }
    }
}

/// Why a solve stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The cost fell below the tolerance.
    Cost,
    /// The gradient norm fell below the tolerance.
    Gradient,
    /// The iteration budget is spent.
    Iterations,
    /// The time budget is spent.
    Time,
}

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Final cost.
    pub cost: f64,
    /// Final gradient norm.
    pub gradient_norm: f64,
    /// Outer iterations taken.
    pub iterations: usize,
    /// Inner iterations, summed.
    pub inner_iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
    /// Final trust-region radius (to resume a solve where it stopped).
    pub radius: f64,
}

impl Report {
    /// The report of a solve that took no iteration (cost and gradient not
    /// evaluated: NaN), its trust region at `radius`.
    pub(crate) fn none(radius: f64) -> Report {
        Report {
            cost: f64::NAN,
            gradient_norm: f64::NAN,
            iterations: 0,
            inner_iterations: 0,
            stop: Stop::Iterations,
            radius,
        }
    }

    /// The report of a solve that went on as `next`: iterations of both,
    /// the rest from `next`.
    pub fn then(self, next: Report) -> Report {
        Report {
            iterations: self.iterations + next.iterations,
            inner_iterations: self.inner_iterations + next.inner_iterations,
            ..next
        }
    }
}

/// Buffers of the solver, sized for one graph.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    g: Vec<f64>,
    eta: Vec<f64>,
    h_eta: Vec<f64>,
    r: Vec<f64>,
    delta: Vec<f64>,
    h_delta: Vec<f64>,
    trial: Vec<f64>,
    mask: Vec<f64>,
    z: Vec<f64>,
    blocks: Vec<f64>,
    /// The Hessian's data at the current point.
    lin: Linearization,
}

/// What the Hessian needs of a point set, computed once per point and reused
/// by every Hessian-vector product there ([`Cost::linearize`], or with the
/// cost and gradient in one pass [`Cost::eval_linearized`]): for each known
/// distance and each active bound the difference vector and the residual,
/// the indices of the active bounds, and each chirality term's residual and
/// volume gradient.
#[derive(Clone, Debug, Default)]
pub struct Linearization {
    /// Bounds active at the point (violated: the only ones with a Hessian).
    active: Vec<u32>,
    /// `dim + 1` numbers per known distance, then per active bound: the
    /// difference of the two ends and the residual.
    terms: Vec<f64>,
    /// Per chirality term its residual and the gradient of the volume with
    /// respect to the simplex's points (`dim` of the 3 used).
    volumes: Vec<(f64, [[f64; 3]; 4])>,
}

impl Linearization {
    /// The indices of the bounds active at the linearised point.
    pub fn active(&self) -> &[u32] {
        &self.active
    }
}

impl Workspace {
    /// Buffers for a graph.
    pub fn new(graph: &Graph) -> Workspace {
        let mut ws = Workspace::default();
        ws.resize(graph);
        ws
    }

    fn resize(&mut self, graph: &Graph) {
        let n = graph.len() * graph.dim;
        for v in [
            &mut self.g,
            &mut self.eta,
            &mut self.h_eta,
            &mut self.r,
            &mut self.delta,
            &mut self.h_delta,
            &mut self.trial,
            &mut self.mask,
            &mut self.z,
        ] {
            v.resize(n, 0.0);
        }
        self.blocks.resize(n * graph.dim, 0.0);
    }
}

/// The cost of a graph, with the extra known distances of the free-anchor
/// variant.
#[derive(Clone, Copy)]
pub struct Cost<'a> {
    /// The graph.
    pub graph: &'a Graph,
    /// Extra known distances (anchor pairs, for [`Anchors::Free`]).
    pub extra: &'a [Edge],
}

#[inline]
fn sub<const K: usize>(x: &[f64], u: usize, v: usize) -> [f64; K] {
    // Point-wise views: one bounds check per point, not per coordinate.
    let (p, _) = x.as_chunks::<K>();
    let (a, b) = (&p[u], &p[v]);
    let mut d = [0.0; K];
    for c in 0..K {
        d[c] = a[c] - b[c];
    }
    d
}

#[inline]
fn dot<const K: usize>(a: &[f64; K], b: &[f64; K]) -> f64 {
    let mut s = 0.0;
    for c in 0..K {
        s += a[c] * b[c];
    }
    s
}

#[inline]
fn combo_at<const K: usize>(x: &[f64], c: &crate::graph::AffinePoint) -> [f64; K] {
    let (pts, _) = x.as_chunks::<K>();
    let mut p = [0.0; K];
    for (i, w) in c.terms() {
        let q = &pts[i];
        for k in 0..K {
            p[k] += w * q[k];
        }
    }
    p
}

/// A bound's difference vector at `x` and by how much it is violated
/// (`d2 − ‖d‖²`, positive where the bound is active).
#[inline]
fn violation<const K: usize>(x: &[f64], b: &crate::graph::Bound) -> ([f64; K], f64) {
    let pu = combo_at::<K>(x, &b.u);
    let pv = combo_at::<K>(x, &b.v);
    let mut d = [0.0; K];
    for c in 0..K {
        d[c] = pu[c] - pv[c];
    }
    (d, b.d2 - dot(&d, &d))
}

#[inline]
fn add_combo<const K: usize>(
    out: &mut [f64],
    c: &crate::graph::AffinePoint,
    v: &[f64; K],
    sign: f64,
) {
    let (pts, _) = out.as_chunks_mut::<K>();
    for (i, w) in c.terms() {
        let q = &mut pts[i];
        for k in 0..K {
            q[k] += sign * w * v[k];
        }
    }
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Gradient of the signed volume with respect to the simplex's points.
#[allow(clippy::needless_range_loop)]
fn det_grad<const K: usize>(x: &[f64], idx: &[u32; 4]) -> (f64, [[f64; K]; 4]) {
    let o = idx[0] as usize;
    let mut out = [[0.0; K]; 4];
    if K == 2 {
        let a = sub::<K>(x, idx[1] as usize, o);
        let b = sub::<K>(x, idx[2] as usize, o);
        let det = a[0] * b[1] - a[1] * b[0];
        out[1][0] = b[1];
        out[1][1] = -b[0];
        out[2][0] = -a[1];
        out[2][1] = a[0];
        for k in 0..K {
            out[0][k] = -(out[1][k] + out[2][k]);
        }
        (det, out)
    } else {
        let a3 = sub::<3>(x, idx[1] as usize, o);
        let b3 = sub::<3>(x, idx[2] as usize, o);
        let c3 = sub::<3>(x, idx[3] as usize, o);
        let bc = cross(&b3, &c3);
        let ca = cross(&c3, &a3);
        let ab = cross(&a3, &b3);
        let det = a3[0] * bc[0] + a3[1] * bc[1] + a3[2] * bc[2];
        for k in 0..3 {
            out[1][k] = bc[k];
            out[2][k] = ca[k];
            out[3][k] = ab[k];
            out[0][k] = -(bc[k] + ca[k] + ab[k]);
        }
        let mut o2 = [[0.0; K]; 4];
        for (r, row) in out.iter().enumerate() {
            o2[r][..K].copy_from_slice(&row[..K]);
        }
        (det, o2)
    }
}

impl Cost<'_> {
    /// Cost at `x`, and its Euclidean gradient into `g` (if given).
    pub fn eval(&self, x: &[f64], g: Option<&mut [f64]>) -> f64 {
        match self.graph.dim {
            2 => self.eval_k::<2>(x, g, None),
            _ => self.eval_k::<3>(x, g, None),
        }
    }

    /// Cost at `x`, its Euclidean gradient into `g` and [`Cost::linearize`]
    /// into `lin`, in one pass over the terms.
    pub fn eval_linearized(&self, x: &[f64], g: &mut [f64], lin: &mut Linearization) -> f64 {
        match self.graph.dim {
            2 => self.eval_k::<2>(x, Some(g), Some(lin)),
            _ => self.eval_k::<3>(x, Some(g), Some(lin)),
        }
    }

    /// Euclidean Hessian of the cost at `x` applied to `xi`, into `out`
    /// (allocates; many products at one point go through
    /// [`Cost::linearize`] and [`Cost::hess_vec_at`]).
    pub fn hess_vec(&self, x: &[f64], xi: &[f64], out: &mut [f64]) {
        let mut lin = Linearization::default();
        self.linearize(x, &mut lin);
        self.hess_vec_at(x, &lin, xi, out);
    }

    /// The data every Hessian-vector product at `x` shares, into `lin`.
    pub fn linearize(&self, x: &[f64], lin: &mut Linearization) {
        match self.graph.dim {
            2 => self.eval_k::<2>(x, None, Some(lin)),
            _ => self.eval_k::<3>(x, None, Some(lin)),
        };
    }

    /// Euclidean Hessian of the cost at `x` applied to `xi`, into `out`;
    /// `lin` is [`Cost::linearize`] at the same `x`.
    pub fn hess_vec_at(&self, x: &[f64], lin: &Linearization, xi: &[f64], out: &mut [f64]) {
        match self.graph.dim {
            2 => self.hess_k::<2>(x, lin, xi, out),
            _ => self.hess_k::<3>(x, lin, xi, out),
        }
    }

    /// Inverse block-Jacobi preconditioner at `x`: for every point its K × K
    /// Gauss–Newton block `G`, shifted to `G + shift·tr(G)/K·I`, scaled so
    /// that the mean eigenvalue over the variables is 1, inverted, into
    /// `blocks` (K² per point, row-major; zero where `mask` is zero).
    pub fn preconditioner(&self, x: &[f64], mask: &[f64], shift: f64, blocks: &mut [f64]) {
        match self.graph.dim {
            2 => self.precond_k::<2>(x, mask, shift, blocks),
            _ => self.precond_k::<3>(x, mask, shift, blocks),
        }
    }

    fn precond_k<const K: usize>(&self, x: &[f64], mask: &[f64], shift: f64, blocks: &mut [f64]) {
        blocks.fill(0.0);
        let kk = K * K;
        let add = |blocks: &mut [f64], i: usize, w2: f64, d: &[f64; K]| {
            let b = &mut blocks[i * kk..(i + 1) * kk];
            for a in 0..K {
                for c in 0..K {
                    b[a * K + c] += w2 * d[a] * d[c];
                }
            }
        };
        for e in self.graph.edges.iter().chain(self.extra) {
            let (u, v) = (e.u as usize, e.v as usize);
            let d = sub::<K>(x, u, v);
            add(blocks, u, 4.0, &d);
            add(blocks, v, 4.0, &d);
        }
        for b in &self.graph.bounds {
            let (d, r) = violation::<K>(x, b);
            if r > 0.0 {
                for (i, w) in b.u.terms().chain(b.v.terms()) {
                    add(blocks, i, 4.0 * b.weight * w * w, &d);
                }
            }
        }
        for ch in &self.graph.volumes {
            let (_, grad) = det_grad::<K>(x, &ch.idx);
            for (k, row) in grad.iter().enumerate().take(K + 1) {
                add(blocks, ch.idx[k] as usize, 1.0, row);
            }
        }
        let n = blocks.len() / kk;
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..n {
            if mask[i * K] == 0.0 {
                continue;
            }
            let b = &mut blocks[i * kk..(i + 1) * kk];
            let mean = (0..K).map(|a| b[a * K + a]).sum::<f64>() / K as f64;
            for a in 0..K {
                b[a * K + a] += shift * mean;
            }
            sum += (1.0 + shift) * mean;
            count += 1;
        }
        let scale = if count > 0 && sum > 0.0 {
            sum / count as f64
        } else {
            1.0
        };
        let floor = 1e-12 * scale;
        for i in 0..n {
            let b = &mut blocks[i * kk..(i + 1) * kk];
            if mask[i * K] == 0.0 {
                b.fill(0.0);
                continue;
            }
            for a in 0..K {
                b[a * K + a] += floor;
            }
            if K == 2 {
                let m = Matrix2::new(b[0], b[1], b[2], b[3]) / scale;
                let inv = m.try_inverse().unwrap_or_else(Matrix2::identity);
                b.copy_from_slice(&[inv[(0, 0)], inv[(0, 1)], inv[(1, 0)], inv[(1, 1)]]);
            } else {
                let m = Matrix3::new(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8]) / scale;
                let inv = m.try_inverse().unwrap_or_else(Matrix3::identity);
                for a in 0..3 {
                    for c in 0..3 {
                        b[a * 3 + c] = inv[(a, c)];
                    }
                }
            }
        }
    }

    /// Cost at `x`; with `g` its gradient, with `lin` the Hessian's data.
    fn eval_k<const K: usize>(
        &self,
        x: &[f64],
        mut g: Option<&mut [f64]>,
        mut lin: Option<&mut Linearization>,
    ) -> f64 {
        if let Some(g) = g.as_deref_mut() {
            g.fill(0.0);
        }
        if let Some(lin) = lin.as_deref_mut() {
            lin.active.clear();
            lin.terms.clear();
            lin.volumes.clear();
        }
        let mut f = 0.0;
        for e in self.graph.edges.iter().chain(self.extra) {
            let (u, v) = (e.u as usize, e.v as usize);
            let d = sub::<K>(x, u, v);
            let r = dot(&d, &d) - e.d2;
            f += 0.5 * r * r;
            if let Some(lin) = lin.as_deref_mut() {
                lin.terms.extend_from_slice(&d);
                lin.terms.push(r);
            }
            if let Some(g) = g.as_deref_mut() {
                let (gp, _) = g.as_chunks_mut::<K>();
                for c in 0..K {
                    gp[u][c] += 2.0 * r * d[c];
                }
                for c in 0..K {
                    gp[v][c] -= 2.0 * r * d[c];
                }
            }
        }
        for (i, b) in self.graph.bounds.iter().enumerate() {
            let (d, r) = violation::<K>(x, b);
            if r > 0.0 {
                f += 0.5 * b.weight * r * r;
                if let Some(lin) = lin.as_deref_mut() {
                    lin.active.push(i as u32);
                    lin.terms.extend_from_slice(&d);
                    lin.terms.push(r);
                }
                if let Some(g) = g.as_deref_mut() {
                    let mut gd = [0.0; K];
                    for c in 0..K {
                        gd[c] = -2.0 * b.weight * r * d[c];
                    }
                    add_combo(g, &b.u, &gd, 1.0);
                    add_combo(g, &b.v, &gd, -1.0);
                }
            }
        }
        for ch in &self.graph.volumes {
            let (det, grad) = det_grad::<K>(x, &ch.idx);
            let r = det - ch.vol;
            f += 0.5 * r * r;
            if let Some(lin) = lin.as_deref_mut() {
                let mut rows = [[0.0; 3]; 4];
                for (row, g) in rows.iter_mut().zip(&grad) {
                    row[..K].copy_from_slice(g);
                }
                lin.volumes.push((r, rows));
            }
            if let Some(g) = g.as_deref_mut() {
                let (gp, _) = g.as_chunks_mut::<K>();
                for (k, row) in grad.iter().enumerate().take(K + 1) {
                    let p = &mut gp[ch.idx[k] as usize];
                    for c in 0..K {
                        p[c] += r * row[c];
                    }
                }
            }
        }
        f
    }

    #[allow(clippy::needless_range_loop)]
    fn hess_k<const K: usize>(&self, x: &[f64], lin: &Linearization, xi: &[f64], out: &mut [f64]) {
        debug_assert_eq!(
            lin.volumes.len(),
            self.graph.volumes.len(),
            "linearised for another graph"
        );
        out.fill(0.0);
        let edges = self.graph.edges.len() + self.extra.len();
        let (known, bounds) = lin.terms.split_at(edges * (K + 1));
        let (out_p, _) = out.as_chunks_mut::<K>();
        for (e, t) in self
            .graph
            .edges
            .iter()
            .chain(self.extra)
            .zip(known.chunks_exact(K + 1))
        {
            let (u, v) = (e.u as usize, e.v as usize);
            let s = sub::<K>(xi, u, v);
            let (d, r) = (&t[..K], t[K]);
            let mut ds = 0.0;
            for c in 0..K {
                ds += d[c] * s[c];
            }
            let mut h = [0.0; K];
            for c in 0..K {
                h[c] = 4.0 * ds * d[c] + 2.0 * r * s[c];
            }
            for c in 0..K {
                out_p[u][c] += h[c];
            }
            for c in 0..K {
                out_p[v][c] -= h[c];
            }
        }
        for (&i, t) in lin.active.iter().zip(bounds.chunks_exact(K + 1)) {
            let b = &self.graph.bounds[i as usize];
            let su = combo_at::<K>(xi, &b.u);
            let sv = combo_at::<K>(xi, &b.v);
            let (d, r) = (&t[..K], t[K]);
            let mut ds = 0.0;
            let mut s = [0.0; K];
            for c in 0..K {
                s[c] = su[c] - sv[c];
                ds += d[c] * s[c];
            }
            let mut h = [0.0; K];
            for c in 0..K {
                h[c] = b.weight * (4.0 * ds * d[c] - 2.0 * r * s[c]);
            }
            add_combo(out, &b.u, &h, 1.0);
            add_combo(out, &b.v, &h, -1.0);
        }
        for (ch, &(r, grad)) in self.graph.volumes.iter().zip(&lin.volumes) {
            let (xi_p, _) = xi.as_chunks::<K>();
            let mut dd = 0.0;
            for (k, row) in grad.iter().enumerate().take(K + 1) {
                let p = &xi_p[ch.idx[k] as usize];
                for c in 0..K {
                    dd += row[c] * p[c];
                }
            }
            // Second derivative of the determinant along xi.
            let o = ch.idx[0] as usize;
            let mut second = [[0.0; K]; 4];
            if K == 2 {
                let sa = sub::<K>(xi, ch.idx[1] as usize, o);
                let sb = sub::<K>(xi, ch.idx[2] as usize, o);
                second[1][0] = sb[1];
                second[1][1] = -sb[0];
                second[2][0] = -sa[1];
                second[2][1] = sa[0];
            } else {
                let a = sub::<3>(x, ch.idx[1] as usize, o);
                let b = sub::<3>(x, ch.idx[2] as usize, o);
                let c = sub::<3>(x, ch.idx[3] as usize, o);
                let sa = sub::<3>(xi, ch.idx[1] as usize, o);
                let sb = sub::<3>(xi, ch.idx[2] as usize, o);
                let sc = sub::<3>(xi, ch.idx[3] as usize, o);
                let t1 = cross(&sb, &c);
                let t1b = cross(&b, &sc);
                let t2 = cross(&sc, &a);
                let t2b = cross(&c, &sa);
                let t3 = cross(&sa, &b);
                let t3b = cross(&a, &sb);
                for k in 0..K {
                    second[1][k] = t1[k] + t1b[k];
                    second[2][k] = t2[k] + t2b[k];
                    second[3][k] = t3[k] + t3b[k];
                }
            }
            for k in 0..K {
                second[0][k] = -(second[1][k] + second[2][k] + second[3][k]);
            }
            let (out_p, _) = out.as_chunks_mut::<K>();
            for (k, (row, srow)) in grad.iter().zip(&second).enumerate().take(K + 1) {
                let p = &mut out_p[ch.idx[k] as usize];
                for c in 0..K {
                    p[c] += dd * row[c] + r * srow[c];
                }
            }
        }
    }
}

/// `z = M⁻¹ r` for block-diagonal `M⁻¹` (K² per point, row-major).
fn apply_blocks(dim: usize, blocks: &[f64], r: &[f64], z: &mut [f64]) {
    let kk = dim * dim;
    for ((zi, ri), b) in z
        .chunks_exact_mut(dim)
        .zip(r.chunks_exact(dim))
        .zip(blocks.chunks_exact(kk))
    {
        for a in 0..dim {
            let mut s = 0.0;
            for c in 0..dim {
                s += b[a * dim + c] * ri[c];
            }
            zi[a] = s;
        }
    }
}

fn vdot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Projects `z` onto the horizontal space at `x` (free-anchor variant):
/// removes its mean (translation) and its vertical part `xΩ`, Ω skew.
fn horizontal(dim: usize, x: &[f64], z: &mut [f64]) {
    let n = x.len() / dim;
    let mut mean = [0.0; 3];
    for i in 0..n {
        for c in 0..dim {
            mean[c] += z[i * dim + c];
        }
    }
    for i in 0..n {
        for c in 0..dim {
            z[i * dim + c] -= mean[c] / n as f64;
        }
    }
    if dim == 2 {
        let mut yty = Matrix2::<f64>::zeros();
        let mut m = Matrix2::<f64>::zeros();
        for i in 0..n {
            for a in 0..2 {
                for b in 0..2 {
                    yty[(a, b)] += x[i * 2 + a] * x[i * 2 + b];
                    m[(a, b)] += x[i * 2 + a] * z[i * 2 + b] - z[i * 2 + a] * x[i * 2 + b];
                }
            }
        }
        // Ω skew: Ω = [[0, w], [−w, 0]]; (YᵀY)Ω + Ω(YᵀY) = tr(YᵀY)·Ω in 2-D.
        let tr = yty.trace();
        if tr > 0.0 {
            let w = m[(0, 1)] / tr;
            for i in 0..n {
                let (y0, y1) = (x[i * 2], x[i * 2 + 1]);
                z[i * 2] -= -w * y1;
                z[i * 2 + 1] -= w * y0;
            }
        }
    } else {
        let mut yty = Matrix3::<f64>::zeros();
        let mut m = Matrix3::<f64>::zeros();
        for i in 0..n {
            for a in 0..3 {
                for b in 0..3 {
                    yty[(a, b)] += x[i * 3 + a] * x[i * 3 + b];
                    m[(a, b)] += x[i * 3 + a] * z[i * 3 + b] - z[i * 3 + a] * x[i * 3 + b];
                }
            }
        }
        let eig = yty.symmetric_eigen();
        let u = eig.eigenvectors;
        let mp = u.transpose() * m * u;
        let mut om = Matrix3::<f64>::zeros();
        for a in 0..3 {
            for b in 0..3 {
                let s = eig.eigenvalues[a] + eig.eigenvalues[b];
                if s > 1e-14 {
                    om[(a, b)] = mp[(a, b)] / s;
                }
            }
        }
        let om = u * om * u.transpose();
        for i in 0..n {
            let y = [x[i * 3], x[i * 3 + 1], x[i * 3 + 2]];
            for b in 0..3 {
                let mut s = 0.0;
                for a in 0..3 {
                    s += y[a] * om[(a, b)];
                }
                z[i * 3 + b] -= s;
            }
        }
    }
}

/// Minimises the cost from the point set `x` (model units, `dim` per point),
/// in place.
pub fn solve(
    cost: &Cost<'_>,
    anchors: Anchors,
    x: &mut [f64],
    ws: &mut Workspace,
    settings: &TrustRegionSettings,
) -> Report {
    let graph = cost.graph;
    let dim = graph.dim;
    ws.resize(graph);
    let start = Instant::now();
    // Mask: 1 on variables, 0 on constants.
    for (i, p) in graph.points.iter().enumerate() {
        let m = if anchors == Anchors::Fixed && p.anchor.is_some() {
            0.0
        } else {
            1.0
        };
        ws.mask[i * dim..(i + 1) * dim].fill(m);
    }
    if anchors == Anchors::Free {
        // Centre the points: translations are projected out.
        let n = graph.len();
        let mut mean = [0.0; 3];
        for i in 0..n {
            for c in 0..dim {
                mean[c] += x[i * dim + c] / n as f64;
            }
        }
        for i in 0..n {
            for c in 0..dim {
                x[i * dim + c] -= mean[c];
            }
        }
    }
    let project = |x: &[f64], z: &mut [f64], mask: &[f64]| {
        for (zi, m) in z.iter_mut().zip(mask) {
            *zi *= m;
        }
        if anchors == Anchors::Free {
            horizontal(dim, x, z);
        }
    };

    let mut radius = settings.initial_radius;
    let mut f = cost.eval_linearized(x, &mut ws.g, &mut ws.lin);
    project(x, &mut ws.g, &ws.mask);
    let mut gnorm = vdot(&ws.g, &ws.g).sqrt();
    let mut iterations = 0;
    let mut inner_total = 0;
    let stop = loop {
        if f <= settings.cost_tolerance {
            break Stop::Cost;
        }
        if gnorm <= settings.gradient_tolerance {
            break Stop::Gradient;
        }
        if iterations >= settings.max_iterations {
            break Stop::Iterations;
        }
        if settings.time_budget.is_some_and(|t| start.elapsed() >= t) {
            break Stop::Time;
        }
        iterations += 1;

        // Truncated CG (Steihaug–Toint) on the model g·η + ½ η·Hη, the trust
        // region ‖η‖_M ≤ Δ in the preconditioner's norm.
        let precondition =
            settings.preconditioner == Preconditioner::BlockJacobi && anchors == Anchors::Fixed;
        if precondition {
            cost.preconditioner(x, &ws.mask, settings.preconditioner_shift, &mut ws.blocks);
        }
        ws.eta.fill(0.0);
        ws.h_eta.fill(0.0);
        ws.r.copy_from_slice(&ws.g);
        // Without a preconditioner z = r: r itself serves, and zᵀr = rᵀr.
        let rr0 = vdot(&ws.r, &ws.r);
        let mut z_r = if precondition {
            apply_blocks(dim, &ws.blocks, &ws.r, &mut ws.z);
            vdot(&ws.z, &ws.r)
        } else {
            rr0
        };
        let norm_r0 = rr0.sqrt();
        let z = if precondition { &ws.z } else { &ws.r };
        for (d, z) in ws.delta.iter_mut().zip(z) {
            *d = -z;
        }
        let (mut e_pe, mut e_pd, mut d_pd) = (0.0, 0.0, z_r);
        let mut on_boundary = false;
        for _ in 0..settings.max_inner {
            inner_total += 1;
            cost.hess_vec_at(x, &ws.lin, &ws.delta, &mut ws.h_delta);
            project(x, &mut ws.h_delta, &ws.mask);
            let d_hd = vdot(&ws.delta, &ws.h_delta);
            let alpha = z_r / d_hd;
            let e_pe_new = e_pe + 2.0 * alpha * e_pd + alpha * alpha * d_pd;
            if d_hd <= 0.0 || e_pe_new >= radius * radius {
                let tau = (-e_pd
                    + (e_pd * e_pd + d_pd * (radius * radius - e_pe))
                        .max(0.0)
                        .sqrt())
                    / d_pd;
                axpy(&mut ws.eta, tau, &ws.delta);
                axpy(&mut ws.h_eta, tau, &ws.h_delta);
                on_boundary = true;
                break;
            }
            e_pe = e_pe_new;
            axpy(&mut ws.eta, alpha, &ws.delta);
            axpy(&mut ws.h_eta, alpha, &ws.h_delta);
            axpy(&mut ws.r, alpha, &ws.h_delta);
            let rr = vdot(&ws.r, &ws.r);
            let norm_r = rr.sqrt();
            if norm_r <= norm_r0 * norm_r0.powf(settings.cg_theta).min(settings.cg_kappa) {
                break;
            }
            let z_r_new = if precondition {
                apply_blocks(dim, &ws.blocks, &ws.r, &mut ws.z);
                vdot(&ws.z, &ws.r)
            } else {
                rr
            };
            let beta = z_r_new / z_r;
            z_r = z_r_new;
            let z = if precondition { &ws.z } else { &ws.r };
            for (d, z) in ws.delta.iter_mut().zip(z) {
                *d = -z + beta * *d;
            }
            e_pd = beta * (e_pd + alpha * d_pd);
            d_pd = z_r + beta * beta * d_pd;
        }

        // Retraction and ratio test.
        for ((t, xi), e) in ws.trial.iter_mut().zip(x.iter()).zip(&ws.eta) {
            *t = xi + e;
        }
        let f_trial = cost.eval(&ws.trial, None);
        let model = -(vdot(&ws.g, &ws.eta) + 0.5 * vdot(&ws.eta, &ws.h_eta));
        let rho = if model > 0.0 {
            (f - f_trial) / model
        } else if f_trial < f {
            1.0
        } else {
            -1.0
        };
        if rho < 0.25 {
            radius *= settings.shrink;
        } else if rho > 0.75 && on_boundary {
            radius = (settings.expand * radius).min(settings.max_radius);
        }
        if rho > settings.accept_ratio {
            x.copy_from_slice(&ws.trial);
            f = cost.eval_linearized(x, &mut ws.g, &mut ws.lin);
            project(x, &mut ws.g, &ws.mask);
            gnorm = vdot(&ws.g, &ws.g).sqrt();
        }
        if radius < 1e-14 {
            break Stop::Gradient;
        }
    };
    Report {
        cost: f,
        gradient_norm: gnorm,
        iterations,
        inner_iterations: inner_total,
        stop,
        radius,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::goal::GoalKind;
    use crate::graph::GraphSettings;
    use crate::robot::Chain;

    /// Gradient and Hessian-vector product against central differences, with
    /// weighted limit hinges active.
    #[test]
    fn derivatives_match_finite_differences() {
        for chain in [Chain::planar(6), Chain::spherical(6)] {
            let mut chain = chain;
            let w = vec![0.3; chain.limitable_joints()];
            chain.set_symmetric_limits(&w);
            let graph = Graph::new(&chain, GoalKind::Pose, &[], &GraphSettings::default());
            assert!(!graph.bounds.is_empty());
            let n = graph.len() * graph.dim;
            let x: Vec<f64> = (0..n)
                .map(|i| ((i * 7919 % 13) as f64) / 5.0 - 1.0)
                .collect();
            let xi: Vec<f64> = (0..n).map(|i| ((i * 31 % 7) as f64) / 3.0 - 1.0).collect();
            let cost = Cost {
                graph: &graph,
                extra: &[],
            };
            let mut g = vec![0.0; n];
            cost.eval(&x, Some(&mut g));
            let h = 1e-6;
            let at = |s: f64| {
                x.iter()
                    .zip(&xi)
                    .map(|(a, b)| a + s * b)
                    .collect::<Vec<f64>>()
            };
            let fd = (cost.eval(&at(h), None) - cost.eval(&at(-h), None)) / (2.0 * h);
            let an = vdot(&g, &xi);
            assert!(
                (fd - an).abs() <= 1e-6 * an.abs().max(1.0),
                "gradient {fd} vs {an}"
            );
            let (mut gp, mut gm, mut hv) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            cost.eval(&at(h), Some(&mut gp));
            cost.eval(&at(-h), Some(&mut gm));
            cost.hess_vec(&x, &xi, &mut hv);
            let scale = hv.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                let fdh = (gp[i] - gm[i]) / (2.0 * h);
                assert!(
                    (fdh - hv[i]).abs() <= 1e-5 * scale,
                    "hessian row {i}: {fdh} vs {}",
                    hv[i]
                );
            }
        }
    }
}

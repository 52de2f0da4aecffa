//! The distance graph: a robot, a goal and obstacles as points with known
//! distances (Ω), lower-bounded distances (Ψ) and chirality terms.
//!
//! Every *body* of the chain (the rigid part between two joints) carries
//! points. A revolute joint contributes two points on its axis, `p` at the
//! joint origin and `q` a length ℓ along the axis; both lie on the bodies before
//! and after the joint, so all distances among the axis points of one body are
//! known whatever the angles. Built-in `planar-N` and `spherical-N` chains
//! contribute their joint centres instead (the paper's model).
//!
//! Within a body, a *frame* of up to K + 1 affinely independent points carries
//! the body: every other point of the body is tied to the frame by known
//! distances, and points that only bounds need (joint-limit points, points
//! sampled along link capsules for obstacles) are affine combinations of the
//! frame points ([`AffinePoint`]), so they cost no variables. A body whose points do
//! not lie in one plane (a line in 2-D) gets a chirality term on its frame
//! simplex, fixing its handedness so that a mirrored body cannot reach zero
//! cost (DESIGN §2).
//!
//! Joint limits `[lo, hi]` become one lower bound each (DESIGN §3): a point
//! `b` of the child body is placed opposite a point `a` of the parent body at
//! θ = (lo + hi)/2, so that `‖a − b‖² ≥ d²(hi)` holds exactly for
//! `lo ≤ θ ≤ hi`. Obstacles are anchors; points sampled along each link's
//! bounding capsule keep a distance of at least obstacle radius + link radius
//! + margin, inflated so that clear samples imply a clear segment.
//!
//! All coordinates are in *model units*: metres divided by [`Graph::scale`],
//! so tolerances do not depend on the robot's size.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use crate::goal::{Goal, GoalKind};
use crate::robot::{Chain, ChainKind};

/// Most segments a link capsule is cut into for its obstacle bounds. A
/// longer capsule gets longer segments, and its bounds grow to keep clear
/// samples a clear segment (the model is then more cautious; parry stays
/// exact), so the graph's size does not grow with the robot's.
pub const MAX_CAPSULE_SAMPLES: usize = 64;

/// A sphere in the distance model (base frame, metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Point3<f64>,
    /// Radius.
    pub radius: f64,
}

/// Settings of the point model.
#[derive(Clone, Debug, PartialEq)]
pub struct GraphSettings {
    /// Length ℓ between the two points on a joint axis, metres; `None` (the
    /// default) picks the chain's reach divided by its number of joints.
    pub axis_length: Option<f64>,
    /// Extra clearance added to every obstacle bound, metres (the solver adds
    /// its margin). Default 0.
    pub margin: f64,
    /// Spacing of the points sampled along link capsules, as a fraction of the
    /// smallest obstacle radius. Default 0.5.
    pub sample_spacing: f64,
    /// Weight of the joint-limit hinge terms relative to the known distances:
    /// light terms let the chain pass near its limits on the way and still
    /// hold them at the solution (`docs/method.md` has the measurements).
    /// Default 0.4.
    pub limit_weight: f64,
    /// Distance from the axis (model units) of the parent point of a
    /// revolute joint-limit bound where no existing point pair serves: a
    /// virtual point there, so every limit has the same lever. An existing
    /// pair serves only if the geometric mean of its two distances from the
    /// axis is at least this. `None` uses any existing pair, else the parent
    /// point farthest from the axis. Default 1.
    pub limit_lever: Option<f64>,
    /// Skip the search for an existing point pair opposite at the middle of a
    /// joint's limits, so every revolute limit uses virtual points (a switch
    /// for tests of the virtual-point path; off by default).
    pub limit_virtual_only: bool,
}

impl Default for GraphSettings {
    fn default() -> Self {
        GraphSettings {
            axis_length: None,
            margin: 0.0,
            sample_spacing: 0.5,
            limit_weight: 0.4,
            limit_lever: Some(1.0),
            limit_virtual_only: false,
        }
    }
}

/// A known squared distance between two points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// First point.
    pub u: u32,
    /// Second point.
    pub v: u32,
    /// Squared distance, model units.
    pub d2: f64,
}

/// An affine combination `Σ w_i p_{idx_i}` of up to four points (weights sum
/// to 1): a point rigid on a body, expressed through the body's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AffinePoint {
    /// Number of terms used.
    pub len: u8,
    /// Point indices.
    pub idx: [u32; 4],
    /// Weights.
    pub w: [f64; 4],
}

impl AffinePoint {
    /// The point itself.
    pub fn point(i: u32) -> AffinePoint {
        AffinePoint {
            len: 1,
            idx: [i, 0, 0, 0],
            w: [1.0, 0.0, 0.0, 0.0],
        }
    }

    /// The terms in use.
    pub fn terms(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.len as usize).map(|k| (self.idx[k] as usize, self.w[k]))
    }
}

/// A lower bound `‖u − v‖² ≥ d2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// First point.
    pub u: AffinePoint,
    /// Second point.
    pub v: AffinePoint,
    /// Squared lower bound, model units.
    pub d2: f64,
    /// What the bound is for.
    pub kind: BoundKind,
    /// Weight of the bound's hinge term in the cost.
    pub weight: f64,
}

/// What a [`Bound`] encodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundKind {
    /// The limits of joint `i`.
    Limit(usize),
    /// Clearance from obstacle sphere `i`.
    Obstacle(usize),
}

/// A signed-volume term: `det[p1 − p0, p2 − p0, p3 − p0]` (2-D: the first
/// three) must equal `vol`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignedVolume {
    /// The simplex's points.
    pub idx: [u32; 4],
    /// Its signed volume (area in 2-D), model units.
    pub vol: f64,
}

/// Where an anchored point sits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnchorSource {
    /// Fixed in the base frame (base points, obstacles), model units.
    Fixed(Vector3<f64>),
    /// Fixed in the tip body's frame (pose goals), model units.
    TipBody(Vector3<f64>),
    /// At the goal position.
    GoalPosition,
    /// Behind the goal position along the aim direction, by this many model
    /// units.
    AimBack(f64),
    /// Ahead of the goal position along the aim direction, by this many
    /// model units.
    AimAhead(f64),
}

/// One point of the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointInfo {
    /// The body whose frame `local` is given in.
    pub body: usize,
    /// Position in that body's frame, model units.
    pub local: Vector3<f64>,
    /// Where the point is anchored, if it is.
    pub anchor: Option<AnchorSource>,
    /// A frame point whose handedness is free (it stiffens a flat body and
    /// carries no angle: recovery skips it).
    pub stiffener: bool,
}

/// The distance graph of a chain for one kind of goal (see the module docs).
#[derive(Clone, Debug)]
pub struct Graph {
    /// Dimension K of the points (2 for planar chains, else 3).
    pub dim: usize,
    /// Metres per model unit.
    pub scale: f64,
    /// Goal kind the graph is built for.
    pub goal_kind: GoalKind,
    /// The points.
    pub points: Vec<PointInfo>,
    /// Known distances between points that are not both anchors.
    pub edges: Vec<Edge>,
    /// Lower bounds.
    pub bounds: Vec<Bound>,
    /// Chirality terms.
    pub volumes: Vec<SignedVolume>,
    /// For each body, its points and their positions in the body frame.
    pub bodies: Vec<Vec<(u32, Vector3<f64>)>>,
    /// Obstacle spheres in the model (metres), in anchor order.
    pub spheres: Vec<Sphere>,
}

/// A point a bound needs before the frames are known.
#[derive(Clone, Copy)]
enum Ref {
    Real(u32),
    Virtual(usize, Vector3<f64>),
}

struct Builder {
    dim: usize,
    points: Vec<PointInfo>,
    bodies: Vec<Vec<(u32, Vector3<f64>)>>,
    virtuals: Vec<Vec<Vector3<f64>>>,
    bounds: Vec<(Ref, Ref, f64, BoundKind)>,
}

const SAME: f64 = 1e-9;

/// Distance (model units) below which points count as lying in the span of
/// a body's frame.
const FRAME_TOL: f64 = 1e-3;

impl Builder {
    fn flat(&self, v: Vector3<f64>) -> Vector3<f64> {
        if self.dim == 2 {
            Vector3::new(v.x, v.y, 0.0)
        } else {
            v
        }
    }

    /// The point of `body` at `local`, reusing one already there.
    fn member(&mut self, body: usize, local: Vector3<f64>) -> u32 {
        let local = self.flat(local);
        if let Some(&(i, _)) = self.bodies[body]
            .iter()
            .find(|(_, l)| (l - local).norm() < SAME)
        {
            return i;
        }
        let i = self.points.len() as u32;
        self.points.push(PointInfo {
            body,
            local,
            anchor: None,
            stiffener: false,
        });
        self.bodies[body].push((i, local));
        i
    }

    /// Makes point `i` (already in some body) a member of `body` at `local`.
    fn share(&mut self, i: u32, body: usize, local: Vector3<f64>) {
        let local = self.flat(local);
        if !self.bodies[body].iter().any(|&(j, _)| j == i) {
            self.bodies[body].push((i, local));
        }
    }
}

/// Greedy affinely independent subset of `pts` (indices into it), at most
/// `dim + 1` of them.
fn frame_of(pts: &[Vector3<f64>], dim: usize, tol: f64) -> Vec<usize> {
    let mut frame: Vec<usize> = Vec::new();
    let mut basis: Vec<Vector3<f64>> = Vec::new();
    for (k, p) in pts.iter().enumerate() {
        if frame.is_empty() {
            frame.push(k);
            continue;
        }
        if frame.len() > dim {
            break;
        }
        let mut r = p - pts[frame[0]];
        for b in &basis {
            r -= b * b.dot(&r);
        }
        if r.norm() > tol {
            basis.push(r.normalize());
            frame.push(k);
        }
    }
    frame
}

/// Distance of `p` from the affine span of `frame`.
fn off_span(p: &Vector3<f64>, frame: &[Vector3<f64>]) -> Vector3<f64> {
    let mut r = p - frame[0];
    let mut basis: Vec<Vector3<f64>> = Vec::new();
    for f in &frame[1..] {
        let mut b = f - frame[0];
        for e in &basis {
            b -= e * e.dot(&b);
        }
        if b.norm() > 0.0 {
            basis.push(b.normalize());
        }
    }
    for b in &basis {
        r -= b * b.dot(&r);
    }
    r
}

/// A unit vector normal to the span of `frame` (fewer than `dim + 1`
/// points), towards `hint` when given.
fn normal_to(frame: &[Vector3<f64>], dim: usize, hint: Option<Vector3<f64>>) -> Vector3<f64> {
    if let Some(h) = hint {
        return h.normalize();
    }
    let mut basis: Vec<Vector3<f64>> = Vec::new();
    for f in &frame[1..] {
        let mut e = f - frame[0];
        for b in &basis {
            e -= b * b.dot(&e);
        }
        if e.norm() > 0.0 {
            basis.push(e.normalize());
        }
    }
    let candidates: &[Vector3<f64>] = if dim == 2 {
        &[Vector3::new(0.0, 1.0, 0.0), Vector3::new(1.0, 0.0, 0.0)]
    } else {
        &[
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
        ]
    };
    let mut best = candidates[0];
    let mut best_norm = -1.0;
    for c in candidates {
        let mut r = *c;
        for b in &basis {
            r -= b * b.dot(&r);
        }
        if r.norm() > best_norm {
            best_norm = r.norm();
            best = r;
        }
    }
    best.normalize()
}

/// Weights of `p` as an affine combination of `frame` (exact when `p` lies in
/// the frame's span).
fn weights(p: &Vector3<f64>, frame: &[Vector3<f64>], dim: usize) -> [f64; 4] {
    let m = frame.len() - 1;
    let mut w = [0.0; 4];
    if m == 0 {
        w[0] = 1.0;
        return w;
    }
    // Least squares on the edge vectors: E c = p − f0.
    let mut e = nalgebra::DMatrix::zeros(dim, m);
    for k in 0..m {
        let d = frame[k + 1] - frame[0];
        for r in 0..dim {
            e[(r, k)] = d[r];
        }
    }
    let rhs = nalgebra::DVector::from_iterator(dim, (p - frame[0]).iter().take(dim).copied());
    let c = e
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .unwrap_or_else(|_| nalgebra::DVector::zeros(m));
    let mut sum = 0.0;
    for k in 0..m {
        w[k + 1] = c[k];
        sum += c[k];
    }
    w[0] = 1.0 - sum;
    w
}

fn det(dim: usize, a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, o: &Vector3<f64>) -> f64 {
    let (a, b, c) = (a - o, b - o, c - o);
    if dim == 2 {
        a.x * b.y - a.y * b.x
    } else {
        a.dot(&b.cross(&c))
    }
}

impl Graph {
    /// Builds the graph of `chain` for goals of `kind`, with obstacle spheres.
    pub fn new(
        chain: &Chain,
        kind: GoalKind,
        spheres: &[Sphere],
        settings: &GraphSettings,
    ) -> Graph {
        let n = chain.dof();
        let dim = if chain.kind == ChainKind::Planar {
            2
        } else {
            3
        };
        let scale = match chain.kind {
            ChainKind::Arm => settings
                .axis_length
                .unwrap_or_else(|| (chain.reach() / n as f64).max(0.05)),
            _ => 1.0,
        };
        let inv = 1.0 / scale;
        let axis_points = chain.kind == ChainKind::Arm;
        let mut b = Builder {
            dim,
            points: Vec::new(),
            bodies: vec![Vec::new(); n + 1],
            virtuals: vec![Vec::new(); n + 1],
            bounds: Vec::new(),
        };

        // Axis (or centre) points, each on the bodies before and after its joint.
        for (j, joint) in chain.joints.iter().enumerate() {
            let o = joint.origin.translation.vector * inv;
            let p = b.member(j, o);
            b.share(p, j + 1, Vector3::zeros());
            if axis_points {
                let dir = joint.origin.rotation * joint.axis.into_inner();
                let q = b.member(j, o + dir);
                b.share(q, j + 1, joint.axis.into_inner());
            }
        }
        // Base points: fixing the base frame, and giving joint 0 a parent point.
        let base_points: Vec<Vector3<f64>> = match chain.kind {
            ChainKind::Arm => vec![Vector3::zeros(), Vector3::x(), Vector3::y()],
            ChainKind::Planar => vec![-Vector3::x()],
            ChainKind::Spherical => vec![-Vector3::z()],
        };
        for l in base_points {
            b.member(0, l);
        }
        for &(i, _) in &b.bodies[0].clone() {
            b.points[i as usize].anchor = Some(AnchorSource::Fixed(b.points[i as usize].local));
        }
        // Goal anchors.
        let tip_local = chain.tip.translation.vector * inv;
        match kind {
            GoalKind::Pose => {
                for &(i, l) in &b.bodies[n].clone() {
                    b.points[i as usize].anchor = Some(AnchorSource::TipBody(l));
                }
            }
            GoalKind::Position => {
                let t = b.member(n, tip_local);
                b.points[t as usize].anchor = Some(AnchorSource::GoalPosition);
            }
            GoalKind::Aim if chain.kind == ChainKind::Spherical => {
                let t = b.member(n, tip_local);
                b.points[t as usize].anchor = Some(AnchorSource::GoalPosition);
                // The tip body's origin lies behind the tip along the aim.
                let back = b.member(n, Vector3::zeros());
                b.points[back as usize].anchor = Some(AnchorSource::AimBack(tip_local.norm()));
            }
            GoalKind::Aim => {
                let t = b.member(n, tip_local);
                b.points[t as usize].anchor = Some(AnchorSource::GoalPosition);
                // A point ahead of the tip on its z axis (wherever the tip
                // frame sits on the body), ahead of the goal along the aim.
                let ahead = if tip_local.norm() > 0.05 {
                    tip_local.norm()
                } else {
                    1.0
                };
                let z = chain.tip.rotation * Vector3::z();
                let a = b.member(n, tip_local + z * ahead);
                b.points[a as usize].anchor = Some(AnchorSource::AimAhead(ahead));
            }
        }
        // Planar chains also carry their tip point for position goals.
        if chain.kind != ChainKind::Arm && kind == GoalKind::Pose {
            let t = b.member(n, tip_local);
            b.points[t as usize].anchor = Some(AnchorSource::TipBody(b.flat(tip_local)));
        }

        // Joint limits.
        for (j, joint) in chain.joints.iter().enumerate() {
            let Some(lim) = joint.limits else { continue };
            if lim.width() >= 2.0 * std::f64::consts::PI - 1e-9 {
                continue;
            }
            if chain.kind == ChainKind::Spherical {
                if j % 2 == 1 {
                    limit_spherical(&mut b, j, lim.lower.abs().max(lim.upper.abs()));
                }
                continue;
            }
            limit_revolute(&mut b, chain, j, lim.mid(), lim.upper, inv, settings);
        }

        // Obstacles: anchors, and bounds on points along each link's capsules.
        let mut sphere_points = Vec::new();
        for s in spheres {
            let c = b.flat(s.center.coords * inv);
            let i = b.points.len() as u32;
            b.points.push(PointInfo {
                body: 0,
                local: c,
                anchor: Some(AnchorSource::Fixed(c)),
                stiffener: false,
            });
            sphere_points.push(i);
        }
        if !spheres.is_empty() {
            let min_r = spheres
                .iter()
                .map(|s| s.radius)
                .fold(f64::INFINITY, f64::min);
            let spacing = (settings.sample_spacing * min_r).max(1e-3) * inv;
            for link in &chain.links {
                let body = link.body;
                let fixed = body == 0 || (body == n && kind == GoalKind::Pose);
                if fixed {
                    continue;
                }
                for col in &link.colliders {
                    let (a, c, r) = col.bounding_capsule();
                    let a = b.flat((link.offset * a).coords * inv);
                    let c = b.flat((link.offset * c).coords * inv);
                    let len = (c - a).norm();
                    let m = ((len / spacing).ceil().max(1.0) as usize).min(MAX_CAPSULE_SAMPLES);
                    let step = len / m as f64;
                    for k in 0..=m {
                        let x = a + (c - a) * (k as f64 / m as f64);
                        b.virtuals[body].push(x);
                        for (o, s) in spheres.iter().enumerate() {
                            let reach = (s.radius + r + settings.margin) * inv;
                            let d2 = reach * reach + 0.25 * step * step;
                            b.bounds.push((
                                Ref::Virtual(body, x),
                                Ref::Real(sphere_points[o]),
                                d2,
                                BoundKind::Obstacle(o),
                            ));
                        }
                        if len == 0.0 {
                            break;
                        }
                    }
                }
            }
        }

        finish(b, scale, kind, spheres.to_vec(), settings.limit_weight)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the graph has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Whether point `i` is an anchor.
    pub fn is_anchor(&self, i: usize) -> bool {
        self.points[i].anchor.is_some()
    }

    /// Positions of the anchors for `goal` (model units, `dim` per point, in
    /// point order; entries of free points are left untouched).
    pub fn place_anchors(&self, chain: &Chain, goal: &Goal, x: &mut [f64]) {
        let inv = 1.0 / self.scale;
        let goal_body: Isometry3<f64> = match goal {
            Goal::Pose(p) => p * chain.tip.inverse(),
            _ => Isometry3::identity(),
        };
        let pos = goal.point().coords * inv;
        let dir = match goal {
            Goal::Aim { direction, .. } => direction.into_inner(),
            _ => Vector3::z(),
        };
        for (i, p) in self.points.iter().enumerate() {
            let Some(src) = p.anchor else { continue };
            let w = match src {
                AnchorSource::Fixed(v) => v,
                AnchorSource::TipBody(l) => {
                    (goal_body.rotation * l) + goal_body.translation.vector * inv
                }
                AnchorSource::GoalPosition => pos,
                AnchorSource::AimBack(d) => pos - dir * d,
                AnchorSource::AimAhead(d) => pos + dir * d,
            };
            x[i * self.dim..(i + 1) * self.dim].copy_from_slice(&w.as_slice()[..self.dim]);
        }
    }

    /// Positions of every point at configuration `q` (model units), written
    /// into `x` (`dim` per point). Anchors get their place at `q` too; call
    /// [`Graph::place_anchors`] after this to put them at the goal.
    pub fn points_at(
        &self,
        chain: &Chain,
        q: &[f64],
        frames: &mut [Isometry3<f64>],
        x: &mut [f64],
    ) {
        chain.body_frames(q, frames);
        let inv = 1.0 / self.scale;
        for (i, p) in self.points.iter().enumerate() {
            let f = &frames[p.body];
            let w = f.rotation * p.local + f.translation.vector * inv;
            x[i * self.dim..(i + 1) * self.dim].copy_from_slice(&w.as_slice()[..self.dim]);
        }
    }

    /// Squared distances of all anchor pairs at their current places in `x`
    /// (the free-anchor solver needs them as known distances).
    pub fn anchor_edges(&self, x: &[f64], out: &mut Vec<Edge>) {
        out.clear();
        let k = self.dim;
        let anchors: Vec<usize> = (0..self.len()).filter(|&i| self.is_anchor(i)).collect();
        for (a, &u) in anchors.iter().enumerate() {
            for &v in &anchors[a + 1..] {
                let d2: f64 = (0..k).map(|c| (x[u * k + c] - x[v * k + c]).powi(2)).sum();
                out.push(Edge {
                    u: u as u32,
                    v: v as u32,
                    d2,
                });
            }
        }
    }
}

/// Bound encoding `lo ≤ θ ≤ hi` of revolute joint `j` (DESIGN §3).
fn limit_revolute(
    b: &mut Builder,
    chain: &Chain,
    j: usize,
    mid: f64,
    hi: f64,
    inv: f64,
    settings: &GraphSettings,
) {
    let (lever, virtual_only) = (settings.limit_lever, settings.limit_virtual_only);
    let joint = &chain.joints[j];
    let frame = Isometry3::from_parts(
        nalgebra::Translation3::from(joint.origin.translation.vector * inv),
        joint.origin.rotation,
    );
    let axis = joint.axis.into_inner();
    let perp = |v: Vector3<f64>| v - axis * axis.dot(&v);
    let turn = |t: f64| UnitQuaternion::from_axis_angle(&joint.axis, t);
    // Parent points in the joint frame; child points in the child body frame
    // (which is the joint frame turned by θ).
    let parent: Vec<(u32, Vector3<f64>)> = b.bodies[j]
        .iter()
        .map(|&(i, l)| {
            (
                i,
                frame.inverse_transform_vector(&(l - frame.translation.vector)),
            )
        })
        .collect();
    let child = b.bodies[j + 1].clone();
    let min_r = 1e-3;
    // An existing pair opposite at mid needs no new point.
    for &(ia, a) in parent.iter().filter(|_| !virtual_only) {
        let pa = perp(a);
        if pa.norm() < min_r {
            continue;
        }
        for &(ic, c) in &child {
            let pc = perp(turn(mid) * c);
            if pc.norm() < min_r || ia == ic {
                continue;
            }
            // A pair close to the axis makes a weak bound: with a lever set,
            // it serves only with a lever as long (UR10 with random limits,
            // one attempt, 1000 trials: 78.3 → 83.3 %; planar, spherical,
            // Panda and iiwa 14 rows unchanged).
            if lever.is_some_and(|l| pa.norm() * pc.norm() < l * l) {
                continue;
            }
            if pa.normalize().dot(&pc.normalize()) < -1.0 + 1e-12 {
                let d2 = (a - turn(hi) * c).norm_squared();
                b.bounds
                    .push((Ref::Real(ia), Ref::Real(ic), d2, BoundKind::Limit(j)));
                return;
            }
        }
    }
    // Otherwise: a parent point at `lever` from the axis (or, without a lever,
    // the parent point farthest from the axis, or a new one), and a child
    // point opposite it at mid.
    let best = parent
        .iter()
        .map(|&(i, a)| (i, a, perp(a).norm()))
        .max_by(|x, y| x.2.total_cmp(&y.2));
    let (aref, a) = match best {
        Some((i, a, r)) if r >= 0.1 && lever.is_none() => (Ref::Real(i), a),
        _ => {
            // A unit vector normal to the axis, in the joint frame, along a
            // coordinate axis; where that would put the point (or its child
            // partner) a hair off a flat body's plane — too close to carry
            // a frame point, too far to be exact through the plane —
            // towards the parent point farthest from the axis instead, which
            // keeps it in the plane. (Always towards the farthest point
            // measured worse: Panda 78.7 → 69.7 %, UR10 with random limits
            // 75.3 → 74.0 %, one attempt, 300 trials.)
            let lever = lever.unwrap_or(1.0);
            let place = |n: Vector3<f64>| {
                let a = n.normalize() * lever;
                let c = turn(-mid) * (axis * axis.dot(&a) - perp(a));
                (
                    a,
                    b.flat((frame * nalgebra::Point3::from(a)).coords),
                    b.flat(c),
                )
            };
            let coordinate = if axis.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let mut chosen = place(perp(coordinate));
            let marginal = |body: usize, p: &Vector3<f64>| {
                let locals: Vec<Vector3<f64>> = b.bodies[body].iter().map(|m| m.1).collect();
                let span: Vec<Vector3<f64>> = frame_of(&locals, b.dim, FRAME_TOL)
                    .iter()
                    .map(|&k| locals[k])
                    .collect();
                let off = if span.is_empty() {
                    0.0
                } else {
                    off_span(p, &span).norm()
                };
                off > 1e-12 && off <= FRAME_TOL
            };
            if let Some((_, far, _)) = best.filter(|x| x.2 >= min_r)
                && (marginal(j, &chosen.1) || marginal(j + 1, &chosen.2))
            {
                chosen = place(perp(far));
            }
            let (a, local, _) = chosen;
            b.virtuals[j].push(local);
            (Ref::Virtual(j, local), a)
        }
    };
    let opposite = axis * axis.dot(&a) - perp(a);
    let c = b.flat(turn(-mid) * opposite);
    b.virtuals[j + 1].push(c);
    let d2 = (a - turn(hi) * c).norm_squared();
    b.bounds
        .push((aref, Ref::Virtual(j + 1, c), d2, BoundKind::Limit(j)));
}

/// Bending limit `|β| ≤ w` of the y joint `j` of a spherical chain: the centres
/// before and after the joint are at least `2 + 2 cos w` apart (squared).
fn limit_spherical(b: &mut Builder, j: usize, w: f64) {
    // Centre after the joint: the origin of the next body's far end.
    let after = b.bodies[j + 1]
        .iter()
        .find(|(_, l)| l.norm() > 0.5)
        .map(|&(i, _)| i);
    // Centre before: the previous link's near end, or the base direction point.
    let before = if j == 1 {
        b.bodies[0]
            .iter()
            .find(|(_, l)| l.norm() > 0.5)
            .map(|&(i, _)| i)
    } else {
        b.bodies[j - 1]
            .iter()
            .find(|(_, l)| l.norm() < 0.5)
            .map(|&(i, _)| i)
    };
    if let (Some(u), Some(v)) = (before, after) {
        let d2 = 2.0 + 2.0 * w.min(std::f64::consts::PI).cos();
        b.bounds
            .push((Ref::Real(u), Ref::Real(v), d2, BoundKind::Limit(j)));
    }
}

/// Frames, edges, chirality and combos for every body.
fn finish(
    mut b: Builder,
    scale: f64,
    kind: GoalKind,
    spheres: Vec<Sphere>,
    limit_weight: f64,
) -> Graph {
    let dim = b.dim;
    let tol = FRAME_TOL;
    let mut edges = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let mut volumes = Vec::new();
    let mut frames: Vec<Vec<(u32, Vector3<f64>)>> = Vec::new();
    for body in 0..b.bodies.len() {
        let locals: Vec<Vector3<f64>> = b.bodies[body].iter().map(|m| m.1).collect();
        let mut fr = frame_of(&locals, dim, tol);
        // Handedness matters when the body's own points, or points written
        // through its frame, leave a plane (a line in 2-D).
        let mut chiral = fr.len() == dim + 1;
        // A body whose points do not span the space is flexible (a point in
        // the plane of three others can leave it at no first-order cost), and
        // points off its span cannot be written through its frame: give such
        // a body one more frame point, off its span.
        if !fr.is_empty() && fr.len() < dim + 1 {
            let span: Vec<Vector3<f64>> = fr.iter().map(|&k| locals[k]).collect();
            let off = b.virtuals[body]
                .iter()
                .map(|v| off_span(v, &span))
                .max_by(|x, y| x.norm().total_cmp(&y.norm()))
                .filter(|o| o.norm() > tol);
            chiral = off.is_some();
            if off.is_some() || locals.len() > fr.len() {
                let centre = span.iter().sum::<Vector3<f64>>() / span.len() as f64;
                let extra = centre + normal_to(&span, dim, off);
                let i = b.points.len() as u32;
                // An extra point on a body that is anchored as a whole is an
                // anchor too.
                let sources: Vec<Option<AnchorSource>> = b.bodies[body]
                    .iter()
                    .map(|m| b.points[m.0 as usize].anchor)
                    .collect();
                let anchor = if body == 0 {
                    Some(AnchorSource::Fixed(extra))
                } else if sources
                    .iter()
                    .all(|s| matches!(s, Some(AnchorSource::TipBody(_))))
                {
                    Some(AnchorSource::TipBody(extra))
                } else {
                    None
                };
                b.points.push(PointInfo {
                    body,
                    local: extra,
                    anchor,
                    stiffener: !chiral,
                });
                b.bodies[body].push((i, extra));
                let locals: Vec<Vector3<f64>> = b.bodies[body].iter().map(|m| m.1).collect();
                fr = frame_of(&locals, dim, tol);
            }
        }
        let members = &b.bodies[body];
        let frame: Vec<(u32, Vector3<f64>)> = fr.iter().map(|&k| members[k]).collect();
        let anchored = |i: u32| b.points[i as usize].anchor.is_some();
        // Frame points among themselves, every other point to the frame.
        let mut push = |u: (u32, Vector3<f64>), v: (u32, Vector3<f64>)| {
            if u.0 != v.0 && !(anchored(u.0) && anchored(v.0)) {
                let (lo, hi) = if u.0 < v.0 { (u.0, v.0) } else { (v.0, u.0) };
                if seen.insert((lo, hi)) {
                    edges.push(Edge {
                        u: lo,
                        v: hi,
                        d2: (u.1 - v.1).norm_squared(),
                    });
                }
            }
        };
        for (k, &f) in frame.iter().enumerate() {
            for &g in &frame[k + 1..] {
                push(f, g);
            }
        }
        for (k, &m) in members.iter().enumerate() {
            if !fr.contains(&k) {
                for &f in &frame {
                    push(m, f);
                }
            }
        }
        if chiral && frame.len() == dim + 1 && !frame.iter().all(|f| anchored(f.0)) {
            let p = |k: usize| frame.get(k).map_or(Vector3::zeros(), |f| f.1);
            let vol = det(dim, &p(1), &p(2), &p(3), &p(0));
            let mut idx = [frame[0].0; 4];
            for (k, f) in frame.iter().enumerate() {
                idx[k] = f.0;
            }
            volumes.push(SignedVolume { idx, vol });
        }
        frames.push(frame);
    }
    let combo = |r: Ref| -> AffinePoint {
        match r {
            Ref::Real(i) => AffinePoint::point(i),
            Ref::Virtual(body, local) => {
                let frame = &frames[body];
                if let Some(&(i, _)) = b.bodies[body]
                    .iter()
                    .find(|(_, l)| (l - local).norm() < SAME)
                {
                    return AffinePoint::point(i);
                }
                let locals: Vec<Vector3<f64>> = frame.iter().map(|f| f.1).collect();
                let w = weights(&local, &locals, dim);
                let mut c = AffinePoint {
                    len: frame.len() as u8,
                    idx: [0; 4],
                    w,
                };
                for (k, f) in frame.iter().enumerate() {
                    c.idx[k] = f.0;
                }
                c
            }
        }
    };
    let bounds = b
        .bounds
        .iter()
        .map(|&(u, v, d2, kind)| Bound {
            u: combo(u),
            v: combo(v),
            d2,
            kind,
            weight: match kind {
                BoundKind::Limit(_) => limit_weight,
                BoundKind::Obstacle(_) => 1.0,
            },
        })
        .collect();
    Graph {
        dim,
        scale,
        goal_kind: kind,
        points: b.points,
        edges,
        bounds,
        volumes,
        bodies: b.bodies,
        spheres,
    }
}

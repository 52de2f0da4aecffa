//! Exact collision checks with parry3d: link shapes against obstacles (and,
//! optionally, against each other).
//!
//! The scheme: a chain's URDF meshes are convex hulls already (read when the
//! chain was built, see [`Chain::from_urdf_file`]); [`resolve_colliders`]
//! gives every link left without geometry a capsule around its segment.
//! [`CollisionModel::new`]
//! then builds one parry shape per collider, placed in its *body* frame (link
//! offset, collider origin and parry's axis conventions folded together), and
//! one per obstacle, placed in the base frame; it also lists the link pairs to
//! test for self-collision (links whose bodies are two or more joints apart).
//! A query takes the chain's body frames, places every link shape by one pose
//! product, and measures each pair's *signed* distance: positive is the gap,
//! negative the penetration depth. Pairs with a ball, and capsule–capsule
//! pairs, are closed forms on parry's point and segment projections (exact,
//! also in penetration). Every other pair goes through parry's GJK on the
//! shapes' *cores* (a capsule's core is its segment; its radius is added
//! back), with EPA when the cores overlap; its buffers are kept per thread,
//! so a query does not allocate, and a bounding-sphere test skips pairs that
//! cannot matter. GJK stops on a relative gap of about 1.5e-7: distances are
//! good to that, and normals at curved cylinder surfaces to about 1e-3.
//! parry 0.31 works in glam; conversions happen at this module's boundary
//! and only nalgebra types are public.
//!
//! ```
//! use edmik::collision::{CollisionModel, CollisionSettings, Body, resolve_colliders};
//! use edmik::nalgebra::{Isometry3, Point3};
//! use edmik::{Chain, Obstacle};
//!
//! let mut chain = Chain::planar(3);
//! let settings = CollisionSettings::default();
//! resolve_colliders(&mut chain, &settings); // unit capsules of radius 0.05
//! let ball = Obstacle::Sphere { center: Point3::new(1.5, 0.3, 0.0), radius: 0.1 };
//! let model = CollisionModel::new(&chain, &[ball], &settings);
//! let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
//! chain.body_frames(&[0.0, 0.0, 0.0], &mut frames);
//! let c = model.clearance(&chain, &frames).unwrap();
//! assert!((c.distance - 0.15).abs() < 1e-12);
//! assert_eq!(c.other, Body::Obstacle(0));
//! ```

use std::cell::RefCell;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Real, Rotation, Vector};
use parry3d_f64::query::PointQuery;
use parry3d_f64::query::details::{
    closest_points_segment_segment_with_locations_nD, contact_convex_polyhedron_ball,
};
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::{
    Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder, Segment, Shape as ParryShape, SupportMap,
};

use crate::obstacle::Obstacle;
use crate::robot::{Chain, Collider, Shape};

/// Settings of the collision model.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionSettings {
    /// Radius of the capsule put around a link's segment when the link has no
    /// usable collision geometry (metres).
    pub default_radius: f64,
    /// Also check non-adjacent links against each other.
    pub self_collision: bool,
}

impl Default for CollisionSettings {
    fn default() -> Self {
        CollisionSettings {
            default_radius: 0.05,
            self_collision: false,
        }
    }
}

/// A near pair: a link and an obstacle (or a second link), with parry's
/// witness point and normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Index of the link in `chain.links`.
    pub link: usize,
    /// What the link is near.
    pub other: Body,
    /// Signed distance (negative: penetration depth).
    pub distance: f64,
    /// Witness point on the link, in the base frame.
    pub point: Point3<f64>,
    /// Unit normal in the base frame along which moving `point` increases the
    /// distance.
    pub normal: Vector3<f64>,
}

/// The other side of a [`Contact`] or [`Clearance`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// Obstacle `i` of the scene.
    Obstacle(usize),
    /// Link `i` of the chain (self-collision).
    Link(usize),
}

/// The smallest clearance found and between what.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Signed distance in metres (negative: in collision).
    pub distance: f64,
    /// Index of the link in `chain.links`.
    pub link: usize,
    /// What it is nearest to.
    pub other: Body,
}

/// What [`CollisionModel::sweep`] found on a joint-space motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    /// Whether the whole motion provably keeps the margin.
    pub clear: bool,
    /// The smallest clearance measured along the motion, its ends included.
    pub least: Clearance,
    /// Where `least` was measured, as the fraction `t ∈ [0, 1]` of the motion.
    pub at: f64,
    /// A proved lower bound on the clearance over the whole motion (where
    /// `clear`; else over the part certified before the check stopped).
    pub bound: f64,
    /// Clearance queries made between the ends.
    pub queries: usize,
}

/// Most clearance queries [`CollisionModel::sweep`] makes on one motion.
const SWEEP_QUERIES: usize = 4096;

/// Shortest piece of a motion (as a fraction of it) that
/// [`CollisionModel::sweep`] splits.
const SWEEP_PIECE: f64 = 1.0 / (1u64 << 24) as f64;

// ---------------------------------------------------------------------------
// Resolving colliders: fallback capsules.
// ---------------------------------------------------------------------------

/// Gives every link without collision geometry a capsule of
/// `settings.default_radius` around its segment, and returns the names of
/// the links that fell back. No file is read here: mesh colliders were read
/// (or dropped, see [`Chain::mesh_warnings`]) when the chain was built.
///
/// A link with no collider gets `Shape::Segment` from its
/// origin to the origin of the next frame along the chain (later links, then
/// the chain's tip frame) that is elsewhere, expressed in the link's frame —
/// provided that point is rigidly attached to the link (a point that a joint
/// in between would swing around is not a segment of this link). Otherwise,
/// or for the last link, the segment has both ends at the origin: a ball.
pub fn resolve_colliders(chain: &mut Chain, settings: &CollisionSettings) -> Vec<String> {
    let empty: Vec<usize> = (0..chain.links.len())
        .filter(|&i| chain.links[i].colliders.is_empty())
        .collect();
    if empty.is_empty() {
        return Vec::new();
    }
    // Frame origins at two configurations: a point fixed to a link has the
    // same place in the link's frame at both.
    let n = chain.dof();
    let mut frames0 = vec![Isometry3::identity(); n + 1];
    let mut frames1 = vec![Isometry3::identity(); n + 1];
    chain.body_frames(&vec![0.0; n], &mut frames0);
    let q1: Vec<f64> = (0..n).map(|k| 0.7 + 0.3 * (k % 5) as f64).collect();
    chain.body_frames(&q1, &mut frames1);
    let origin_of = |frames: &[Isometry3<f64>], j: usize| -> Isometry3<f64> {
        if j < chain.links.len() {
            chain.link_pose(frames, j)
        } else {
            chain.tip_pose(frames)
        }
    };

    let ends: Vec<(usize, Point3<f64>)> = empty
        .into_iter()
        .map(|i| {
            let (pose0, pose1) = (origin_of(&frames0, i), origin_of(&frames1, i));
            let mut b = Point3::origin();
            for j in i + 1..=chain.links.len() {
                let p0 = pose0.inverse_transform_point(&Point3::from(
                    origin_of(&frames0, j).translation.vector,
                ));
                if p0.coords.norm() <= 1e-9 {
                    continue;
                }
                let p1 = pose1.inverse_transform_point(&Point3::from(
                    origin_of(&frames1, j).translation.vector,
                ));
                if (p1 - p0).norm() <= 1e-9 {
                    b = p0;
                }
                break;
            }
            (i, b)
        })
        .collect();
    let mut fell_back = Vec::with_capacity(ends.len());
    for (i, b) in ends {
        let link = &mut chain.links[i];
        link.colliders.push(Collider {
            origin: Isometry3::identity(),
            shape: Shape::Segment {
                a: [0.0; 3],
                b: b.coords.into(),
                radius: settings.default_radius,
            },
        });
        fell_back.push(link.name.clone());
    }
    fell_back
}

// ---------------------------------------------------------------------------
// The model.
// ---------------------------------------------------------------------------

/// A parry shape.
#[derive(Clone)]
enum Geom {
    Ball(Ball),
    Capsule(Capsule),
    Cuboid(Cuboid),
    Cylinder(Cylinder),
    Hull(ConvexPolyhedron),
}

impl Geom {
    fn support_map(&self) -> &dyn SupportMap {
        match self {
            Geom::Ball(s) => s,
            Geom::Capsule(s) => s,
            Geom::Cuboid(s) => s,
            Geom::Cylinder(s) => s,
            Geom::Hull(s) => s,
        }
    }

    /// The shape without its rounding: a capsule is its segment grown by
    /// its radius.
    fn core(&self) -> (&dyn SupportMap, Real) {
        match self {
            Geom::Capsule(s) => (&s.segment, s.radius),
            _ => (self.support_map(), 0.0),
        }
    }

    fn shape(&self) -> &dyn ParryShape {
        match self {
            Geom::Ball(s) => s,
            Geom::Capsule(s) => s,
            Geom::Cuboid(s) => s,
            Geom::Cylinder(s) => s,
            Geom::Hull(s) => s,
        }
    }
}

/// A shape at a fixed pose in some frame (a body frame for link parts, the
/// base frame for obstacles), with its bounding sphere in its own frame.
#[derive(Clone)]
struct Part {
    geom: Geom,
    pose: Pose,
    center: Vector,
    radius: Real,
}

impl Part {
    fn new(geom: Geom, pose: Pose) -> Part {
        let sphere = geom.shape().compute_local_bounding_sphere();
        Part {
            geom,
            pose,
            center: sphere.center,
            radius: sphere.radius,
        }
    }
}

/// A link's collider in its body frame.
#[derive(Clone)]
struct LinkPart {
    part: Part,
    link: usize,
    body: usize,
    /// Radius about its body's origin of a ball holding the shape.
    reach: Real,
}

/// A shape's pose in the base frame, with what the closed forms need: its
/// bounding sphere's centre and, for a capsule, its segment.
#[derive(Clone)]
struct Placed {
    pose: Pose,
    center: Vector,
    radius: Real,
    segment: Segment,
}

impl Placed {
    fn new(part: &Part, pose: Pose) -> Placed {
        let segment = match &part.geom {
            Geom::Capsule(c) => Segment::new(pose * c.segment.a, pose * c.segment.b),
            _ => Segment::new(pose.translation, pose.translation),
        };
        Placed {
            center: pose * part.center,
            radius: part.radius,
            segment,
            pose,
        }
    }
}

/// Signed distance of a pair, the witness point on the first shape and the
/// unit normal pointing from the first shape toward the second (base frame).
#[derive(Clone, Copy)]
struct Hit {
    dist: Real,
    point1: Vector,
    normal1: Vector,
}

thread_local! {
    /// EPA buffers, reused so that penetration queries do not allocate.
    static EPA_BUFFERS: RefCell<EPA> = RefCell::new(EPA::new());
}

/// parry shapes of a chain's links and a scene's obstacles.
#[derive(Clone)]
pub struct CollisionModel {
    links: Vec<LinkPart>,
    /// `arm[k]`: the sum of the distances between successive joint origins
    /// from joint 0 to joint `k` (configuration-independent).
    arm: Vec<Real>,
    /// Obstacle shapes, placed once and for all.
    obstacles: Vec<(Part, Placed)>,
    /// Self-collision pairs, as indices into `links` (first < second).
    self_pairs: Vec<(usize, usize)>,
}

impl CollisionModel {
    /// Builds the model. The chain's colliders should be resolved first
    /// ([`resolve_colliders`]); hulls whose points span no volume are
    /// skipped.
    pub fn new(chain: &Chain, obstacles: &[Obstacle], settings: &CollisionSettings) -> Self {
        let mut links = Vec::new();
        for (index, link) in chain.links.iter().enumerate() {
            for c in &link.colliders {
                if let Some((geom, local)) = collider_geom(c) {
                    let part = Part::new(geom, to_pose(&(link.offset * c.origin)) * local);
                    let reach = (part.pose * part.center).length() + part.radius;
                    links.push(LinkPart {
                        part,
                        link: index,
                        body: link.body,
                        reach,
                    });
                }
            }
        }
        let obstacles = obstacles
            .iter()
            .map(|o| {
                let part = obstacle_part(o);
                let placed = Placed::new(&part, part.pose);
                (part, placed)
            })
            .collect();
        let mut self_pairs = Vec::new();
        if settings.self_collision {
            for (i, a) in links.iter().enumerate() {
                for (j, b) in links.iter().enumerate().skip(i + 1) {
                    if a.body.abs_diff(b.body) >= 2 {
                        self_pairs.push((i, j));
                    }
                }
            }
        }
        let mut arm = vec![0.0; chain.dof()];
        for k in 1..chain.dof() {
            arm[k] = arm[k - 1] + chain.joints[k].origin.translation.vector.norm();
        }
        CollisionModel {
            links,
            arm,
            obstacles,
            self_pairs,
        }
    }

    /// Number of pairs a query measures: link shapes times obstacles, plus
    /// the self-collision pairs.
    pub fn pair_count(&self) -> usize {
        self.links.len() * self.obstacles.len() + self.self_pairs.len()
    }

    /// The smallest clearance over all link/obstacle pairs (and non-adjacent
    /// link pairs with self-collision on), given the chain's body frames
    /// ([`Chain::body_frames`]). `None` when there is nothing to check.
    pub fn clearance(&self, chain: &Chain, frames: &[Isometry3<f64>]) -> Option<Clearance> {
        debug_assert_eq!(frames.len(), chain.dof() + 1, "one frame per body");
        let mut best: Option<Clearance> = None;
        let mut cutoff = Real::INFINITY;
        self.for_each_pair(frames, |g1, p1, g2, p2, link, other| {
            if let Some(h) = signed::<false>(g1, p1, g2, p2, cutoff)
                && best.is_none_or(|b| h.dist < b.distance)
            {
                best = Some(Clearance {
                    distance: h.dist,
                    link,
                    other,
                });
                cutoff = h.dist;
            }
        });
        best
    }

    /// Every pair closer than `influence`, with witness points and normals,
    /// appended to `out` (cleared first). Self-collision pairs are reported
    /// from the side of the link that comes first in `chain.links`, with the
    /// other link as [`Body::Link`].
    ///
    /// The linearised clearance of a pair is `distance + normalᵀ·δpoint`
    /// for a small displacement `δpoint` of the link's witness point.
    pub fn contacts(
        &self,
        chain: &Chain,
        frames: &[Isometry3<f64>],
        influence: f64,
        out: &mut Vec<Contact>,
    ) {
        debug_assert_eq!(frames.len(), chain.dof() + 1, "one frame per body");
        out.clear();
        self.for_each_pair(frames, |g1, p1, g2, p2, link, other| {
            if let Some(h) =
                signed::<true>(g1, p1, g2, p2, influence).filter(|h| h.dist < influence)
            {
                out.push(Contact {
                    link,
                    other,
                    distance: h.dist,
                    point: Point3::new(h.point1.x, h.point1.y, h.point1.z),
                    normal: -Vector3::new(h.normal1.x, h.normal1.y, h.normal1.z),
                });
            }
        });
    }

    /// A bound on how fast any point of any link shape moves, in metres per
    /// unit of `t`, while the joints move along `q(t) = q0 + t·dq`, against
    /// an obstacle (or, for self-collision pairs, against another link).
    ///
    /// A point on body `b` moves at `|Σ_{j<b} dq_j · a_j × (p − o_j)|`, and
    /// `|p − o_j|` is at most the distance from joint `j`'s origin `o_j` to
    /// the body's origin along the chain (the joint offsets' lengths, fixed)
    /// plus the radius of a ball about the body's origin holding the shape,
    /// whatever the configuration.
    pub fn sweep_rate(&self, dq: &[f64]) -> f64 {
        let rate = |lp: &LinkPart| -> Real {
            let end = lp.body.min(dq.len());
            (0..end)
                .map(|j| dq[j].abs() * (self.arm[end - 1] - self.arm[j] + lp.reach))
                .sum()
        };
        let mut most: Real = if self.obstacles.is_empty() {
            0.0
        } else {
            self.links.iter().map(rate).fold(0.0, Real::max)
        };
        for &(i, j) in &self.self_pairs {
            most = most.max(rate(&self.links[i]) + rate(&self.links[j]));
        }
        most
    }

    /// Checks the motion from `q0` to `q1` (joint angles moving linearly,
    /// `q(t) = q0 + t·(q1 − q0)`, as a robot moves between waypoints) for
    /// clearance `margin`, by conservative advancement: no clearance can
    /// fall faster than [`CollisionModel::sweep_rate`] `V` per unit `t`, so
    /// a piece `[t₀, t₁]` whose end clearances `d₀, d₁` satisfy
    /// `(d₀ − margin) + (d₁ − margin) > V·(t₁ − t₀)` keeps the margin
    /// throughout, with at least `(d₀ + d₁ − V·(t₁ − t₀)) / 2`; any other
    /// piece is halved and its middle measured. The check stops, not clear,
    /// at the first measured clearance below the margin (in time order) or
    /// where a piece shorter than 2⁻²⁴ of the motion (or 4096 queries) still
    /// cannot be proved. `ends` are the clearances at `q0` and `q1`;
    /// `frames` a buffer of one frame per body.
    pub fn sweep(
        &self,
        chain: &Chain,
        q0: &[f64],
        q1: &[f64],
        ends: [Clearance; 2],
        margin: f64,
        frames: &mut [Isometry3<f64>],
    ) -> Sweep {
        let dq: Vec<f64> = q1.iter().zip(q0).map(|(b, a)| b - a).collect();
        let rate = self.sweep_rate(&dq);
        let (mut least, mut at) = if ends[1].distance < ends[0].distance {
            (ends[1], 1.0)
        } else {
            (ends[0], 0.0)
        };
        let mut sweep = Sweep {
            clear: ends.iter().all(|c| c.distance >= margin),
            least,
            at,
            bound: least.distance,
            queries: 0,
        };
        if !sweep.clear {
            return sweep;
        }
        let mut q = q0.to_vec();
        // Pieces still to prove, the earliest on top.
        let mut pieces = vec![(0.0, ends[0], 1.0, ends[1])];
        while let Some((t0, c0, t1, c1)) = pieces.pop() {
            let len = t1 - t0;
            let slack = (c0.distance - margin) + (c1.distance - margin);
            if slack > rate * len {
                sweep.bound = sweep
                    .bound
                    .min(0.5 * (c0.distance + c1.distance - rate * len));
                continue;
            }
            if len < SWEEP_PIECE || sweep.queries >= SWEEP_QUERIES {
                sweep.clear = false;
                sweep.bound = sweep.bound.min(margin);
                break;
            }
            let tm = 0.5 * (t0 + t1);
            for ((x, a), d) in q.iter_mut().zip(q0).zip(&dq) {
                *x = a + tm * d;
            }
            chain.body_frames(&q, frames);
            sweep.queries += 1;
            let Some(cm) = self.clearance(chain, frames) else {
                break;
            };
            if cm.distance < least.distance {
                (least, at) = (cm, tm);
            }
            if cm.distance.is_nan() || cm.distance < margin {
                sweep.clear = false;
                (least, at) = (cm, tm);
                sweep.bound = sweep.bound.min(cm.distance);
                break;
            }
            pieces.push((tm, cm, t1, c1));
            pieces.push((t0, c0, tm, cm));
        }
        sweep.least = least;
        sweep.at = at;
        sweep
    }

    /// Calls `f` on every pair that is checked, placed at body poses
    /// `frames`: each link part against each obstacle, then the self-collision
    /// pairs; `f` gets both shapes and poses, the link and what it is paired
    /// with.
    fn for_each_pair(
        &self,
        frames: &[Isometry3<f64>],
        mut f: impl FnMut(&Geom, &Placed, &Geom, &Placed, usize, Body),
    ) {
        for lp in &self.links {
            let p1 = self.place(lp, frames);
            for (k, (obstacle, p2)) in self.obstacles.iter().enumerate() {
                f(
                    &lp.part.geom,
                    &p1,
                    &obstacle.geom,
                    p2,
                    lp.link,
                    Body::Obstacle(k),
                );
            }
        }
        for &(i, j) in &self.self_pairs {
            let (a, b) = (&self.links[i], &self.links[j]);
            let (p1, p2) = (self.place(a, frames), self.place(b, frames));
            f(
                &a.part.geom,
                &p1,
                &b.part.geom,
                &p2,
                a.link,
                Body::Link(b.link),
            );
        }
    }

    fn place(&self, lp: &LinkPart, frames: &[Isometry3<f64>]) -> Placed {
        Placed::new(&lp.part, to_pose(&frames[lp.body]) * lp.part.pose)
    }
}

/// The parry shape of a collider and its pose in the collider's frame
/// (cylinders are turned from parry's y axis onto URDF's z axis).
fn collider_geom(c: &Collider) -> Option<(Geom, Pose)> {
    let id = Pose::IDENTITY;
    Some(match &c.shape {
        Shape::Sphere { radius } => (Geom::Ball(Ball::new(*radius)), id),
        Shape::Box { size } => (
            Geom::Cuboid(Cuboid::new(Vector::from_array(*size) * 0.5)),
            id,
        ),
        Shape::Cylinder { radius, length } => (
            Geom::Cylinder(Cylinder::new(0.5 * length, *radius)),
            Pose::from_rotation(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2)),
        ),
        Shape::Capsule { radius, length } => {
            (Geom::Capsule(Capsule::new_z(0.5 * length, *radius)), id)
        }
        Shape::Segment { a, b, radius } => (
            Geom::Capsule(Capsule::new(
                Vector::from_array(*a),
                Vector::from_array(*b),
                *radius,
            )),
            id,
        ),
        Shape::Hull { points } => {
            let points: Vec<Vector> = points.iter().map(|p| Vector::from_array(*p)).collect();
            (Geom::Hull(ConvexPolyhedron::from_convex_hull(&points)?), id)
        }
    })
}

/// The parry shape of an obstacle, at its pose in the base frame.
fn obstacle_part(o: &Obstacle) -> Part {
    match o {
        Obstacle::Sphere { center, radius } => Part::new(
            Geom::Ball(Ball::new(*radius)),
            Pose::from_translation(vec(&center.coords)),
        ),
        Obstacle::Box {
            center,
            half_extents,
            rotation,
        } => Part::new(
            Geom::Cuboid(Cuboid::new(vec(half_extents))),
            Pose::from_parts(vec(&center.coords), rot(rotation)),
        ),
        Obstacle::Capsule { a, b, radius } => Part::new(
            Geom::Capsule(Capsule::new(vec(&a.coords), vec(&b.coords), *radius)),
            Pose::IDENTITY,
        ),
    }
}

fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn rot(q: &UnitQuaternion<f64>) -> Rotation {
    let c = &q.coords;
    Rotation::from_xyzw(c.x, c.y, c.z, c.w)
}

fn to_pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(vec(&iso.translation.vector), rot(&iso.rotation))
}

// ---------------------------------------------------------------------------
// Pair queries.
// ---------------------------------------------------------------------------

/// Signed distance between two placed shapes. Pairs that need GJK are first
/// tested on their bounding spheres, and skipped (`None`) when they cannot be
/// closer than `cutoff`.
///
/// Without `WITNESS`, only `dist` is meaningful for the hot capsule–ball pair.
fn signed<const WITNESS: bool>(
    g1: &Geom,
    p1: &Placed,
    g2: &Geom,
    p2: &Placed,
    cutoff: Real,
) -> Option<Hit> {
    if !WITNESS && let (Geom::Capsule(c1), Geom::Ball(b2)) = (g1, g2) {
        let c = p2.pose.translation;
        let q = p1.segment.project_local_point(c, true).point;
        return Some(Hit {
            dist: (c - q).length() - c1.radius - b2.radius,
            point1: q,
            normal1: Vector::ZERO,
        });
    }
    match (g1, g2) {
        (Geom::Ball(b1), Geom::Ball(b2)) => Some(ball_ball(
            p1.pose.translation,
            b1.radius,
            p2.pose.translation,
            b2.radius,
        )),
        (_, Geom::Ball(b2)) => Some(shape_ball(g1, p1, p2.pose.translation, b2.radius)),
        (Geom::Ball(b1), _) => {
            // Measured from the other shape, then turned around.
            let c1 = p1.pose.translation;
            let h = shape_ball(g2, p2, c1, b1.radius);
            let normal1 = -h.normal1;
            Some(Hit {
                dist: h.dist,
                point1: c1 + normal1 * b1.radius,
                normal1,
            })
        }
        (Geom::Capsule(c1), Geom::Capsule(c2)) => Some(capsule_capsule(
            &p1.segment,
            c1.radius,
            &p2.segment,
            c2.radius,
        )),
        _ => general(g1, p1, g2, p2, cutoff),
    }
}

fn ball_ball(c1: Vector, r1: Real, c2: Vector, r2: Real) -> Hit {
    let (n, len) = (c2 - c1).normalize_and_length();
    let normal1 = if len > Real::EPSILON { n } else { Vector::X };
    Hit {
        dist: len - r1 - r2,
        point1: c1 + normal1 * r1,
        normal1,
    }
}

/// A convex shape against a ball of centre `c` (base frame) and radius `r`.
fn shape_ball(g1: &Geom, p1: &Placed, c: Vector, r: Real) -> Hit {
    if let Geom::Capsule(cap) = g1 {
        // The closed form on parry's segment projection.
        let seg = &p1.segment;
        let q = seg.project_local_point(c, true).point;
        let (n, len) = (c - q).normalize_and_length();
        let normal1 = if len > Real::EPSILON {
            n
        } else {
            seg.direction()
                .map_or(Vector::X, |d| d.any_orthonormal_vector())
        };
        return Hit {
            dist: len - cap.radius - r,
            point1: q + normal1 * cap.radius,
            normal1,
        };
    }
    let pos12 = Pose::from_translation(p1.pose.inverse_transform_point(c));
    let ball = Ball::new(r);
    let contact = match g1 {
        Geom::Cuboid(s) => contact_convex_polyhedron_ball(&pos12, s, &ball, Real::MAX),
        Geom::Cylinder(s) => contact_convex_polyhedron_ball(&pos12, s, &ball, Real::MAX),
        Geom::Hull(s) => contact_convex_polyhedron_ball(&pos12, s, &ball, Real::MAX),
        Geom::Capsule(s) => contact_convex_polyhedron_ball(&pos12, s, &ball, Real::MAX),
        Geom::Ball(s) => contact_convex_polyhedron_ball(&pos12, s, &ball, Real::MAX),
    };
    match contact {
        Some(k) => Hit {
            dist: k.dist,
            point1: p1.pose * k.point1,
            normal1: p1.pose.rotation * k.normal1,
        },
        // Not reached with an infinite prediction; a touching pair is the
        // conservative answer.
        None => Hit {
            dist: 0.0,
            point1: p1.center,
            normal1: (c - p1.center).try_normalize().unwrap_or(Vector::X),
        },
    }
}

/// Two capsules from their segments' closest points. Capsules are segments
/// grown by their radii, so this is exact even when the segments cross: the
/// segments' own overlap is flat and has no depth, and the depth is the sum
/// of the radii.
fn capsule_capsule(s1: &Segment, r1: Real, s2: &Segment, r2: Real) -> Hit {
    let (l1, l2) = closest_points_segment_segment_with_locations_nD((&s1.a, &s1.b), (&s2.a, &s2.b));
    let (q1, q2) = (s1.point_at(&l1), s2.point_at(&l2));
    let (n, len) = (q2 - q1).normalize_and_length();
    let normal1 = if len > 1e-12 {
        n
    } else {
        // Crossing: out of the plane of both segments, toward the second.
        let (d1, d2) = (s1.b - s1.a, s2.b - s2.a);
        let n = d1
            .cross(d2)
            .try_normalize()
            .or_else(|| d1.try_normalize().map(|d| d.any_orthonormal_vector()))
            .or_else(|| d2.try_normalize().map(|d| d.any_orthonormal_vector()))
            .unwrap_or(Vector::X);
        let towards = 0.5 * (s2.a + s2.b - s1.a - s1.b);
        if n.dot(towards) < 0.0 { -n } else { n }
    };
    Hit {
        dist: len - r1 - r2,
        point1: q1 + normal1 * r1,
        normal1,
    }
}

/// Any two convex shapes: GJK between their cores (a capsule's core is its
/// segment, which GJK resolves exactly where the rounded shape would only
/// converge), and EPA when the cores overlap; the radii are then subtracted.
fn general(g1: &Geom, p1: &Placed, g2: &Geom, p2: &Placed, cutoff: Real) -> Option<Hit> {
    if (p2.center - p1.center).length() - p1.radius - p2.radius >= cutoff {
        return None;
    }
    let ((g1, r1), (g2, r2)) = (g1.core(), g2.core());
    let pos12 = p1.pose.inv_mul(&p2.pose);
    let dir = pos12.translation.try_normalize().unwrap_or(Vector::X);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&pos12, g1, g2, dir));
    let local = match gjk::closest_points(&pos12, g1, g2, Real::MAX, true, &mut simplex) {
        GJKResult::ClosestPoints(a, b, n) => Some((a, b, n)),
        GJKResult::Intersection => {
            EPA_BUFFERS.with(|epa| epa.borrow_mut().closest_points(&pos12, g1, g2, &simplex))
        }
        _ => None,
    };
    Some(match local {
        // `b` is the witness point on the second core in the first's frame,
        // `n` the unit normal from the first toward the second.
        Some((a, b, n)) => Hit {
            dist: (b - a).dot(n) - r1 - r2,
            point1: p1.pose * (a + n * r1),
            normal1: p1.pose.rotation * n,
        },
        // Degenerate overlap that EPA cannot measure: the cores touch at
        // least, so the depth is at least the sum of the radii.
        None => Hit {
            dist: -r1 - r2,
            point1: p1.center,
            normal1: (p2.center - p1.center).try_normalize().unwrap_or(Vector::X),
        },
    })
}

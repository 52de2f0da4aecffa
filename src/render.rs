//! Pictures of an answer: the robot's collision shapes at a configuration,
//! every obstacle, the goal frame and the reached tip frame, and the closest
//! link–obstacle pair, in three orthographic views (front, side, top) and an
//! isometric one, as one SVG.
//!
//! The scheme: a [`Shot`] says what to draw (a chain, its obstacles, a
//! configuration, a goal, a title); [`draw`] places the chain's bodies by
//! forward kinematics, measures every link's clearance with the same parry
//! model the solver checks with, and writes the SVG. Each [`View`] is an
//! orthographic projection onto two unit axes of the base frame: a ball
//! projects to a circle, a capsule to a stadium (a line with round caps as
//! wide as the capsule), and boxes, cylinders and mesh hulls to the convex
//! hull of their projected corners or rim points, so every outline is exact
//! (a cylinder's to its 24-point rims). Shapes are painted far to near by the
//! depth of their centres. All four views share one scale, fitted to the
//! robot, the goal and the tip; obstacles widen the frame by at most the
//! robot's own size (a huge table is cut off at the panel's edge). The same
//! shot gives the same bytes: nothing depends on the clock or the machine.
//!
//! Links are filled by their clearance ([`clearance_colour`]): red in
//! collision, orange below the margin, then yellow through green up to
//! [`CLEARANCE_SPAN`] beyond the margin; blue where there is nothing to be
//! clear of. `docs/pictures.md` shows the pictures and the scale.
//!
//! This module is the outer ring: it uses the library as a user does, and
//! nothing in the pipeline imports it.
//!
//! ```
//! use edmik::render::{Shot, View, draw};
//! let chain = edmik::Chain::planar(3);
//! let picture = draw(&Shot::new(&chain, &[], &[0.3, -0.2, 0.5]))?;
//! assert!(picture.svg.starts_with("<svg"));
//! let [x, y] = picture.layout.pixel(View::Top, &[0.0, 0.0, 0.0].into());
//! assert!(x > 0.0 && y > 0.0);
//! # Ok::<(), edmik::Error>(())
//! ```

use std::fmt::Write;

use nalgebra::{Isometry3, Point3, Vector3};

use crate::collision::{self, Body, CollisionModel, CollisionSettings};
use crate::error::{Error, Result};
use crate::goal::Goal;
use crate::obstacle::Obstacle;
use crate::robot::{Chain, Shape};
use crate::solver::{Solution, Solver, Status};

/// Writes into a `String` (which cannot fail).
macro_rules! w {
    ($s:expr, $($t:tt)*) => {{
        let _ = write!($s, $($t)*);
    }};
}

/// One of the four views of a picture: an orthographic projection of the
/// base frame onto a right and an up axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// The x–z plane seen from −y: x to the right, z up.
    Front,
    /// The y–z plane seen from +x: y to the right, z up.
    Side,
    /// The x–y plane seen from +z: x to the right, y up.
    Top,
    /// Seen from (1, −1, 1): x to the lower right, y to the upper right,
    /// z up.
    Iso,
}

impl View {
    /// The four views in the order they are laid out: front and side on top,
    /// top and isometric below.
    pub const ALL: [View; 4] = [View::Front, View::Side, View::Top, View::Iso];

    /// The view's name as its panel is labelled.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front (from −y)",
            View::Side => "side (from +x)",
            View::Top => "top (from +z)",
            View::Iso => "isometric (from +x −y +z)",
        }
    }

    /// The view's right and up directions in the base frame: orthogonal unit
    /// vectors; their cross product points toward the viewer.
    pub fn basis(self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            View::Front => (Vector3::x(), Vector3::z()),
            View::Side => (Vector3::y(), Vector3::z()),
            View::Top => (Vector3::x(), Vector3::y()),
            View::Iso => (
                Vector3::new(1.0, 1.0, 0.0) / 2f64.sqrt(),
                Vector3::new(-1.0, 1.0, 2.0) / 6f64.sqrt(),
            ),
        }
    }

    /// Where `p` lands in the view's plane, metres: `[right, up]`.
    pub fn project(self, p: &Point3<f64>) -> [f64; 2] {
        let (r, u) = self.basis();
        [r.dot(&p.coords), u.dot(&p.coords)]
    }

    /// How near `p` is to the viewer, metres (larger is nearer).
    pub fn depth(self, p: &Point3<f64>) -> f64 {
        let (r, u) = self.basis();
        r.cross(&u).dot(&p.coords)
    }

    fn index(self) -> usize {
        match self {
            View::Front => 0,
            View::Side => 1,
            View::Top => 2,
            View::Iso => 3,
        }
    }
}

/// Width of a picture, pixels.
pub const WIDTH: f64 = 1200.0;
/// Height of a picture, pixels.
pub const HEIGHT: f64 = HEADER + 2.0 * PANEL_H + GAP + FOOTER;
const HEADER: f64 = 64.0;
const FOOTER: f64 = 58.0;
const PANEL_W: f64 = 585.0;
const PANEL_H: f64 = 430.0;
const GAP: f64 = 10.0;
/// Room inside a panel's edges: for its label above and its scale bar below.
const PAD_TOP: f64 = 30.0;
const PAD_BOTTOM: f64 = 40.0;
const PAD_SIDE: f64 = 24.0;
/// Length of a drawn frame axis, pixels (for an axis in the view's plane).
const AXIS_PX: f64 = 30.0;

/// Where things land in a picture: one scale for all views, a centre per
/// view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Pixels per metre, the same in every view.
    pub scale: f64,
    /// Per view: the panel's left, top, width and height (pixels) and the
    /// point of the view's plane at its centre (metres).
    panels: [([f64; 4], [f64; 2]); 4],
}

impl Layout {
    /// The pixel `[x, y]` (x to the right, y down, from the picture's top
    /// left corner) where point `p` of the base frame lands in `view`.
    pub fn pixel(&self, view: View, p: &Point3<f64>) -> [f64; 2] {
        let [u, v] = view.project(p);
        let ([x, y, w, h], [cu, cv]) = self.panels[view.index()];
        let (mx, my) = (x + 0.5 * w, y + PAD_TOP + 0.5 * (h - PAD_TOP - PAD_BOTTOM));
        [mx + (u - cu) * self.scale, my - (v - cv) * self.scale]
    }

    /// The panel of `view`: left, top, width and height, pixels.
    pub fn panel(&self, view: View) -> [f64; 4] {
        self.panels[view.index()].0
    }
}

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub [u8; 3]);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        let [r, g, b] = self.0;
        format!("#{r:02x}{g:02x}{b:02x}")
    }

    /// The colour a fraction `t` (0 … 1) of the way to `other`.
    fn mix(self, other: Rgb, t: f64) -> Rgb {
        let t = t.clamp(0.0, 1.0);
        let c = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
        Rgb([
            c(self.0[0], other.0[0]),
            c(self.0[1], other.0[1]),
            c(self.0[2], other.0[2]),
        ])
    }

    /// The colour's outline shade: 40 % darker.
    fn darker(self) -> Rgb {
        self.mix(Rgb([0, 0, 0]), 0.4)
    }
}

/// A link in collision (clearance < 0).
pub const COLLIDING: Rgb = Rgb([0xd6, 0x27, 0x28]);
/// A link clear of everything, but by less than the margin.
pub const BELOW_MARGIN: Rgb = Rgb([0xf5, 0x8b, 0x1f]);
/// A link with nothing to be clear of (no obstacles, no self-collision).
pub const NEUTRAL: Rgb = Rgb([0x4c, 0x78, 0xa8]);
/// The scale from the margin (its first stop) to [`CLEARANCE_SPAN`] beyond
/// it (its last): fraction of the span, colour.
const SCALE: [(f64, Rgb); 3] = [
    (0.0, Rgb([0xf2, 0xc1, 0x2e])),
    (0.25, Rgb([0x9c, 0xc8, 0x3c])),
    (1.0, Rgb([0x2a, 0x9d, 0x5c])),
];
/// Beyond the margin by this much (metres) or more, a link is full green.
pub const CLEARANCE_SPAN: f64 = 0.2;

/// The fill of a link whose smallest clearance is `clearance` (`None`:
/// nothing to check against), given the margin: [`COLLIDING`] below 0,
/// [`BELOW_MARGIN`] below the margin, then yellow → yellow-green → green
/// over [`CLEARANCE_SPAN`] metres beyond it, [`NEUTRAL`] for `None`.
pub fn clearance_colour(clearance: Option<f64>, margin: f64) -> Rgb {
    let Some(d) = clearance else {
        return NEUTRAL;
    };
    if d < 0.0 {
        return COLLIDING;
    }
    if d < margin {
        return BELOW_MARGIN;
    }
    let t = ((d - margin) / CLEARANCE_SPAN).clamp(0.0, 1.0);
    let k = if t <= SCALE[1].0 { 0 } else { 1 };
    let (t0, c0) = SCALE[k];
    let (t1, c1) = SCALE[k + 1];
    c0.mix(c1, (t - t0) / (t1 - t0))
}

/// What a picture shows.
#[derive(Clone, Debug)]
pub struct Shot<'a> {
    /// The robot (links without collision geometry are drawn with the
    /// fallback capsule the solver would give them).
    pub chain: &'a Chain,
    /// The obstacles, in the base frame.
    pub obstacles: &'a [Obstacle],
    /// One angle per joint.
    pub q: &'a [f64],
    /// The goal, drawn as a target with its frame (dashed axes).
    pub goal: Option<&'a Goal>,
    /// The clearance links must keep, metres (colours and the red pair).
    pub margin: f64,
    /// Whether non-adjacent links are checked against each other.
    pub self_collision: bool,
    /// Radius of the capsule around a link without collision geometry.
    pub fallback_radius: f64,
    /// The title line.
    pub title: String,
    /// The line under the title.
    pub caption: String,
}

impl<'a> Shot<'a> {
    /// `chain` at `q` among `obstacles`: no goal, no margin, no
    /// self-collision, the solver's default fallback radius, no title.
    pub fn new(chain: &'a Chain, obstacles: &'a [Obstacle], q: &'a [f64]) -> Shot<'a> {
        Shot {
            chain,
            obstacles,
            q,
            goal: None,
            margin: 0.0,
            self_collision: false,
            fallback_radius: crate::Config::default().fallback_link_radius,
            title: String::new(),
            caption: String::new(),
        }
    }

    /// `solution` to `goal`, as `solver` found it: its robot, obstacles,
    /// margin and self-collision switch; the title is `label` and the
    /// status, the caption the errors, the clearance and its pair, the
    /// attempts and (with `time`) the solve's time. An unreachable goal
    /// shows the start; any other failed goal its best attempt.
    pub fn of_answer(
        solver: &'a Solver,
        goal: &'a Goal,
        solution: &'a Solution,
        label: &str,
        time: bool,
    ) -> Shot<'a> {
        let config = solver.config();
        let mut caption = Vec::new();
        match solution.status {
            Status::Unreachable { excess } => caption.push(format!(
                "the goal lies {excess:.4} m beyond the chain's reach: the start is drawn"
            )),
            _ => {
                caption.push(format!(
                    "position error {:.2e} m, orientation error {:.2e} rad",
                    solution.position_error, solution.orientation_error
                ));
                if let Some(c) = &solution.clearance {
                    caption.push(format!(
                        "clearance {:+.4} m ({})",
                        c.distance,
                        solver.describe(c)
                    ));
                }
                caption.push(format!("{} attempt(s)", solution.attempts));
            }
        }
        if time {
            caption.push(format!("{:.3} ms", solution.time.as_secs_f64() * 1e3));
        }
        let failed = solution.failures.names();
        if !failed.is_empty() && !matches!(solution.status, Status::Unreachable { .. }) {
            caption.push(format!("best attempt, failed: {}", failed.join(", ")));
        }
        Shot {
            chain: solver.chain(),
            obstacles: solver.obstacles(),
            q: &solution.q,
            goal: Some(goal),
            margin: config.margin,
            self_collision: config.self_collision,
            fallback_radius: config.fallback_link_radius,
            title: format!("{label}: {}", solution.status.as_str()),
            caption: caption.join(" · "),
        }
    }
}

/// The closest pair of a picture: a link and what it is nearest to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// Index of the link in `chain.links`.
    pub link: usize,
    /// An obstacle, or a second link.
    pub other: Body,
    /// Signed distance, metres (negative: penetration depth).
    pub distance: f64,
    /// The nearest point on the link, base frame.
    pub on_link: Point3<f64>,
    /// The nearest point on the other, base frame.
    pub on_other: Point3<f64>,
}

/// A drawn picture.
#[derive(Clone, Debug)]
pub struct Picture {
    /// The SVG document.
    pub svg: String,
    /// Where points of the base frame land in it.
    pub layout: Layout,
    /// Each link's smallest clearance, metres (`None`: nothing to check
    /// against), in `chain.links` order.
    pub clearances: Vec<Option<f64>>,
    /// Each link's fill ([`clearance_colour`] of its clearance).
    pub colours: Vec<Rgb>,
    /// The closest pair, if anything is checked.
    pub closest: Option<Closest>,
}

/// A shape in the base frame, as far as drawing goes.
#[derive(Clone, Debug)]
enum Solid {
    /// A ball: centre, radius.
    Ball(Point3<f64>, f64),
    /// A capsule: segment ends, radius.
    Stadium(Point3<f64>, Point3<f64>, f64),
    /// The convex hull of points.
    Hull(Vec<Point3<f64>>),
}

impl Solid {
    fn centre(&self) -> Point3<f64> {
        match self {
            Solid::Ball(c, _) => *c,
            Solid::Stadium(a, b, _) => nalgebra::center(a, b),
            Solid::Hull(p) => {
                let sum: Vector3<f64> = p.iter().map(|p| p.coords).sum();
                Point3::from(sum / p.len().max(1) as f64)
            }
        }
    }

    /// Points and radii whose balls hold the shape.
    fn blobs(&self, out: &mut Vec<(Point3<f64>, f64)>) {
        match self {
            Solid::Ball(c, r) => out.push((*c, *r)),
            Solid::Stadium(a, b, r) => out.extend([(*a, *r), (*b, *r)]),
            Solid::Hull(p) => out.extend(p.iter().map(|p| (*p, 0.0))),
        }
    }
}

/// What a solid stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Owner {
    /// A collider of link `i`; `outline`: a mesh hull, drawn as an outline.
    Link { link: usize, outline: bool },
    /// Obstacle `i`.
    Obstacle(usize),
}

/// The solid of a collider shape placed at `pose`.
fn solid_of(shape: &Shape, pose: &Isometry3<f64>) -> Solid {
    let at = |x: f64, y: f64, z: f64| pose * Point3::new(x, y, z);
    match shape {
        Shape::Sphere { radius } => Solid::Ball(at(0.0, 0.0, 0.0), *radius),
        Shape::Capsule { radius, length } => {
            let h = 0.5 * length;
            Solid::Stadium(at(0.0, 0.0, -h), at(0.0, 0.0, h), *radius)
        }
        Shape::Segment { a, b, radius } => {
            Solid::Stadium(pose * Point3::from(*a), pose * Point3::from(*b), *radius)
        }
        Shape::Cylinder { radius, length } => {
            let h = 0.5 * length;
            let rim = (0..24).flat_map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 24.0;
                let (s, c) = t.sin_cos();
                [
                    at(radius * c, radius * s, -h),
                    at(radius * c, radius * s, h),
                ]
            });
            Solid::Hull(rim.collect())
        }
        Shape::Box { size } => {
            let [x, y, z] = size.map(|s| 0.5 * s);
            Solid::Hull(corners(|sx, sy, sz| at(sx * x, sy * y, sz * z)))
        }
        Shape::Hull { points } => {
            Solid::Hull(points.iter().map(|p| pose * Point3::from(*p)).collect())
        }
    }
}

/// The eight corners `f(±1, ±1, ±1)`.
fn corners(f: impl Fn(f64, f64, f64) -> Point3<f64>) -> Vec<Point3<f64>> {
    (0..8)
        .map(|k| {
            let sign = |bit: usize| if k >> bit & 1 == 0 { -1.0 } else { 1.0 };
            f(sign(2), sign(1), sign(0))
        })
        .collect()
}

fn obstacle_solid(o: &Obstacle) -> Solid {
    match o {
        Obstacle::Sphere { center, radius } => Solid::Ball(*center, *radius),
        Obstacle::Capsule { a, b, radius } => Solid::Stadium(*a, *b, *radius),
        Obstacle::Box {
            center,
            half_extents: h,
            rotation,
        } => Solid::Hull(corners(|x, y, z| {
            center + rotation * Vector3::new(x * h.x, y * h.y, z * h.z)
        })),
    }
}

/// The convex hull of 2-D points, counter-clockwise in a y-up frame
/// (Andrew's monotone chain; collinear points dropped).
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// A pixel coordinate with one decimal (no `-0.0`).
fn px(x: f64) -> String {
    let s = format!("{x:.1}");
    if s == "-0.0" { "0.0".into() } else { s }
}

/// Text for SVG or HTML: `&`, `<`, `>`, `"` and `'` escaped.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&#39;"),
            c => s.push(c),
        }
    }
    s
}

/// A length with a unit that reads well for a scale bar: 1, 2 or 5 times a
/// power of ten, at most `most` metres.
fn nice_length(most: f64) -> f64 {
    let p = 10f64.powf(most.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * p)
        .find(|&l| l <= most)
        .unwrap_or(p)
}

/// A length in metres for a label (`0.2 m`, `5 mm`, `10 m`).
fn length_label(l: f64) -> String {
    if l < 0.01 {
        format!("{} mm", trim(l * 1e3))
    } else if l < 1.0 {
        format!("{} cm", trim(l * 1e2))
    } else {
        format!("{} m", trim(l))
    }
}

fn trim(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Draws `shot`: the SVG and where things landed in it. An error where the
/// configuration does not hold one finite angle per joint.
pub fn draw(shot: &Shot) -> Result<Picture> {
    let n = shot.chain.dof();
    if shot.q.len() != n || shot.q.iter().any(|x| !x.is_finite()) {
        return Err(Error::Invalid(format!(
            "render: the configuration must hold {n} finite angles (one per joint of {}), got {:?}",
            shot.chain.name, shot.q
        )));
    }
    let settings = CollisionSettings {
        default_radius: shot.fallback_radius,
        self_collision: shot.self_collision,
    };
    let mut chain = shot.chain.clone();
    collision::resolve_colliders(&mut chain, &settings);
    let mut frames = vec![Isometry3::identity(); n + 1];
    chain.body_frames(shot.q, &mut frames);

    // Clearances: every pair, with witness points.
    let mut clearances: Vec<Option<f64>> = vec![None; chain.links.len()];
    let mut closest: Option<Closest> = None;
    if !shot.obstacles.is_empty() || shot.self_collision {
        let model = CollisionModel::new(&chain, shot.obstacles, &settings);
        let mut contacts = Vec::new();
        model.contacts(&chain, &frames, f64::INFINITY, &mut contacts);
        for c in &contacts {
            let mut lower = |i: usize| {
                clearances[i] = Some(clearances[i].map_or(c.distance, |d: f64| d.min(c.distance)));
            };
            lower(c.link);
            if let Body::Link(j) = c.other {
                lower(j);
            }
            if closest.is_none_or(|b| c.distance < b.distance) {
                closest = Some(Closest {
                    link: c.link,
                    other: c.other,
                    distance: c.distance,
                    on_link: c.point,
                    on_other: c.point - c.normal * c.distance,
                });
            }
        }
    }
    let colours: Vec<Rgb> = clearances
        .iter()
        .map(|&d| clearance_colour(d, shot.margin))
        .collect();
    let red_pair = closest.filter(|c| c.distance < shot.margin);

    // The solids.
    let mut solids: Vec<(Owner, Solid)> = Vec::new();
    for (i, link) in chain.links.iter().enumerate() {
        let pose = frames[link.body] * link.offset;
        for c in &link.colliders {
            let outline = matches!(c.shape, Shape::Hull { .. });
            solids.push((
                Owner::Link { link: i, outline },
                solid_of(&c.shape, &(pose * c.origin)),
            ));
        }
    }
    let robot_solids = solids.len();
    for (i, o) in shot.obstacles.iter().enumerate() {
        solids.push((Owner::Obstacle(i), obstacle_solid(o)));
    }
    let tip = chain.tip_pose(&frames);
    let joints: Vec<Point3<f64>> = (0..n).map(|j| chain.joint_axis(&frames, j).0).collect();

    let layout = fit(
        &solids[..robot_solids],
        &solids[robot_solids..],
        shot,
        &tip,
        &joints,
    );
    let mut svg = String::with_capacity(64 * 1024);
    w!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"sans-serif\">\n"
    );
    w!(
        svg,
        "<rect width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"#ffffff\"/>\n"
    );
    w!(svg, "<defs>");
    for view in View::ALL {
        let [x, y, w, h] = layout.panel(view);
        w!(
            svg,
            "<clipPath id=\"clip-{}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
            view.index(),
            px(x),
            px(y),
            px(w),
            px(h)
        );
    }
    w!(svg, "</defs>\n");
    w!(
        svg,
        "<text x=\"12\" y=\"26\" font-size=\"18\" font-weight=\"bold\">{}</text>\n",
        escape(&shot.title)
    );
    w!(
        svg,
        "<text x=\"12\" y=\"50\" font-size=\"13\" fill=\"#333333\">{}</text>\n",
        escape(&shot.caption)
    );
    for view in View::ALL {
        let [x, y, w, h] = layout.panel(view);
        w!(
            svg,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#f8f8f6\" stroke=\"#c8c8c8\"/>\n",
            px(x),
            px(y),
            px(w),
            px(h)
        );
        w!(svg, "<g clip-path=\"url(#clip-{})\">\n", view.index());
        let mut order: Vec<usize> = (0..solids.len()).collect();
        let depth: Vec<f64> = solids
            .iter()
            .map(|(_, s)| view.depth(&s.centre()))
            .collect();
        order.sort_by(|&a, &b| depth[a].total_cmp(&depth[b]).then(a.cmp(&b)));
        for k in order {
            let (owner, solid) = &solids[k];
            let red = red_pair.is_some_and(|c| match *owner {
                Owner::Link { link, .. } => link == c.link || c.other == Body::Link(link),
                Owner::Obstacle(i) => c.other == Body::Obstacle(i),
            });
            let style = match *owner {
                Owner::Link { link, outline } => {
                    let fill = colours[link];
                    let stroke = if red {
                        COLLIDING.darker()
                    } else {
                        fill.darker()
                    };
                    Style {
                        fill,
                        fill_opacity: if outline { 0.3 } else { 1.0 },
                        stroke,
                        stroke_width: if red {
                            3.0
                        } else if outline {
                            1.6
                        } else {
                            1.0
                        },
                    }
                }
                Owner::Obstacle(_) => Style {
                    fill: Rgb([0xa3, 0xa6, 0xab]),
                    fill_opacity: 0.55,
                    stroke: if red {
                        COLLIDING
                    } else {
                        Rgb([0x6b, 0x70, 0x75])
                    },
                    stroke_width: if red { 3.0 } else { 1.0 },
                },
            };
            shape_svg(&mut svg, &layout, view, solid, &style);
        }
        for j in &joints {
            let [x, y] = layout.pixel(view, j);
            w!(
                svg,
                "<circle cx=\"{}\" cy=\"{}\" r=\"2.2\" fill=\"#303030\"/>\n",
                px(x),
                px(y)
            );
        }
        if let Some(goal) = shot.goal {
            goal_svg(&mut svg, &layout, view, goal);
        }
        frame_svg(&mut svg, &layout, view, &tip, &[0, 1, 2], false);
        let [x, y] = layout.pixel(view, &tip.translation.vector.into());
        w!(
            svg,
            "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"#202020\"/>\n",
            px(x),
            px(y)
        );
        if let Some(c) = &closest {
            pair_svg(&mut svg, &layout, view, c, red_pair.is_some());
        }
        w!(svg, "</g>\n");
        panel_furniture(&mut svg, &layout, view);
    }
    legend_svg(
        &mut svg,
        shot.margin,
        !shot.obstacles.is_empty() || shot.self_collision,
    );
    w!(svg, "</svg>\n");
    Ok(Picture {
        svg,
        layout,
        clearances,
        colours,
        closest,
    })
}

/// How a solid is painted.
struct Style {
    fill: Rgb,
    fill_opacity: f64,
    stroke: Rgb,
    stroke_width: f64,
}

fn shape_svg(svg: &mut String, layout: &Layout, view: View, solid: &Solid, st: &Style) {
    let s = layout.scale;
    let fill = if st.fill_opacity < 1.0 {
        format!(
            "fill=\"{}\" fill-opacity=\"{}\"",
            st.fill.hex(),
            st.fill_opacity
        )
    } else {
        format!("fill=\"{}\"", st.fill.hex())
    };
    let circle = |svg: &mut String, c: &Point3<f64>, r: f64| {
        let [x, y] = layout.pixel(view, c);
        w!(
            svg,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {fill} stroke=\"{}\" stroke-width=\"{}\"/>\n",
            px(x),
            px(y),
            px((r * s).max(0.5)),
            st.stroke.hex(),
            st.stroke_width
        );
    };
    match solid {
        Solid::Ball(c, r) => circle(svg, c, *r),
        Solid::Stadium(a, b, r) => {
            let ([xa, ya], [xb, yb]) = (layout.pixel(view, a), layout.pixel(view, b));
            if (xa - xb).hypot(ya - yb) < 0.05 {
                circle(svg, a, *r);
                return;
            }
            let width = (2.0 * r * s).max(1.0);
            let line = format!(
                "x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke-linecap=\"round\"",
                px(xa),
                px(ya),
                px(xb),
                px(yb)
            );
            // The outline: a wider stroke below; the fill: the stroke on top.
            w!(
                svg,
                "<line {line} stroke=\"{}\" stroke-width=\"{}\"/>",
                st.stroke.hex(),
                px(width + 2.0 * st.stroke_width)
            );
            let opacity = if st.fill_opacity < 1.0 {
                format!(" stroke-opacity=\"{}\"", st.fill_opacity)
            } else {
                String::new()
            };
            w!(
                svg,
                "<line {line} stroke=\"{}\" stroke-width=\"{}\"{opacity}/>\n",
                st.fill.hex(),
                px(width)
            );
        }
        Solid::Hull(points) => {
            let flat: Vec<[f64; 2]> = points.iter().map(|p| layout.pixel(view, p)).collect();
            let hull = convex_hull(&flat);
            let mut pts = String::new();
            for (k, [x, y]) in hull.iter().enumerate() {
                if k > 0 {
                    pts.push(' ');
                }
                w!(pts, "{},{}", px(*x), px(*y));
            }
            w!(
                svg,
                "<polygon points=\"{pts}\" {fill} stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"/>\n",
                st.stroke.hex(),
                st.stroke_width
            );
        }
    }
}

/// Colours of the x, y and z axes of a drawn frame.
const AXIS_COLOURS: [&str; 3] = ["#e53935", "#43a047", "#1e88e5"];

/// The axes `which` of `pose`, `AXIS_PX` long where they lie in the view's
/// plane; dashed for a goal.
fn frame_svg(
    svg: &mut String,
    layout: &Layout,
    view: View,
    pose: &Isometry3<f64>,
    which: &[usize],
    dashed: bool,
) {
    let o = Point3::from(pose.translation.vector);
    let [x0, y0] = layout.pixel(view, &o);
    for &k in which {
        let mut axis = Vector3::zeros();
        axis[k] = AXIS_PX / layout.scale;
        let [x1, y1] = layout.pixel(view, &(o + pose.rotation * axis));
        w!(
            svg,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2.2\"{}/>\n",
            px(x0),
            px(y0),
            px(x1),
            px(y1),
            AXIS_COLOURS[k],
            if dashed {
                " stroke-dasharray=\"5 3\""
            } else {
                ""
            }
        );
    }
}

/// The goal: a target ring at its position, and its frame (a pose goal's
/// three axes, an aim goal's z axis) dashed.
fn goal_svg(svg: &mut String, layout: &Layout, view: View, goal: &Goal) {
    let p = goal.point();
    match goal {
        Goal::Pose(pose) => frame_svg(svg, layout, view, pose, &[0, 1, 2], true),
        Goal::Aim { direction, .. } => {
            let d = direction.into_inner();
            let up = if d.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let pose = Isometry3::face_towards(&p, &(p + d), &up);
            frame_svg(svg, layout, view, &pose, &[2], true);
        }
        Goal::Position(_) => {}
    }
    let [x, y] = layout.pixel(view, &p);
    w!(
        svg,
        "<circle cx=\"{}\" cy=\"{}\" r=\"8\" fill=\"none\" stroke=\"#c2185b\" stroke-width=\"2\"/>",
        px(x),
        px(y)
    );
    w!(
        svg,
        "<path d=\"M{} {}h-6M{} {}h6M{} {}v-6M{} {}v6\" stroke=\"#c2185b\" stroke-width=\"1.5\"/>\n",
        px(x - 8.0),
        px(y),
        px(x + 8.0),
        px(y),
        px(x),
        px(y - 8.0),
        px(x),
        px(y + 8.0)
    );
}

/// The closest pair: a segment between its witness points, labelled with
/// the distance; red when below the margin.
fn pair_svg(svg: &mut String, layout: &Layout, view: View, c: &Closest, red: bool) {
    let ([xa, ya], [xb, yb]) = (
        layout.pixel(view, &c.on_link),
        layout.pixel(view, &c.on_other),
    );
    let colour = if red {
        COLLIDING.hex()
    } else {
        "#222222".into()
    };
    w!(
        svg,
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{colour}\" stroke-width=\"1.8\"/>",
        px(xa),
        px(ya),
        px(xb),
        px(yb)
    );
    for (x, y) in [(xa, ya), (xb, yb)] {
        w!(
            svg,
            "<circle cx=\"{}\" cy=\"{}\" r=\"2.5\" fill=\"{colour}\"/>",
            px(x),
            px(y)
        );
    }
    w!(
        svg,
        "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"{colour}\" stroke=\"#ffffff\" stroke-width=\"3\" paint-order=\"stroke\">{:.4} m</text>\n",
        px(0.5 * (xa + xb) + 6.0),
        px(0.5 * (ya + yb) - 6.0),
        c.distance
    );
}

/// A panel's label, the base frame's axes and a scale bar.
fn panel_furniture(svg: &mut String, layout: &Layout, view: View) {
    let [x, y, w, h] = layout.panel(view);
    w!(
        svg,
        "<text x=\"{}\" y=\"{}\" font-size=\"13\" fill=\"#444444\">{}</text>\n",
        px(x + 8.0),
        px(y + 18.0),
        escape(view.name())
    );
    // The base frame's axes, in the bottom right corner.
    let (ox, oy) = (x + w - 46.0, y + h - 28.0);
    let (r, u) = view.basis();
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        let mut e = Vector3::zeros();
        e[k] = 1.0;
        let (dx, dy) = (22.0 * r.dot(&e), -22.0 * u.dot(&e));
        if dx.hypot(dy) < 3.0 {
            // Along the line of sight: a dot (toward the viewer) or a cross.
            let toward = r.cross(&u).dot(&e) > 0.0;
            w!(
                svg,
                "<circle cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"{}\" stroke=\"{}\"/>",
                px(ox),
                px(oy),
                if toward { AXIS_COLOURS[k] } else { "none" },
                AXIS_COLOURS[k]
            );
            w!(
                svg,
                "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"{}\">{name}</text>",
                px(ox - 14.0),
                px(oy + 14.0),
                AXIS_COLOURS[k]
            );
            continue;
        }
        w!(
            svg,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\"/>",
            px(ox),
            px(oy),
            px(ox + dx),
            px(oy + dy),
            AXIS_COLOURS[k]
        );
        w!(
            svg,
            "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"{}\" text-anchor=\"middle\">{name}</text>",
            px(ox + 1.35 * dx),
            px(oy + 1.35 * dy + 4.0),
            AXIS_COLOURS[k]
        );
    }
    svg.push('\n');
    // The scale bar, bottom left.
    let length = nice_length(0.3 * w / layout.scale);
    let bar = length * layout.scale;
    let (bx, by) = (x + 14.0, y + h - 16.0);
    w!(
        svg,
        "<path d=\"M{} {}v6h{}v-6\" fill=\"none\" stroke=\"#333333\" stroke-width=\"1.5\"/>",
        px(bx),
        px(by - 6.0),
        px(bar)
    );
    w!(
        svg,
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#333333\" text-anchor=\"middle\">{}</text>\n",
        px(bx + 0.5 * bar),
        px(by - 9.0),
        length_label(length)
    );
}

/// The colour scale and what the marks mean, along the bottom.
fn legend_svg(svg: &mut String, margin: f64, checked: bool) {
    let y = HEIGHT - FOOTER + 12.0;
    let mut x = 14.0;
    w!(
        svg,
        "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#333333\">link clearance:</text>",
        px(x),
        px(y + 11.0)
    );
    x += 96.0;
    let swatch = |svg: &mut String, x: f64, colour: Rgb, label: &str| {
        w!(
            svg,
            "<rect x=\"{}\" y=\"{}\" width=\"14\" height=\"14\" fill=\"{}\"/>",
            px(x),
            px(y),
            colour.hex()
        );
        w!(
            svg,
            "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#333333\">{}</text>",
            px(x + 18.0),
            px(y + 11.0),
            escape(label)
        );
    };
    if checked {
        swatch(svg, x, COLLIDING, "< 0");
        x += 52.0;
        if margin > 0.0 {
            swatch(svg, x, BELOW_MARGIN, "< margin");
            x += 82.0;
        }
        // The continuous part: margin … margin + span, in 20 steps.
        let steps = 20;
        let cell = 8.0;
        for k in 0..steps {
            let d = margin + CLEARANCE_SPAN * (k as f64 + 0.5) / steps as f64;
            w!(
                svg,
                "<rect x=\"{}\" y=\"{}\" width=\"{cell}\" height=\"14\" fill=\"{}\"/>",
                px(x + cell * k as f64),
                px(y),
                clearance_colour(Some(d), margin).hex()
            );
        }
        let end = x + cell * steps as f64;
        for (t, label) in [
            (
                0.0,
                if margin > 0.0 {
                    "margin".to_string()
                } else {
                    "0".to_string()
                },
            ),
            (0.5, format!("+{}", length_label(0.5 * CLEARANCE_SPAN))),
            (1.0, format!("≥ +{}", length_label(CLEARANCE_SPAN))),
        ] {
            w!(
                svg,
                "<text x=\"{}\" y=\"{}\" font-size=\"11\" fill=\"#333333\" text-anchor=\"middle\">{}</text>",
                px(x + t * (end - x)),
                px(y + 28.0),
                escape(&label)
            );
        }
        x = end + 40.0;
    } else {
        swatch(svg, x, NEUTRAL, "nothing to check (no obstacles)");
        x += 230.0;
    }
    // The marks.
    let mark_y = y + 7.0;
    w!(
        svg,
        "<circle cx=\"{}\" cy=\"{}\" r=\"7\" fill=\"none\" stroke=\"#c2185b\" stroke-width=\"2\"/><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2.2\" stroke-dasharray=\"5 3\"/>",
        px(x + 7.0),
        px(mark_y),
        px(x + 16.0),
        px(mark_y),
        px(x + 40.0),
        px(mark_y),
        AXIS_COLOURS[0]
    );
    w!(
        svg,
        "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#333333\">goal (dashed axes)</text>",
        px(x + 46.0),
        px(y + 11.0)
    );
    x += 170.0;
    w!(
        svg,
        "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"#202020\"/><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2.2\"/>",
        px(x + 3.0),
        px(mark_y),
        px(x + 3.0),
        px(mark_y),
        px(x + 30.0),
        px(mark_y),
        AXIS_COLOURS[0]
    );
    w!(
        svg,
        "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#333333\">reached tip</text>",
        px(x + 36.0),
        px(y + 11.0)
    );
    x += 120.0;
    if checked {
        w!(
            svg,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#222222\" stroke-width=\"1.8\"/>",
            px(x),
            px(mark_y),
            px(x + 26.0),
            px(mark_y)
        );
        w!(
            svg,
            "<text x=\"{}\" y=\"{}\" font-size=\"12\" fill=\"#333333\">closest pair (red: below the margin)</text>",
            px(x + 32.0),
            px(y + 11.0)
        );
    }
    w!(
        svg,
        "<text x=\"14\" y=\"{}\" font-size=\"11\" fill=\"#666666\">x red, y green, z blue · obstacles grey · joints: dots · outlined: mesh hulls</text>\n",
        px(HEIGHT - 6.0)
    );
}

/// One scale for all views and a centre per view: the robot, the tip, the
/// goal and the joints fill the panels; obstacles widen the frame by at most
/// the robot's size on each side.
fn fit(
    robot: &[(Owner, Solid)],
    obstacles: &[(Owner, Solid)],
    shot: &Shot,
    tip: &Isometry3<f64>,
    joints: &[Point3<f64>],
) -> Layout {
    let mut blobs = Vec::new();
    for (_, s) in robot {
        s.blobs(&mut blobs);
    }
    blobs.push((Point3::from(tip.translation.vector), 0.0));
    blobs.extend(joints.iter().map(|p| (*p, 0.0)));
    if let Some(g) = shot.goal {
        blobs.push((g.point(), 0.0));
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for (p, r) in &blobs {
        lo = lo.inf(&(p.coords - Vector3::repeat(*r)));
        hi = hi.sup(&(p.coords + Vector3::repeat(*r)));
    }
    let size = (hi - lo).max().max(0.1);
    let (grow_lo, grow_hi) = (lo - Vector3::repeat(size), hi + Vector3::repeat(size));
    let mut extra = Vec::new();
    for (_, s) in obstacles {
        s.blobs(&mut extra);
    }
    for (p, r) in extra {
        // Clamp each obstacle's extent into the widened robot box.
        let a = (p.coords - Vector3::repeat(r)).sup(&grow_lo).inf(&grow_hi);
        let b = (p.coords + Vector3::repeat(r)).sup(&grow_lo).inf(&grow_hi);
        blobs.push((Point3::from(a), 0.0));
        blobs.push((Point3::from(b), 0.0));
        // A ball's silhouette reaches its radius along every view's axes.
        if r > 0.0 && r <= size {
            blobs.push((p, r));
        }
    }
    let mut panels = [([0.0; 4], [0.0; 2]); 4];
    let mut scale = f64::INFINITY;
    for view in View::ALL {
        let (mut umin, mut umax, mut vmin, mut vmax) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (p, r) in &blobs {
            let [u, v] = view.project(p);
            umin = umin.min(u - r);
            umax = umax.max(u + r);
            vmin = vmin.min(v - r);
            vmax = vmax.max(v + r);
        }
        let k = view.index();
        let (col, row) = ((k % 2) as f64, (k / 2) as f64);
        let rect = [
            GAP + col * (PANEL_W + GAP),
            HEADER + row * (PANEL_H + GAP),
            PANEL_W,
            PANEL_H,
        ];
        // Room for the frame axes drawn at the tip and the goal.
        let room_w = PANEL_W - 2.0 * PAD_SIDE - 2.0 * AXIS_PX;
        let room_h = PANEL_H - PAD_TOP - PAD_BOTTOM - 2.0 * AXIS_PX;
        scale = scale
            .min(room_w / (umax - umin).max(1e-9))
            .min(room_h / (vmax - vmin).max(1e-9));
        panels[k] = (rect, [0.5 * (umin + umax), 0.5 * (vmin + vmax)]);
    }
    if !scale.is_finite() || scale <= 0.0 {
        scale = 100.0;
    }
    Layout { scale, panels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_are_right_handed_and_unit() {
        for view in View::ALL {
            let (r, u) = view.basis();
            assert!((r.norm() - 1.0).abs() < 1e-12 && (u.norm() - 1.0).abs() < 1e-12);
            assert!(r.dot(&u).abs() < 1e-12);
        }
        // Front from −y, side from +x, top from +z.
        let toward = |v: View| {
            let (r, u) = v.basis();
            r.cross(&u)
        };
        assert_eq!(toward(View::Front), -Vector3::y());
        assert_eq!(toward(View::Side), Vector3::x());
        assert_eq!(toward(View::Top), Vector3::z());
        assert!((toward(View::Iso) - Vector3::new(1.0, -1.0, 1.0) / 3f64.sqrt()).norm() < 1e-12);
    }

    #[test]
    fn projection_drops_the_line_of_sight() {
        let p = Point3::new(0.3, -0.7, 1.1);
        assert_eq!(View::Front.project(&p), [0.3, 1.1]);
        assert_eq!(View::Side.project(&p), [-0.7, 1.1]);
        assert_eq!(View::Top.project(&p), [0.3, -0.7]);
        assert_eq!(View::Front.depth(&p), 0.7);
        // Iso: the point plus any multiple of the line of sight lands alike.
        let sight = Vector3::new(1.0, -1.0, 1.0);
        let [a, b] = View::Iso.project(&p);
        let [c, d] = View::Iso.project(&(p + 2.5 * sight));
        assert!((a - c).abs() < 1e-12 && (b - d).abs() < 1e-12);
        assert!(View::Iso.depth(&(p + sight)) > View::Iso.depth(&p));
    }

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.0],
            [0.2, 0.7],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert_eq!(convex_hull(&[[1.0, 2.0], [1.0, 2.0]]), vec![[1.0, 2.0]]);
    }

    #[test]
    fn colour_scale_runs_red_orange_yellow_green() {
        assert_eq!(clearance_colour(None, 0.0), NEUTRAL);
        assert_eq!(clearance_colour(Some(-0.01), 0.02), COLLIDING);
        assert_eq!(clearance_colour(Some(0.01), 0.02), BELOW_MARGIN);
        assert_eq!(clearance_colour(Some(0.02), 0.02), SCALE[0].1);
        assert_eq!(
            clearance_colour(Some(0.02 + CLEARANCE_SPAN), 0.02),
            SCALE[2].1
        );
        assert_eq!(clearance_colour(Some(5.0), 0.02), SCALE[2].1);
        // Greener as the clearance grows.
        let g = |d| {
            clearance_colour(Some(d), 0.0).0[1] as i32 - clearance_colour(Some(d), 0.0).0[0] as i32
        };
        assert!(g(0.02) < g(0.08) && g(0.08) < g(0.19));
    }

    #[test]
    fn scale_bars_read_well() {
        assert_eq!(nice_length(0.73), 0.5);
        assert_eq!(nice_length(0.3), 0.2);
        assert_eq!(nice_length(3.0), 2.0);
        assert_eq!(nice_length(0.1), 0.1);
        assert_eq!(length_label(0.2), "20 cm");
        assert_eq!(length_label(0.005), "5 mm");
        assert_eq!(length_label(2.0), "2 m");
    }

    #[test]
    fn a_configuration_of_the_wrong_length_is_an_error() {
        let chain = Chain::planar(3);
        let e = draw(&Shot::new(&chain, &[], &[0.0, 0.0])).unwrap_err();
        assert!(e.to_string().contains("3 finite angles"), "{e}");
        assert!(draw(&Shot::new(&chain, &[], &[0.0, f64::NAN, 0.0])).is_err());
    }

    #[test]
    fn the_same_shot_gives_the_same_bytes() {
        let chain = Chain::planar(4);
        let ball = [Obstacle::Sphere {
            center: Point3::new(2.0, 1.0, 0.0),
            radius: 0.3,
        }];
        let q = [0.2, 0.4, -0.3, 0.1];
        let a = draw(&Shot::new(&chain, &ball, &q)).unwrap();
        let b = draw(&Shot::new(&chain, &ball, &q)).unwrap();
        assert_eq!(a.svg, b.svg);
        assert!(a.closest.is_some());
    }
}

//! Robot model: a serial chain of revolute joints, with forward kinematics and
//! the geometric Jacobian.
//!
//! A [`Chain`] is read from a URDF file between a named base link and tip link
//! ([`Chain::from_urdf_file`]), or built in ([`Chain::planar`],
//! [`Chain::spherical`]). Fixed joints are folded into the transforms of the
//! joints around them; prismatic, planar, floating and spherical joints on the
//! chain are an error that names the joint.
//!
//! The chain's *bodies* are the rigid parts between joints: body 0 is the base,
//! body `k` is moved by joints `0..k`, body `n` (for `n` joints) carries the
//! tip. Every URDF link on the path belongs to one body, at a fixed offset.
//!
//! Collision geometry is read with the chain: URDF primitives become
//! [`Shape`]s, and each `<mesh>` is read there and then (STL, OBJ or COLLADA
//! `.dae`, through `mesh-loader`) and kept as the convex hull of its scaled
//! vertices, [`Shape::Hull`]. A mesh that cannot be used (missing file,
//! unreadable, unsupported format, no volume) does not stop the chain from
//! loading: its collider is dropped and [`Chain::mesh_warnings`] says which
//! link, which file and why. The path rules are at
//! [`Chain::from_urdf_file`].
//!
//! ```
//! use edmik::Chain;
//! let chain = Chain::planar(3);
//! let tip = chain.fk(&[0.0, 0.0, 0.0]);
//! assert!((tip.translation.vector.x - 3.0).abs() < 1e-12);
//! ```

mod mesh;

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use nalgebra::{
    Isometry3, Matrix6xX, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3, Vector4,
};
use rand::Rng;

use crate::error::{Error, MAX_LENGTH, Result};

/// Joint range in radians, `lower ≤ θ ≤ upper`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Lowest angle.
    pub lower: f64,
    /// Highest angle.
    pub upper: f64,
}

impl Limits {
    /// Whether `theta` lies in the range, with slack `tol`.
    pub fn contains(&self, theta: f64, tol: f64) -> bool {
        theta >= self.lower - tol && theta <= self.upper + tol
    }

    /// Width of the range.
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }

    /// Middle of the range.
    pub fn mid(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }
}

/// One revolute joint of a [`Chain`].
#[derive(Clone, Debug)]
pub struct Joint {
    /// The joint's name (from the URDF, or `j0`, `j1`, … for built-in chains).
    pub name: String,
    /// Pose of the joint frame in the frame of the body before it, at θ = 0
    /// (fixed joints in between already folded in).
    pub origin: Isometry3<f64>,
    /// Rotation axis in the joint frame, unit length.
    pub axis: Unit<Vector3<f64>>,
    /// Range of motion; `None` for a continuous joint.
    pub limits: Option<Limits>,
}

/// A collision primitive of a link, in URDF conventions (cylinders and
/// capsules along their local z axis, centred at their origin).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Ball of the given radius.
    Sphere {
        /// Radius in metres.
        radius: f64,
    },
    /// Box with the given full side lengths.
    Box {
        /// Side lengths along x, y, z.
        size: [f64; 3],
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Length along z.
        length: f64,
    },
    /// Capsule along z: a cylinder of `length` with hemispherical caps.
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the cylindrical part along z.
        length: f64,
    },
    /// Capsule between two points of the link frame (the scene files' form).
    Segment {
        /// First end point.
        a: [f64; 3],
        /// Second end point.
        b: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// Convex hull given by its points. A URDF mesh becomes one when the
    /// chain is built: the hull's vertices, scaled by the mesh's `scale`.
    Hull {
        /// Points whose convex hull is the shape.
        points: Vec<[f64; 3]>,
    },
}

/// A collision primitive placed in its link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Collider {
    /// Pose of the shape in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// A URDF link on the chain: which body it rides on and where.
#[derive(Clone, Debug)]
pub struct Link {
    /// The link's name.
    pub name: String,
    /// Index of the body it belongs to (0 = base, `k` = after joint `k - 1`).
    pub body: usize,
    /// Pose of the link frame in the body frame.
    pub offset: Isometry3<f64>,
    /// Collision geometry, in the link frame.
    pub colliders: Vec<Collider>,
}

/// What kind of point model a chain gets (see [`crate::graph`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainKind {
    /// A general revolute arm: two points per joint axis, 6-D goals.
    Arm,
    /// `planar-N`: N unit links in the plane, goals are position + heading.
    Planar,
    /// `spherical-N`: N unit links with 2-DOF joints, goals are position +
    /// last-link direction.
    Spherical,
}

/// A serial chain of revolute joints from a base link to a tip link.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Name of the robot.
    pub name: String,
    /// Name of the base link.
    pub base_link: String,
    /// Name of the tip link.
    pub tip_link: String,
    /// The revolute joints, base first.
    pub joints: Vec<Joint>,
    /// Pose of the tip link in the frame of the last body.
    pub tip: Isometry3<f64>,
    /// URDF links on the chain, base first.
    pub links: Vec<Link>,
    /// The point model this chain gets.
    pub kind: ChainKind,
    /// Directory of the URDF file, which mesh paths were resolved against
    /// (`None` for URDF text and built-in chains).
    pub source_dir: Option<std::path::PathBuf>,
    /// Mesh colliders dropped while the chain was built, with the reason.
    /// Solvers with collision checks repeat them in their warnings; a scene
    /// that replaces a link's geometry drops that link's entries.
    pub mesh_warnings: Vec<MeshWarning>,
}

/// A URDF collision mesh that could not be used: its collider was dropped
/// (and the link, if left without geometry, falls back to a capsule when a
/// solver checks collisions).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshWarning {
    /// The link whose collider it was.
    pub link: String,
    /// The mesh file as written in the URDF.
    pub filename: String,
    /// Why it was dropped: not found (and where it was looked for), not
    /// readable, not STL, OBJ or COLLADA, not parsed (the parser's message),
    /// or no vertices or no volume.
    pub reason: String,
}

impl fmt::Display for MeshWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "link `{}`: collision mesh `{}` {}; its collider is dropped",
            self.link, self.filename, self.reason
        )
    }
}

fn parse_urdf(text: &str, origin: &str) -> Result<urdf_rs::Robot> {
    urdf_rs::read_from_string(text).map_err(|e| Error::Urdf {
        path: origin.to_string(),
        message: e.to_string(),
    })
}

/// Why a URDF pose cannot be used: a number that is not finite, or a
/// translation beyond ±[`MAX_LENGTH`].
fn pose_problem(pose: &urdf_rs::Pose) -> Option<String> {
    let (xyz, rpy) = (pose.xyz.0, pose.rpy.0);
    if !xyz.iter().chain(&rpy).all(|x| x.is_finite()) {
        return Some(format!(
            "origin xyz {xyz:?} rpy {rpy:?} must be finite numbers"
        ));
    }
    (!xyz.iter().all(|x| x.abs() <= MAX_LENGTH))
        .then(|| format!("origin xyz {xyz:?} must lie within ±{MAX_LENGTH} m"))
}

/// Why a collision shape's size cannot be used: not finite, negative, or
/// beyond [`MAX_LENGTH`] (a zero size is allowed: a point or a flat shape).
fn size_problem(what: &str, x: f64) -> Option<String> {
    (!(x.is_finite() && (0.0..=MAX_LENGTH).contains(&x)))
        .then(|| format!("collision {what} {x} must be between 0 and {MAX_LENGTH} m"))
}

/// Checks that the URDF's links and joints form a tree: link names unique,
/// every joint between declared links, no link with two parents, no cycle.
fn check_tree(robot: &urdf_rs::Robot, origin: &str) -> Result<()> {
    let invalid = |link: &str, reason: String| Error::InvalidLink {
        path: origin.to_string(),
        link: link.to_string(),
        reason,
    };
    let mut declared: HashMap<&str, usize> = HashMap::new();
    for l in &robot.links {
        *declared.entry(l.name.as_str()).or_default() += 1;
    }
    if let Some(l) = robot.links.iter().find(|l| declared[l.name.as_str()] > 1) {
        return Err(invalid(
            &l.name,
            format!("declared {} times", declared[l.name.as_str()]),
        ));
    }
    let mut parent: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !declared.contains_key(link.as_str()) {
                return Err(Error::InvalidJoint {
                    path: origin.to_string(),
                    joint: j.name.clone(),
                    reason: format!("its {role} link `{link}` is not declared"),
                });
            }
        }
        if let Some(first) = parent.insert(j.child.link.as_str(), j) {
            return Err(invalid(
                &j.child.link,
                format!(
                    "has two parent joints, `{}` and `{}` (a URDF is a tree: one parent a link)",
                    first.name, j.name
                ),
            ));
        }
    }
    for l in &robot.links {
        let mut at = l.name.as_str();
        for _ in 0..=robot.joints.len() {
            match parent.get(at) {
                Some(j) => at = j.parent.link.as_str(),
                None => break,
            }
            if at == l.name {
                return Err(invalid(
                    &l.name,
                    "the joints above it lead back to it: a cycle, not a tree".to_string(),
                ));
            }
        }
    }
    Ok(())
}

fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, w] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, w),
    )
}

/// A URDF link's colliders; meshes are read (relative to `dir`), and those
/// that cannot be used are dropped with a warning in `warnings`.
/// An error names the link where a shape's pose or size cannot be used.
fn colliders(
    link: &urdf_rs::Link,
    dir: Option<&Path>,
    warnings: &mut Vec<MeshWarning>,
    origin: &str,
) -> Result<Vec<Collider>> {
    let mut out = Vec::new();
    for c in &link.collision {
        let size = match &c.geometry {
            urdf_rs::Geometry::Box { size } => {
                size.0.iter().find_map(|&x| size_problem("box size", x))
            }
            urdf_rs::Geometry::Cylinder { radius, length }
            | urdf_rs::Geometry::Capsule { radius, length } => {
                size_problem("radius", *radius).or_else(|| size_problem("length", *length))
            }
            urdf_rs::Geometry::Sphere { radius } => size_problem("radius", *radius),
            urdf_rs::Geometry::Mesh { scale, .. } => scale
                .as_ref()
                .and_then(|s| s.0.iter().find_map(|&x| size_problem("mesh scale", x))),
        };
        if let Some(reason) = pose_problem(&c.origin).or(size) {
            return Err(Error::InvalidLink {
                path: origin.to_string(),
                link: link.name.clone(),
                reason,
            });
        }
        match collider(c, dir) {
            Ok(c) => out.push(c),
            Err((filename, reason)) => warnings.push(MeshWarning {
                link: link.name.clone(),
                filename,
                reason,
            }),
        }
    }
    Ok(out)
}

/// A URDF collision element as a collider, or (for a mesh that cannot be
/// used) its file name and why.
fn collider(
    c: &urdf_rs::Collision,
    dir: Option<&Path>,
) -> std::result::Result<Collider, (String, String)> {
    let shape = match &c.geometry {
        urdf_rs::Geometry::Box { size } => Shape::Box { size: size.0 },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
            let points = mesh::hull(filename, scale, dir).map_err(|r| (filename.clone(), r))?;
            Shape::Hull { points }
        }
    };
    Ok(Collider {
        origin: isometry(&c.origin),
        shape,
    })
}

impl Chain {
    /// Reads the chain from `base` to `tip` out of a URDF file, with the
    /// collision meshes of its links.
    ///
    /// Mesh files: `package://pkg/rest` is looked up as `pkg/rest` and as
    /// `rest` in the URDF's directory and each of its ancestors; `file://`
    /// and absolute paths are taken as they are; other relative paths are
    /// relative to the URDF's directory. STL (binary or ASCII), OBJ and
    /// COLLADA (`.dae`, with its `<unit>` and node transforms) are read; the
    /// collider is the convex hull of the vertices, scaled by the mesh's
    /// `scale`. A missing or unreadable file, another format, a file that
    /// does not parse, or vertices that span no volume drop the collider
    /// and add a [`MeshWarning`]; the chain still loads.
    pub fn from_urdf_file(path: impl AsRef<Path>, base: &str, tip: &str) -> Result<Chain> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let origin = path.display().to_string();
        let robot = parse_urdf(&text, &origin)?;
        let dir = path.parent();
        let mut chain = Chain::build(&robot, base, tip, &origin, dir)?;
        chain.source_dir = dir.map(Path::to_path_buf);
        Ok(chain)
    }

    /// Reads the chain from `base` to `tip` out of URDF text; `origin` names
    /// the text in error messages (a file name, or `<string>`). Meshes are
    /// read as by [`Chain::from_urdf_file`], except that relative paths are
    /// relative to the current directory and `package://` paths are not
    /// found.
    pub fn from_urdf_text(text: &str, base: &str, tip: &str, origin: &str) -> Result<Chain> {
        Chain::from_urdf(&parse_urdf(text, origin)?, base, tip, origin)
    }

    /// Builds the chain from `base` to `tip` of a parsed URDF robot; meshes
    /// as by [`Chain::from_urdf_text`].
    pub fn from_urdf(robot: &urdf_rs::Robot, base: &str, tip: &str, origin: &str) -> Result<Chain> {
        Chain::build(robot, base, tip, origin, None)
    }

    /// The chain from `base` to `tip`, with mesh paths resolved against
    /// `dir` (the current directory where `None`; no `package://` lookup).
    fn build(
        robot: &urdf_rs::Robot,
        base: &str,
        tip: &str,
        origin: &str,
        dir: Option<&Path>,
    ) -> Result<Chain> {
        check_tree(robot, origin)?;
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        for name in [base, tip] {
            if !links.contains_key(name) {
                let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
                names.sort_unstable();
                return Err(Error::MissingLink {
                    path: origin.to_string(),
                    link: name.to_string(),
                    available: names.join(", "),
                });
            }
        }
        let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        // Walk up from the tip to the base.
        let mut path = Vec::new();
        let mut at = tip;
        while at != base {
            match parent_joint.get(at) {
                Some(j) if path.len() <= robot.joints.len() => {
                    path.push(*j);
                    at = j.parent.link.as_str();
                }
                _ => {
                    return Err(Error::NotBelow {
                        path: origin.to_string(),
                        base: base.to_string(),
                        tip: tip.to_string(),
                    });
                }
            }
        }
        path.reverse();

        let mut joints = Vec::new();
        let mut mesh_warnings = Vec::new();
        let mut chain_links = vec![Link {
            name: base.to_string(),
            body: 0,
            offset: Isometry3::identity(),
            colliders: colliders(links[base], dir, &mut mesh_warnings, origin)?,
        }];
        // Pose of the current link in the current body frame.
        let mut pending = Isometry3::identity();
        for j in path {
            let invalid = |reason: String| Error::InvalidJoint {
                path: origin.to_string(),
                joint: j.name.clone(),
                reason,
            };
            if let Some(reason) = pose_problem(&j.origin) {
                return Err(invalid(reason));
            }
            if let Some(m) = &j.mimic
                && j.joint_type != urdf_rs::JointType::Fixed
            {
                return Err(invalid(format!(
                    "mimics joint `{}`: mimic joints are not supported on the chain (make it fixed, or give the chain's tip above it)",
                    m.joint
                )));
            }
            let joint_origin = isometry(&j.origin);
            match j.joint_type {
                urdf_rs::JointType::Fixed => pending *= joint_origin,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    let axis = Vector3::from(j.axis.xyz.0);
                    let norm = axis.norm();
                    if !norm.is_finite() || norm < 1e-9 {
                        return Err(invalid(format!("axis {:?} has no direction", j.axis.xyz.0)));
                    }
                    let limits = if j.joint_type == urdf_rs::JointType::Continuous {
                        None
                    } else {
                        let (lo, hi) = (j.limit.lower, j.limit.upper);
                        if lo.is_nan() || hi.is_nan() || lo > hi {
                            return Err(invalid(format!("limits [{lo}, {hi}] are not a range")));
                        }
                        if lo == hi {
                            return Err(invalid(format!(
                                "a revolute joint with limits [{lo}, {hi}] cannot move (a missing <limit lower upper> reads as [0, 0]; an unlimited joint is type=\"continuous\", a locked one type=\"fixed\")"
                            )));
                        }
                        if lo.is_infinite() || hi.is_infinite() {
                            None
                        } else {
                            Some(Limits {
                                lower: lo,
                                upper: hi,
                            })
                        }
                    };
                    joints.push(Joint {
                        name: j.name.clone(),
                        origin: pending * joint_origin,
                        axis: Unit::new_unchecked(axis / norm),
                        limits,
                    });
                    pending = Isometry3::identity();
                }
                ref other => {
                    return Err(Error::UnsupportedJoint {
                        path: origin.to_string(),
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            }
            let child = j.child.link.as_str();
            chain_links.push(Link {
                name: child.to_string(),
                body: joints.len(),
                offset: pending,
                colliders: colliders(links[child], dir, &mut mesh_warnings, origin)?,
            });
        }
        if joints.is_empty() {
            return Err(Error::InvalidJoint {
                path: origin.to_string(),
                joint: format!("{base} → {tip}"),
                reason: "the chain has no revolute joint".to_string(),
            });
        }
        Ok(Chain {
            name: robot.name.clone(),
            base_link: base.to_string(),
            tip_link: tip.to_string(),
            joints,
            tip: pending,
            links: chain_links,
            kind: ChainKind::Arm,
            source_dir: None,
            mesh_warnings,
        })
    }

    /// `planar-N`: `n` revolute joints about z, unit links along x.
    pub fn planar(n: usize) -> Chain {
        let joints = (0..n)
            .map(|i| Joint {
                name: format!("j{i}"),
                origin: if i == 0 {
                    Isometry3::identity()
                } else {
                    Isometry3::translation(1.0, 0.0, 0.0)
                },
                axis: Vector3::z_axis(),
                limits: None,
            })
            .collect();
        Chain::builtin(
            format!("planar-{n}"),
            joints,
            Isometry3::translation(1.0, 0.0, 0.0),
            ChainKind::Planar,
        )
    }

    /// `spherical-N`: `n` 2-DOF joints (about z, then about y, at one point),
    /// unit links along the local z axis.
    pub fn spherical(n: usize) -> Chain {
        let mut joints = Vec::with_capacity(2 * n);
        for i in 0..n {
            joints.push(Joint {
                name: format!("j{i}z"),
                origin: if i == 0 {
                    Isometry3::identity()
                } else {
                    Isometry3::translation(0.0, 0.0, 1.0)
                },
                axis: Vector3::z_axis(),
                limits: None,
            });
            joints.push(Joint {
                name: format!("j{i}y"),
                origin: Isometry3::identity(),
                axis: Vector3::y_axis(),
                limits: None,
            });
        }
        Chain::builtin(
            format!("spherical-{n}"),
            joints,
            Isometry3::translation(0.0, 0.0, 1.0),
            ChainKind::Spherical,
        )
    }

    /// A built-in chain by name: `planar-N` or `spherical-N`.
    pub fn builtin_by_name(name: &str) -> Result<Chain> {
        let parse = |s: &str| s.parse::<usize>().ok().filter(|n| (2..=10_000).contains(n));
        if let Some(n) = name.strip_prefix("planar-").and_then(parse) {
            return Ok(Chain::planar(n));
        }
        if let Some(n) = name.strip_prefix("spherical-").and_then(parse) {
            return Ok(Chain::spherical(n));
        }
        Err(Error::Invalid(format!(
            "unknown built-in robot `{name}`: expected planar-N or spherical-N with 2 ≤ N ≤ 10000"
        )))
    }

    fn builtin(name: String, joints: Vec<Joint>, tip: Isometry3<f64>, kind: ChainKind) -> Chain {
        let links = (0..=joints.len())
            .map(|k| Link {
                name: format!("link{k}"),
                body: k,
                offset: Isometry3::identity(),
                colliders: Vec::new(),
            })
            .collect();
        Chain {
            name,
            base_link: "link0".to_string(),
            tip_link: "tip".to_string(),
            joints,
            tip,
            links,
            kind,
            source_dir: None,
            mesh_warnings: Vec::new(),
        }
    }

    /// Number of joints (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of physical links of the model: bodies of a built-in chain's
    /// links (planar, spherical), or the arm's joints.
    pub fn segments(&self) -> usize {
        match self.kind {
            ChainKind::Spherical => self.dof() / 2,
            _ => self.dof(),
        }
    }

    /// Sets symmetric limits `±w[i]` on the joints that carry the model's
    /// limits: every joint of an arm or planar chain, the bending (y) joints of
    /// a spherical chain. `w` has one entry per such joint.
    pub fn set_symmetric_limits(&mut self, w: &[f64]) {
        let step = if self.kind == ChainKind::Spherical {
            2
        } else {
            1
        };
        let first = step - 1;
        for (j, &wi) in self.joints.iter_mut().skip(first).step_by(step).zip(w) {
            j.limits = Some(Limits {
                lower: -wi,
                upper: wi,
            });
        }
    }

    /// Draws random symmetric limits `±w`, each half-width `w` uniform in
    /// [0.2, π] rad (the paper's protocol), on the joints
    /// [`Chain::set_symmetric_limits`] limits.
    pub fn draw_symmetric_limits(&mut self, rng: &mut impl Rng) {
        let w: Vec<f64> = (0..self.limitable_joints())
            .map(|_| rng.random_range(0.2..=std::f64::consts::PI))
            .collect();
        self.set_symmetric_limits(&w);
    }

    /// Number of joints that [`Chain::set_symmetric_limits`] limits.
    pub fn limitable_joints(&self) -> usize {
        if self.kind == ChainKind::Spherical {
            self.dof() / 2
        } else {
            self.dof()
        }
    }

    /// Poses of every body in the base frame: `frames[0]` is the identity,
    /// `frames[k]` the frame right after joint `k - 1` turned by `q[k - 1]`.
    /// `frames` must have `dof() + 1` entries.
    pub fn body_frames(&self, q: &[f64], frames: &mut [Isometry3<f64>]) {
        self.body_frames_to(q, frames, self.dof());
    }

    /// [`Chain::body_frames`] up to body `last` only: `frames[0..=last]`
    /// (the rest unchanged), for moves that change only joints before it.
    fn body_frames_to(&self, q: &[f64], frames: &mut [Isometry3<f64>], last: usize) {
        assert_eq!(q.len(), self.dof(), "one angle per joint");
        assert_eq!(frames.len(), self.dof() + 1, "one frame per body");
        frames[0] = Isometry3::identity();
        // `frames[k] * joint.origin * turn(θ)` in scalars, operation for
        // operation as nalgebra composes them (the same bits for the same
        // turn, its half angle's sine and cosine from `sin_cos`), without
        // its temporaries: the solver's hot loop.
        let (mut t, mut r) = ([0.0; 3], [0.0, 0.0, 0.0, 1.0]);
        let bodies = &mut frames[1..=last];
        for ((joint, &theta), frame) in self.joints.iter().zip(q).zip(bodies) {
            let o = joint.origin.translation.vector;
            // shift = r · o (UnitQuaternion × Vector3).
            let [x, y, z, w] = r;
            let u = [
                (y * o.z - z * o.y) * 2.0,
                (z * o.x - x * o.z) * 2.0,
                (x * o.y - y * o.x) * 2.0,
            ];
            let v = [
                y * u[2] - z * u[1],
                z * u[0] - x * u[2],
                x * u[1] - y * u[0],
            ];
            for i in 0..3 {
                t[i] += u[i] * w + v[i] + o[i];
            }
            let r1 = quat_mul(r, joint.origin.rotation.coords.into());
            let (sin, cos) = sin_cos(theta / 2.0);
            let a = joint.axis;
            r = quat_mul(r1, [a.x * sin, a.y * sin, a.z * sin, cos]);
            *frame = Isometry3::from_parts(
                t.into(),
                UnitQuaternion::new_unchecked(Quaternion::from(Vector4::from(r))),
            );
        }
    }

    /// Pose of the tip link in the base frame, given body frames.
    pub fn tip_pose(&self, frames: &[Isometry3<f64>]) -> Isometry3<f64> {
        frames[self.dof()] * self.tip
    }

    /// Forward kinematics: the tip pose in the base frame. Allocates a frame
    /// buffer; in loops, use [`Chain::body_frames`] with a buffer of your own.
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        let mut frames = vec![Isometry3::identity(); self.dof() + 1];
        self.body_frames(q, &mut frames);
        self.tip_pose(&frames)
    }

    /// World origin and unit axis of joint `j`, given body frames.
    pub fn joint_axis(&self, frames: &[Isometry3<f64>], j: usize) -> (Point3<f64>, Vector3<f64>) {
        let f = &frames[j + 1];
        (
            Point3::from(f.translation.vector),
            f.rotation * self.joints[j].axis.into_inner(),
        )
    }

    /// Geometric Jacobian of a point fixed to body `body` (world position
    /// `point`), written into `out` (6 × dof): rows 0–2 linear velocity, rows
    /// 3–5 angular velocity. Columns of joints that do not move the body are 0.
    pub fn jacobian_into(
        &self,
        frames: &[Isometry3<f64>],
        body: usize,
        point: &Point3<f64>,
        out: &mut Matrix6xX<f64>,
    ) {
        assert_eq!(out.ncols(), self.dof());
        let moving = body.min(self.dof());
        // Column-major, six entries a joint, written in place.
        let (cols, rest) = out.as_mut_slice().split_at_mut(6 * moving);
        rest.fill(0.0);
        for (j, col) in cols.chunks_exact_mut(6).enumerate() {
            let (o, w) = self.joint_axis(frames, j);
            let v = w.cross(&(point - o));
            col.copy_from_slice(&[v.x, v.y, v.z, w.x, w.y, w.z]);
        }
    }

    /// Geometric Jacobian of the tip (6 × dof), written into `out`.
    pub fn tip_jacobian_into(&self, frames: &[Isometry3<f64>], out: &mut Matrix6xX<f64>) {
        let tip = self.tip_pose(frames);
        self.jacobian_into(
            frames,
            self.dof(),
            &Point3::from(tip.translation.vector),
            out,
        );
    }

    /// Pose of every URDF link in the base frame, given body frames.
    pub fn link_pose(&self, frames: &[Isometry3<f64>], link: usize) -> Isometry3<f64> {
        let l = &self.links[link];
        frames[l.body] * l.offset
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Whether every angle of `q` lies within its joint's limits (slack `tol`).
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        self.joints
            .iter()
            .zip(q)
            .all(|(j, &t)| j.limits.is_none_or(|l| l.contains(t, tol)))
    }

    /// The zero configuration, except that a joint whose range does not hold
    /// 0 strictly inside it sits at the middle of its range (the Panda's
    /// elbow, whose range ends at −0.07 rad, starts bent rather than on its
    /// limit).
    pub fn neutral(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| match j.limits {
                Some(l) if !(l.lower < 0.0 && 0.0 < l.upper) => l.mid(),
                _ => 0.0,
            })
            .collect()
    }

    /// Clamps `q` into the joint limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (j, t) in self.joints.iter().zip(q.iter_mut()) {
            if let Some(l) = j.limits {
                *t = t.clamp(l.lower, l.upper);
            }
        }
    }

    /// A configuration drawn uniformly within the limits (continuous joints
    /// in [−π, π]), written into `q`.
    pub fn random_config_into(&self, rng: &mut impl Rng, q: &mut [f64]) {
        use std::f64::consts::PI;
        for (j, t) in self.joints.iter().zip(q.iter_mut()) {
            *t = match j.limits {
                Some(l) if l.width() > 0.0 => rng.random_range(l.lower..=l.upper),
                Some(l) => l.lower,
                None => rng.random_range(-PI..PI),
            };
        }
    }

    /// A configuration drawn uniformly within the limits.
    pub fn random_config(&self, rng: &mut impl Rng) -> Vec<f64> {
        let mut q = vec![0.0; self.dof()];
        self.random_config_into(rng, &mut q);
        q
    }

    /// The sum of the lengths between successive joint origins and the tip:
    /// no goal farther than this from the first joint can be reached.
    pub fn reach(&self) -> f64 {
        let mut total = 0.0;
        for j in self.joints.iter().skip(1) {
            total += j.origin.translation.vector.norm();
        }
        total + self.tip.translation.vector.norm()
    }

    /// World position of the first joint (fixed in the base frame).
    pub fn shoulder(&self) -> Point3<f64> {
        Point3::from(self.joints[0].origin.translation.vector)
    }

    /// Flips joint `j` of `q` in place: the elbow or wrist flip of an arm.
    /// The axis of joint `j` is mirrored in the plane through the axes of
    /// joints `j − 1` and `j + 1`, and those three angles change so that
    /// every other axis, and every body beyond joint `j + 1`, stays where it
    /// was: another configuration with the same tip pose. Each changed angle
    /// is then taken, of its values whole turns apart, as the one within its
    /// limits nearest to where it was (as recovery picks them). `frames` is
    /// a buffer of one frame per body (scratch: only the bodies up to
    /// `j + 2` are written).
    ///
    /// The flip exists where the two neighbouring axes lie in one plane at
    /// every angle of joint `j`: both parallel to it (the elbow of a UR arm)
    /// or both meeting it in one point (a spherical wrist); see
    /// [`Chain::flippable`]. Returns whether the bodies beyond joint `j + 1`
    /// ended where they were (within 1e-9 of the reach; `q` is changed
    /// either way); false, with `q` unchanged, where `j` has no neighbour on
    /// each side or the two neighbouring axes are one line. No allocation.
    ///
    /// ```
    /// use edmik::Chain;
    /// let chain = Chain::planar(3);
    /// let mut frames = vec![Default::default(); 4];
    /// let mut q = [0.3, 0.8, -0.2];
    /// assert!(chain.flip(&mut q, 1, &mut frames));
    /// assert!((q[1] + 0.8).abs() < 1e-12); // the middle joint bends the other way
    /// let (a, b) = (chain.fk(&[0.3, 0.8, -0.2]), chain.fk(&q));
    /// assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    /// ```
    pub fn flip(&self, q: &mut [f64], j: usize, frames: &mut [Isometry3<f64>]) -> bool {
        self.flip_off(q, j, frames).is_some_and(|off| off <= 1e-9)
    }

    /// [`Chain::flip`], returning how far the bodies beyond joint `j + 1`
    /// ended from where they were, as a fraction of the reach (0 for an
    /// exact flip); `None`, with `q` unchanged, where `j` has no flip.
    pub(crate) fn flip_off(
        &self,
        q: &mut [f64],
        j: usize,
        frames: &mut [Isometry3<f64>],
    ) -> Option<f64> {
        if j == 0 || j + 1 >= self.dof() {
            return None;
        }
        self.body_frames_to(q, frames, j + 2);
        let (a, u) = self.joint_axis(frames, j - 1);
        let (b, v) = self.joint_axis(frames, j);
        let (c, w) = self.joint_axis(frames, j + 1);
        let len = self.reach().max(1e-9);
        // Normal of the plane through the two neighbouring axes: across both
        // where they meet, across one and the line between them where they
        // are parallel; of the two, the one that leaves axis j + 1 closer to
        // the plane.
        let off = |n: Vector3<f64>| n.dot(&(c - a)).abs() + n.dot(&w).abs() * len;
        let normal = [u.cross(&w), u.cross(&(c - a))]
            .into_iter()
            .filter_map(|n| n.try_normalize(1e-12))
            .min_by(|m, n| off(*m).total_cmp(&off(*n)))?;
        let mirror = |p: Point3<f64>| p - normal * (2.0 * normal.dot(&(p - a)));
        let (old, before) = ([q[j - 1], q[j], q[j + 1]], frames[j + 2]);
        // Turn joint j − 1 so that axis j lands on its mirror image, then
        // joint j so that axis j + 1 returns, then joint j + 1 so that the
        // next body returns.
        let axis_j = [b, b + v * len];
        q[j - 1] += turn(a, u, &axis_j, &axis_j.map(mirror));
        let axis_next = [c, c + w * len];
        self.body_frames_to(q, frames, j + 2);
        let (b, v) = self.joint_axis(frames, j);
        let (c2, w2) = self.joint_axis(frames, j + 1);
        q[j] += turn(b, v, &[c2, c2 + w2 * len], &axis_next);
        self.body_frames_to(q, frames, j + 2);
        let (c, w) = self.joint_axis(frames, j + 1);
        let corners = |f: &Isometry3<f64>| {
            [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()]
                .map(|e| f * Point3::from(e * len))
        };
        q[j + 1] += turn(c, w, &corners(&frames[j + 2]), &corners(&before));
        for (k, old) in (j - 1..=j + 1).zip(old) {
            q[k] = nearest_turn(q[k], old, self.joints[k].limits);
        }
        self.body_frames_to(q, frames, j + 2);
        let moved = corners(&frames[j + 2])
            .iter()
            .zip(corners(&before))
            .map(|(p, o)| (p - o).norm())
            .fold(0.0, f64::max);
        Some(moved / len)
    }

    /// Mirrors `q` in place, as nearly as the joints allow, through the plane
    /// of the first joint's axis and the wrist point (the point of the last
    /// axis nearest the one before it): the other shoulder of an arm,
    /// reaching the wrist over the other side of its base. Each joint in
    /// turn, from the first, is turned so that the next joint's axis comes
    /// closest to its mirror image; the last two so that the tip frame
    /// returns to where it was. Each angle is then taken, of its values
    /// whole turns apart, as the one within its limits nearest to where it
    /// was. An arm's offsets do not mirror, so the tip ends near its pose,
    /// not on it: the start of a short polish to the other branch. `frames`
    /// is a buffer of one frame per body. Returns false, with `q` unchanged,
    /// on a chain of fewer than three joints or where the wrist point lies
    /// on the first axis.
    ///
    /// ```
    /// use edmik::Chain;
    /// let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")?;
    /// let mut frames = vec![Default::default(); 7];
    /// let q0 = [0.4, -1.2, 1.5, -1.9, -1.5, 0.3];
    /// let mut q = q0;
    /// assert!(chain.mirror(&mut q, &mut frames));
    /// // The base turned most of a half turn; the tip's point stays near.
    /// assert!((q[0] - q0[0]).abs() > 2.0);
    /// let (a, b) = (chain.fk(&q0), chain.fk(&q));
    /// assert!((a.translation.vector - b.translation.vector).norm() < 0.5);
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn mirror(&self, q: &mut [f64], frames: &mut [Isometry3<f64>]) -> bool {
        let n = self.dof();
        if n < 3 {
            return false;
        }
        self.body_frames(q, frames);
        let len = self.reach().max(1e-9);
        let tip = self.tip_pose(frames);
        let (a, u) = self.joint_axis(frames, 0);
        let (b, v) = self.joint_axis(frames, n - 2);
        let (c, w) = self.joint_axis(frames, n - 1);
        // The wrist: the point of the last axis nearest the one before it.
        let wrist = {
            let (d, vw) = (b - c, v.dot(&w));
            let den = 1.0 - vw * vw;
            if den < 1e-9 {
                c
            } else {
                c + w * ((w.dot(&d) - vw * v.dot(&d)) / den)
            }
        };
        let Some(normal) = u.cross(&(wrist - a)).try_normalize(1e-9) else {
            return false;
        };
        let mirror = |p: Point3<f64>| p - normal * (2.0 * normal.dot(&(p - a)));
        let corners = |f: &Isometry3<f64>| {
            [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()]
                .map(|e| f * Point3::from(e * len))
        };
        let tip_corners = corners(&tip);
        // Where axes 1 to n − 2 go: two points of each, mirrored.
        let inner = n - 2;
        let images: Vec<[Point3<f64>; 2]> = (1..=inner)
            .map(|k| {
                let (c, w) = self.joint_axis(frames, k);
                [mirror(c), mirror(c + w * len)]
            })
            .collect();
        let old = q.to_vec();
        for j in 0..n {
            self.body_frames(q, frames);
            let (b, v) = self.joint_axis(frames, j);
            q[j] += if j < inner {
                let (c, w) = self.joint_axis(frames, j + 1);
                turn(b, v, &[c, c + w * len], &images[j])
            } else {
                turn(b, v, &corners(&self.tip_pose(frames)), &tip_corners)
            };
        }
        for ((t, was), joint) in q.iter_mut().zip(old).zip(&self.joints) {
            *t = nearest_turn(*t, was, joint.limits);
        }
        true
    }

    /// The joints that [`Chain::flip`] flips exactly wherever their
    /// neighbouring axes do not line up (the elbow of a UR arm, a spherical
    /// wrist, every inner joint of a planar chain): those it flips exactly
    /// in three fixed test configurations, changing the joint's angle in at
    /// least one.
    pub fn flippable(&self) -> Vec<usize> {
        self.flippable_within(1e-9)
    }

    /// The joints whose [`Chain::flip`] leaves the bodies beyond joint
    /// `j + 1` within `tolerance` × the reach of where they were, in the
    /// three test configurations of [`Chain::flippable`] (which is this at
    /// 1e-9), changing the joint's angle in at least one. A flip off by a
    /// little (the KUKA iiwa's shoulder and elbow, whose axes miss each
    /// other by 0.44 mm) is the start of a short polish to the other branch.
    ///
    /// ```
    /// use edmik::Chain;
    /// let chain = Chain::planar(4);
    /// assert_eq!(chain.flippable_within(1e-3), chain.flippable());
    /// ```
    pub fn flippable_within(&self, tolerance: f64) -> Vec<usize> {
        let n = self.dof();
        let mut frames = vec![Isometry3::identity(); n + 1];
        // Angles 0.4–2.7 rad, clear of 0 and π (where axes may line up).
        let tests: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                (0..n)
                    .map(|i| 0.4 + ((0.37 * k as f64 + 0.61 * i as f64) % 2.3))
                    .collect()
            })
            .collect();
        (1..n.saturating_sub(1))
            .filter(|&j| {
                let mut changed = false;
                let within = tests.iter().all(|t| {
                    let mut q = t.clone();
                    let off = self.flip_off(&mut q, j, &mut frames);
                    changed |= (nearest_turn(q[j], t[j], None) - t[j]).abs() > 1e-6;
                    off.is_some_and(|off| off <= tolerance)
                });
                within && changed
            })
            .collect()
    }
}

/// The angle about the axis through `a` along unit `u` that best carries the
/// points `from` onto `to` (0 where nothing is off the axis).
fn turn(a: Point3<f64>, u: Vector3<f64>, from: &[Point3<f64>], to: &[Point3<f64>]) -> f64 {
    let pairs = from.iter().zip(to).map(|(p, t)| (p - a, t - a));
    best_turn(&u, pairs, 0.0).unwrap_or(0.0)
}

/// The angle about the unit `axis` that best turns each first vector of
/// `pairs` onto its second, in the closed form of the one-dimensional
/// Procrustes problem over their parts across the axis; `None` where those
/// parts are too short to say (the norm of the summed products at most
/// `tol`).
pub(crate) fn best_turn(
    axis: &Vector3<f64>,
    pairs: impl IntoIterator<Item = (Vector3<f64>, Vector3<f64>)>,
    tol: f64,
) -> Option<f64> {
    let (mut c, mut s) = (0.0, 0.0);
    for (p, v) in pairs {
        let pp = p - axis * axis.dot(&p);
        let vp = v - axis * axis.dot(&v);
        c += pp.dot(&vp);
        s += axis.dot(&pp.cross(&vp));
    }
    (c.hypot(s) > tol).then(|| s.atan2(c))
}

/// Of the angles equal to `theta` modulo 2π, the one within `limits` nearest
/// to `near`, or (where none is within) the one nearest to the range.
pub(crate) fn nearest_turn(theta: f64, near: f64, limits: Option<Limits>) -> f64 {
    use std::f64::consts::TAU;
    let base = theta + TAU * ((near - theta) / TAU).round();
    let Some(l) = limits else { return base };
    let outside = |t: f64| (l.lower - t).max(t - l.upper).max(0.0);
    (-3..=3)
        .map(|k| base + TAU * k as f64)
        .min_by(|a, b| {
            let key = |t: f64| (outside(t), (t - near).abs());
            let ((oa, da), (ob, db)) = (key(*a), key(*b));
            oa.total_cmp(&ob).then(da.total_cmp(&db))
        })
        .unwrap_or(base)
}

impl Collider {
    /// A capsule `(a, b, radius)` in the link frame that contains the shape.
    /// The distance model covers links with these; parry checks the exact
    /// shapes.
    pub fn bounding_capsule(&self) -> (Point3<f64>, Point3<f64>, f64) {
        let (a, b, r) = match &self.shape {
            Shape::Sphere { radius } => (Point3::origin(), Point3::origin(), *radius),
            Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
                let h = 0.5 * length;
                (Point3::new(0.0, 0.0, -h), Point3::new(0.0, 0.0, h), *radius)
            }
            Shape::Segment { a, b, radius } => (Point3::from(*a), Point3::from(*b), *radius),
            Shape::Box { size } => {
                // Along the longest side, the radius covering the cross-section.
                let long = (0..3)
                    .max_by(|&i, &j| size[i].total_cmp(&size[j]))
                    .unwrap_or(0);
                let (u, v) = ((long + 1) % 3, (long + 2) % 3);
                let mut a = Point3::origin();
                a[long] = -0.5 * size[long];
                (a, -a, 0.5 * size[u].hypot(size[v]))
            }
            Shape::Hull { points } => bounding_capsule_of(points),
        };
        (self.origin * a, self.origin * b, r)
    }
}

/// A capsule holding a point cloud: along its longest box side, through the
/// box centre.
fn bounding_capsule_of(points: &[[f64; 3]]) -> (Point3<f64>, Point3<f64>, f64) {
    if points.is_empty() {
        return (Point3::origin(), Point3::origin(), 0.0);
    }
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        let p = Vector3::from(*p);
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    let centre = Point3::from((lo + hi) * 0.5);
    let ext = hi - lo;
    let long = ext.imax();
    let mut axis = Vector3::zeros();
    axis[long] = 1.0;
    let (half, mut r) = (0.5 * ext[long], 0.0f64);
    for p in points {
        let d = Point3::from(*p) - centre;
        let t = d.dot(&axis).clamp(-half, half);
        r = r.max((d - axis * t).norm());
    }
    (centre - axis * half, centre + axis * half, r)
}

/// The Hamilton product of quaternions stored `[x, y, z, w]`, with
/// nalgebra's operations in nalgebra's order.
#[inline(always)]
fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
        a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
        a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
        a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
    ]
}

/// `(sin x, cos x)`: fdlibm's kernels on [−π/4, π/4] (errors below an ulp)
/// after its reduction by π/2 (`__ieee754_rem_pio2`'s Cody–Waite rounds,
/// for |x| < 2¹⁹·π/2), the standard library's beyond. Within an ulp of the
/// platform's `sincos` at less than half its instructions in the hot loop,
/// and the same bits on every platform within that range.
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    const PIO2_1: f64 = f64::from_bits(0x3FF921FB_54400000); // first 33 bits of π/2
    const PIO2_1T: f64 = f64::from_bits(0x3DD0B461_1A626331); // π/2 − PIO2_1
    const PIO2_2: f64 = f64::from_bits(0x3DD0B461_1A600000); // next 33 bits
    const PIO2_2T: f64 = f64::from_bits(0x3BA3198A_2E037073); // π/2 − (PIO2_1 + PIO2_2)
    const PIO2_3: f64 = f64::from_bits(0x3BA3198A_2E000000); // next 33 bits
    const PIO2_3T: f64 = f64::from_bits(0x397B839A_252049C1); // π/2 − (PIO2_1 + PIO2_2 + PIO2_3)
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²: adding it rounds to an integer
    let a = x.abs();
    if a < 7.450_580_596_923_828e-9 {
        // |x| < 2⁻²⁷: sin x rounds to x (and keeps the sign of a zero), cos x to 1.
        return (x, 1.0);
    }
    if a <= std::f64::consts::FRAC_PI_4 {
        return (kernel_sin(x, 0.0, false), kernel_cos(x, 0.0));
    }
    if a >= 823_550.0 || a.is_nan() {
        // Beyond the reduction's range, or not finite.
        return x.sin_cos();
    }
    let n = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i64;
    let e = exponent(x);
    let mut r = x - n * PIO2_1;
    let mut w = n * PIO2_1T;
    let mut y0 = r - w;
    // Where the first round cancels, a second (good to 118 bits), and
    // where that cancels too, a third (151 bits).
    for (head, tail, cut) in [(PIO2_2, PIO2_2T, 16), (PIO2_3, PIO2_3T, 49)] {
        if e - exponent(y0) <= cut {
            break;
        }
        let t = r;
        w = n * head;
        r = t - w;
        w = n * tail - ((t - r) - w);
        y0 = r - w;
    }
    let y1 = (r - y0) - w;
    let (s, c) = (kernel_sin(y0, y1, true), kernel_cos(y0, y1));
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// fdlibm's `__kernel_sin(x, y, iy)` on [−π/4, π/4], `y` the tail of `x`.
#[inline(always)]
fn kernel_sin(x: f64, y: f64, tail: bool) -> f64 {
    const S1: f64 = f64::from_bits(0xBFC55555_55555549);
    const S2: f64 = f64::from_bits(0x3F811111_1110F8A6);
    const S3: f64 = f64::from_bits(0xBF2A01A0_19C161D5);
    const S4: f64 = f64::from_bits(0x3EC71DE3_57B1FE7D);
    const S5: f64 = f64::from_bits(0xBE5AE5E6_8A2B9CEB);
    const S6: f64 = f64::from_bits(0x3DE5D93A_5ACFD57C);
    let z = x * x;
    let v = z * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    if tail {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    } else {
        x + v * (S1 + z * r)
    }
}

/// fdlibm's `__kernel_cos(x, y)` on [−π/4, π/4], `y` the tail of `x`.
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3FA55555_5555554C);
    const C2: f64 = f64::from_bits(0xBF56C16C_16C15177);
    const C3: f64 = f64::from_bits(0x3EFA01A0_19CB1590);
    const C4: f64 = f64::from_bits(0xBE927E4F_809C52AD);
    const C5: f64 = f64::from_bits(0x3E21EE9E_BDB4B1C4);
    const C6: f64 = f64::from_bits(0xBDA8FAE9_BE8838D4);
    let z = x * x;
    let r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Distance in ulps between two finite doubles of one sign.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let key = |x: f64| {
            let b = x.to_bits() as i64;
            if b < 0 { i64::MIN - b } else { b }
        };
        key(a).abs_diff(key(b))
    }

    /// `Chain::body_frames` composes its frames in scalars; it must give the
    /// very bits of nalgebra's `frames[k] * origin * turn`, `turn` the
    /// half-angle quaternion of `from_axis_angle` (with [`sin_cos`]), which
    /// it replaced, on bundled arms and the built-in chains, at random angles
    /// well beyond the limits.
    #[test]
    fn body_frames_are_nalgebras_composition_bit_for_bit() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/robots");
        let arm =
            |f: &str, base: &str, tip: &str| Chain::from_urdf_file(dir.join(f), base, tip).unwrap();
        let chains = [
            Chain::planar(5),
            Chain::spherical(3),
            arm("ur10.urdf", "world", "ee_link"),
            arm("panda.urdf", "panda_link0", "panda_link8"),
            arm("iiwa14.urdf", "base_link", "tool0"),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let bits = |i: &Isometry3<f64>| {
            let (t, r) = (i.translation.vector, i.rotation.coords);
            [t.x, t.y, t.z, r.x, r.y, r.z, r.w].map(f64::to_bits)
        };
        for chain in &chains {
            let n = chain.dof();
            let mut frames = vec![Isometry3::identity(); n + 1];
            for _ in 0..200 {
                let q: Vec<f64> = (0..n).map(|_| rng.random_range(-7.0..7.0)).collect();
                chain.body_frames(&q, &mut frames);
                let mut f = Isometry3::identity();
                for (k, (joint, &theta)) in chain.joints.iter().zip(&q).enumerate() {
                    let (s, c) = sin_cos(theta / 2.0);
                    let turn = UnitQuaternion::new_unchecked(Quaternion::from_parts(
                        c,
                        joint.axis.into_inner() * s,
                    ));
                    f = f * joint.origin * turn;
                    assert_eq!(
                        bits(&frames[k + 1]),
                        bits(&f),
                        "{} frame {}",
                        chain.name,
                        k + 1
                    );
                }
            }
        }
    }

    /// `sin_cos` within an ulp of the platform's on every kind of angle: a
    /// joint's half angles, large ones, those next to multiples of π/2
    /// (where the reduction cancels), tiny ones; zeros keep their sign, and
    /// the non-finite go to the standard library.
    #[test]
    fn sin_cos_is_within_an_ulp_of_the_platforms() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut xs: Vec<f64> = (0..200_000).map(|_| rng.random_range(-8.0..8.0)).collect();
        xs.extend((0..20_000).map(|_| rng.random_range(-8e5..8e5)));
        for k in -2000..=2000 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([m, m.next_up(), m.next_down(), m + 1e-9, m - 1e-12]);
        }
        xs.extend([
            1e-300, -1e-20, 7.45e-9, -7.46e-9, 1e-5, 0.785, 0.786, 823_549.0,
        ]);
        for &x in &xs {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert!(
                ulps(s, es) <= 1 && ulps(c, ec) <= 1,
                "{x:e}: {s:e} {c:e} against {es:e} {ec:e}"
            );
        }
        assert_eq!(sin_cos(0.0).0.to_bits(), 0.0f64.to_bits());
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin_cos(-0.0).1, 1.0);
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(1e7), 1e7f64.sin_cos());
    }
}

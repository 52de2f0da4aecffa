//! The scene file's schema (TOML and JSON) and the checks of its values.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::{GoalQuery, RandomGoals, Scene, SceneOptions, ScenePath};
use crate::error::{Error, MAX_BUDGET_MS, MAX_LENGTH, Result};
use crate::goal::{Goal, GoalKind};
use crate::obstacle::Obstacle;
use crate::robot::{Chain, ChainKind, Collider, Shape};
use crate::solver::{OrientationTolerance, PathSettings, PositionTolerance, Prefer, Tolerance};

pub(super) fn scene_error(path: &str, message: String) -> Error {
    Error::Scene {
        path: path.to_string(),
        message,
    }
}

/// Parses JSON into `T`; an error names the field where it went wrong
/// (`goals[0].position: invalid length 4, expected an array of length 3 at
/// line 1 column 71`).
pub(super) fn from_json<T: serde::de::DeserializeOwned>(
    text: &str,
) -> std::result::Result<T, String> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path == "." || path.is_empty() {
            format!("invalid JSON: {inner}")
        } else {
            format!("invalid JSON: {path}: {inner}")
        }
    })?;
    de.end().map_err(|e| format!("invalid JSON: {e}"))?;
    Ok(value)
}

/// Parses TOML into `T`; an error names the field where it went wrong and
/// shows the line.
pub(super) fn from_toml<T: serde::de::DeserializeOwned>(
    text: &str,
) -> std::result::Result<T, String> {
    let invalid = |e: toml::de::Error| format!("invalid TOML: {}", e.to_string().trim_end());
    let de = toml::Deserializer::parse(text).map_err(invalid)?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = invalid(e.into_inner());
        if path == "." || path.is_empty() {
            inner
        } else {
            format!("{path}: {inner}")
        }
    })
}

pub(super) fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// The file being read, for error messages and value checks.
pub(super) struct Ctx<'a>(pub(super) &'a str);

impl Ctx<'_> {
    pub(super) fn plain(&self, message: String) -> Error {
        scene_error(self.0, message)
    }

    pub(super) fn field(&self, field: impl fmt::Display, message: impl fmt::Display) -> Error {
        scene_error(self.0, format!("{field}: {message}"))
    }

    pub(super) fn finite(&self, field: impl fmt::Display, x: f64) -> Result<f64> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.field(field, format!("must be a finite number, got {x}")))
        }
    }

    pub(super) fn positive(&self, field: impl fmt::Display, x: f64) -> Result<f64> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.field(field, format!("must be positive, got {x}")))
        }
    }

    pub(super) fn vec3(&self, field: impl fmt::Display, v: [f64; 3]) -> Result<Vector3<f64>> {
        if v.iter().all(|x| x.is_finite() && x.abs() <= MAX_LENGTH) {
            Ok(Vector3::from(v))
        } else {
            Err(self.field(
                field,
                format!("must be finite numbers within ±{MAX_LENGTH}, got {v:?}"),
            ))
        }
    }

    /// A length: positive, at most [`MAX_LENGTH`] metres.
    pub(super) fn length(&self, field: impl fmt::Display, x: f64) -> Result<f64> {
        if x.is_finite() && x > 0.0 && x <= MAX_LENGTH {
            Ok(x)
        } else {
            Err(self.field(
                field,
                format!("must be positive and at most {MAX_LENGTH} m, got {x}"),
            ))
        }
    }

    pub(super) fn unit3(
        &self,
        field: impl fmt::Display,
        v: [f64; 3],
    ) -> Result<Unit<Vector3<f64>>> {
        let field = field.to_string();
        let v = self.vec3(&field, v)?;
        Unit::try_new(v, 1e-12)
            .ok_or_else(|| self.field(field, "must be a non-zero vector, got [0, 0, 0]"))
    }

    /// `[x, y, z, w]`, normalised.
    pub(super) fn quaternion(
        &self,
        field: impl fmt::Display,
        q: [f64; 4],
    ) -> Result<UnitQuaternion<f64>> {
        if !q.iter().all(|x| x.is_finite()) {
            return Err(self.field(field, format!("must be finite numbers, got {q:?}")));
        }
        let [x, y, z, w] = q;
        let q = Quaternion::new(w, x, y, z);
        if q.norm() < 1e-12 {
            return Err(self.field(
                field,
                "must be non-zero ([x, y, z, w], normalised when read)",
            ));
        }
        Ok(UnitQuaternion::from_quaternion(q))
    }

    /// Roll, pitch, yaw about fixed x, y, z (URDF convention).
    pub(super) fn rpy(
        &self,
        field: impl fmt::Display,
        rpy: [f64; 3],
    ) -> Result<UnitQuaternion<f64>> {
        let v = self.vec3(field, rpy)?;
        Ok(UnitQuaternion::from_euler_angles(v.x, v.y, v.z))
    }

    /// An orientation from an optional `rpy` and an optional `quaternion`.
    pub(super) fn orientation(
        &self,
        at: &str,
        rpy: Option<[f64; 3]>,
        quaternion: Option<[f64; 4]>,
    ) -> Result<Option<UnitQuaternion<f64>>> {
        match (rpy, quaternion) {
            (Some(_), Some(_)) => Err(self.field(
                at,
                "both `quaternion` and `rpy` given: give one orientation",
            )),
            (Some(r), None) => self.rpy(format!("{at}.rpy"), r).map(Some),
            (None, Some(q)) => self.quaternion(format!("{at}.quaternion"), q).map(Some),
            (None, None) => Ok(None),
        }
    }
}

/// Exactly `N` numbers: a longer or shorter array is an error (serde's own
/// arrays let some formats drop extra elements silently).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Exact<const N: usize>(pub(super) [f64; N]);

impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visitor<const N: usize>;
        impl<'de, const N: usize> serde::de::Visitor<'de> for Visitor<N> {
            type Value = Exact<N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of {N} numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Exact<N>, A::Error> {
                let mut out = [0.0; N];
                let mut n = 0;
                while let Some(x) = seq.next_element::<f64>()? {
                    if n < N {
                        out[n] = x;
                    }
                    n += 1;
                }
                if n == N {
                    Ok(Exact(out))
                } else {
                    Err(serde::de::Error::custom(format!(
                        "expected an array of {N} numbers, got {n}"
                    )))
                }
            }
        }
        d.deserialize_seq(Visitor::<N>)
    }
}

/// Deserializes exactly `N` numbers.
pub(super) fn exact<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> std::result::Result<[f64; N], D::Error> {
    Exact::<N>::deserialize(d).map(|e| e.0)
}

/// Deserializes an optional array of exactly `N` numbers.
pub(super) fn exact_opt<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> std::result::Result<Option<[f64; N]>, D::Error> {
    Option::<Exact<N>>::deserialize(d).map(|e| e.map(|e| e.0))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    name: Option<String>,
    description: Option<String>,
    robot: RawRobot,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
    #[serde(default)]
    goals: Vec<RawGoal>,
    random_goals: Option<RawRandomGoals>,
    #[serde(default)]
    options: RawOptions,
    #[serde(default)]
    paths: Vec<RawPath>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    urdf: Option<String>,
    base: Option<String>,
    tip: Option<String>,
    builtin: Option<String>,
    #[serde(default)]
    capsules: Vec<RawCapsule>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCapsule {
    link: String,
    #[serde(deserialize_with = "exact")]
    a: [f64; 3],
    #[serde(deserialize_with = "exact")]
    b: [f64; 3],
    radius: f64,
}

/// A checked capsule: link name, end points, radius.
pub(super) struct LinkCapsule {
    link: String,
    field: String,
    collider: Collider,
}

impl RawCapsule {
    pub(super) fn check(&self, ctx: &Ctx, at: &str) -> Result<LinkCapsule> {
        let a = ctx.vec3(format!("{at}.a"), self.a)?;
        let b = ctx.vec3(format!("{at}.b"), self.b)?;
        let radius = ctx.length(format!("{at}.radius"), self.radius)?;
        Ok(LinkCapsule {
            link: self.link.clone(),
            field: format!("{at}.link"),
            collider: Collider {
                origin: Isometry3::identity(),
                shape: Shape::Segment {
                    a: a.into(),
                    b: b.into(),
                    radius,
                },
            },
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    shape: Option<String>,
    #[serde(default, deserialize_with = "exact_opt")]
    center: Option<[f64; 3]>,
    radius: Option<f64>,
    #[serde(default, deserialize_with = "exact_opt")]
    size: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact_opt")]
    rpy: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact_opt")]
    quaternion: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "exact_opt")]
    a: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact_opt")]
    b: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGoal {
    #[serde(deserialize_with = "exact")]
    position: [f64; 3],
    #[serde(default, deserialize_with = "exact_opt")]
    quaternion: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "exact_opt")]
    rpy: Option<[f64; 3]>,
    heading: Option<f64>,
    #[serde(default, deserialize_with = "exact_opt")]
    direction: Option<[f64; 3]>,
    tolerance: Option<RawTolerance>,
    prefer: Option<String>,
    reference: Option<Vec<f64>>,
    consistency: Option<OneOrMany>,
    solutions: Option<i64>,
    min_separation: Option<f64>,
}

/// A tip pose as a `[[goals]]` entry writes one, without its query: a
/// path's `from`, `to` and `waypoints`.
#[derive(Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    #[serde(deserialize_with = "exact")]
    position: [f64; 3],
    #[serde(default, deserialize_with = "exact_opt")]
    quaternion: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "exact_opt")]
    rpy: Option<[f64; 3]>,
    heading: Option<f64>,
    #[serde(default, deserialize_with = "exact_opt")]
    direction: Option<[f64; 3]>,
}

/// A `[[paths]]` entry: a line (`from` or `start`, `to`, `step`, `turn`)
/// or explicit `waypoints`, and how to follow it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPath {
    name: Option<String>,
    from: Option<RawPose>,
    to: Option<RawPose>,
    step: Option<f64>,
    turn: Option<f64>,
    waypoints: Option<Vec<RawPose>>,
    start: Option<Vec<f64>>,
    tolerance: Option<RawTolerance>,
    max_joint_step: Option<OneOrMany>,
    jump_factor: Option<f64>,
    refinements: Option<i64>,
    start_candidates: Option<i64>,
    start_separation: Option<f64>,
}

/// A value for every joint, or one for all of them.
#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTolerance {
    position: Option<f64>,
    #[serde(default, deserialize_with = "exact_opt")]
    position_box: Option<[f64; 3]>,
    orientation: Option<f64>,
    free_axis: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRandomGoals {
    count: i64,
    #[serde(default)]
    seed: u64,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptions {
    margin: Option<f64>,
    /// `restarts` is the older name.
    #[serde(alias = "restarts")]
    attempts: Option<i64>,
    time_budget_ms: Option<f64>,
    seed: Option<u64>,
    self_collision: Option<bool>,
    tolerance: Option<RawTolerance>,
    prefer: Option<String>,
    clearance_slack: Option<f64>,
}

impl RawScene {
    pub(super) fn build(self, ctx: &Ctx, base_dir: &Path) -> Result<Scene> {
        let mut chain = self.robot.chain(ctx, base_dir)?;
        let capsules = self
            .robot
            .capsules
            .iter()
            .enumerate()
            .map(|(i, c)| c.check(ctx, &format!("robot.capsules[{i}]")))
            .collect::<Result<Vec<_>>>()?;
        apply_capsules(ctx, &mut chain, &capsules)?;
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| o.check(ctx, &format!("obstacles[{i}]")))
            .collect::<Result<Vec<_>>>()?;
        let goals = self
            .goals
            .iter()
            .enumerate()
            .map(|(i, g)| g.check(ctx, &format!("goals[{i}]"), chain.kind))
            .collect::<Result<Vec<_>>>()?;
        let queries = self
            .goals
            .iter()
            .enumerate()
            .map(|(i, g)| g.query(ctx, &format!("goals[{i}]"), chain.dof()))
            .collect::<Result<Vec<_>>>()?;
        let random_goals = match self.random_goals {
            None => None,
            Some(r) if r.count >= 1 => Some(RandomGoals {
                count: r.count as usize,
                seed: r.seed,
            }),
            Some(r) => {
                return Err(ctx.field(
                    "random_goals.count",
                    format!("must be at least 1, got {}", r.count),
                ));
            }
        };
        let options = self.options.check(ctx)?;
        let paths = self
            .paths
            .iter()
            .enumerate()
            .map(|(i, p)| p.check(ctx, i, &chain))
            .collect::<Result<Vec<_>>>()?;
        for (i, p) in paths.iter().enumerate() {
            if let Some(j) = paths[..i].iter().position(|o| o.name == p.name) {
                return Err(ctx.field(
                    format!("paths[{i}].name"),
                    format!(
                        "{:?} is also the name of paths[{j}]: a path's name selects it, give each its own",
                        p.name
                    ),
                ));
            }
        }
        let name = self.name.unwrap_or_else(|| {
            Path::new(ctx.0)
                .file_stem()
                .map_or_else(|| ctx.0.to_string(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scene {
            path: PathBuf::from(ctx.0),
            name,
            description: self.description,
            chain,
            obstacles,
            goals,
            queries,
            random_goals,
            options,
            paths,
        })
    }
}

impl RawRobot {
    fn chain(&self, ctx: &Ctx, base_dir: &Path) -> Result<Chain> {
        match (&self.builtin, &self.urdf) {
            (Some(name), None) => {
                if let Some(f) = [("base", &self.base), ("tip", &self.tip)]
                    .iter()
                    .find_map(|(f, v)| v.as_ref().map(|_| *f))
                {
                    return Err(ctx.field(
                        format!("robot.{f}"),
                        "only for a URDF robot: a built-in chain has its own base and tip",
                    ));
                }
                Chain::builtin_by_name(name).map_err(|e| match e {
                    Error::Invalid(m) => ctx.field("robot.builtin", m),
                    other => other,
                })
            }
            (None, Some(urdf)) => {
                let missing = |f: &str| {
                    ctx.field(
                        format!("robot.{f}"),
                        "missing: a URDF robot needs `base` and `tip` link names",
                    )
                };
                let base = self.base.as_deref().ok_or_else(|| missing("base"))?;
                let tip = self.tip.as_deref().ok_or_else(|| missing("tip"))?;
                let file = base_dir.join(urdf);
                if !file.is_file() {
                    return Err(
                        ctx.field("robot.urdf", format!("file `{}` not found", file.display()))
                    );
                }
                load_chain(ctx, &file, base, tip, "robot.base", "robot.tip")
            }
            (Some(_), Some(_)) => {
                Err(ctx.field("robot", "both `builtin` and `urdf` given: give one robot"))
            }
            (None, None) => Err(ctx.field(
                "robot",
                "no robot: give `urdf` (with `base` and `tip`) or `builtin`",
            )),
        }
    }
}

/// Reads a chain, turning a missing base or tip link into a scene error that
/// names the field.
pub(super) fn load_chain(
    ctx: &Ctx,
    urdf: &Path,
    base: &str,
    tip: &str,
    base_field: &str,
    tip_field: &str,
) -> Result<Chain> {
    Chain::from_urdf_file(urdf, base, tip).map_err(|e| match e {
        Error::MissingLink {
            path,
            link,
            available,
        } => ctx.field(
            if link == base { base_field } else { tip_field },
            format!("no link named `{link}` in {path} (links: {available})"),
        ),
        other => other,
    })
}

/// Puts the capsules in place of the collision geometry of the links they
/// name.
pub(super) fn apply_capsules(ctx: &Ctx, chain: &mut Chain, capsules: &[LinkCapsule]) -> Result<()> {
    let mut indices = Vec::with_capacity(capsules.len());
    for c in capsules {
        let i = chain.link_index(&c.link).ok_or_else(|| {
            let names: Vec<&str> = chain.links.iter().map(|l| l.name.as_str()).collect();
            ctx.field(
                &c.field,
                format!(
                    "no link `{}` on the chain {} → {} (links: {})",
                    c.link,
                    chain.base_link,
                    chain.tip_link,
                    names.join(", ")
                ),
            )
        })?;
        indices.push(i);
    }
    for &i in &indices {
        chain.links[i].colliders.clear();
        let name = &chain.links[i].name;
        chain.mesh_warnings.retain(|w| &w.link != name);
    }
    for (c, &i) in capsules.iter().zip(&indices) {
        chain.links[i].colliders.push(c.collider.clone());
    }
    Ok(())
}

impl RawObstacle {
    fn check(&self, ctx: &Ctx, at: &str) -> Result<Obstacle> {
        let shape = self.shape.as_deref().unwrap_or("sphere");
        let fields: [(&str, bool); 7] = [
            ("center", self.center.is_some()),
            ("radius", self.radius.is_some()),
            ("size", self.size.is_some()),
            ("rpy", self.rpy.is_some()),
            ("quaternion", self.quaternion.is_some()),
            ("a", self.a.is_some()),
            ("b", self.b.is_some()),
        ];
        let allowed: &[&str] = match shape {
            "sphere" => &["center", "radius"],
            "box" => &["center", "size", "rpy", "quaternion"],
            "capsule" => &["a", "b", "radius"],
            other => {
                return Err(ctx.field(
                    format!("{at}.shape"),
                    format!("unknown shape `{other}` (expected sphere, box or capsule)"),
                ));
            }
        };
        if let Some((f, _)) = fields.iter().find(|(f, set)| *set && !allowed.contains(f)) {
            return Err(ctx.field(
                format!("{at}.{f}"),
                format!(
                    "not a field of a {shape} (a {shape} takes {})",
                    allowed.join(", ")
                ),
            ));
        }
        let need = |f: &str| ctx.field(format!("{at}.{f}"), format!("missing: a {shape} needs it"));
        let point = |f: &str, v: Option<[f64; 3]>| -> Result<Point3<f64>> {
            let v = v.ok_or_else(|| need(f))?;
            Ok(Point3::from(ctx.vec3(format!("{at}.{f}"), v)?))
        };
        let radius = || -> Result<f64> {
            let r = self.radius.ok_or_else(|| need("radius"))?;
            ctx.length(format!("{at}.radius"), r)
        };
        Ok(match shape {
            "sphere" => Obstacle::Sphere {
                center: point("center", self.center)?,
                radius: radius()?,
            },
            "box" => {
                let center = point("center", self.center)?;
                let size = self.size.ok_or_else(|| need("size"))?;
                for (k, s) in size.iter().enumerate() {
                    ctx.length(format!("{at}.size[{k}]"), *s)?;
                }
                let rotation = ctx
                    .orientation(at, self.rpy, self.quaternion)?
                    .unwrap_or_else(UnitQuaternion::identity);
                Obstacle::Box {
                    center,
                    half_extents: Vector3::from(size) * 0.5,
                    rotation,
                }
            }
            _ => Obstacle::Capsule {
                a: point("a", self.a)?,
                b: point("b", self.b)?,
                radius: radius()?,
            },
        })
    }
}

impl RawGoal {
    fn check(&self, ctx: &Ctx, at: &str, kind: ChainKind) -> Result<Goal> {
        RawPose {
            position: self.position,
            quaternion: self.quaternion,
            rpy: self.rpy,
            heading: self.heading,
            direction: self.direction,
        }
        .check(ctx, at, kind)
    }
}

impl RawPose {
    fn check(&self, ctx: &Ctx, at: &str, kind: ChainKind) -> Result<Goal> {
        let position = Point3::from(ctx.vec3(format!("{at}.position"), self.position)?);
        let given: Vec<&str> = [
            ("quaternion", self.quaternion.is_some()),
            ("rpy", self.rpy.is_some()),
            ("heading", self.heading.is_some()),
            ("direction", self.direction.is_some()),
        ]
        .iter()
        .filter(|(_, set)| *set)
        .map(|(f, _)| *f)
        .collect();
        if given.len() > 1 {
            return Err(ctx.field(
                at,
                format!(
                    "both `{}` and `{}` given: give at most one orientation",
                    given[0], given[1]
                ),
            ));
        }
        let wrong = |f: &str, want: &str| {
            let robot = match kind {
                ChainKind::Arm => "a URDF arm",
                ChainKind::Planar => "a built-in planar chain",
                ChainKind::Spherical => "a built-in spherical chain",
            };
            ctx.field(format!("{at}.{f}"), format!("not for {robot}: use {want}"))
        };
        let arm_orientation = "`quaternion`, `rpy` or `direction`";
        let goal = match (given.first().copied(), kind) {
            (None, _) => Goal::Position(position),
            (Some("heading"), ChainKind::Planar) => {
                let h = ctx.finite(format!("{at}.heading"), self.heading.unwrap_or_default())?;
                Goal::Pose(Isometry3::from_parts(
                    Translation3::from(position.coords),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), h),
                ))
            }
            (Some("direction"), ChainKind::Spherical | ChainKind::Arm) => Goal::Aim {
                position,
                direction: ctx.unit3(
                    format!("{at}.direction"),
                    self.direction.unwrap_or_default(),
                )?,
            },
            (Some("quaternion" | "rpy"), ChainKind::Arm) => {
                let rotation = ctx
                    .orientation(at, self.rpy, self.quaternion)?
                    .unwrap_or_else(UnitQuaternion::identity);
                Goal::Pose(Isometry3::from_parts(
                    Translation3::from(position.coords),
                    rotation,
                ))
            }
            (Some(f), ChainKind::Planar) => return Err(wrong(f, "`heading`")),
            (Some(f), ChainKind::Spherical) => return Err(wrong(f, "`direction`")),
            (Some(f), ChainKind::Arm) => return Err(wrong(f, arm_orientation)),
        };
        Ok(goal)
    }
}

impl RawGoal {
    /// What the goal asks beyond its pose.
    fn query(&self, ctx: &Ctx, at: &str, dof: usize) -> Result<GoalQuery> {
        let per_joint = |field: &str, v: &[f64], one: bool| -> Result<Vec<f64>> {
            if v.len() != dof && !(one && v.len() == 1) {
                return Err(ctx.field(
                    format!("{at}.{field}"),
                    format!("{} values given, the robot has {dof} joints", v.len()),
                ));
            }
            v.iter()
                .enumerate()
                .map(|(k, &x)| ctx.finite(format!("{at}.{field}[{k}]"), x))
                .collect()
        };
        let reference = match &self.reference {
            Some(r) => Some(per_joint("reference", r, false)?),
            None => None,
        };
        let consistency = match &self.consistency {
            Some(OneOrMany::One(d)) => Some(vec![ctx.positive(format!("{at}.consistency"), *d)?]),
            Some(OneOrMany::Many(v)) => {
                let v = per_joint("consistency", v, true)?;
                for (k, &d) in v.iter().enumerate() {
                    ctx.positive(format!("{at}.consistency[{k}]"), d)?;
                }
                Some(v)
            }
            None => None,
        };
        let solutions = match self.solutions {
            Some(k) if k < 1 => {
                return Err(ctx.field(
                    format!("{at}.solutions"),
                    format!("must be at least 1, got {k}"),
                ));
            }
            Some(k) => k as usize,
            None => 1,
        };
        let min_separation = match self.min_separation {
            Some(d) if !(d.is_finite() && d >= 0.0) => {
                return Err(ctx.field(
                    format!("{at}.min_separation"),
                    format!("must be a finite number ≥ 0, got {d}"),
                ));
            }
            Some(d) => d,
            None => GoalQuery::default().min_separation,
        };
        Ok(GoalQuery {
            tolerance: match &self.tolerance {
                Some(t) => Some(t.check(ctx, &format!("{at}.tolerance"))?),
                None => None,
            },
            prefer: prefer(ctx, &format!("{at}.prefer"), self.prefer.as_deref())?,
            reference,
            consistency,
            solutions,
            min_separation,
        })
    }
}

/// What a goal of `kind` is, in words.
fn kind_name(kind: GoalKind) -> &'static str {
    match kind {
        GoalKind::Pose => "a full pose",
        GoalKind::Position => "a position",
        GoalKind::Aim => "a position and direction",
    }
}

impl RawPath {
    /// The path of entry `i` for `chain`: its waypoints (a line expanded by
    /// [`Goal::line`]), start, tolerance and settings.
    fn check(&self, ctx: &Ctx, i: usize, chain: &Chain) -> Result<ScenePath> {
        let at = format!("paths[{i}]");
        let at = at.as_str();
        let dof = chain.dof();
        let name = match &self.name {
            Some(n) if n.is_empty() => {
                return Err(ctx.field(format!("{at}.name"), "must not be empty"));
            }
            Some(n) => n.clone(),
            None => format!("path-{i}"),
        };
        let start = match &self.start {
            Some(q) if q.len() != dof => {
                return Err(ctx.field(
                    format!("{at}.start"),
                    format!("{} values given, the robot has {dof} joints", q.len()),
                ));
            }
            Some(q) => Some(
                q.iter()
                    .enumerate()
                    .map(|(k, &x)| ctx.finite(format!("{at}.start[{k}]"), x))
                    .collect::<Result<Vec<_>>>()?,
            ),
            None => None,
        };
        let waypoints = match (&self.waypoints, &self.to) {
            (Some(_), Some(_)) => {
                return Err(ctx.field(
                    at,
                    "both `waypoints` and `to` given: give explicit waypoints or a line",
                ));
            }
            (None, None) => {
                return Err(ctx.field(
                    at,
                    "no path: give `to` (a straight line from `from`, or from the tool pose \
                     at `start`) or `waypoints`",
                ));
            }
            (Some(ws), None) => self.explicit(ctx, at, ws, chain.kind)?,
            (None, Some(to)) => self.line(ctx, at, to, start.as_deref(), chain)?,
        };
        let d = PathSettings::default();
        let max_joint_step = match &self.max_joint_step {
            None => d.max_joint_step,
            Some(OneOrMany::One(x)) => vec![ctx.positive(format!("{at}.max_joint_step"), *x)?],
            Some(OneOrMany::Many(v)) => {
                if v.len() != 1 && v.len() != dof {
                    return Err(ctx.field(
                        format!("{at}.max_joint_step"),
                        format!(
                            "{} values given: give one, or one per joint (the robot has {dof})",
                            v.len()
                        ),
                    ));
                }
                v.iter()
                    .enumerate()
                    .map(|(k, &x)| ctx.positive(format!("{at}.max_joint_step[{k}]"), x))
                    .collect::<Result<Vec<_>>>()?
            }
        };
        let non_negative = |field: &str, x: Option<f64>, default: f64| match x {
            Some(x) if !(x.is_finite() && x >= 0.0) => Err(ctx.field(
                format!("{at}.{field}"),
                format!("must be a finite number ≥ 0, got {x}"),
            )),
            Some(x) => Ok(x),
            None => Ok(default),
        };
        let jump_factor = non_negative("jump_factor", self.jump_factor, d.jump_factor)?;
        let start_separation = non_negative(
            "start_separation",
            self.start_separation,
            d.start_separation,
        )?;
        let refinements = match self.refinements {
            Some(r) if !(0..=30).contains(&r) => {
                return Err(ctx.field(
                    format!("{at}.refinements"),
                    format!("must be between 0 and 30, got {r}"),
                ));
            }
            Some(r) => r as u32,
            None => d.refinements,
        };
        let start_candidates = match self.start_candidates {
            Some(k) if k < 1 => {
                return Err(ctx.field(
                    format!("{at}.start_candidates"),
                    format!("must be at least 1, got {k}"),
                ));
            }
            Some(k) => k as usize,
            None => d.start_candidates,
        };
        let settings = PathSettings {
            max_joint_step,
            jump_factor,
            refinements,
            start_candidates,
            start_separation,
        };
        // Checked above field by field; the library's own check as well.
        settings.validate(dof).map_err(|e| match e {
            Error::Invalid(m) => ctx.field(at, m),
            other => other,
        })?;
        Ok(ScenePath {
            name,
            waypoints,
            start,
            tolerance: match &self.tolerance {
                Some(t) => Some(t.check(ctx, &format!("{at}.tolerance"))?),
                None => None,
            },
            settings,
        })
    }

    /// Explicit waypoints, all of one kind.
    fn explicit(&self, ctx: &Ctx, at: &str, ws: &[RawPose], kind: ChainKind) -> Result<Vec<Goal>> {
        let line_only = [
            ("from", self.from.is_some()),
            ("step", self.step.is_some()),
            ("turn", self.turn.is_some()),
        ];
        if let Some((f, _)) = line_only.iter().find(|(_, set)| *set) {
            return Err(ctx.field(
                format!("{at}.{f}"),
                "only for a line (with `to`), not with `waypoints`",
            ));
        }
        if ws.is_empty() {
            return Err(ctx.field(
                format!("{at}.waypoints"),
                "empty: give at least one waypoint",
            ));
        }
        let goals = ws
            .iter()
            .enumerate()
            .map(|(k, w)| w.check(ctx, &format!("{at}.waypoints[{k}]"), kind))
            .collect::<Result<Vec<_>>>()?;
        let first = GoalKind::of(&goals[0]);
        if let Some(k) = goals.iter().position(|g| GoalKind::of(g) != first) {
            return Err(ctx.field(
                format!("{at}.waypoints[{k}]"),
                format!(
                    "{} goal, waypoint 0 {}: a path's waypoints are of one kind (give each the same orientation field)",
                    kind_name(GoalKind::of(&goals[k])),
                    kind_name(first)
                ),
            ));
        }
        Ok(goals)
    }

    /// The waypoints of the straight line to `to`, from `from` or the tool
    /// pose at `start`.
    fn line(
        &self,
        ctx: &Ctx,
        at: &str,
        to: &RawPose,
        start: Option<&[f64]>,
        chain: &Chain,
    ) -> Result<Vec<Goal>> {
        let step = match self.step {
            Some(s) => ctx.length(format!("{at}.step"), s)?,
            None => 0.001,
        };
        let turn = match self.turn {
            Some(t) => ctx.positive(format!("{at}.turn"), t)?,
            None => 0.01,
        };
        let to = to.check(ctx, &format!("{at}.to"), chain.kind)?;
        let kind = GoalKind::of(&to);
        let from = match (&self.from, start) {
            (Some(f), _) => f.check(ctx, &format!("{at}.from"), chain.kind)?,
            (None, Some(q)) => Goal::reached(chain, q, kind),
            (None, None) => {
                return Err(ctx.field(
                    format!("{at}.from"),
                    "missing: a line starts at `from`, or at the tool pose of `start`",
                ));
            }
        };
        if GoalKind::of(&from) != kind {
            return Err(ctx.field(
                format!("{at}.from"),
                format!(
                    "{}, `to` {}: give both ends the same orientation field",
                    kind_name(GoalKind::of(&from)),
                    kind_name(kind)
                ),
            ));
        }
        let line = |a: &Isometry3<f64>, b: &Isometry3<f64>| {
            Goal::line(a, b, step, turn).map_err(|e| match e {
                Error::Invalid(m) => ctx.field(at, m),
                other => other,
            })
        };
        match (from, to) {
            (Goal::Pose(a), Goal::Pose(b)) => line(&a, &b),
            (Goal::Position(a), Goal::Position(b)) => {
                let (a, b) = (
                    Isometry3::translation(a.x, a.y, a.z),
                    Isometry3::translation(b.x, b.y, b.z),
                );
                Ok(line(&a, &b)?
                    .iter()
                    .map(|g| Goal::Position(g.point()))
                    .collect())
            }
            _ => Err(ctx.field(
                format!("{at}.to"),
                "a line takes full poses (`quaternion`, `rpy` or `heading`) or positions: \
                 give a path of directions as `waypoints`",
            )),
        }
    }
}

fn prefer(ctx: &Ctx, at: &str, name: Option<&str>) -> Result<Option<Prefer>> {
    name.map(|n| {
        Prefer::from_name(n).map_err(|_| {
            ctx.field(
                at,
                format!("{n:?} is not one of \"fast\", \"nearest\", \"clearance\""),
            )
        })
    })
    .transpose()
}

impl RawTolerance {
    fn check(&self, ctx: &Ctx, at: &str) -> Result<Tolerance> {
        let d = Tolerance::default();
        let position = match (self.position, self.position_box) {
            (Some(_), Some(_)) => {
                return Err(ctx.field(at, "both `position` and `position_box` given: give one"));
            }
            (Some(r), None) => PositionTolerance::Ball(ctx.length(format!("{at}.position"), r)?),
            (None, Some(b)) => {
                for (k, &x) in b.iter().enumerate() {
                    ctx.length(format!("{at}.position_box[{k}]"), x)?;
                }
                PositionTolerance::Box(b)
            }
            (None, None) => d.position,
        };
        let orientation = match (self.orientation, self.free_axis) {
            (Some(_), Some(_)) => {
                return Err(ctx.field(at, "both `orientation` and `free_axis` given: give one"));
            }
            (Some(a), None) => {
                OrientationTolerance::Angle(ctx.positive(format!("{at}.orientation"), a)?)
            }
            (None, Some(w)) => OrientationTolerance::FreeAxis {
                within: ctx.positive(format!("{at}.free_axis"), w)?,
            },
            (None, None) => d.orientation,
        };
        Ok(Tolerance {
            position,
            orientation,
        })
    }
}

impl RawOptions {
    fn check(&self, ctx: &Ctx) -> Result<SceneOptions> {
        let d = SceneOptions::default();
        let margin = match self.margin {
            Some(m) if !(m.is_finite() && (0.0..=MAX_LENGTH).contains(&m)) => {
                return Err(ctx.field(
                    "options.margin",
                    format!("must be zero or positive and at most {MAX_LENGTH} m, got {m}"),
                ));
            }
            Some(m) => m,
            None => d.margin,
        };
        let attempts = match self.attempts {
            Some(r) if r < 1 => {
                return Err(ctx.field("options.attempts", format!("must be at least 1, got {r}")));
            }
            Some(r) => r as usize,
            None => d.attempts,
        };
        let time_budget_ms = match self.time_budget_ms {
            Some(t) if t > MAX_BUDGET_MS => {
                return Err(ctx.field(
                    "options.time_budget_ms",
                    format!("must be at most {MAX_BUDGET_MS} ms, got {t}"),
                ));
            }
            Some(t) => ctx.positive("options.time_budget_ms", t)?,
            None => d.time_budget_ms,
        };
        let clearance_slack = match self.clearance_slack {
            Some(c) if !(c.is_finite() && (0.0..=MAX_LENGTH).contains(&c)) => {
                return Err(ctx.field(
                    "options.clearance_slack",
                    format!("must be zero or positive and at most {MAX_LENGTH} m, got {c}"),
                ));
            }
            Some(c) => c,
            None => d.clearance_slack,
        };
        Ok(SceneOptions {
            margin,
            attempts,
            time_budget_ms,
            tolerance: match &self.tolerance {
                Some(t) => t.check(ctx, "options.tolerance")?,
                None => d.tolerance,
            },
            prefer: prefer(ctx, "options.prefer", self.prefer.as_deref())?.unwrap_or(d.prefer),
            clearance_slack,
            seed: self.seed.unwrap_or(d.seed),
            self_collision: self.self_collision.unwrap_or(d.self_collision),
        })
    }
}

//! What is asked: obstacles, goals, and scene files that bundle them with a
//! robot.
//!
//! A scene file names a robot, the obstacles around it, the goals for its tip
//! and the solver options, in TOML (`.toml`) or JSON (`.json`, same schema).
//! Every table rejects fields it does not know, and every value is checked:
//! an error names the file and the field (`obstacles[2].radius: must be
//! positive, got -1`). Lengths are metres, angles radians, positions in the
//! frame of the robot's base link.
//!
//! ```toml
//! name = "ur10-table"                  # optional; default: the file name
//! description = "…"                    # optional, free text
//!
//! [robot]                              # either a URDF chain …
//! urdf = "robots/ur10.urdf"            # relative to the scene file
//! base = "world"
//! tip = "ee_link"
//! # builtin = "planar-10"              # … or a built-in planar-N / spherical-N
//!
//! [[robot.capsules]]                   # optional; replaces the link's URDF
//! link = "forearm_link"                # collision geometry (several per link
//! a = [0.0, 0.0, 0.0]                  # allowed), end points in the link frame
//! b = [0.0, 0.0, 0.5723]
//! radius = 0.065
//!
//! [[obstacles]]                        # a sphere (shape defaults to "sphere")
//! center = [0.6, 0.0, 0.4]
//! radius = 0.1
//! [[obstacles]]
//! shape = "box"                        # full side lengths; optional `rpy` or
//! center = [0.7, 0.0, -0.02]           # `quaternion` = [x, y, z, w]
//! size = [0.8, 1.2, 0.04]
//! [[obstacles]]
//! shape = "capsule"
//! a = [0.5, 0.3, 0.0]
//! b = [0.5, 0.3, 0.3]
//! radius = 0.04
//!
//! [[goals]]                            # position, and at most one of
//! position = [0.6, 0.2, 0.5]           # quaternion = [x, y, z, w], rpy = [r, p, y]
//! rpy = [3.14159, 0.0, 0.0]            # (fixed axes), heading (planar-N, about z),
//!                                      # direction = [x, y, z] (spherical-N, tip z)
//! [random_goals]                       # goals from random collision-free
//! count = 100                          # configurations, drawn by the engine
//! seed = 7                             # (default 0)
//!
//! [options]                            # all optional
//! margin = 0.0                         # clearance margin, m
//! attempts = 50                        # per goal (older name: restarts)
//! time_budget_ms = 50.0                # per goal
//! seed = 0                             # of the restarts' random configurations
//! self_collision = false
//! ```
//!
//! Reference scenes in the `spheres-v1` JSON format (a `format` field equal to
//! `"spheres-v1"` and a `scenes` object of named entries with `robot_urdf`,
//! `base_link`, `tip_link`, `spheres` and `robot_capsules`) are read by
//! [`load_reference`]; [`FileKind::detect`] tells the two kinds apart and
//! [`load_any`] reads either.

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::error::{Error, Result};
use crate::goal::Goal;
use crate::obstacle::Obstacle;
use crate::robot::{Chain, ChainKind, Collider, Shape};
use crate::solver::{Config, Options, Solver};


/// Goals for the engine to draw: the tip poses of `count` random
/// collision-free configurations within the limits, from `seed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RandomGoals {
    /// How many goals (≥ 1).
    pub count: usize,
    /// Seed of the random configurations.
    pub seed: u64,
}

/// Solver options a scene carries (the `[options]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// Clearance every link must keep from every obstacle, in metres (≥ 0).
    pub margin: f64,
    /// Most attempts per goal: the first start plus restarts (≥ 1; the
    /// file's `attempts`, or its older name `restarts`). Default 50, as
    /// [`Options::default`](crate::Options).
    pub attempts: usize,
    /// Time budget per goal in milliseconds (> 0).
    pub time_budget_ms: f64,
    /// Seed of the restarts' random configurations.
    pub seed: u64,
    /// Also keep non-adjacent links clear of each other.
    pub self_collision: bool,
}

impl Default for SceneOptions {
    /// No margin, 50 attempts, 50 ms a goal, seed 0, no self-collision.
    fn default() -> Self {
        SceneOptions {
            margin: 0.0,
            attempts: 50,
            time_budget_ms: 50.0,
            seed: 0,
            self_collision: false,
        }
    }
}

impl SceneOptions {
    /// The time budget per goal as a [`Duration`](std::time::Duration).
    pub fn time_budget(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64(self.time_budget_ms / 1000.0)
    }

    /// `config` with the scene's margin and self-collision switch.
    pub fn config(&self, config: Config) -> Config {
        Config {
            margin: self.margin,
            self_collision: self.self_collision,
            ..config
        }
    }

    /// The scene's attempts, time budget and seed, on top of `options`.
    pub fn options(&self, options: Options) -> Options {
        Options {
            max_attempts: self.attempts,
            time_budget: Some(self.time_budget()),
            seed: self.seed,
            ..options
        }
    }
}

impl Solver {
    /// A solver for the scene's robot (with its capsules) among its
    /// obstacles, with its options: margin, self-collision, attempts, time
    /// budget and seed; everything else at its default.
    ///
    /// ```
    /// let scene = edmik::Scene::load("scenes/panda-table.toml")?;
    /// let mut solver = edmik::Solver::from_scene(&scene)?;
    /// let solution = solver.solve(&scene.goals[0]);
    /// assert_eq!(solution.status, edmik::Status::Solved);
    /// # Ok::<(), edmik::Error>(())
    /// ```
    pub fn from_scene(scene: &Scene) -> Result<Solver> {
        let config = scene.options.config(Config::default());
        let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config)?;
        solver.set_options(scene.options.options(Options::default()))?;
        Ok(solver)
    }
}

/// A robot, its surroundings and what is asked of it.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The file the scene came from (or the name given for text).
    pub path: PathBuf,
    /// The scene's name: its `name` field, the file stem, or for a reference
    /// scene the entry's key (`ur10/octahedron`).
    pub name: String,
    /// Free-text description, if the file has one.
    pub description: Option<String>,
    /// The robot, with the scene's capsules in place of the collision
    /// geometry of the links they name.
    pub chain: Chain,
    /// Obstacles in the base link's frame.
    pub obstacles: Vec<Obstacle>,
    /// Explicit goals, in file order.
    pub goals: Vec<Goal>,
    /// Goals for the engine to draw at random, if asked for.
    pub random_goals: Option<RandomGoals>,
    /// Solver options.
    pub options: SceneOptions,
}

/// The two syntaxes of a scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneFormat {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`), the same schema.
    Json,
}

/// What a file holds, as far as scenes go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// One edmik scene, in the given syntax.
    Scene(SceneFormat),
    /// A `spheres-v1` reference file: several named scenes of spheres.
    ReferenceSpheresV1,
}

impl FileKind {
    /// Tells the kind of a file from its extension and, for JSON, from a
    /// top-level `format` field (`"spheres-v1"`: a reference file; none: a
    /// scene).
    pub fn detect(path: impl AsRef<Path>) -> Result<FileKind> {
        let path = path.as_ref();
        match SceneFormat::from_extension(path)? {
            SceneFormat::Toml => Ok(FileKind::Scene(SceneFormat::Toml)),
            SceneFormat::Json => {
                let text = read(path)?;
                FileKind::of_json(&text, &path.display().to_string())
            }
        }
    }

    fn of_json(text: &str, origin: &str) -> Result<FileKind> {
        #[derive(Deserialize)]
        struct Probe {
            format: Option<serde_json::Value>,
        }
        let probe: Probe = serde_json::from_str(text)
            .map_err(|e| scene_error(origin, format!("invalid JSON: {e}")))?;
        match probe.format {
            None => Ok(FileKind::Scene(SceneFormat::Json)),
            Some(serde_json::Value::String(s)) if s == "spheres-v1" => {
                Ok(FileKind::ReferenceSpheresV1)
            }
            Some(other) => Err(scene_error(
                origin,
                format!(
                    "format: unknown format {other} (expected \"spheres-v1\" for a reference file, or no `format` field for an edmik scene)"
                ),
            )),
        }
    }
}

impl SceneFormat {
    /// The syntax an extension stands for: `.toml` or `.json`.
    pub fn from_extension(path: &Path) -> Result<SceneFormat> {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("toml") => Ok(SceneFormat::Toml),
            Some(e) if e.eq_ignore_ascii_case("json") => Ok(SceneFormat::Json),
            _ => Err(scene_error(
                &path.display().to_string(),
                "unknown scene file extension: expected .toml or .json".to_string(),
            )),
        }
    }
}

impl Scene {
    /// Reads a scene file, TOML or JSON by its extension. URDF paths are
    /// relative to the file's folder. A `spheres-v1` reference file is an
    /// error here: read it with [`load_reference`] (or [`load_any`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let format = SceneFormat::from_extension(path)?;
        let text = read(path)?;
        let origin = path.display().to_string();
        if format == SceneFormat::Json
            && FileKind::of_json(&text, &origin)? != FileKind::Scene(format)
        {
            return Err(scene_error(
                &origin,
                "this is a spheres-v1 reference file of several scenes, not one scene: read it with `load_reference`".to_string(),
            ));
        }
        let base_dir = path.parent().unwrap_or(Path::new(""));
        Scene::from_str_as(&text, format, &origin, base_dir)
    }

    /// Parses a TOML scene. `path_for_messages` names the text in errors (and
    /// gives the default name); URDF paths are relative to `base_dir`.
    pub fn from_toml_str(text: &str, path_for_messages: &str, base_dir: &Path) -> Result<Scene> {
        Scene::from_str_as(text, SceneFormat::Toml, path_for_messages, base_dir)
    }

    /// Parses a JSON scene (the same schema as TOML); as
    /// [`Scene::from_toml_str`].
    pub fn from_json_str(text: &str, path_for_messages: &str, base_dir: &Path) -> Result<Scene> {
        Scene::from_str_as(text, SceneFormat::Json, path_for_messages, base_dir)
    }

    /// Parses a scene in the given syntax; as [`Scene::from_toml_str`].
    pub fn from_str_as(
        text: &str,
        format: SceneFormat,
        path_for_messages: &str,
        base_dir: &Path,
    ) -> Result<Scene> {
        let ctx = Ctx(path_for_messages);
        let raw: RawScene = match format {
            SceneFormat::Toml => toml::from_str(text)
                .map_err(|e| ctx.plain(format!("invalid TOML: {}", e.to_string().trim_end())))?,
            SceneFormat::Json => {
                serde_json::from_str(text).map_err(|e| ctx.plain(format!("invalid JSON: {e}")))?
            }
        };
        raw.build(&ctx, base_dir)
    }
}

/// Reads a file of either kind ([`FileKind::detect`]): one scene, or every
/// scene of a reference file (see [`load_reference`] for `robots_dir`).
pub fn load_any(path: impl AsRef<Path>, robots_dir: Option<&Path>) -> Result<Vec<Scene>> {
    let path = path.as_ref();
    match FileKind::detect(path)? {
        FileKind::Scene(_) => Ok(vec![Scene::load(path)?]),
        FileKind::ReferenceSpheresV1 => load_reference(path, robots_dir),
    }
}

/// Reads a `spheres-v1` reference file into one [`Scene`] per entry, in file
/// order, named by the entry's key (`ur10/octahedron`): its spheres as
/// obstacles, its `robot_capsules` as the robot's whole collision model (the
/// format's definition of collision-free is "every capsule clear of every
/// sphere", so every URDF collision element is dropped, also on links with no
/// capsule), `random_goals` of 100 from the entry's `scene_seed` (0 when
/// null), default options. The entry's `robot_urdf` is looked for in `robots_dir` if given,
/// else beside the JSON file, else in `../robots/` from it.
pub fn load_reference(path: &Path, robots_dir: Option<&Path>) -> Result<Vec<Scene>> {
    let text = read(path)?;
    let origin = path.display().to_string();
    let ctx = Ctx(&origin);
    let file: RefFile =
        serde_json::from_str(&text).map_err(|e| ctx.plain(format!("invalid JSON: {e}")))?;
    if file.format != "spheres-v1" {
        return Err(ctx.field(
            "format",
            format!("expected \"spheres-v1\", got {:?}", file.format),
        ));
    }
    let json_dir = path.parent().unwrap_or(Path::new(""));
    let mut dirs: Vec<PathBuf> = robots_dir.map(Path::to_path_buf).into_iter().collect();
    dirs.push(json_dir.to_path_buf());
    dirs.push(json_dir.join("..").join("robots"));
    let mut chains: HashMap<(PathBuf, String, String), Chain> = HashMap::new();
    let mut scenes = Vec::with_capacity(file.scenes.0.len());
    for (key, entry) in file.scenes.0 {
        let at = |field: &str| format!("scenes[{key:?}].{field}");
        let urdf = dirs
            .iter()
            .map(|d| d.join(&entry.robot_urdf))
            .find(|p| p.is_file())
            .ok_or_else(|| {
                let tried: Vec<String> = dirs
                    .iter()
                    .map(|d| d.join(&entry.robot_urdf).display().to_string())
                    .collect();
                ctx.field(
                    at("robot_urdf"),
                    format!(
                        "file `{}` not found (looked for {})",
                        entry.robot_urdf,
                        tried.join(", ")
                    ),
                )
            })?;
        let cache_key = (
            urdf.clone(),
            entry.base_link.clone(),
            entry.tip_link.clone(),
        );
        let mut chain = match chains.get(&cache_key) {
            Some(c) => c.clone(),
            None => {
                let c = load_chain(
                    &ctx,
                    &urdf,
                    &entry.base_link,
                    &entry.tip_link,
                    &at("base_link"),
                    &at("tip_link"),
                )?;
                chains.insert(cache_key, c.clone());
                c
            }
        };
        let mut obstacles = Vec::with_capacity(entry.spheres.len());
        for (i, s) in entry.spheres.iter().enumerate() {
            let f = |name: &str| at(&format!("spheres[{i}].{name}"));
            obstacles.push(Obstacle::Sphere {
                center: Point3::from(ctx.vec3(f("center"), s.center)?),
                radius: ctx.positive(f("radius"), s.radius)?,
            });
        }
        let capsules = entry
            .robot_capsules
            .iter()
            .enumerate()
            .map(|(i, c)| c.check(&ctx, &at(&format!("robot_capsules[{i}]"))))
            .collect::<Result<Vec<_>>>()?;
        for link in &mut chain.links {
            link.colliders.clear();
        }
        chain.mesh_warnings.clear();
        apply_capsules(&ctx, &mut chain, &capsules)?;
        scenes.push(Scene {
            path: path.to_path_buf(),
            name: key.clone(),
            description: entry.note.or_else(|| file.description.clone()),
            chain,
            obstacles,
            goals: Vec::new(),
            random_goals: Some(RandomGoals {
                count: 100,
                seed: entry.scene_seed.unwrap_or(0),
            }),
            options: SceneOptions::default(),
        });
    }
    Ok(scenes)
}

// ---------------------------------------------------------------------------
// Errors

fn scene_error(path: &str, message: String) -> Error {
    Error::Scene {
        path: path.to_string(),
        message,
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// The file being read, for error messages and value checks.
struct Ctx<'a>(&'a str);

impl Ctx<'_> {
    fn plain(&self, message: String) -> Error {
        scene_error(self.0, message)
    }

    fn field(&self, field: impl fmt::Display, message: impl fmt::Display) -> Error {
        scene_error(self.0, format!("{field}: {message}"))
    }

    fn finite(&self, field: impl fmt::Display, x: f64) -> Result<f64> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.field(field, format!("must be a finite number, got {x}")))
        }
    }

    fn positive(&self, field: impl fmt::Display, x: f64) -> Result<f64> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.field(field, format!("must be positive, got {x}")))
        }
    }

    fn vec3(&self, field: impl fmt::Display, v: [f64; 3]) -> Result<Vector3<f64>> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vector3::from(v))
        } else {
            Err(self.field(field, format!("must be finite numbers, got {v:?}")))
        }
    }

    fn unit3(&self, field: impl fmt::Display, v: [f64; 3]) -> Result<Unit<Vector3<f64>>> {
        let field = field.to_string();
        let v = self.vec3(&field, v)?;
        Unit::try_new(v, 1e-12)
            .ok_or_else(|| self.field(field, "must be a non-zero vector, got [0, 0, 0]"))
    }

    /// `[x, y, z, w]`, normalised.
    fn quaternion(&self, field: impl fmt::Display, q: [f64; 4]) -> Result<UnitQuaternion<f64>> {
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
    fn rpy(&self, field: impl fmt::Display, rpy: [f64; 3]) -> Result<UnitQuaternion<f64>> {
        let v = self.vec3(field, rpy)?;
        Ok(UnitQuaternion::from_euler_angles(v.x, v.y, v.z))
    }

    /// An orientation from an optional `rpy` and an optional `quaternion`.
    fn orientation(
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

// ---------------------------------------------------------------------------
// The file schema

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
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
struct RawCapsule {
    link: String,
    a: [f64; 3],
    b: [f64; 3],
    radius: f64,
}

/// A checked capsule: link name, end points, radius.
struct LinkCapsule {
    link: String,
    field: String,
    collider: Collider,
}

impl RawCapsule {
    fn check(&self, ctx: &Ctx, at: &str) -> Result<LinkCapsule> {
        let a = ctx.vec3(format!("{at}.a"), self.a)?;
        let b = ctx.vec3(format!("{at}.b"), self.b)?;
        let radius = ctx.positive(format!("{at}.radius"), self.radius)?;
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
    center: Option<[f64; 3]>,
    radius: Option<f64>,
    size: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    quaternion: Option<[f64; 4]>,
    a: Option<[f64; 3]>,
    b: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGoal {
    position: [f64; 3],
    quaternion: Option<[f64; 4]>,
    rpy: Option<[f64; 3]>,
    heading: Option<f64>,
    direction: Option<[f64; 3]>,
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
}

impl RawScene {
    fn build(self, ctx: &Ctx, base_dir: &Path) -> Result<Scene> {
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
            random_goals,
            options,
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
fn load_chain(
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
fn apply_capsules(ctx: &Ctx, chain: &mut Chain, capsules: &[LinkCapsule]) -> Result<()> {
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
            ctx.positive(format!("{at}.radius"), r)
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
                    ctx.positive(format!("{at}.size[{k}]"), *s)?;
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
        let arm_orientation = "`quaternion` or `rpy`";
        let goal = match (given.first().copied(), kind) {
            (None, _) => Goal::Position(position),
            (Some("heading"), ChainKind::Planar) => {
                let h = ctx.finite(format!("{at}.heading"), self.heading.unwrap_or_default())?;
                Goal::Pose(Isometry3::from_parts(
                    Translation3::from(position.coords),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), h),
                ))
            }
            (Some("direction"), ChainKind::Spherical) => Goal::Aim {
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

impl RawOptions {
    fn check(&self, ctx: &Ctx) -> Result<SceneOptions> {
        let d = SceneOptions::default();
        let margin = match self.margin {
            Some(m) if !(m.is_finite() && m >= 0.0) => {
                return Err(ctx.field(
                    "options.margin",
                    format!("must be zero or positive, got {m}"),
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
            Some(t) => ctx.positive("options.time_budget_ms", t)?,
            None => d.time_budget_ms,
        };
        Ok(SceneOptions {
            margin,
            attempts,
            time_budget_ms,
            seed: self.seed.unwrap_or(d.seed),
            self_collision: self.self_collision.unwrap_or(d.self_collision),
        })
    }
}

// ---------------------------------------------------------------------------
// The spheres-v1 reference format (lenient: unknown fields are ignored)

#[derive(Deserialize)]
struct RefFile {
    format: String,
    description: Option<String>,
    scenes: Entries,
}

#[derive(Deserialize)]
struct RefEntry {
    robot_urdf: String,
    base_link: String,
    tip_link: String,
    scene_seed: Option<u64>,
    spheres: Vec<RefSphere>,
    #[serde(default)]
    robot_capsules: Vec<RawCapsule>,
    note: Option<String>,
}

#[derive(Deserialize)]
struct RefSphere {
    center: [f64; 3],
    radius: f64,
}

/// The `scenes` object, in file order.
struct Entries(Vec<(String, RefEntry)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Entries;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object of named scenes")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Entries, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    out.push(entry);
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(Visitor)
    }
}

//! Scene files: a robot, the obstacles around it, the goals for its tip,
//! Cartesian paths for it and the solver's options, in TOML (`.toml`) or JSON (`.json`, the same
//! schema), and the `spheres-v1` reference format of several scenes.
//!
//! The schema is written once, in `docs/scene-format.md`, with the commented
//! `scenes/example.toml` beside it. Every table rejects fields it does not
//! know, and every value is checked: an error names the file and the field
//! (`obstacles[2].radius: must be positive, got -1`). Lengths are metres,
//! angles radians, positions in the frame of the robot's base link.
//!
//! ```
//! let scene = edmik::Scene::load("scenes/panda-table.toml")?;
//! assert_eq!(scene.chain.dof(), 7);
//! # Ok::<(), edmik::Error>(())
//! ```
//!
//! [`Scene::load`] reads one scene, [`load_reference`] a reference file,
//! [`load_any`] either ([`FileKind::detect`] tells them apart). This module
//! is the outer ring: it uses the library as a user does.

mod generate;
mod reference;
mod schema;

pub use generate::SceneSet;
pub use reference::load_reference;

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::Result;
use crate::goal::Goal;
use crate::obstacle::Obstacle;
use crate::robot::Chain;
use crate::solver::{Config, Options, PathSettings, Prefer, Solver, Tolerance};

use schema::{Ctx, RawScene, read, scene_error};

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
    /// Tolerance of every goal without its own (`[options.tolerance]`).
    /// Default [`Tolerance::default`]: 1e-6 m and rad.
    pub tolerance: Tolerance,
    /// Which valid answer a goal without its own `prefer` gets. Default
    /// `fast`.
    pub prefer: Prefer,
    /// Clearance beyond the margin that polish aims for, metres. Default
    /// 1e-4, as [`Options::clearance_slack`].
    pub clearance_slack: f64,
}

/// What a scene's goal asks beyond its pose (the `[[goals]]` entry's
/// `tolerance`, `prefer`, `reference`, `consistency`, `solutions` and
/// `min_separation`); what it leaves unset comes from the scene's options.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalQuery {
    /// Its own tolerance.
    pub tolerance: Option<Tolerance>,
    /// Its own preference.
    pub prefer: Option<Prefer>,
    /// The configuration `nearest` measures travel from and the
    /// consistency limits are centred on (default: the start).
    pub reference: Option<Vec<f64>>,
    /// Consistency limits, radians: one value, or one per joint.
    pub consistency: Option<Vec<f64>>,
    /// How many answers to return ([`Solver::solve_many`] where more than
    /// one). Default 1.
    pub solutions: usize,
    /// Least weighted joint-space distance between those answers, radians.
    /// Default 0.1.
    pub min_separation: f64,
}

impl Default for GoalQuery {
    /// Nothing of its own, one answer.
    fn default() -> Self {
        GoalQuery {
            tolerance: None,
            prefer: None,
            reference: None,
            consistency: None,
            solutions: 1,
            min_separation: 0.1,
        }
    }
}

impl GoalQuery {
    /// `options` with what this goal sets.
    pub fn options(&self, options: &Options) -> Options {
        let mut o = options.clone();
        if let Some(t) = self.tolerance {
            o.tolerance = t;
        }
        if let Some(p) = self.prefer {
            o.prefer = p;
        }
        if self.reference.is_some() {
            o.reference.clone_from(&self.reference);
        }
        if self.consistency.is_some() {
            o.consistency.clone_from(&self.consistency);
        }
        o
    }
}

/// A Cartesian path of a scene (a `[[paths]]` entry), for
/// [`Solver::path`]: `edmik path` follows it among the scene's obstacles,
/// with the scene's options and its own tolerance.
///
/// ```
/// let scene = edmik::Scene::load("scenes/ur10-path.toml")?;
/// let path = &scene.paths[0];
/// assert_eq!(path.waypoints.len(), 201); // 20 cm at 1 mm
/// let mut solver = edmik::Solver::from_scene(&scene)?;
/// solver.set_options(path.options(solver.options()))?;
/// let answer = solver.path(&path.waypoints, path.start.as_deref(), &path.settings)?;
/// assert!(answer.complete());
/// # Ok::<(), edmik::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ScenePath {
    /// Its `name`; default `path-I`, I its index in the file.
    pub name: String,
    /// The waypoints, in the base link's frame, all of one kind: the
    /// entry's `waypoints`, or its line ([`Goal::line`] from `from`, or from
    /// the tool pose at `start`, to `to`, `step` metres and `turn` radians
    /// apart at most).
    pub waypoints: Vec<Goal>,
    /// The robot's configuration the path starts from (`start`, one angle
    /// per joint); without one the solver picks the best of several
    /// solutions of the first waypoint.
    pub start: Option<Vec<f64>>,
    /// Its own tolerance, for every waypoint, in place of the scene's
    /// `[options] tolerance`.
    pub tolerance: Option<Tolerance>,
    /// How the path is followed (`max_joint_step`, `jump_factor`,
    /// `refinements`, `start_candidates`, `start_separation`).
    pub settings: PathSettings,
}

impl ScenePath {
    /// `options` with the path's tolerance, where it has one.
    pub fn options(&self, options: &Options) -> Options {
        let mut o = options.clone();
        if let Some(t) = self.tolerance {
            o.tolerance = t;
        }
        o
    }
}

impl Default for SceneOptions {
    /// No margin, 50 attempts, 50 ms a goal, seed 0, no self-collision, the
    /// default tolerance and slack, `fast`.
    fn default() -> Self {
        let o = Options::default();
        SceneOptions {
            margin: 0.0,
            attempts: 50,
            time_budget_ms: 50.0,
            seed: 0,
            self_collision: false,
            tolerance: o.tolerance,
            prefer: o.prefer,
            clearance_slack: o.clearance_slack,
        }
    }
}

impl Scene {
    /// What goal `i` asks beyond its pose (nothing of its own where the
    /// scene lists no query for it).
    pub fn query(&self, i: usize) -> GoalQuery {
        self.queries.get(i).cloned().unwrap_or_default()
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

    /// The scene's attempts, time budget, seed, tolerance, preference and
    /// clearance slack, on top of `options`.
    pub fn options(&self, options: Options) -> Options {
        Options {
            max_attempts: self.attempts,
            time_budget: Some(self.time_budget()),
            seed: self.seed,
            tolerance: self.tolerance,
            prefer: self.prefer,
            clearance_slack: self.clearance_slack,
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
    /// What each goal asks beyond its pose, one entry per goal (fewer:
    /// the rest ask nothing of their own; see [`Scene::query`]).
    pub queries: Vec<GoalQuery>,
    /// Goals for the engine to draw at random, if asked for.
    pub random_goals: Option<RandomGoals>,
    /// Solver options.
    pub options: SceneOptions,
    /// Cartesian paths (`[[paths]]`), in file order; empty for a scene
    /// without them and for reference scenes. `edmik solve` and `edmik
    /// batch` do not run them; `edmik path` does.
    pub paths: Vec<ScenePath>,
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
            SceneFormat::Toml => schema::from_toml(text).map_err(|e| ctx.plain(e))?,
            SceneFormat::Json => schema::from_json(text).map_err(|e| ctx.plain(e))?,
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

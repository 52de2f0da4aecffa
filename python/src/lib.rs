//! Python bindings of edmik: robots, obstacles, a solver, scenes and the
//! batch run, with numpy arrays for poses and joint angles.
//!
//! Every input is checked here or by the engine before it is used, and bad
//! input raises `ValueError` with the engine's message; every solve runs
//! with the GIL released.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use engine::eval::{self, GoalAnswer};
use engine::nalgebra::{
    Isometry3, Matrix3, Point3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use engine::{Chain, Config, Goal, Obstacle, Options, Prefer, Tolerance};
use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn check<T>(r: engine::Result<T>) -> PyResult<T> {
    r.map_err(value_error)
}

/// `value` as the Python objects its JSON reads as (dicts, lists, numbers).
fn json_to_py<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(value_error)?;
    PyModule::import(py, "json")?
        .getattr("loads")?
        .call1((text,))
}

// ---------------------------------------------------------------------------
// Reading numbers from Python.
// ---------------------------------------------------------------------------

/// A flat vector of floats from a numpy array or a sequence, its shape and
/// values checked.
fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    // A contiguous float64 array: copied as it is, without registering a
    // borrow (the common case, and the cheapest).
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && let Ok(v) = a.to_vec()
    {
        return Ok((a.shape().to_vec(), v));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        let shape = a.shape().to_vec();
        let v: Vec<f64> = a.as_array().iter().copied().collect();
        return Ok((shape, v));
    }
    let np = PyModule::import(obj.py(), "numpy")?;
    let arr = np
        .getattr("asarray")?
        .call1((obj, "float64"))
        .map_err(|e| value_error(format!("{what}: not an array of numbers ({e})")))?;
    let a = arr
        .extract::<PyReadonlyArrayDyn<'_, f64>>()
        .map_err(|e| value_error(format!("{what}: not an array of numbers ({e})")))?;
    let shape = a.shape().to_vec();
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    Ok((shape, v))
}

fn finite_all(what: &str, v: &[f64]) -> PyResult<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(value_error(format!(
            "{what}: element {i} is {}, not a finite number",
            v[i]
        )));
    }
    Ok(())
}

/// A vector of exactly `n` finite floats.
fn vector(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<f64>> {
    let (shape, v) = floats(obj, what)?;
    if shape.len() != 1 || v.len() != n {
        return Err(value_error(format!(
            "{what}: expected {n} numbers, got an array of shape {shape:?}"
        )));
    }
    finite_all(what, &v)?;
    Ok(v)
}

fn point(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Point3<f64>> {
    let v = vector(obj, what, 3)?;
    Ok(Point3::new(v[0], v[1], v[2]))
}

fn quaternion(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<UnitQuaternion<f64>> {
    let v = vector(obj, what, 4)?;
    let q = Quaternion::new(v[3], v[0], v[1], v[2]);
    if q.norm() < 1e-12 {
        return Err(value_error(format!(
            "{what}: the quaternion [x, y, z, w] must not be zero"
        )));
    }
    Ok(UnitQuaternion::from_quaternion(q))
}

/// A pose from a row-major 4×4 homogeneous matrix.
fn pose_from_matrix(m: &[f64], what: &str) -> PyResult<Isometry3<f64>> {
    finite_all(what, m)?;
    let bottom = [m[12], m[13], m[14], m[15]];
    if (bottom[0].abs() + bottom[1].abs() + bottom[2].abs() + (bottom[3] - 1.0).abs()) > 1e-9 {
        return Err(value_error(format!(
            "{what}: the last row of a 4×4 pose must be [0, 0, 0, 1], got {bottom:?}"
        )));
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > 1e-6 || r.determinant() < 0.0 {
        return Err(value_error(format!(
            "{what}: the upper-left 3×3 block of a pose must be a rotation (orthonormal, determinant +1; off by {off:.2e})"
        )));
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let rotation = UnitQuaternion::from_quaternion(*rotation.quaternion());
    Ok(Isometry3::from_parts(
        Translation3::new(m[3], m[7], m[11]),
        rotation,
    ))
}

/// A goal from a 4×4 matrix, a `(position, quaternion_xyzw)` pair or a
/// position.
fn goal_from_py(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Goal> {
    if let Ok(t) = obj.cast::<PyTuple>()
        && t.len() == 2
    {
        let position = point(&t.get_item(0)?, &format!("{what} position"))?;
        let rotation = quaternion(&t.get_item(1)?, &format!("{what} quaternion"))?;
        return Ok(Goal::Pose(Isometry3::from_parts(
            Translation3::from(position.coords),
            rotation,
        )));
    }
    if let Ok(l) = obj.cast::<PyList>()
        && l.len() == 2
    {
        return goal_from_py(&PyTuple::new(obj.py(), l.iter())?.into_any(), what);
    }
    let (shape, v) = floats(obj, what)?;
    match shape.as_slice() {
        [4, 4] => Ok(Goal::Pose(pose_from_matrix(&v, what)?)),
        [3] => {
            finite_all(what, &v)?;
            check(Goal::position([v[0], v[1], v[2]]))
        }
        _ => Err(value_error(format!(
            "{what}: expected a 4×4 pose matrix, a (position, quaternion_xyzw) pair or a 3-vector position, got an array of shape {shape:?}"
        ))),
    }
}

fn matrix_of<'py>(py: Python<'py>, p: &Isometry3<f64>) -> Bound<'py, PyArray2<f64>> {
    let m = p.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|i| (0..4).map(|j| m[(i, j)]).collect())
        .collect();
    PyArray2::from_vec2(py, &rows).expect("4×4 rows")
}

fn goal_to_py<'py>(py: Python<'py>, g: &Goal) -> PyResult<Bound<'py, PyAny>> {
    Ok(match g {
        Goal::Pose(p) => matrix_of(py, p).into_any(),
        Goal::Position(p) => PyArray1::from_vec(py, vec![p.x, p.y, p.z]).into_any(),
        Goal::Aim {
            position,
            direction,
        } => {
            let p = PyArray1::from_vec(py, vec![position.x, position.y, position.z]);
            let d = PyArray1::from_vec(py, vec![direction.x, direction.y, direction.z]);
            PyTuple::new(py, [p.into_any(), d.into_any()])?.into_any()
        }
    })
}

// ---------------------------------------------------------------------------
// Robot.
// ---------------------------------------------------------------------------

/// A serial chain of revolute joints from a base link to a tip link.
#[pyclass(frozen, module = "edmik")]
struct Robot {
    chain: Chain,
}

#[pymethods]
impl Robot {
    /// The chain of a URDF file from link `base` to link `tip`.
    #[staticmethod]
    fn from_urdf(path: std::path::PathBuf, base: &str, tip: &str) -> PyResult<Robot> {
        Ok(Robot {
            chain: check(Chain::from_urdf_file(path, base, tip))?,
        })
    }

    /// The built-in planar chain of `n` unit links.
    #[staticmethod]
    fn planar(n: usize) -> PyResult<Robot> {
        if !(1..=10_000).contains(&n) {
            return Err(value_error(format!(
                "planar: n must be between 1 and 10000, got {n}"
            )));
        }
        Ok(Robot {
            chain: Chain::planar(n),
        })
    }

    /// The chain's name.
    #[getter]
    fn name(&self) -> String {
        self.chain.name.clone()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The joints' names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Joint limits, (dof, 2) radians: lower, upper; nan for continuous joints.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = self
            .chain
            .joints
            .iter()
            .map(|j| match j.limits {
                Some(l) => vec![l.lower, l.upper],
                None => vec![f64::NAN, f64::NAN],
            })
            .collect();
        if rows.is_empty() {
            return PyArray2::zeros(py, [0, 2], false);
        }
        PyArray2::from_vec2(py, &rows).expect("rows of two")
    }

    /// Tip pose at joint angles `q` as a 4×4 homogeneous matrix (base frame).
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vector(q, "q", self.chain.dof())?;
        Ok(matrix_of(py, &self.chain.fk(&q)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot({:?}, {} → {}, dof={})",
            self.chain.name,
            self.chain.base_link,
            self.chain.tip_link,
            self.chain.dof()
        )
    }
}

// ---------------------------------------------------------------------------
// Obstacles.
// ---------------------------------------------------------------------------

/// A ball obstacle (base frame, metres).
#[pyclass(frozen, module = "edmik")]
struct Sphere {
    center: Point3<f64>,
    radius: f64,
}

impl Sphere {
    fn obstacle(&self) -> Obstacle {
        Obstacle::Sphere {
            center: self.center,
            radius: self.radius,
        }
    }
}

#[pymethods]
impl Sphere {
    #[new]
    fn new(center: &Bound<'_, PyAny>, radius: f64) -> PyResult<Sphere> {
        let s = Sphere {
            center: point(center, "Sphere center")?,
            radius,
        };
        check(s.obstacle().validate("Sphere"))?;
        Ok(s)
    }

    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.center.coords.as_slice())
    }

    #[getter]
    fn radius(&self) -> f64 {
        self.radius
    }

    fn __repr__(&self) -> String {
        let c = self.center;
        format!(
            "Sphere(center=[{}, {}, {}], radius={})",
            c.x, c.y, c.z, self.radius
        )
    }
}

/// A box obstacle: centre, full side lengths and orientation quaternion
/// `[x, y, z, w]` (base frame, metres).
#[pyclass(frozen, name = "Box", module = "edmik")]
struct BoxObstacle {
    center: Point3<f64>,
    half_extents: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
}

impl BoxObstacle {
    fn obstacle(&self) -> Obstacle {
        Obstacle::Box {
            center: self.center,
            half_extents: self.half_extents,
            rotation: self.rotation,
        }
    }
}

#[pymethods]
impl BoxObstacle {
    #[new]
    #[pyo3(signature = (center, size, quaternion = None))]
    fn new(
        center: &Bound<'_, PyAny>,
        size: &Bound<'_, PyAny>,
        quaternion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<BoxObstacle> {
        let size = vector(size, "Box size", 3)?;
        let rotation = match quaternion {
            Some(q) => self::quaternion(q, "Box quaternion")?,
            None => UnitQuaternion::identity(),
        };
        let b = BoxObstacle {
            center: point(center, "Box center")?,
            half_extents: Vector3::new(size[0], size[1], size[2]) / 2.0,
            rotation,
        };
        check(b.obstacle().validate("Box"))?;
        Ok(b)
    }

    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.center.coords.as_slice())
    }

    /// Full side lengths.
    #[getter]
    fn size<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, (self.half_extents * 2.0).as_slice().to_vec())
    }

    /// Orientation `[x, y, z, w]`.
    #[getter]
    fn quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.rotation.quaternion();
        PyArray1::from_vec(py, vec![q.i, q.j, q.k, q.w])
    }

    fn __repr__(&self) -> String {
        let (c, h, q) = (self.center, self.half_extents, self.rotation.quaternion());
        format!(
            "Box(center=[{}, {}, {}], size=[{}, {}, {}], quaternion=[{}, {}, {}, {}])",
            c.x,
            c.y,
            c.z,
            2.0 * h.x,
            2.0 * h.y,
            2.0 * h.z,
            q.i,
            q.j,
            q.k,
            q.w
        )
    }
}

/// A capsule obstacle: the points within `radius` of the segment `a`–`b`.
#[pyclass(frozen, module = "edmik")]
struct Capsule {
    a: Point3<f64>,
    b: Point3<f64>,
    radius: f64,
}

impl Capsule {
    fn obstacle(&self) -> Obstacle {
        Obstacle::Capsule {
            a: self.a,
            b: self.b,
            radius: self.radius,
        }
    }
}

#[pymethods]
impl Capsule {
    #[new]
    fn new(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>, radius: f64) -> PyResult<Capsule> {
        let c = Capsule {
            a: point(a, "Capsule a")?,
            b: point(b, "Capsule b")?,
            radius,
        };
        check(c.obstacle().validate("Capsule"))?;
        Ok(c)
    }

    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.a.coords.as_slice())
    }

    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.b.coords.as_slice())
    }

    #[getter]
    fn radius(&self) -> f64 {
        self.radius
    }

    fn __repr__(&self) -> String {
        let (a, b) = (self.a, self.b);
        format!(
            "Capsule(a=[{}, {}, {}], b=[{}, {}, {}], radius={})",
            a.x, a.y, a.z, b.x, b.y, b.z, self.radius
        )
    }
}

fn obstacle_to_py<'py>(py: Python<'py>, o: &Obstacle) -> PyResult<Bound<'py, PyAny>> {
    Ok(match *o {
        Obstacle::Sphere { center, radius } => {
            Bound::new(py, Sphere { center, radius })?.into_any()
        }
        Obstacle::Box {
            center,
            half_extents,
            rotation,
        } => Bound::new(
            py,
            BoxObstacle {
                center,
                half_extents,
                rotation,
            },
        )?
        .into_any(),
        Obstacle::Capsule { a, b, radius } => Bound::new(py, Capsule { a, b, radius })?.into_any(),
    })
}

/// An obstacle from an `edmik.Sphere`/`Box`/`Capsule`, or a dict
/// `{"shape": "sphere" | "box" | "capsule", ...}` with the constructor's
/// arguments as keys (`"type"` is taken for `"shape"` too).
fn obstacle_from_py(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Obstacle> {
    if let Ok(s) = obj.cast::<Sphere>() {
        return Ok(s.get().obstacle());
    }
    if let Ok(s) = obj.cast::<BoxObstacle>() {
        return Ok(s.get().obstacle());
    }
    if let Ok(s) = obj.cast::<Capsule>() {
        return Ok(s.get().obstacle());
    }
    let Ok(d) = obj.cast::<PyDict>() else {
        return Err(value_error(format!(
            "{what}: expected an edmik.Sphere, Box or Capsule, or a dict with a \"shape\", got {}",
            obj.get_type().name()?
        )));
    };
    let shape = match (d.get_item("shape")?, d.get_item("type")?) {
        (Some(s), _) | (None, Some(s)) => s.extract::<String>().map_err(|_| {
            value_error(format!(
                "{what}.shape: must be \"sphere\", \"box\" or \"capsule\""
            ))
        })?,
        (None, None) => {
            return Err(value_error(format!(
                "{what}: a dict obstacle needs \"shape\": \"sphere\", \"box\" or \"capsule\""
            )));
        }
    };
    let allowed: &[&str] = match shape.as_str() {
        "sphere" => &["center", "radius"],
        "box" => &["center", "size", "quaternion"],
        "capsule" => &["a", "b", "radius"],
        other => {
            return Err(value_error(format!(
                "{what}.shape: {other:?} is not one of \"sphere\", \"box\", \"capsule\""
            )));
        }
    };
    for k in d.keys() {
        let k: String = k.extract()?;
        if k != "shape" && k != "type" && !allowed.contains(&k.as_str()) {
            return Err(value_error(format!(
                "{what}.{k}: not a field of a {shape} (fields: {})",
                allowed.join(", ")
            )));
        }
    }
    let need = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(key)?
            .ok_or_else(|| value_error(format!("{what}.{key}: missing (a {shape} needs it)")))
    };
    let radius = |key: &str| -> PyResult<f64> {
        need(key)?
            .extract::<f64>()
            .map_err(|_| value_error(format!("{what}.{key}: must be a number")))
    };
    let o = match shape.as_str() {
        "sphere" => Obstacle::Sphere {
            center: point(&need("center")?, &format!("{what}.center"))?,
            radius: radius("radius")?,
        },
        "box" => {
            let size = vector(&need("size")?, &format!("{what}.size"), 3)?;
            Obstacle::Box {
                center: point(&need("center")?, &format!("{what}.center"))?,
                half_extents: Vector3::new(size[0], size[1], size[2]) / 2.0,
                rotation: match d.get_item("quaternion")? {
                    Some(q) => quaternion(&q, &format!("{what}.quaternion"))?,
                    None => UnitQuaternion::identity(),
                },
            }
        }
        _ => Obstacle::Capsule {
            a: point(&need("a")?, &format!("{what}.a"))?,
            b: point(&need("b")?, &format!("{what}.b"))?,
            radius: radius("radius")?,
        },
    };
    check(o.validate(what))?;
    Ok(o)
}

// ---------------------------------------------------------------------------
// Status and Solution.
// ---------------------------------------------------------------------------

/// Outcome of a solve (`int(status)` is the code `solve_batch` returns).
#[pyclass(eq, eq_int, frozen, module = "edmik")]
#[derive(Clone, Copy, PartialEq, Eq)]
#[allow(clippy::upper_case_acronyms, non_camel_case_types)]
enum Status {
    SOLVED = 0,
    APPROXIMATE = 1,
    UNREACHABLE = 2,
    NO_COLLISION_FREE_SOLUTION = 3,
    REJECTED = 4,
    NOT_CONVERGED = 5,
}

impl Status {
    fn of(s: &engine::Status) -> Status {
        match s {
            engine::Status::Solved => Status::SOLVED,
            engine::Status::Approximate => Status::APPROXIMATE,
            engine::Status::Unreachable { .. } => Status::UNREACHABLE,
            engine::Status::NoCollisionFreeSolution => Status::NO_COLLISION_FREE_SOLUTION,
            engine::Status::Rejected => Status::REJECTED,
            engine::Status::NotConverged => Status::NOT_CONVERGED,
        }
    }
}

#[pymethods]
impl Status {
    /// The status as the CLI's JSON writes it (`"solved"`, ...).
    #[getter]
    fn label(&self) -> &'static str {
        match self {
            Status::SOLVED => "solved",
            Status::APPROXIMATE => "approximate",
            Status::UNREACHABLE => "unreachable",
            Status::NO_COLLISION_FREE_SOLUTION => "no_collision_free_solution",
            Status::REJECTED => "rejected",
            Status::NOT_CONVERGED => "not_converged",
        }
    }
}

/// The answer to one goal.
#[pyclass(frozen, module = "edmik")]
struct Solution {
    answer: GoalAnswer,
}

#[pymethods]
impl Solution {
    #[getter]
    fn status(&self) -> Status {
        Status::of(&self.answer.solution.status)
    }

    /// Joint angles of the best attempt, radians.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.answer.solution.q)
    }

    /// Position error by forward kinematics, metres.
    #[getter]
    fn position_error(&self) -> f64 {
        self.answer.solution.position_error
    }

    /// Orientation error by forward kinematics, radians.
    #[getter]
    fn orientation_error(&self) -> f64 {
        self.answer.solution.orientation_error
    }

    /// With an unreachable goal: how far beyond the reach it lies, metres.
    #[getter]
    fn unreachable_by(&self) -> Option<f64> {
        match self.answer.solution.status {
            engine::Status::Unreachable { excess } => Some(excess),
            _ => None,
        }
    }

    /// `None` without obstacles (and self-collision), else `(distance, pair)`:
    /// the smallest signed clearance in metres and between what
    /// (`"link ↔ obstacle i"` or `"link ↔ link"`).
    #[getter]
    fn clearance(&self) -> Option<(f64, String)> {
        let c = self.answer.solution.clearance?;
        Some((
            c.distance,
            self.answer.clearance_pair.clone().unwrap_or_default(),
        ))
    }

    /// The checks the answer failed (`"position"`, `"orientation"`, `"limits"`,
    /// `"collision"`, `"rejected"`).
    #[getter]
    fn failed(&self) -> Vec<&'static str> {
        self.answer.solution.failures.names()
    }

    /// Weighted joint travel from the reference (the start), radians.
    #[getter]
    fn travel(&self) -> f64 {
        self.answer.solution.travel
    }

    #[getter]
    fn attempts(&self) -> usize {
        self.answer.solution.attempts
    }

    /// Wall-clock time of the solve, milliseconds (one-time setup excluded).
    #[getter]
    fn time_ms(&self) -> f64 {
        self.answer.solution.time.as_secs_f64() * 1e3
    }

    /// One-time setup (graphs, start pool) this solve did first, milliseconds.
    #[getter]
    fn setup_ms(&self) -> f64 {
        self.answer.solution.setup_time.as_secs_f64() * 1e3
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.answer.solution.seed
    }

    /// The fields of `edmik solve --json` for this goal.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.answer)
    }

    fn __bool__(&self) -> bool {
        self.answer.solution.status == engine::Status::Solved
    }

    fn __repr__(&self) -> String {
        let s = &self.answer.solution;
        let q: Vec<String> = s.q.iter().map(|x| format!("{x:.4}")).collect();
        let clearance = match self.clearance() {
            Some((d, pair)) => format!(", clearance=({d:.4}, {pair:?})"),
            None => String::new(),
        };
        format!(
            "Solution(status={}, q=[{}], position_error={:.2e}, orientation_error={:.2e}{clearance}, attempts={}, time_ms={:.3})",
            s.status.as_str(),
            q.join(", "),
            s.position_error,
            s.orientation_error,
            s.attempts,
            self.time_ms()
        )
    }
}

// ---------------------------------------------------------------------------
// Cartesian paths.
// ---------------------------------------------------------------------------

/// The answer to `Solver.path`: the joint path and how far it got.
#[pyclass(frozen, module = "edmik")]
struct Path {
    answer: engine::PathAnswer,
    dof: usize,
}

#[pymethods]
impl Path {
    /// Whether every waypoint was reached.
    #[getter]
    fn complete(&self) -> bool {
        self.answer.complete()
    }

    /// Waypoints reached / waypoints asked.
    #[getter]
    fn fraction(&self) -> f64 {
        self.answer.fraction
    }

    /// Waypoints reached, in order from the first.
    #[getter]
    fn reached(&self) -> usize {
        self.answer.reached
    }

    /// The joint path, (M, dof): the start where it is not at the first
    /// waypoint, the waypoints reached and the points refinement added.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let points = &self.answer.points;
        let q: Vec<f64> = points.iter().flat_map(|p| p.q.iter().copied()).collect();
        PyArray1::from_vec(py, q)
            .reshape([points.len(), self.dof])
            .map_err(value_error)
    }

    /// Where along the waypoints each point lies (M,): i at waypoint i,
    /// fractions between, −1 for the start.
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.answer.points.iter().map(|p| p.s))
    }

    /// The waypoint each point reaches (M,), −1 for added points and the
    /// start.
    #[getter]
    fn waypoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let w = self.answer.points.iter();
        PyArray1::from_iter(py, w.map(|p| p.waypoint.map_or(-1, |w| w as i64)))
    }

    /// Where and why the path stopped: None, or a dict with `waypoint`,
    /// `s`, `reason` and `message`.
    #[getter]
    fn stop<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(f) = &self.answer.failure else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("waypoint", f.waypoint)?;
        d.set_item("s", f.s)?;
        d.set_item("reason", f.reason.as_str())?;
        d.set_item("message", &f.message)?;
        Ok(Some(d))
    }

    /// The least clearance along the motion and between what, or None
    /// without collision checks.
    #[getter]
    fn min_clearance(&self) -> Option<(f64, String)> {
        let c = self.answer.least_clearance.as_ref()?;
        Some((c.distance, c.between.clone()))
    }

    /// A proved lower bound on the clearance over the whole motion.
    #[getter]
    fn clearance_bound(&self) -> Option<f64> {
        self.answer.clearance_bound
    }

    /// Largest move of any joint between consecutive points, radians.
    #[getter]
    fn largest_joint_step(&self) -> f64 {
        self.answer.largest_joint_step
    }

    /// Wall-clock time of the query, milliseconds.
    #[getter]
    fn time_ms(&self) -> f64 {
        self.answer.time.as_secs_f64() * 1e3
    }

    /// The fields of `edmik path --json` for this path.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.answer)
    }

    fn __bool__(&self) -> bool {
        self.answer.complete()
    }

    fn __len__(&self) -> usize {
        self.answer.points.len()
    }

    fn __repr__(&self) -> String {
        let a = &self.answer;
        let stop = a
            .failure
            .as_ref()
            .map_or(String::new(), |f| format!(", stop={:?}", f.message));
        format!(
            "Path(complete={}, reached={}/{}, points={}, largest_joint_step={:.4}{stop}, time_ms={:.3})",
            if a.complete() { "True" } else { "False" },
            a.reached,
            a.waypoints,
            a.points.len(),
            a.largest_joint_step,
            self.time_ms()
        )
    }
}

/// Waypoints of a pose array: (N, 4, 4) or a sequence of poses.
fn waypoints_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Goal>> {
    if let Ok((shape, v)) = floats(obj, "waypoints")
        && let [n, 4, 4] = shape.as_slice()
    {
        return (0..*n)
            .map(|i| {
                pose_from_matrix(&v[16 * i..16 * i + 16], &format!("waypoints[{i}]"))
                    .map(Goal::Pose)
            })
            .collect();
    }
    let mut out = Vec::new();
    for (i, item) in obj.try_iter()?.enumerate() {
        out.push(goal_from_py(&item?, &format!("waypoints[{i}]"))?);
    }
    Ok(out)
}

/// The waypoints of a straight tool move from pose `start` to pose `end`,
/// at most `step` metres and `turn` radians apart: an (N, 4, 4) array.
#[pyfunction]
#[pyo3(signature = (start, end, step = 0.001, turn = 0.01))]
fn line<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    step: f64,
    turn: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let pose = |obj: &Bound<'py, PyAny>, what: &str| match goal_from_py(obj, what)? {
        Goal::Pose(p) => Ok(p),
        _ => Err(value_error(format!(
            "{what}: a pose (4×4 or position and quaternion), not a position"
        ))),
    };
    let goals = check(Goal::line(
        &pose(start, "start")?,
        &pose(end, "end")?,
        step,
        turn,
    ))?;
    let mut v = Vec::with_capacity(16 * goals.len());
    for g in &goals {
        let Goal::Pose(p) = g else {
            unreachable!("a line of poses")
        };
        let m = p.to_homogeneous();
        v.extend((0..4).flat_map(|i| (0..4).map(move |j| m[(i, j)])));
    }
    Ok(PyArray1::from_vec(py, v)
        .reshape([goals.len(), 4, 4])
        .map_err(value_error)?
        .into_any())
}

// ---------------------------------------------------------------------------
// Solver.
// ---------------------------------------------------------------------------

/// A solver for one robot among fixed obstacles. Thread-safe: each call
/// takes an idle copy (they share the graphs and start pool) or makes one.
#[pyclass(frozen, module = "edmik")]
struct Solver {
    base: engine::Solver,
    idle: Mutex<Vec<engine::Solver>>,
    /// The first exception the validity callback raised during a call,
    /// raised again when the call returns.
    validity_error: Arc<Mutex<Option<PyErr>>>,
}

impl Solver {
    fn wrap(base: engine::Solver) -> Solver {
        Solver {
            base,
            idle: Mutex::new(Vec::new()),
            validity_error: Arc::new(Mutex::new(None)),
        }
    }

    /// This solver with `validity` (a callable taking the joint angles as
    /// an array and returning true to accept) as its validity check, or
    /// unchanged with None. An exception in it rejects the candidate, and
    /// the call that made it raises it.
    fn checked_by(mut self, validity: Option<&Bound<'_, PyAny>>) -> PyResult<Solver> {
        let Some(f) = validity else {
            return Ok(self);
        };
        if !f.is_callable() {
            return Err(value_error("validity: must be callable (q) -> bool"));
        }
        let f: Py<PyAny> = f.clone().unbind();
        let slot = Arc::clone(&self.validity_error);
        let check: engine::Validity = Arc::new(move |q: &[f64]| {
            Python::attach(|py| {
                let answer = f
                    .bind(py)
                    .call1((PyArray1::from_slice(py, q),))
                    .and_then(|r| r.is_truthy());
                answer.unwrap_or_else(|e| {
                    slot.lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .get_or_insert(e);
                    false
                })
            })
        });
        self.base.set_validity(Some(check));
        Ok(self)
    }

    /// Runs `f` on an idle copy of the solver, with the GIL released; an
    /// exception the validity callback raised meanwhile is raised here.
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut engine::Solver) -> T + Send,
    ) -> PyResult<T> {
        let out = py.detach(|| {
            let taken = self.idle.lock().unwrap_or_else(|e| e.into_inner()).pop();
            let mut s = taken.unwrap_or_else(|| self.base.clone());
            let out = f(&mut s);
            self.idle.lock().unwrap_or_else(|e| e.into_inner()).push(s);
            out
        });
        let raised = self
            .validity_error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        match raised {
            Some(e) => Err(e),
            None => Ok(out),
        }
    }

    fn start(&self, q0: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<f64>>> {
        q0.map(|q| vector(q, what, self.base.chain().dof()))
            .transpose()
    }

    fn answer(&self, s: engine::Solution) -> Solution {
        Solution {
            answer: GoalAnswer::new(&self.base, s),
        }
    }
}

fn budget(ms: Option<f64>, what: &str) -> PyResult<Option<Duration>> {
    match ms {
        None => Ok(None),
        Some(0.0) => Ok(None),
        Some(x) if x.is_finite() && x > 0.0 && x <= engine::error::MAX_BUDGET_MS => {
            Ok(Some(Duration::from_secs_f64(x / 1e3)))
        }
        Some(x) => Err(value_error(format!(
            "{what}: must be a number of milliseconds in (0, 1e9], or 0 or None for no budget, got {x}"
        ))),
    }
}

fn tolerance_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Tolerance> {
    use engine::{OrientationTolerance, PositionTolerance};
    if let Ok(t) = obj.extract::<f64>() {
        return Ok(Tolerance::new(t, t));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        // As a scene's `tolerance = {...}`: position | position_box, orientation | free_axis.
        let mut t = Tolerance::default();
        for (key, value) in d.iter() {
            let key: String = key.extract()?;
            let what = format!("tolerance[{key:?}]");
            match key.as_str() {
                "position" => t.position = PositionTolerance::Ball(value.extract()?),
                "position_box" => {
                    let b = vector(&value, &what, 3)?;
                    t.position = PositionTolerance::Box([b[0], b[1], b[2]]);
                }
                "orientation" => t.orientation = OrientationTolerance::Angle(value.extract()?),
                "free_axis" => {
                    t.orientation = OrientationTolerance::FreeAxis {
                        within: value.extract()?,
                    }
                }
                _ => {
                    return Err(value_error(format!(
                        "{what}: unknown key; expected position, position_box, orientation or free_axis"
                    )));
                }
            }
        }
        return Ok(t);
    }
    let v = vector(obj, "tolerance", 2).map_err(|_| {
        value_error("tolerance: must be a number (metres and radians), a pair (position m, orientation rad) or a dict (position | position_box, orientation | free_axis)")
    })?;
    Ok(Tolerance::new(v[0], v[1]))
}

/// Options with what the keyword arguments set.
/// The planner-query options a solver may be given besides attempts,
/// budget, seed, tolerance and preference.
#[derive(Default)]
struct Query<'a, 'py> {
    reference: Option<&'a Bound<'py, PyAny>>,
    consistency: Option<&'a Bound<'py, PyAny>>,
    joint_weights: Option<&'a Bound<'py, PyAny>>,
    clearance_slack: Option<f64>,
}

#[allow(clippy::too_many_arguments)]
fn options_with(
    mut o: Options,
    attempts: Option<usize>,
    time_budget_ms: Option<Option<f64>>,
    seed: Option<u64>,
    tolerance: Option<&Bound<'_, PyAny>>,
    prefer: Option<&str>,
    query: &Query<'_, '_>,
) -> PyResult<Options> {
    if let Some(n) = attempts {
        o.max_attempts = n;
    }
    if let Some(b) = time_budget_ms {
        o.time_budget = budget(b, "time_budget_ms")?;
    }
    if let Some(s) = seed {
        o.seed = s;
    }
    if let Some(t) = tolerance {
        o.tolerance = tolerance_from_py(t)?;
    }
    if let Some(p) = prefer {
        o.prefer = check(Prefer::from_name(p))?;
    }
    let many = |obj: &Bound<'_, PyAny>, what: &str| -> PyResult<Vec<f64>> {
        if let Ok(x) = obj.extract::<f64>() {
            return Ok(vec![x]);
        }
        let (shape, v) = floats(obj, what)?;
        if shape.len() != 1 {
            return Err(value_error(format!(
                "{what}: expected a vector, got an array of shape {shape:?}"
            )));
        }
        finite_all(what, &v)?;
        Ok(v)
    };
    if let Some(r) = query.reference {
        o.reference = Some(many(r, "reference")?);
    }
    if let Some(c) = query.consistency {
        o.consistency = Some(many(c, "consistency")?);
    }
    if let Some(w) = query.joint_weights {
        o.joint_weights = Some(many(w, "joint_weights")?);
    }
    if let Some(slack) = query.clearance_slack {
        o.clearance_slack = slack;
    }
    Ok(o)
}

#[pymethods]
impl Solver {
    #[new]
    #[pyo3(signature = (robot, obstacles = None, margin = 0.0, attempts = 50, time_budget_ms = None, seed = 0, tolerance = None, prefer = "fast", self_collision = false, reference = None, consistency = None, joint_weights = None, clearance_slack = None, validity = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: &Robot,
        obstacles: Option<&Bound<'_, PyAny>>,
        margin: f64,
        attempts: usize,
        time_budget_ms: Option<f64>,
        seed: u64,
        tolerance: Option<&Bound<'_, PyAny>>,
        prefer: &str,
        self_collision: bool,
        reference: Option<&Bound<'_, PyAny>>,
        consistency: Option<&Bound<'_, PyAny>>,
        joint_weights: Option<&Bound<'_, PyAny>>,
        clearance_slack: Option<f64>,
        validity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Solver> {
        let mut obs = Vec::new();
        if let Some(list) = obstacles {
            for (i, o) in list.try_iter()?.enumerate() {
                obs.push(obstacle_from_py(&o?, &format!("obstacles[{i}]"))?);
            }
        }
        let default_tol = 1e-6f64.into_pyobject(py)?.into_any();
        let options = options_with(
            Options::default(),
            Some(attempts),
            Some(time_budget_ms),
            Some(seed),
            Some(tolerance.unwrap_or(&default_tol)),
            Some(prefer),
            &Query {
                reference,
                consistency,
                joint_weights,
                clearance_slack,
            },
        )?;
        let config = Config {
            margin,
            self_collision,
            ..Config::default()
        };
        let chain = robot.chain.clone();
        let mut s = check(engine::Solver::with_obstacles(chain, &obs, config))?;
        check(s.set_options(options))?;
        Solver::wrap(s).checked_by(validity)
    }

    /// A solver sharing this one's robot, obstacles and one-time setup, with
    /// the options given changed (`time_budget_ms=0`: no budget).
    #[pyo3(signature = (attempts = None, time_budget_ms = None, seed = None, tolerance = None, prefer = None, reference = None, consistency = None, joint_weights = None, clearance_slack = None, validity = None))]
    #[allow(clippy::too_many_arguments)]
    fn with_options(
        &self,
        attempts: Option<usize>,
        time_budget_ms: Option<f64>,
        seed: Option<u64>,
        tolerance: Option<&Bound<'_, PyAny>>,
        prefer: Option<&str>,
        reference: Option<&Bound<'_, PyAny>>,
        consistency: Option<&Bound<'_, PyAny>>,
        joint_weights: Option<&Bound<'_, PyAny>>,
        clearance_slack: Option<f64>,
        validity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Solver> {
        let o = options_with(
            self.base.options().clone(),
            attempts,
            time_budget_ms.map(Some),
            seed,
            tolerance,
            prefer,
            &Query {
                reference,
                consistency,
                joint_weights,
                clearance_slack,
            },
        )?;
        let mut s = self.base.clone();
        check(s.set_options(o))?;
        let mut out = Solver::wrap(s);
        out.validity_error = Arc::clone(&self.validity_error);
        out.checked_by(validity)
    }

    /// The robot.
    #[getter]
    fn robot(&self) -> Robot {
        Robot {
            chain: self.base.chain().clone(),
        }
    }

    /// The obstacles.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.base
            .obstacles()
            .iter()
            .map(|o| obstacle_to_py(py, o))
            .collect()
    }

    /// Warnings from building the solver (links given a fallback capsule).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.base.warnings().to_vec()
    }

    /// The options in force: attempts, time_budget_ms, seed, prefer.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = self.base.options();
        let d = PyDict::new(py);
        d.set_item("attempts", o.max_attempts)?;
        d.set_item(
            "time_budget_ms",
            o.time_budget.map(|b| b.as_secs_f64() * 1e3),
        )?;
        d.set_item("seed", o.seed)?;
        d.set_item("prefer", o.prefer.as_str())?;
        d.set_item("margin", self.base.config().margin)?;
        Ok(d)
    }

    /// Builds the one-time setup (graphs, start pool) for goals of `pose`'s
    /// kind now; returns the milliseconds spent.
    fn prepare(&self, py: Python<'_>, pose: &Bound<'_, PyAny>) -> PyResult<f64> {
        let goal = goal_from_py(pose, "pose")?;
        Ok(py.detach(|| self.base.prepare(&goal)).as_secs_f64() * 1e3)
    }

    /// Solves for `pose` (4×4 matrix, `(position, quaternion_xyzw)` or a
    /// position), the first attempt from `q0` if given.
    #[pyo3(signature = (pose, q0 = None))]
    fn solve(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Solution> {
        let goal = goal_from_py(pose, "pose")?;
        let start = self.start(q0, "q0")?;
        let s = self.with(py, |s| match &start {
            Some(q) => s.solve_from(&goal, q),
            None => Ok(s.solve(&goal)),
        })?;
        Ok(self.answer(check(s)?))
    }

    /// Warm start from an earlier answer `q_prev` for a nearby goal.
    fn track(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        q_prev: &Bound<'_, PyAny>,
    ) -> PyResult<Solution> {
        let goal = goal_from_py(pose, "pose")?;
        let prev = vector(q_prev, "q_prev", self.base.chain().dof())?;
        let s = self.with(py, |s| s.track(&goal, &prev))?;
        Ok(self.answer(check(s)?))
    }

    /// Up to `k` distinct answers, pairwise at least `min_separation` apart
    /// in joint space.
    #[pyo3(signature = (pose, k, min_separation = 0.1, q0 = None))]
    fn solve_many(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        k: usize,
        min_separation: f64,
        q0: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<Solution>> {
        let goal = goal_from_py(pose, "pose")?;
        let start = self.start(q0, "q0")?;
        let sols = self.with(py, |s| {
            let start = start.unwrap_or_else(|| s.start_for(&goal));
            s.solve_many(&goal, &start, k, min_separation)
        })?;
        Ok(check(sols)?.into_iter().map(|s| self.answer(s)).collect())
    }

    /// The smallest clearance at configuration `q` and between what, or
    /// None with nothing to check (no obstacles, no self-collision).
    fn clearance(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<Option<(f64, String)>> {
        let q = vector(q, "q", self.base.chain().dof())?;
        self.with(py, |s| {
            s.clearance(&q).map(|c| (c.distance, s.describe(&c)))
        })
    }

    /// For benchmarks: tracks each pose of an (N, 4, 4) array from the
    /// answer to the one before (the first from `q_prev`; after an answer
    /// that is not solved, from the last solved one), as a Python loop over
    /// `track` would, and returns each call's wall-clock milliseconds
    /// measured in Rust around the engine's `track`: the Rust figure for the
    /// same goals.
    fn timed_track<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        q_prev: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let goals = waypoints_from_py(poses)?;
        let mut prev = vector(q_prev, "q_prev", self.base.chain().dof())?;
        let times = self.with(py, |s| {
            let mut out = Vec::with_capacity(goals.len());
            for g in &goals {
                let t0 = std::time::Instant::now();
                let sol = s.track(g, &prev);
                out.push(t0.elapsed().as_secs_f64() * 1e3);
                match sol {
                    Ok(sol) if sol.status == engine::Status::Solved => prev = sol.q,
                    Ok(_) => {}
                    Err(e) => return Err(e),
                }
            }
            Ok(out)
        })?;
        Ok(PyArray1::from_vec(py, check(times)?))
    }

    /// Follows the tool through `waypoints` ((N, 4, 4) poses, or a
    /// sequence of poses or positions; `edmik.line` makes a straight move)
    /// with no joint jumps, the motion between points checked for
    /// collisions: from `q0` (the robot's current configuration) or, without
    /// it, from the solution of the first waypoint that completes the most.
    #[pyo3(signature = (waypoints, q0 = None, max_joint_step = 0.1, jump_factor = 10.0, refinements = 6, start_candidates = 8))]
    #[allow(clippy::too_many_arguments)]
    fn path(
        &self,
        py: Python<'_>,
        waypoints: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        max_joint_step: f64,
        jump_factor: f64,
        refinements: u32,
        start_candidates: usize,
    ) -> PyResult<Path> {
        let goals = waypoints_from_py(waypoints)?;
        let start = self.start(q0, "q0")?;
        let settings = engine::PathSettings {
            max_joint_step: vec![max_joint_step],
            jump_factor,
            refinements,
            start_candidates,
            ..engine::PathSettings::default()
        };
        let answer = self.with(py, |s| s.path(&goals, start.as_deref(), &settings))?;
        Ok(Path {
            answer: check(answer)?,
            dof: self.base.chain().dof(),
        })
    }

    /// Solves every pose of an (N, 4, 4) array (or positions, (N, 3)) in
    /// parallel, as `solve` one by one would. Returns a dict of arrays:
    /// `status` (int codes of `Status`), `q` (N, dof), `position_error`,
    /// `orientation_error`, `time_ms`. `threads`: rayon's global pool
    /// (RAYON_NUM_THREADS, else one per core) when None.
    #[pyo3(signature = (poses, threads = None))]
    fn solve_batch<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (shape, v) = floats(poses, "poses")?;
        let goals: Vec<Goal> = match shape.as_slice() {
            [n, 4, 4] => (0..*n)
                .map(|i| {
                    pose_from_matrix(&v[16 * i..16 * i + 16], &format!("poses[{i}]"))
                        .map(Goal::Pose)
                })
                .collect::<PyResult<_>>()?,
            [n, 3] => (0..*n)
                .map(|i| {
                    let p = &v[3 * i..3 * i + 3];
                    finite_all(&format!("poses[{i}]"), p)?;
                    check(Goal::position([p[0], p[1], p[2]]))
                })
                .collect::<PyResult<_>>()?,
            _ => {
                return Err(value_error(format!(
                    "poses: expected an (N, 4, 4) array of poses or (N, 3) of positions, got shape {shape:?}"
                )));
            }
        };
        let pool = match threads {
            Some(0) => return Err(value_error("threads: must be at least 1")),
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(value_error)?,
            ),
            None => None,
        };
        let sols = py.detach(|| match &pool {
            Some(p) => p.install(|| self.base.solve_all(&goals)),
            None => self.base.solve_all(&goals),
        });
        if let Some(e) = self
            .validity_error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            return Err(e);
        }
        let n = sols.len();
        let dof = self.base.chain().dof();
        let status: Vec<i64> = sols.iter().map(|s| Status::of(&s.status) as i64).collect();
        let q: Vec<f64> = sols.iter().flat_map(|s| s.q.iter().copied()).collect();
        let d = PyDict::new(py);
        d.set_item("status", PyArray1::from_vec(py, status))?;
        d.set_item(
            "q",
            PyArray1::from_vec(py, q)
                .reshape([n, dof])
                .map_err(value_error)?,
        )?;
        d.set_item(
            "position_error",
            PyArray1::from_iter(py, sols.iter().map(|s| s.position_error)),
        )?;
        d.set_item(
            "orientation_error",
            PyArray1::from_iter(py, sols.iter().map(|s| s.orientation_error)),
        )?;
        d.set_item(
            "time_ms",
            PyArray1::from_iter(py, sols.iter().map(|s| s.time.as_secs_f64() * 1e3)),
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let o = self.base.options();
        format!(
            "Solver({:?}, obstacles={}, margin={}, attempts={}, time_budget_ms={:?}, seed={}, prefer={:?})",
            self.base.chain().name,
            self.base.obstacles().len(),
            self.base.config().margin,
            o.max_attempts,
            o.time_budget.map(|b| b.as_secs_f64() * 1e3),
            o.seed,
            o.prefer.as_str()
        )
    }
}

// ---------------------------------------------------------------------------
// Scenes and the batch run.
// ---------------------------------------------------------------------------

/// A scene file: robot, obstacles, goals and options.
#[pyclass(frozen, module = "edmik")]
struct Scene {
    scene: engine::Scene,
}

#[pymethods]
impl Scene {
    #[getter]
    fn name(&self) -> String {
        self.scene.name.clone()
    }

    #[getter]
    fn path(&self) -> String {
        self.scene.path.display().to_string()
    }

    #[getter]
    fn robot(&self) -> Robot {
        Robot {
            chain: self.scene.chain.clone(),
        }
    }

    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.scene
            .obstacles
            .iter()
            .map(|o| obstacle_to_py(py, o))
            .collect()
    }

    /// The explicit goals: 4×4 pose matrices, positions (3-vectors), or
    /// `(position, direction)` pairs for aim goals.
    #[getter]
    fn goals<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.scene.goals.iter().map(|g| goal_to_py(py, g)).collect()
    }

    /// A solver with the scene's robot, obstacles and options. With `goal`
    /// = i: the options `edmik solve` uses for goal i (its own tolerance,
    /// preference, ... and seed). `attempts` and `time_budget_ms` override
    /// the scene's (`time_budget_ms=0`: no budget, as the CLI's
    /// `--time-budget-ms 0`).
    #[pyo3(signature = (goal = None, attempts = None, time_budget_ms = None))]
    fn solver(
        &self,
        goal: Option<usize>,
        attempts: Option<usize>,
        time_budget_ms: Option<f64>,
    ) -> PyResult<Solver> {
        let scene = &self.scene;
        let overrides = eval::Overrides {
            max_attempts: attempts,
            time_budget: time_budget_ms
                .map(|b| budget(Some(b), "time_budget_ms"))
                .transpose()?,
            ..eval::Overrides::default()
        };
        let (config, options) =
            eval::scene_pipeline(scene, (&Config::default(), &Options::default()), &overrides);
        let mut s = check(engine::Solver::with_obstacles(
            scene.chain.clone(),
            &scene.obstacles,
            config,
        ))?;
        let options = match goal {
            None => options,
            Some(i) if i < scene.goals.len() => {
                let mut o = overrides.apply(scene.query(i).options(&options));
                o.seed = eval::goal_seed(options.seed, i);
                o
            }
            Some(i) => {
                return Err(value_error(format!(
                    "goal: the scene {} has {} goals, no goal {i}",
                    scene.name,
                    scene.goals.len()
                )));
            }
        };
        check(s.set_options(options))?;
        Ok(Solver::wrap(s))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, robot={:?}, obstacles={}, goals={})",
            self.scene.name,
            self.scene.chain.name,
            self.scene.obstacles.len(),
            self.scene.goals.len()
        )
    }
}

/// Loads a scene file (TOML or JSON).
#[pyfunction]
fn load_scene(path: std::path::PathBuf) -> PyResult<Scene> {
    Ok(Scene {
        scene: check(engine::Scene::load(path))?,
    })
}

/// What `edmik batch --json` prints for these scene files, as a dict.
#[pyfunction]
#[pyo3(signature = (paths, attempts = None, time_budget_ms = None, threads = 1, ablation = true))]
fn batch<'py>(
    py: Python<'py>,
    paths: Vec<std::path::PathBuf>,
    attempts: Option<usize>,
    time_budget_ms: Option<f64>,
    threads: usize,
    ablation: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if attempts == Some(0) {
        return Err(value_error("attempts: must be at least 1, got 0"));
    }
    if threads == 0 {
        return Err(value_error("threads: must be at least 1, got 0"));
    }
    let overrides = eval::Overrides {
        max_attempts: attempts,
        time_budget: time_budget_ms
            .map(|b| budget(Some(b), "time_budget_ms"))
            .transpose()?,
        ..eval::Overrides::default()
    };
    let text = py.detach(|| -> Result<String, String> {
        let config = Config::default();
        let mut options = Options::default();
        if let Some(n) = attempts {
            options.max_attempts = n;
        }
        if let Some(b) = overrides.time_budget {
            options.time_budget = b;
        }
        let mut merge = eval::Merge::default();
        let mut scenes = Vec::new();
        for path in &paths {
            match engine::scene::load_any(path, None) {
                Ok(s) => scenes.extend(s),
                Err(e) => {
                    let r = eval::Record::Error(eval::SceneError {
                        scene: path.display().to_string(),
                        error: e.to_string(),
                    });
                    merge.absorb(&r)?;
                }
            }
        }
        eval::run_batch(
            &scenes,
            ((&config, &options), &overrides),
            &eval::BatchOptions {
                threads,
                ablation,
                shard: eval::Shard::default(),
            },
            &mut merge,
            &mut |_| Ok(()),
            &mut |_, _| {},
        )
        .map_err(|e| e.to_string())?;
        serde_json::to_string(&merge.report()).map_err(|e| e.to_string())
    });
    let text = text.map_err(value_error)?;
    PyModule::import(py, "json")?
        .getattr("loads")?
        .call1((text,))
}

/// Collision-free inverse kinematics (edmik) from Python.
#[pymodule]
fn edmik(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Robot>()?;
    m.add_class::<Sphere>()?;
    m.add_class::<BoxObstacle>()?;
    m.add_class::<Capsule>()?;
    m.add_class::<Status>()?;
    m.add_class::<Solution>()?;
    m.add_class::<Solver>()?;
    m.add_class::<Path>()?;
    m.add_function(wrap_pyfunction!(line, m)?)?;
    m.add_class::<Scene>()?;
    m.add_function(wrap_pyfunction!(load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

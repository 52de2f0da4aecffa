//! Collision-free inverse kinematics as low-rank Euclidean distance matrix
//! completion.
//!
//! A robot's kinematics is written as distances between points fixed to its
//! links; a goal pose, joint limits and obstacles become known distances and
//! lower bounds; a Riemannian trust-region solver completes the distance
//! matrix; joint angles are read off the points, polished by a small QP and
//! verified by forward kinematics and exact collision distances.
//!
//! # Start here
//!
//! ```
//! use edmik::{Chain, Config, Goal, Solver, Status};
//! let chain = Chain::from_urdf_file("scenes/robots/ur10.urdf", "world", "ee_link")?;
//! let goal = Goal::pose([0.6, 0.2, 0.5], [1.0, 0.0, 0.0, 0.0])?; // position, quaternion x, y, z, w
//! let mut solver = Solver::new(chain, Config::default())?; // among obstacles: Solver::with_obstacles
//! assert_eq!(solver.solve(&goal).status, Status::Solved);
//! # Ok::<(), edmik::Error>(())
//! ```
//!
//! Build a [`Solver`] once per robot and obstacle set (its [`Config`] is fixed
//! then), and solve many goals with it; [`Options`] (attempts, time budget,
//! tolerances, seed) may change between solves. A [`Solution`] carries a
//! [`Status`]: numerical outcomes are statuses, bad input is an [`Error`]. A
//! [`Scene`] file bundles a robot, obstacles, goals and options, and
//! [`Solver::from_scene`] builds its solver. [`Solver::path`] follows the
//! tool along waypoints ([`Goal::line`]: a straight move) with no joint
//! jumps and the motion between them checked for collisions.
//!
//! # The problem
//!
//! With the robot, goal and obstacles as points `P ∈ R^{N×K}` (K = 2 or 3),
//! known squared distances `d̃` on an edge set Ω and squared lower bounds `l`
//! on an edge set Ψ, the solver minimises
//!
//! ```text
//! ½ Σ_Ω (‖p_u − p_v‖² − d̃_uv)² + ½ Σ_Ψ max(l_uv − ‖p_u − p_v‖², 0)²
//! ```
//!
//! plus signed-volume terms that fix each body's handedness, by a Riemannian
//! trust region (on `R^{N×K}/O(K)` with free anchors; on a flat manifold with
//! the anchors fixed, the default). Recovery reads the joint angles off the
//! points; polish makes them exact within limits and clearance; forward
//! kinematics and parry verify every answer.
//!
//! # Layout
//!
//! The data flows one way: [`robot`], [`goal`], [`obstacle`] and [`error`]
//! are the vocabulary; the pipeline stands on them (`graph` → `riemannian` →
//! `recover` → `polish` → `collision`, with `goal_path`), driven by
//! [`solver`]; [`scene`] files, [`eval`] (the batch and table runs behind
//! the command line), and the pictures ([`render`]: SVG views of an answer;
//! [`report`]: the HTML page of a batch) are an outer ring that uses the
//! library as a user does.
//! `docs/method.md` explains the method and each design choice.

#![warn(missing_docs)]

pub mod error;
pub mod goal;
pub mod obstacle;
pub mod robot;

#[doc(hidden)]
pub mod collision;
#[doc(hidden)]
pub mod goal_path;
#[doc(hidden)]
pub mod graph;
#[doc(hidden)]
pub mod polish;
#[doc(hidden)]
pub mod recover;
#[doc(hidden)]
pub mod riemannian;

pub mod solver;

pub mod eval;
pub mod render;
pub mod report;
pub mod scene;

pub use collision::{Body, Clearance};
pub use error::{Error, Result};
pub use goal::{Goal, GoalKind};
pub use obstacle::Obstacle;
pub use robot::{Chain, ChainKind, Collider, Joint, Limits, Link, Shape};
pub use scene::Scene;
pub use solver::{
    Config, Continuation, Failures, Options, OrientationTolerance, PathAnswer, PathClearance,
    PathFailure, PathPoint, PathSettings, PathStop, PositionTolerance, Prefer, Solution, Solver,
    Status, Tolerance, Tuning, Validity,
};

pub use nalgebra;
pub use rand;

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

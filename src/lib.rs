#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod error;
pub mod robot;
pub mod scene;
pub mod graph;
pub mod riemannian;
pub mod recover;
pub mod collision;
pub mod polish;
pub mod ik;
pub mod eval;

pub use error::{Error, Result};
pub use robot::{Chain, ChainKind, Collider, Joint, Limits, Link, Shape};
pub use scene::{Goal, Obstacle, RandomGoals, Scene, SceneOptions, load_any, load_reference};
pub use collision::{Clearance, CollisionModel, CollisionSettings};
pub use polish::{PolishSettings, Polisher};
pub use ik::{Settings, Solution, Solver, Status};
pub use nalgebra;

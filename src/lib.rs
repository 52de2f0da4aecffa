#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod collision;
pub mod continuation;
pub mod error;
pub mod eval;
pub mod graph;
pub mod ik;
pub mod polish;
pub mod recover;
pub mod riemannian;
pub mod robot;
pub mod scene;

pub use collision::{Clearance, CollisionModel, CollisionSettings};
pub use error::{Error, Result};
pub use ik::{Continuation, Settings, Solution, Solver, Status};
pub use nalgebra;
pub use polish::{PolishSettings, Polisher};
pub use robot::{Chain, ChainKind, Collider, Joint, Limits, Link, Shape};
pub use scene::{Goal, Obstacle, RandomGoals, Scene, SceneOptions, load_any, load_reference};

//! Exact collision checks with parry3d: link shapes against obstacles (and,
//! optionally, against each other).
//!
//! (API fixed; implementation in progress.)

use nalgebra::{Isometry3, Point3, Vector3};

use crate::robot::Chain;
use crate::scene::Obstacle;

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
    pub other: Other,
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
pub enum Other {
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
    pub other: Other,
}

/// Loads mesh colliders as convex hulls where their file is found, and gives
/// every link without usable geometry a capsule of `settings.default_radius`
/// around its segment. Returns the names of the links that fell back.
pub fn resolve_colliders(chain: &mut Chain, settings: &CollisionSettings) -> Vec<String> {
    let _ = (chain, settings);
    todo!()
}

/// parry shapes of a chain's links and a scene's obstacles.
#[derive(Clone)]
pub struct CollisionModel {}

impl CollisionModel {
    /// Builds the model. The chain's colliders should be resolved first
    /// ([`resolve_colliders`]).
    pub fn new(chain: &Chain, obstacles: &[Obstacle], settings: &CollisionSettings) -> Self {
        let _ = (chain, obstacles, settings);
        todo!()
    }

    /// The smallest clearance over all link/obstacle pairs (and non-adjacent
    /// link pairs with self-collision on), given the chain's body frames
    /// ([`Chain::body_frames`]). `None` when there is nothing to check.
    pub fn clearance(&self, chain: &Chain, frames: &[Isometry3<f64>]) -> Option<Clearance> {
        let _ = (chain, frames);
        todo!()
    }

    /// Every pair closer than `influence`, with witness points and normals,
    /// appended to `out` (cleared first).
    pub fn contacts(
        &self,
        chain: &Chain,
        frames: &[Isometry3<f64>],
        influence: f64,
        out: &mut Vec<Contact>,
    ) {
        let _ = (chain, frames, influence, out);
        todo!()
    }
}

//! What the robot must keep clear of: an [`Obstacle`] in the base link's
//! frame, and the balls that cover it in the distance model.

use nalgebra::{Point3, UnitQuaternion, Vector3};

use crate::error::{Error, MAX_LENGTH, Result};

/// An obstacle in the base link's frame (metres). Spheres enter the distance
/// model as they are; boxes and capsules are covered by spheres there and
/// checked exactly by parry.
#[derive(Clone, Debug, PartialEq)]
pub enum Obstacle {
    /// A ball.
    Sphere {
        /// Centre.
        center: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// A box.
    Box {
        /// Centre.
        center: Point3<f64>,
        /// Half side lengths along the box's own axes.
        half_extents: Vector3<f64>,
        /// Orientation of the box's axes.
        rotation: UnitQuaternion<f64>,
    },
    /// A capsule: the points within `radius` of the segment `a`–`b`.
    Capsule {
        /// First end of the segment.
        a: Point3<f64>,
        /// Second end of the segment.
        b: Point3<f64>,
        /// Radius.
        radius: f64,
    },
}

impl Obstacle {
    /// Balls whose union contains the obstacle, for the distance model: a
    /// sphere is itself; a box is cut into a grid of equal cells, each covered
    /// by the ball around it; a capsule gets balls along its segment, end
    /// points included. Radii stay at most `max_radius` where that is
    /// practical: a box is cut into at most [`MAX_COVERING_SPHERES`] cells, and
    /// a capsule thicker than `max_radius` gets balls of about 1.12 times its
    /// own radius. A `max_radius` that is not a positive number means no limit
    /// (the fewest balls). The balls overshoot the shape by less than their
    /// radius; the exact shape is what parry checks. Deterministic.
    ///
    /// ```
    /// use edmik::Obstacle;
    /// use edmik::nalgebra::{Point3, UnitQuaternion, Vector3};
    /// let table = Obstacle::Box {
    ///     center: Point3::new(0.5, 0.0, -0.02),
    ///     half_extents: Vector3::new(0.4, 0.6, 0.02),
    ///     rotation: UnitQuaternion::identity(),
    /// };
    /// let balls = table.covering_spheres(0.1);
    /// assert!(balls.iter().all(|&(_, r)| r <= 0.1));
    /// ```
    pub fn covering_spheres(&self, max_radius: f64) -> Vec<(Point3<f64>, f64)> {
        let max_radius = if max_radius > 0.0 {
            max_radius
        } else {
            f64::INFINITY
        };
        match self {
            Obstacle::Sphere { center, radius } => vec![(*center, *radius)],
            Obstacle::Box {
                center,
                half_extents,
                rotation,
            } => cover_box(center, half_extents, rotation, max_radius),
            Obstacle::Capsule { a, b, radius } => cover_capsule(a, b, *radius, max_radius),
        }
    }
}

impl Obstacle {
    /// Checks the obstacle's numbers: finite, coordinates within
    /// ±[`MAX_LENGTH`], radii and side lengths positive and at most
    /// `MAX_LENGTH`. The error names `what` (e.g. `obstacles[2]`) and the
    /// field.
    pub fn validate(&self, what: &str) -> Result<()> {
        let point = |field: &str, p: &Point3<f64>| {
            if p.iter().all(|x| x.is_finite() && x.abs() <= MAX_LENGTH) {
                Ok(())
            } else {
                Err(Error::Invalid(format!(
                    "{what}.{field}: coordinates must be finite and within ±{MAX_LENGTH} m, got [{}, {}, {}]",
                    p.x, p.y, p.z
                )))
            }
        };
        let length = |field: &str, x: f64| {
            if x.is_finite() && x > 0.0 && x <= MAX_LENGTH {
                Ok(())
            } else {
                Err(Error::Invalid(format!(
                    "{what}.{field}: must be positive and at most {MAX_LENGTH} m, got {x}"
                )))
            }
        };
        match self {
            Obstacle::Sphere { center, radius } => {
                point("center", center)?;
                length("radius", *radius)
            }
            Obstacle::Box {
                center,
                half_extents,
                rotation,
            } => {
                point("center", center)?;
                for (k, h) in half_extents.iter().enumerate() {
                    length(&format!("half_extents[{k}]"), *h)?;
                }
                if rotation.coords.iter().all(|x| x.is_finite()) {
                    Ok(())
                } else {
                    Err(Error::Invalid(format!("{what}.rotation: must be finite")))
                }
            }
            Obstacle::Capsule { a, b, radius } => {
                point("a", a)?;
                point("b", b)?;
                length("radius", *radius)
            }
        }
    }
}

/// The most balls [`Obstacle::covering_spheres`] puts in one box.
pub const MAX_COVERING_SPHERES: usize = 4096;

fn cover_box(
    center: &Point3<f64>,
    half: &Vector3<f64>,
    rotation: &UnitQuaternion<f64>,
    max_radius: f64,
) -> Vec<(Point3<f64>, f64)> {
    // Cells per axis: split the longest cell side until the cell's half
    // diagonal fits in `max_radius`, or the count reaches the cap.
    let mut n = [1usize; 3];
    let side = |n: &[usize; 3], i: usize| 2.0 * half[i] / n[i] as f64;
    let half_diagonal =
        |n: &[usize; 3]| 0.5 * (0..3).map(|i| side(n, i).powi(2)).sum::<f64>().sqrt();
    while half_diagonal(&n) > max_radius {
        let i = (0..3)
            .max_by(|&i, &j| side(&n, i).total_cmp(&side(&n, j)))
            .unwrap_or(0);
        let count = n.iter().product::<usize>() / n[i] * (n[i] + 1);
        if count > MAX_COVERING_SPHERES {
            break;
        }
        n[i] += 1;
    }
    let r = half_diagonal(&n);
    let mut balls = Vec::with_capacity(n.iter().product());
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let local = Vector3::new(
                    -half.x + side(&n, 0) * (i as f64 + 0.5),
                    -half.y + side(&n, 1) * (j as f64 + 0.5),
                    -half.z + side(&n, 2) * (k as f64 + 0.5),
                );
                balls.push((center + rotation * local, r));
            }
        }
    }
    balls
}

fn cover_capsule(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    max_radius: f64,
) -> Vec<(Point3<f64>, f64)> {
    let length = (b - a).norm();
    if length == 0.0 {
        return vec![(*a, radius)];
    }
    // Balls of radius R centred on the segment, spacing s, cover the capsule
    // when R² ≥ radius² + (s/2)² (and R ≥ radius for the end caps).
    let big = max_radius.max(radius * 1.25f64.sqrt());
    let spacing = 2.0 * (big * big - radius * radius).sqrt();
    let gaps = if spacing.is_finite() {
        ((length / spacing).ceil() as usize).clamp(1, MAX_COVERING_SPHERES - 1)
    } else {
        1
    };
    let step = length / gaps as f64;
    let r = radius.hypot(0.5 * step);
    (0..=gaps)
        .map(|i| (a + (b - a) * (i as f64 / gaps as f64), r))
        .collect()
}

/// Balls covering `obstacle` for the distance model: of radius `radius` or,
/// where that would take more than `most` balls, larger (each try 1.25 times
/// the last, up to 1 km).
pub fn cover(obstacle: &Obstacle, radius: f64, most: usize) -> Vec<(Point3<f64>, f64)> {
    let mut r = radius;
    loop {
        let balls = obstacle.covering_spheres(r);
        if balls.len() <= most.max(1) || r > 1e3 {
            return balls;
        }
        r *= 1.25;
    }
}

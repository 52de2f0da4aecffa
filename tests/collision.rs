//! Collision checks against closed forms, reference scenes and finite
//! differences.

mod common;

use std::f64::consts::PI;
use std::path::Path;

use edmik::collision::{
    Body, Clearance, CollisionModel, CollisionSettings, Contact, resolve_colliders,
};
use edmik::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use edmik::{Chain, Collider, Obstacle, Scene, Shape};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Distance from `c` to the segment `ab`, independent of parry.
fn point_segment(c: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((c - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (c - (a + ab * t)).norm()
}

fn frames_of(chain: &Chain, q: &[f64]) -> Vec<Isometry3<f64>> {
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    chain.body_frames(q, &mut frames);
    frames
}

fn segment(a: [f64; 3], b: [f64; 3], radius: f64) -> Collider {
    Collider {
        origin: Isometry3::identity(),
        shape: Shape::Segment { a, b, radius },
    }
}

/// A one-joint chain whose moving link carries `collider`; its body frame is
/// set freely by the tests.
fn one_link(collider: Collider) -> Chain {
    let mut chain = Chain::planar(1);
    for l in &mut chain.links {
        l.colliders.clear();
    }
    chain.links[1].colliders.push(collider);
    chain
}

fn pose(t: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn coord() -> impl Strategy<Value = f64> {
    -1.0..1.0f64
}

fn angle() -> impl Strategy<Value = f64> {
    -PI..PI
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// parry's signed capsule–sphere distance equals the closed form,
    /// separated or overlapping.
    #[test]
    fn capsule_sphere_matches_closed_form(
        a in [coord(), coord(), coord()],
        b in [coord(), coord(), coord()],
        rc in 0.0..0.3f64,
        c in [coord(), coord(), coord()],
        rs in 0.0..0.3f64,
        t in [coord(), coord(), coord()],
        rpy in [angle(), angle(), angle()],
    ) {
        let chain = one_link(segment(a, b, rc));
        let center = Point3::from(c);
        let obstacle = Obstacle::Sphere { center, radius: rs };
        let model = CollisionModel::new(&chain, &[obstacle], &CollisionSettings::default());
        let frame = pose(t, rpy);
        let frames = [Isometry3::identity(), frame];
        let got = model.clearance(&chain, &frames).unwrap();
        let want = point_segment(&center, &(frame * Point3::from(a)), &(frame * Point3::from(b)))
            - rc
            - rs;
        prop_assert!((got.distance - want).abs() < 1e-9, "{} vs {}", got.distance, want);
        prop_assert_eq!(got.link, 1);
        prop_assert_eq!(got.other, Body::Obstacle(0));
    }

    /// A sphere collider against a turned box obstacle: the closed form of
    /// the point–box distance (inside: minus the depth to the nearest face).
    #[test]
    fn sphere_box_matches_closed_form(
        c in [coord(), coord(), coord()],
        r in 0.0..0.3f64,
        h in [0.05..0.5f64, 0.05..0.5f64, 0.05..0.5f64],
        rpy in [angle(), angle(), angle()],
    ) {
        let chain = one_link(Collider {
            origin: Isometry3::translation(c[0], c[1], c[2]),
            shape: Shape::Sphere { radius: r },
        });
        let rotation = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let center = Point3::new(0.1, -0.2, 0.05);
        let half = Vector3::from(h);
        let obstacle = Obstacle::Box { center, half_extents: half, rotation };
        let model = CollisionModel::new(&chain, &[obstacle], &CollisionSettings::default());
        let frames = [Isometry3::identity(); 2];
        let got = model.clearance(&chain, &frames).unwrap().distance;
        let p = rotation.inverse() * (Point3::from(c) - center);
        let outside = Vector3::from_fn(|i, _| (p[i].abs() - half[i]).max(0.0)).norm();
        let want = if outside > 0.0 {
            outside - r
        } else {
            -(0..3).map(|i| half[i] - p[i].abs()).fold(f64::INFINITY, f64::min) - r
        };
        prop_assert!((got - want).abs() < 1e-9, "{} vs {}", got, want);
    }
}

#[test]
fn cylinder_and_capsule_lie_along_z() {
    let settings = CollisionSettings::default();
    let ball = Obstacle::Sphere {
        center: Point3::new(0.0, 0.0, 1.5),
        radius: 0.1,
    };
    let frames = [Isometry3::identity(); 2];
    for (shape, want) in [
        (
            Shape::Cylinder {
                radius: 0.2,
                length: 2.0,
            },
            0.4,
        ),
        (
            Shape::Capsule {
                radius: 0.2,
                length: 2.0,
            },
            0.2,
        ),
        (
            Shape::Box {
                size: [0.4, 0.4, 2.0],
            },
            0.4,
        ),
    ] {
        let chain = one_link(Collider {
            origin: Isometry3::identity(),
            shape: shape.clone(),
        });
        let model = CollisionModel::new(&chain, std::slice::from_ref(&ball), &settings);
        let got = model.clearance(&chain, &frames).unwrap().distance;
        assert!((got - want).abs() < 1e-9, "{shape:?}: {got} vs {want}");
    }
}

#[test]
fn planar_chain_clear_and_colliding() {
    let settings = CollisionSettings::default();
    let mut chain = Chain::planar(3);
    let fell_back = resolve_colliders(&mut chain, &settings);
    assert_eq!(fell_back, ["link0", "link1", "link2", "link3"]);
    // The base has no segment of its own (the next frame is swung by joint 0).
    assert_eq!(
        chain.links[0].colliders,
        [segment([0.0; 3], [0.0; 3], 0.05)]
    );
    for k in 1..=3 {
        assert_eq!(
            chain.links[k].colliders,
            [segment([0.0; 3], [1.0, 0.0, 0.0], 0.05)]
        );
    }
    let frames = frames_of(&chain, &[0.0, 0.0, 0.0]);

    let near = Obstacle::Sphere {
        center: Point3::new(1.5, 0.3, 0.0),
        radius: 0.1,
    };
    let model = CollisionModel::new(&chain, &[near], &settings);
    let c = model.clearance(&chain, &frames).unwrap();
    assert!((c.distance - 0.15).abs() < 1e-12, "{c:?}");
    assert_eq!((c.link, c.other), (2, Body::Obstacle(0)));

    let far = Obstacle::Sphere {
        center: Point3::new(0.0, 5.0, 0.0),
        radius: 0.5,
    };
    let hit = Obstacle::Sphere {
        center: Point3::new(2.5, 0.05, 0.0),
        radius: 0.1,
    };
    let model = CollisionModel::new(&chain, &[far, hit], &settings);
    let c = model.clearance(&chain, &frames).unwrap();
    assert!((c.distance + 0.1).abs() < 1e-12, "{c:?}");
    assert_eq!((c.link, c.other), (3, Body::Obstacle(1)));

    // Turned away, it is clear.
    let frames = frames_of(&chain, &[0.0, -1.0, 0.0]);
    assert!(model.clearance(&chain, &frames).unwrap().distance > 0.0);
}

#[test]
fn nothing_to_check_is_none() {
    let chain = Chain::planar(3);
    let model = CollisionModel::new(&chain, &[], &CollisionSettings::default());
    let frames = frames_of(&chain, &[0.0; 3]);
    assert_eq!(model.clearance(&chain, &frames), None);
    let mut out = vec![];
    model.contacts(&chain, &frames, 1.0, &mut out);
    assert!(out.is_empty());
}

struct RefScene {
    chain: Chain,
    spheres: Vec<(Point3<f64>, f64)>,
    /// (link index, a, b, radius)
    capsules: Vec<(usize, Point3<f64>, Point3<f64>, f64)>,
}

fn ur10_reference(shared: &Path) -> RefScene {
    let text = std::fs::read_to_string(shared.join("scenes-reference/spheres-v1.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let scene = &json["scenes"]["ur10"];
    let mut chain =
        Chain::from_urdf_file(shared.join("robots/ur10.urdf"), "world", "ee_link").unwrap();
    for l in &mut chain.links {
        l.colliders.clear();
    }
    let xyz = |v: &serde_json::Value| -> [f64; 3] {
        let a = v.as_array().unwrap();
        [0, 1, 2].map(|i| a[i].as_f64().unwrap())
    };
    let mut capsules = Vec::new();
    for c in scene["robot_capsules"].as_array().unwrap() {
        let link = chain.link_index(c["link"].as_str().unwrap()).unwrap();
        let (a, b, r) = (xyz(&c["a"]), xyz(&c["b"]), c["radius"].as_f64().unwrap());
        chain.links[link].colliders.push(segment(a, b, r));
        capsules.push((link, Point3::from(a), Point3::from(b), r));
    }
    let spheres = scene["spheres"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                Point3::from(xyz(&s["center"])),
                s["radius"].as_f64().unwrap(),
            )
        })
        .collect();
    RefScene {
        chain,
        spheres,
        capsules,
    }
}

/// A bundled scene of spheres (its robot carries the reference capsule
/// model, see `scenes/*.toml`) as a `RefScene`.
fn bundled_reference(file: &str) -> RefScene {
    let scene = Scene::load(common::root().join("scenes").join(file)).unwrap();
    let mut capsules = Vec::new();
    for (link, l) in scene.chain.links.iter().enumerate() {
        for c in &l.colliders {
            let Shape::Segment { a, b, radius } = c.shape else {
                panic!("{file}: {} has a {:?}", l.name, c.shape)
            };
            let (a, b) = (c.origin * Point3::from(a), c.origin * Point3::from(b));
            capsules.push((link, a, b, radius));
        }
    }
    let spheres = scene
        .obstacles
        .iter()
        .map(|o| match *o {
            Obstacle::Sphere { center, radius } => (center, radius),
            ref other => panic!("{file}: {other:?}"),
        })
        .collect();
    RefScene {
        chain: scene.chain,
        spheres,
        capsules,
    }
}

impl RefScene {
    fn obstacles(&self) -> Vec<Obstacle> {
        self.spheres
            .iter()
            .map(|&(center, radius)| Obstacle::Sphere { center, radius })
            .collect()
    }

    /// The reference's own rule, by closed form: the smallest
    /// `|dist(centre, segment ab)| − r_capsule − r_sphere`.
    fn closed_form(&self, frames: &[Isometry3<f64>]) -> Clearance {
        let mut best = Clearance {
            distance: f64::INFINITY,
            link: 0,
            other: Body::Obstacle(0),
        };
        for &(link, a, b, rc) in &self.capsules {
            let p = self.chain.link_pose(frames, link);
            for (k, (c, rs)) in self.spheres.iter().enumerate() {
                let d = point_segment(c, &(p * a), &(p * b)) - rc - rs;
                if d < best.distance {
                    best = Clearance {
                        distance: d,
                        link,
                        other: Body::Obstacle(k),
                    };
                }
            }
        }
        best
    }

    /// The closed form for one link and one sphere.
    fn pair(&self, frames: &[Isometry3<f64>], link: usize, other: Body) -> f64 {
        let Body::Obstacle(k) = other else {
            panic!("{other:?}")
        };
        let (c, rs) = self.spheres[k];
        let p = self.chain.link_pose(frames, link);
        self.capsules
            .iter()
            .filter(|cap| cap.0 == link)
            .map(|&(_, a, b, rc)| point_segment(&c, &(p * a), &(p * b)) - rc - rs)
            .fold(f64::INFINITY, f64::min)
    }

    /// The model names the nearest pair (a pair tied with it, where two links
    /// meet at a joint, will do), at the closed form's distance.
    fn check(&self, frames: &[Isometry3<f64>], got: &Clearance) {
        let want = self.closed_form(frames);
        assert!(
            (got.distance - want.distance).abs() < 1e-9,
            "{got:?} vs {want:?}"
        );
        let named = self.pair(frames, got.link, got.other);
        assert!((named - want.distance).abs() < 1e-9, "{got:?} vs {want:?}");
    }
}

#[test]
#[ignore = "needs ../shared"]
fn ur10_reference_scene_agrees_with_closed_form() {
    let scene = ur10_reference(&common::shared());
    let chain = &scene.chain;
    let model = CollisionModel::new(chain, &scene.obstacles(), &CollisionSettings::default());

    // Hand-picked: arm up, wrist bent; clear of every sphere.
    let clear = [0.0, -PI / 2.0, 0.0, -PI / 2.0, 0.0, 0.0];
    let frames = frames_of(chain, &clear);
    let got = model.clearance(chain, &frames).unwrap();
    let want = scene.closed_form(&frames);
    assert!(got.distance > 0.05, "{got:?}");
    assert!((got.distance - want.distance).abs() < 1e-9);
    assert_eq!((got.link, got.other), (want.link, want.other));

    let (hits, misses) = sample_against_closed_form(&scene, &model, 500);
    // The scene file says about a third of uniform configurations collide.
    assert!(
        hits > 100 && misses > 200,
        "{hits} colliding, {misses} clear"
    );
}

/// Checks parry's clearance against the closed form at `n` random
/// configurations (seed 7); how many collide and how many are clear.
fn sample_against_closed_form(
    scene: &RefScene,
    model: &CollisionModel,
    n: usize,
) -> (usize, usize) {
    let chain = &scene.chain;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut hits, mut misses) = (0, 0);
    for _ in 0..n {
        let q = chain.random_config(&mut rng);
        let frames = frames_of(chain, &q);
        let got = model.clearance(chain, &frames).unwrap();
        scene.check(&frames, &got);
        if got.distance < 0.0 {
            hits += 1;
        } else {
            misses += 1;
        }
    }
    (hits, misses)
}

#[test]
fn ur10_among_a_bundled_scene_agrees_with_closed_form() {
    // The project's UR10 with the reference capsule model among the cube's
    // eight spheres: about 14 % of configurations are free (the scene's
    // notes).
    let scene = bundled_reference("ur10-cube.toml");
    let chain = &scene.chain;
    assert_eq!(scene.capsules.len(), 7);
    let model = CollisionModel::new(chain, &scene.obstacles(), &CollisionSettings::default());
    let (hits, misses) = sample_against_closed_form(&scene, &model, 500);
    assert!(
        hits > 300 && misses > 25,
        "{hits} colliding, {misses} clear"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn ur10_known_collision_is_named() {
    let scene = ur10_reference(&common::shared());
    let chain = &scene.chain;
    let model = CollisionModel::new(chain, &scene.obstacles(), &CollisionSettings::default());
    // Turned toward sphere 0 (centre (−0.109, −0.421, 0.168), radius
    // 0.191) and reaching down: the upper arm goes through it.
    let q = [-2.07, -0.3, 1.5, 0.0, 0.0, 0.0];
    let frames = frames_of(chain, &q);
    let got = model.clearance(chain, &frames).unwrap();
    let want = scene.closed_form(&frames);
    assert!(got.distance < -0.1, "{got:?}");
    assert!((got.distance - want.distance).abs() < 1e-9);
    assert_eq!(chain.links[got.link].name, "upper_arm_link");
    assert_eq!(got.other, Body::Obstacle(0));
    assert_eq!((got.link, got.other), (want.link, want.other));
    println!(
        "ur10 {q:?}: {} hits obstacle {:?} by {:.3} m",
        chain.links[got.link].name, got.other, -got.distance
    );
}

/// Signed distance of the pair in `c` after moving body `body` by `delta`.
fn moved_distance(
    model: &CollisionModel,
    chain: &Chain,
    frames: &[Isometry3<f64>],
    body: usize,
    delta: Vector3<f64>,
    c: &Contact,
) -> f64 {
    let mut moved = frames.to_vec();
    moved[body] = Translation3::from(delta) * moved[body];
    let mut out = vec![];
    model.contacts(chain, &moved, f64::INFINITY, &mut out);
    out.iter()
        .find(|o| o.link == c.link && o.other == c.other)
        .unwrap()
        .distance
}

#[test]
fn contact_normals_match_finite_differences() {
    let settings = CollisionSettings::default();
    let shapes = [
        segment([0.0, 0.0, -0.3], [0.1, 0.0, 0.4], 0.1),
        Collider {
            origin: pose([0.0, 0.1, 0.0], [0.3, 0.2, 0.1]),
            shape: Shape::Box {
                size: [0.3, 0.2, 0.5],
            },
        },
        Collider {
            origin: pose([0.0, 0.0, 0.1], [0.5, 0.0, 0.0]),
            shape: Shape::Cylinder {
                radius: 0.1,
                length: 0.6,
            },
        },
        Collider {
            origin: Isometry3::identity(),
            shape: Shape::Sphere { radius: 0.15 },
        },
    ];
    let obstacles = [
        Obstacle::Sphere {
            center: Point3::new(0.2, 0.1, 0.3),
            radius: 0.1,
        },
        Obstacle::Box {
            center: Point3::new(-0.2, 0.4, 0.0),
            half_extents: Vector3::new(0.1, 0.2, 0.3),
            rotation: UnitQuaternion::from_euler_angles(0.1, 0.7, -0.2),
        },
        Obstacle::Capsule {
            a: Point3::new(0.0, -0.4, -0.3),
            b: Point3::new(0.3, -0.3, 0.3),
            radius: 0.1,
        },
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Wide enough that GJK's stopping tolerance does not swamp the difference.
    let h = 1e-4;
    let (mut checked, mut penetrating) = (0, 0);
    let mut worst = [0.0f64; 4];
    for shape in &shapes {
        let chain = one_link(shape.clone());
        let model = CollisionModel::new(&chain, &obstacles, &settings);
        for _ in 0..40 {
            let t = [0, 1, 2].map(|_| rng.random_range(-0.4..0.4));
            let rpy = [0, 1, 2].map(|_| rng.random_range(-PI..PI));
            let frames = [Isometry3::identity(), pose(t, rpy)];
            let mut out = vec![];
            model.contacts(&chain, &frames, f64::INFINITY, &mut out);
            assert_eq!(out.len(), obstacles.len());
            for c in &out {
                assert!((c.normal.norm() - 1.0).abs() < 1e-9);
                let fd = Vector3::from_fn(|i, _| {
                    let e = Vector3::ith(i, h);
                    (moved_distance(&model, &chain, &frames, 1, e, c)
                        - moved_distance(&model, &chain, &frames, 1, -e, c))
                        / (2.0 * h)
                });
                // EPA's depth is accurate to its own tolerance, not to 1e-9;
                // GJK stops on a relative gap of about 1.5e-7, which leaves
                // the normal at a curved (cylinder) surface good to about
                // the square root of that.
                let curved = matches!(shape.shape, Shape::Cylinder { .. })
                    && !matches!(c.other, Body::Obstacle(0));
                let kind = usize::from(curved) * 2 + usize::from(c.distance < 0.0);
                let tol = [1e-5, 1e-3, 1e-2, 1e-2][kind];
                let err = (fd - c.normal).norm();
                worst[kind] = worst[kind].max(err);
                assert!(
                    err < tol,
                    "{shape:?} vs {:?}: d {} normal {} fd {}",
                    c.other,
                    c.distance,
                    c.normal,
                    fd
                );
                checked += 1;
                penetrating += usize::from(c.distance < 0.0);
            }
        }
    }
    println!("worst normal errors (exact/GJK, EPA, curved GJK, curved EPA): {worst:?}");
    assert!(checked > 400 && penetrating > 10, "{checked} {penetrating}");
}

#[test]
fn contacts_respect_influence_and_agree_with_clearance() {
    let settings = CollisionSettings::default();
    let mut chain = Chain::planar(3);
    resolve_colliders(&mut chain, &settings);
    let obstacles = [
        Obstacle::Sphere {
            center: Point3::new(1.5, 0.3, 0.0),
            radius: 0.1,
        },
        Obstacle::Sphere {
            center: Point3::new(2.5, -0.5, 0.0),
            radius: 0.1,
        },
    ];
    let model = CollisionModel::new(&chain, &obstacles, &settings);
    let frames = frames_of(&chain, &[0.0; 3]);
    let mut out = vec![Contact {
        link: 99,
        other: Body::Link(99),
        distance: 0.0,
        point: Point3::origin(),
        normal: Vector3::x(),
    }];
    model.contacts(&chain, &frames, 0.2, &mut out);
    assert_eq!(out.len(), 1, "{out:?}");
    let c = out[0];
    assert_eq!((c.link, c.other), (2, Body::Obstacle(0)));
    assert!((c.distance - 0.15).abs() < 1e-12);
    assert!((c.point - Point3::new(1.5, 0.05, 0.0)).norm() < 1e-12);
    assert!((c.normal - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    model.contacts(&chain, &frames, 1.0, &mut out);
    assert!(out.len() > 1);
    let min = out.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min);
    assert_eq!(min, model.clearance(&chain, &frames).unwrap().distance);
}

#[test]
#[ignore = "needs ../shared"]
fn puma_without_meshes_falls_back_to_capsules() {
    let shared = common::shared();
    let mut chain =
        Chain::from_urdf_file(shared.join("robots/puma560.urdf"), "link1", "link7").unwrap();
    let settings = CollisionSettings {
        default_radius: 0.04,
        ..Default::default()
    };
    let names = resolve_colliders(&mut chain, &settings);
    let all: Vec<String> = chain.links.iter().map(|l| l.name.clone()).collect();
    assert_eq!(names, all);
    let mut segments = 0;
    for link in &chain.links {
        assert_eq!(link.colliders.len(), 1, "{}", link.name);
        match link.colliders[0].shape {
            Shape::Segment { a, b, radius } => {
                assert_eq!(a, [0.0; 3]);
                assert_eq!(radius, 0.04);
                segments += usize::from(b != [0.0; 3]);
            }
            ref s => panic!("{}: {s:?}", link.name),
        }
    }
    assert!(segments >= 3, "{:#?}", chain.links);
    // The last link is a ball.
    let last = chain.links.last().unwrap();
    assert_eq!(last.colliders[0], segment([0.0; 3], [0.0; 3], 0.04));
    // Same names again: deterministic, and nothing is added twice.
    let mut again =
        Chain::from_urdf_file(shared.join("robots/puma560.urdf"), "link1", "link7").unwrap();
    assert_eq!(resolve_colliders(&mut again, &settings), names);
    assert!(resolve_colliders(&mut again, &settings).is_empty());
}

#[test]
#[ignore = "needs ../shared"]
fn fallback_segment_reaches_the_next_joint() {
    let mut chain = common::shared_arm("ur10.urdf", "world", "ee_link");
    // The meshes are absent: every link but ee_link (a box) falls back.
    let names = resolve_colliders(&mut chain, &CollisionSettings::default());
    let want: Vec<&str> = chain
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|&n| n != "ee_link")
        .collect();
    assert_eq!(names, want);
    check_ur10_fallback_segments(&chain);
}

#[test]
fn fallback_segments_of_the_project_ur10_reach_the_next_joint() {
    // The project's UR10 without its capsules: every link falls back.
    let mut chain = common::ur10();
    for l in &mut chain.links {
        l.colliders.clear();
    }
    let names = resolve_colliders(&mut chain, &CollisionSettings::default());
    let want: Vec<&str> = chain.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, want);
    check_ur10_fallback_segments(&chain);
}

/// The fallback segments of the UR10's arm links end at the next joint.
fn check_ur10_fallback_segments(chain: &Chain) {
    let b_of = |name: &str| match chain.links[chain.link_index(name).unwrap()].colliders[0].shape {
        Shape::Segment { b, .. } => Vector3::from(b),
        _ => unreachable!(),
    };
    // The reference scene's hand-made capsules end where these do.
    for (name, want) in [
        ("shoulder_link", [0.0, 0.220941, 0.0]),
        ("upper_arm_link", [0.0, -0.1719, 0.612]),
        ("forearm_link", [0.0, 0.0, 0.5723]),
        ("wrist_1_link", [0.0, 0.1149, 0.0]),
    ] {
        assert!(
            (b_of(name) - Vector3::from(want)).norm() < 1e-9,
            "{name}: {}",
            b_of(name)
        );
    }
}

#[test]
fn self_collision_of_a_folded_chain() {
    let mut chain = Chain::planar(3);
    let off = CollisionSettings::default();
    assert!(!off.self_collision);
    resolve_colliders(&mut chain, &off);
    // Folded back on itself: link 3 crosses link 1.
    let folded = frames_of(&chain, &[0.0, 2.8, 2.8]);
    let straight = frames_of(&chain, &[0.0, 0.0, 0.0]);

    let model = CollisionModel::new(&chain, &[], &off);
    assert_eq!(model.clearance(&chain, &folded), None);

    let on = CollisionSettings {
        self_collision: true,
        ..off
    };
    let model = CollisionModel::new(&chain, &[], &on);
    let c = model.clearance(&chain, &folded).unwrap();
    assert!(c.distance < -0.05, "{c:?}");
    assert_eq!((c.link, c.other), (1, Body::Link(3)));
    let mut out = vec![];
    model.contacts(&chain, &folded, 0.0, &mut out);
    assert!(out.iter().any(|o| o.link == 1 && o.other == Body::Link(3)));
    assert!(
        out.iter()
            .all(|o| matches!(o.other, Body::Link(j) if j >= o.link + 2))
    );

    // Stretched out, adjacent links touch but are never paired.
    let c = model.clearance(&chain, &straight).unwrap();
    assert!((c.distance - 0.9).abs() < 1e-12, "{c:?}");
}

#[test]
fn self_collision_normal_moves_the_first_link_away() {
    // A bent planar chain whose non-adjacent links come near without touching.
    let mut chain = Chain::planar(3);
    resolve_colliders(&mut chain, &CollisionSettings::default());
    let settings = CollisionSettings {
        self_collision: true,
        ..Default::default()
    };
    let model = CollisionModel::new(&chain, &[], &settings);
    let frames = frames_of(&chain, &[0.0, 2.5, 0.5]);
    let mut out = vec![];
    model.contacts(&chain, &frames, f64::INFINITY, &mut out);
    let h = 1e-6;
    for c in &out {
        let body = chain.links[c.link].body;
        let fd = Vector3::from_fn(|i, _| {
            let e = Vector3::ith(i, h);
            (moved_distance(&model, &chain, &frames, body, e, c)
                - moved_distance(&model, &chain, &frames, body, -e, c))
                / (2.0 * h)
        });
        // Planar: the z component is degenerate only when the pair overlaps.
        assert!((fd - c.normal).norm() < 1e-5, "{c:?} fd {fd}");
    }
}

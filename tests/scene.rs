//! Scene files, bundled scenes and bundled robots.

mod common;

use std::path::{Path, PathBuf};

use edmik::nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use edmik::scene::{
    FileKind, RandomGoals, Scene, SceneFormat, SceneOptions, load_any, load_reference,
};
use edmik::{Chain, Error, Goal, Obstacle, Shape};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

fn robots_dir() -> PathBuf {
    scenes_dir().join("robots")
}

fn bundled() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("toml" | "json")
            )
        })
        .collect();
    files.sort();
    files
}

// ---------------------------------------------------------------------------
// Bundled scenes

#[test]
fn every_bundled_scene_loads() {
    let files = bundled();
    assert!(
        files.len() >= 14,
        "expected the bundled scenes, found {files:?}"
    );
    for f in &files {
        let scene = Scene::load(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(
            scene.name,
            f.file_stem().unwrap().to_str().unwrap(),
            "{}: name",
            f.display()
        );
        assert!(
            !scene.goals.is_empty() || scene.random_goals.is_some(),
            "{}: nothing asked",
            f.display()
        );
        assert_eq!(
            FileKind::detect(f).unwrap(),
            FileKind::Scene(SceneFormat::Toml)
        );
        // load_any agrees.
        let any = load_any(f, None).unwrap();
        assert_eq!(any.len(), 1);
        assert_eq!(any[0].obstacles, scene.obstacles);
    }
}

/// The robots, their first-joint heights and the environments' spheres.
const ROBOTS: [(&str, f64); 3] = [("ur10", 0.1273), ("iiwa14", 0.1575), ("panda", 0.333)];

fn environment(name: &str) -> (f64, Vec<[f64; 3]>) {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    match name {
        "octahedron" => {
            let mut c = Vec::new();
            for sx in [1.0, -1.0] {
                for sy in [1.0, -1.0] {
                    c.push([0.75 * sx, 0.75 * sy, 0.0]);
                }
            }
            c.push([0.0, 0.0, 0.75]);
            c.push([0.0, 0.0, -0.75]);
            (0.4, c)
        }
        "cube" => {
            let mut c = Vec::new();
            for x in [1.0, -1.0] {
                for y in [1.0, -1.0] {
                    for z in [1.0, -1.0] {
                        c.push([0.5 * x, 0.5 * y, 0.5 * z]);
                    }
                }
            }
            (0.45, c)
        }
        "icosahedron" => {
            let mut c = Vec::new();
            for s in [1.0, -1.0] {
                for t in [1.0, -1.0] {
                    let v = [0.0, 0.5 * s, 0.5 * t * phi];
                    // The three cyclic permutations.
                    c.push(v);
                    c.push([v[2], v[0], v[1]]);
                    c.push([v[1], v[2], v[0]]);
                }
            }
            (0.5, c)
        }
        _ => unreachable!(),
    }
}

#[test]
fn environment_scenes_hold_the_authors_spheres_shifted_to_the_first_joint() {
    for (robot, height) in ROBOTS {
        for env in ["octahedron", "cube", "icosahedron"] {
            let file = scenes_dir().join(format!("{robot}-{env}.toml"));
            let scene = Scene::load(&file).unwrap();
            // The authors' first-joint frame; the iiwa's own joint A1 is at
            // the base link origin (their model puts it 0.1575 m up).
            let own = if robot == "iiwa14" { 0.0 } else { height };
            assert!(
                (scene.chain.shoulder().z - own).abs() < 1e-12,
                "{robot} first joint"
            );
            let (radius, centres) = environment(env);
            assert_eq!(scene.obstacles.len(), centres.len(), "{robot}-{env}");
            for c in &centres {
                let want = Point3::new(c[0], c[1], c[2] + height);
                let found = scene.obstacles.iter().any(|o| match o {
                    Obstacle::Sphere { center, radius: r } => {
                        (center - want).norm() < 1e-9 && (r - radius).abs() < 1e-12
                    }
                    _ => false,
                });
                assert!(found, "{robot}-{env}: no sphere at {want}");
            }
            let r = scene.random_goals.expect("random goals");
            assert_eq!(r.count, 100);
            // Every link of the chain that the reference models has capsules.
            assert!(
                scene
                    .chain
                    .links
                    .iter()
                    .flat_map(|l| &l.colliders)
                    .all(|c| matches!(c.shape, Shape::Segment { .. })),
                "{robot}-{env}: scene capsules replace the URDF geometry"
            );
        }
    }
}

/// Shortest distance from `p` to the segment a–b.
fn point_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// World capsules (a, b, r) of a chain at `q`, from every collider.
fn world_capsules(chain: &Chain, q: &[f64]) -> Vec<(Point3<f64>, Point3<f64>, f64)> {
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    chain.body_frames(q, &mut frames);
    let mut out = Vec::new();
    for (i, link) in chain.links.iter().enumerate() {
        let pose = chain.link_pose(&frames, i);
        for c in &link.colliders {
            let (a, b, r) = c.bounding_capsule();
            out.push((pose * a, pose * b, r));
        }
    }
    out
}

/// Fraction of random configurations (within the limits) whose capsules all
/// clear all spheres, the reference model's test.
fn free_fraction(scene: &Scene, samples: usize) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut free = 0;
    for _ in 0..samples {
        let q = scene.chain.random_config(&mut rng);
        let caps = world_capsules(&scene.chain, &q);
        let hit = scene.obstacles.iter().any(|o| match o {
            Obstacle::Sphere { center, radius } => caps
                .iter()
                .any(|(a, b, r)| point_segment(center, a, b) - r - radius <= 0.0),
            _ => unreachable!(),
        });
        if !hit {
            free += 1;
        }
    }
    free as f64 / samples as f64
}

#[test]
fn environment_scenes_free_fractions() {
    // The notes in the files: the Panda octahedron has no free configuration,
    // the icosahedra very few.
    for (robot, _) in ROBOTS {
        for env in ["octahedron", "cube", "icosahedron"] {
            let scene = Scene::load(scenes_dir().join(format!("{robot}-{env}.toml"))).unwrap();
            let f = free_fraction(&scene, 2000);
            println!(
                "{robot}-{env}: {:.2} % of random configurations free",
                100.0 * f
            );
            if (robot, env) == ("panda", "octahedron") {
                assert_eq!(f, 0.0);
            }
            if (robot, env) == ("ur10", "icosahedron") {
                assert!(f < 0.02, "{robot}-{env}: {f}");
            }
            if (robot, env) == ("iiwa14", "octahedron") {
                assert!(f > 0.1, "{robot}-{env}: {f}");
            }
        }
    }
}

#[test]
fn scene_capsules_match_the_bundled_urdf_capsules() {
    // The environment scenes carry the reference capsule models; the bundled
    // URDFs are sized the same: at q = 0 and at random q the two sets of world
    // capsules agree (up to the rounding of the iiwa's 0.436 mm offsets).
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (robot, _) in ROBOTS {
        let scene = Scene::load(scenes_dir().join(format!("{robot}-cube.toml"))).unwrap();
        let plain = Chain::from_urdf_file(
            robots_dir().join(format!("{robot}.urdf")),
            &scene.chain.base_link,
            &scene.chain.tip_link,
        )
        .unwrap();
        for _ in 0..20 {
            let q = plain.random_config(&mut rng);
            let mine = world_capsules(&plain, &q);
            let refs = world_capsules(&scene.chain, &q);
            assert_eq!(mine.len(), refs.len(), "{robot}: capsule count");
            for (a, b, r) in &refs {
                let found = mine.iter().any(|(c, d, s)| {
                    let same = ((a - c).norm() < 1e-5 && (b - d).norm() < 1e-5)
                        || ((a - d).norm() < 1e-5 && (b - c).norm() < 1e-5);
                    same && (r - s).abs() < 1e-12
                });
                assert!(
                    found,
                    "{robot}: reference capsule {a} – {b} r {r} not in the URDF"
                );
            }
        }
    }
}

#[test]
fn table_free_and_unreachable_scenes() {
    let table = Scene::load(scenes_dir().join("panda-table.toml")).unwrap();
    assert!(table.obstacles.len() >= 3);
    assert!(matches!(table.obstacles[0], Obstacle::Box { .. }));
    assert_eq!(table.goals.len(), 4);
    assert!((table.options.margin - 0.01).abs() < 1e-15);
    // The rpy and the quaternion forms of "tip z down" agree.
    let (Goal::Pose(g0), Goal::Pose(g1)) = (table.goals[0], table.goals[1]) else {
        panic!("pose goals")
    };
    assert!(g0.rotation.angle_to(&g1.rotation) < 1e-12);
    assert!(((g0.rotation * Vector3::z()) + Vector3::z()).norm() < 1e-12);
    // Top-down goals keep the flange 0.1 m clear of every object's top.
    for g in &table.goals {
        assert!(g.point().z >= 0.15);
        assert!((g.point() - table.chain.shoulder()).norm() < 0.7);
    }

    let free = Scene::load(scenes_dir().join("iiwa14-free.toml")).unwrap();
    assert!(free.obstacles.is_empty());
    assert_eq!(
        free.random_goals,
        Some(RandomGoals {
            count: 100,
            seed: 14
        })
    );

    let far = Scene::load(scenes_dir().join("ur10-unreachable.toml")).unwrap();
    let reach = far.chain.reach();
    let d: Vec<f64> = far
        .goals
        .iter()
        .map(|g| (g.point() - far.chain.shoulder()).norm())
        .collect();
    assert!(
        d[0] < reach && d[1] > reach + 0.5,
        "reach {reach}, distances {d:?}"
    );
}

// ---------------------------------------------------------------------------
// Errors

fn err(text: &str) -> String {
    err_as(text, SceneFormat::Toml)
}

fn err_as(text: &str, format: SceneFormat) -> String {
    match Scene::from_str_as(text, format, "bad.scene", &scenes_dir()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(Error::Scene { path, message }) => {
            assert_eq!(path, "bad.scene");
            message
        }
        Err(e) => panic!("not a scene error: {e}"),
    }
}

const UR10: &str = "[robot]\nurdf = \"robots/ur10.urdf\"\nbase = \"world\"\ntip = \"ee_link\"\n";

fn with_ur10(rest: &str) -> String {
    format!("{UR10}{rest}")
}

fn assert_has(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "`{p}` not in: {message}");
    }
}

#[test]
fn a_good_minimal_scene() {
    let s = Scene::from_toml_str(&with_ur10(""), "mini.toml", &scenes_dir()).unwrap();
    assert_eq!(s.name, "mini");
    assert_eq!(s.options, SceneOptions::default());
    assert!(s.obstacles.is_empty() && s.goals.is_empty() && s.random_goals.is_none());
    assert!(s.paths.is_empty());
    assert_eq!(s.chain.dof(), 6);
}

#[test]
fn unknown_fields_are_named() {
    assert_has(&err(&with_ur10("colour = \"red\"\n")), &["colour", "line"]);
    assert_has(
        &err(&with_ur10(
            "[[obstacles]]\ncentre = [0, 0, 0]\nradius = 1\n",
        )),
        &["centre"],
    );
    assert_has(&err(&with_ur10("[options]\nmargins = 0.1\n")), &["margins"]);
    assert_has(
        &err(&with_ur10("[[goals]]\nposition = [1, 0, 0]\nyaw = 1\n")),
        &["yaw"],
    );
    assert_has(&err(&format!("{UR10}mass = 3\n")), &["mass"]);
    assert_has(
        &err_as(
            r#"{"robot": {"builtin": "planar-3", "colour": 1}}"#,
            SceneFormat::Json,
        ),
        &["colour", "line"],
    );
}

#[test]
fn both_quaternion_and_rpy_is_an_error() {
    let m = err(&with_ur10(
        "[[goals]]\nposition = [0.5, 0, 0.5]\nquaternion = [0, 0, 0, 1]\nrpy = [0, 0, 0]\n",
    ));
    assert_has(&m, &["goals[0]", "quaternion", "rpy"]);
    let m = err(&with_ur10(
        "[[obstacles]]\nshape = \"box\"\ncenter = [1, 0, 0]\nsize = [1, 1, 1]\nquaternion = [0, 0, 0, 1]\nrpy = [0, 0, 0]\n",
    ));
    assert_has(&m, &["obstacles[0]", "quaternion", "rpy"]);
}

#[test]
fn bad_values_name_their_field() {
    let sphere = "[[obstacles]]\ncenter = [1, 0, 0]\nradius = 0.1\n";
    let m = err(&with_ur10(&format!(
        "{sphere}{sphere}[[obstacles]]\ncenter = [1, 0, 0]\nradius = -1\n"
    )));
    assert_eq!(
        m,
        "obstacles[2].radius: must be positive and at most 1000000 m, got -1"
    );
    let cases: &[(&str, &[&str])] = &[
        (
            "[[obstacles]]\ncenter = [1, 0, nan]\nradius = 1\n",
            &["obstacles[0].center", "finite"],
        ),
        (
            "[[obstacles]]\nshape = \"box\"\ncenter = [1, 0, 0]\nsize = [1, 0, 1]\n",
            &["obstacles[0].size[1]", "positive"],
        ),
        (
            "[[obstacles]]\nshape = \"box\"\ncenter = [1, 0, 0]\nsize = [1, 1, 1]\nradius = 2\n",
            &["obstacles[0].radius", "not a field of a box"],
        ),
        (
            "[[obstacles]]\nshape = \"cone\"\ncenter = [1, 0, 0]\n",
            &["obstacles[0].shape", "cone"],
        ),
        (
            "[[obstacles]]\nshape = \"capsule\"\na = [1, 0, 0]\nradius = 1\n",
            &["obstacles[0].b", "missing"],
        ),
        (
            "[[obstacles]]\ncenter = [1, 0]\nradius = 1\n",
            &["obstacles[0].center", "3 numbers", "got 2"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nquaternion = [0, 0, 0, 0]\n",
            &["goals[0].quaternion", "non-zero"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nheading = 1\n",
            &["goals[0].heading", "not for a URDF arm"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\ndirection = [0, 0, 0]\n",
            &["goals[0].direction", "non-zero"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\ntolerance = { position = 0.1, position_box = [1, 1, 1] }\n",
            &["goals[0].tolerance", "both `position` and `position_box`"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\ntolerance = { orientation = 0.1, free_axis = 0.1 }\n",
            &["goals[0].tolerance", "both `orientation` and `free_axis`"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\ntolerance = { position = -1 }\n",
            &["goals[0].tolerance.position", "positive"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\ntolerance = { roll = 1 }\n",
            &["goals[0].tolerance", "roll"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nprefer = \"closest\"\n",
            &["goals[0].prefer", "\"closest\" is not one of"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nreference = [0, 0, 0]\n",
            &[
                "goals[0].reference",
                "3 values given, the robot has 6 joints",
            ],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nconsistency = [0.1, 0.2]\n",
            &["goals[0].consistency", "2 values given"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nconsistency = -0.1\n",
            &["goals[0].consistency", "positive"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nsolutions = 0\n",
            &["goals[0].solutions", "at least 1"],
        ),
        (
            "[[goals]]\nposition = [1, 0, 0]\nmin_separation = -1\n",
            &["goals[0].min_separation"],
        ),
        (
            "[options]\nprefer = \"slow\"\n",
            &["options.prefer", "\"slow\""],
        ),
        (
            "[options]\nclearance_slack = -1\n",
            &["options.clearance_slack"],
        ),
        ("[[goals]]\nquaternion = [0, 0, 0, 1]\n", &["position"]),
        (
            "[random_goals]\ncount = 0\n",
            &["random_goals.count", "at least 1, got 0"],
        ),
        ("[options]\nmargin = -0.1\n", &["options.margin"]),
        // `restarts` is the older name of `attempts`.
        (
            "[options]\nattempts = 0\n",
            &["options.attempts", "at least 1"],
        ),
        (
            "[options]\nrestarts = 0\n",
            &["options.attempts", "at least 1"],
        ),
        (
            "[options]\ntime_budget_ms = 0\n",
            &["options.time_budget_ms", "positive"],
        ),
        (
            "[[robot.capsules]]\nlink = \"forearm_link\"\na = [0, 0, 0]\nb = [0, 0, 1]\nradius = 0\n",
            &["robot.capsules[0].radius", "positive"],
        ),
    ];
    for (text, parts) in cases {
        assert_has(&err(&with_ur10(text)), parts);
    }
}

#[test]
fn robot_errors() {
    let m = err("[robot]\nurdf = \"robots/nope.urdf\"\nbase = \"a\"\ntip = \"b\"\n");
    assert_has(&m, &["robot.urdf", "nope.urdf", "not found"]);
    let m = err(&with_ur10(
        "[[robot.capsules]]\nlink = \"no_such_link\"\na = [0, 0, 0]\nb = [0, 0, 1]\nradius = 0.1\n",
    ));
    assert_has(
        &m,
        &["robot.capsules[0].link", "no_such_link", "forearm_link"],
    );
    let m = err("[robot]\nurdf = \"robots/ur10.urdf\"\nbase = \"world\"\ntip = \"hand\"\n");
    assert_has(&m, &["robot.tip", "hand"]);
    let m = err("[robot]\nurdf = \"robots/ur10.urdf\"\ntip = \"ee_link\"\n");
    assert_has(&m, &["robot.base", "missing"]);
    let m = err(
        "[robot]\nurdf = \"robots/ur10.urdf\"\nbase = \"world\"\ntip = \"ee_link\"\nbuiltin = \"planar-3\"\n",
    );
    assert_has(&m, &["robot", "builtin", "urdf"]);
    assert_has(
        &err("[robot]\nbuiltin = \"planar-1\"\n"),
        &["robot.builtin", "planar-1"],
    );
    assert_has(
        &err("[robot]\nbuiltin = \"planar-3\"\ntip = \"x\"\n"),
        &["robot.tip"],
    );
    assert_has(&err("[robot]\n"), &["robot", "no robot"]);
    assert_has(&err("name = \"x\"\n"), &["robot"]);
    let m =
        err("[robot]\nbuiltin = \"planar-3\"\n[[goals]]\nposition = [1, 1, 0]\nrpy = [0, 0, 1]\n");
    assert_has(&m, &["goals[0].rpy", "heading"]);
}

#[test]
fn syntax_errors_name_the_file_and_line() {
    let dir = common::scratch("scene-test");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("broken.toml");
    std::fs::write(&bad, "[robot\nbuiltin = \"planar-3\"\n").unwrap();
    let e = Scene::load(&bad).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, Error::Scene { .. }), "{e:?}");
    assert_has(&text, &["broken.toml", "TOML", "line 1"]);

    let bad = dir.join("broken.json");
    std::fs::write(&bad, "{\"robot\": {\"builtin\": \"planar-3\"},\n}").unwrap();
    let text = Scene::load(&bad).unwrap_err().to_string();
    assert_has(&text, &["broken.json", "JSON", "line 2"]);

    let e = Scene::load(dir.join("absent.toml")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert_has(&e.to_string(), &["absent.toml"]);

    let e = Scene::load(dir.join("scene.yaml")).unwrap_err();
    assert_has(&e.to_string(), &["scene.yaml", ".toml or .json"]);
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------
// Values

#[test]
fn goals_and_obstacles_read_as_written() {
    let s = Scene::from_toml_str(
        &with_ur10(
            "[[obstacles]]\nshape = \"box\"\ncenter = [1, 2, 3]\nsize = [0.2, 0.4, 0.6]\nrpy = [0, 0, 1.5707963267948966]\n\
             [[obstacles]]\nshape = \"box\"\ncenter = [1, 2, 3]\nsize = [0.2, 0.4, 0.6]\nquaternion = [0, 0, 2, 2]\n\
             [[obstacles]]\nshape = \"capsule\"\na = [0, 0, 0]\nb = [0, 0, 1]\nradius = 0.1\n\
             [[goals]]\nposition = [0.5, 0, 0.5]\nrpy = [0.1, 0.2, 0.3]\n\
             [[goals]]\nposition = [0.5, 0, 0.5]\nquaternion = [0, 0, 0, -3]\n\
             [[goals]]\nposition = [0.5, 0, 0.5]\n\
             [random_goals]\ncount = 5\n\
             [options]\nmargin = 0.02\nrestarts = 7\ntime_budget_ms = 2.5\nseed = 9\nself_collision = true\n",
        ),
        "values.toml",
        &scenes_dir(),
    )
    .unwrap();
    let Obstacle::Box {
        half_extents,
        rotation,
        ..
    } = &s.obstacles[0]
    else {
        panic!()
    };
    assert!((half_extents - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-15);
    let Obstacle::Box { rotation: r2, .. } = &s.obstacles[1] else {
        panic!()
    };
    assert!(
        rotation.angle_to(r2) < 1e-12,
        "rpy and quaternion: a quarter turn about z"
    );
    assert!(matches!(s.obstacles[2], Obstacle::Capsule { radius, .. } if radius == 0.1));
    let Goal::Pose(p) = s.goals[0] else { panic!() };
    let want = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    assert!(p.rotation.angle_to(&want) < 1e-15);
    // Fixed axes: R = Rz(y) Ry(p) Rx(r).
    let composed = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.2)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.1);
    assert!(p.rotation.angle_to(&composed) < 1e-12);
    let Goal::Pose(p) = s.goals[1] else { panic!() };
    assert!(p.rotation.angle() < 1e-15, "normalised quaternion");
    assert_eq!(s.goals[2], Goal::Position(Point3::new(0.5, 0.0, 0.5)));
    assert_eq!(s.random_goals, Some(RandomGoals { count: 5, seed: 0 }));
    assert_eq!(
        s.options,
        SceneOptions {
            margin: 0.02,
            attempts: 7,
            time_budget_ms: 2.5,
            seed: 9,
            self_collision: true,
            ..SceneOptions::default()
        }
    );
    assert_eq!(
        s.options.time_budget(),
        std::time::Duration::from_micros(2500)
    );
    // `attempts`, and `restarts` (above) as its older name.
    let s = Scene::from_toml_str(
        &with_ur10("[options]\nattempts = 3\n"),
        "attempts.toml",
        &scenes_dir(),
    )
    .unwrap();
    assert_eq!(s.options.attempts, 3);
}

#[test]
fn builtin_goals() {
    let s = Scene::from_toml_str(
        "[robot]\nbuiltin = \"planar-4\"\n[[goals]]\nposition = [2, 1, 0]\nheading = 0.5\n",
        "p.toml",
        Path::new("."),
    )
    .unwrap();
    let Goal::Pose(p) = s.goals[0] else { panic!() };
    assert!((p.rotation.scaled_axis() - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
    let s = Scene::from_toml_str(
        "[robot]\nbuiltin = \"spherical-3\"\n[[goals]]\nposition = [1, 1, 1]\ndirection = [0, 0, 2]\n",
        "s.toml",
        Path::new("."),
    )
    .unwrap();
    let Goal::Aim { direction, .. } = s.goals[0] else {
        panic!()
    };
    assert!((direction.into_inner() - Vector3::z()).norm() < 1e-15);
}

#[test]
fn capsules_replace_the_link_geometry() {
    let s = Scene::load(scenes_dir().join("example.toml")).unwrap();
    let plain = Chain::from_urdf_file(robots_dir().join("ur10.urdf"), "world", "ee_link").unwrap();
    let i = s.chain.link_index("forearm_link").unwrap();
    assert_eq!(s.chain.links[i].colliders.len(), 2);
    assert!(
        s.chain.links[i]
            .colliders
            .iter()
            .all(|c| matches!(c.shape, Shape::Segment { .. }))
    );
    // Body links keep the URDF's.
    let j = s.chain.link_index("upper_arm_link").unwrap();
    assert_eq!(s.chain.links[j].colliders, plain.links[j].colliders);
    assert!(matches!(
        plain.links[j].colliders[0].shape,
        Shape::Capsule { .. }
    ));
}

/// A TOML scene and the same tables written as JSON load to the same scene.
#[test]
fn json_and_toml_give_the_same_scene() {
    for f in bundled() {
        let text = std::fs::read_to_string(&f).unwrap();
        let value: toml::Value = toml::from_str(&text).unwrap();
        let json = serde_json::to_string_pretty(&value).unwrap();
        let name = f.with_extension("json").display().to_string();
        let a = Scene::load(&f).unwrap();
        let b = Scene::from_json_str(&json, &name, &scenes_dir()).unwrap();
        assert_eq!(a.name, b.name);
        assert_eq!(a.description, b.description);
        assert_eq!(a.obstacles, b.obstacles, "{name}");
        assert_eq!(a.goals, b.goals, "{name}");
        assert_eq!(a.random_goals, b.random_goals);
        assert_eq!(a.options, b.options);
        assert_eq!(a.chain.dof(), b.chain.dof());
        for (la, lb) in a.chain.links.iter().zip(&b.chain.links) {
            assert_eq!(la.name, lb.name);
            assert_eq!(la.colliders, lb.colliders);
        }
    }
    // And through a file, with detection.
    let dir = common::scratch("scene-json");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("planar.json");
    std::fs::write(
        &f,
        r#"{"robot": {"builtin": "planar-5"}, "random_goals": {"count": 3}}"#,
    )
    .unwrap();
    assert_eq!(
        FileKind::detect(&f).unwrap(),
        FileKind::Scene(SceneFormat::Json)
    );
    let s = Scene::load(&f).unwrap();
    assert_eq!(s.name, "planar");
    assert_eq!(s.chain.dof(), 5);
    std::fs::write(
        &f,
        r#"{"format": "scene-v9", "robot": {"builtin": "planar-5"}}"#,
    )
    .unwrap();
    assert_has(
        &FileKind::detect(&f).unwrap_err().to_string(),
        &["format", "scene-v9"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------
// Reference scenes

#[test]
#[ignore = "needs ../shared"]
fn reference_scenes_load() {
    let dir = common::shared().join("scenes-reference");
    let spheres = dir.join("spheres-v1.json");
    assert_eq!(
        FileKind::detect(&spheres).unwrap(),
        FileKind::ReferenceSpheresV1
    );
    let e = Scene::load(&spheres).unwrap_err();
    assert_has(&e.to_string(), &["spheres-v1", "load_reference"]);

    // Robots from the JSON's ../robots/.
    let scenes = load_reference(&spheres, None).unwrap();
    let names: Vec<&str> = scenes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["ur10", "panda"]);
    let ur10 = &scenes[0];
    assert_eq!(ur10.obstacles.len(), 6);
    assert_eq!(
        ur10.obstacles[0],
        Obstacle::Sphere {
            center: Point3::new(-0.109, -0.421, 0.168),
            radius: 0.191
        }
    );
    assert_eq!(
        ur10.random_goals,
        Some(RandomGoals {
            count: 100,
            seed: 127
        })
    );
    let i = ur10.chain.link_index("upper_arm_link").unwrap();
    assert_eq!(
        ur10.chain.links[i].colliders[0].shape,
        Shape::Segment {
            a: [0.0, 0.0, 0.0],
            b: [0.0, -0.1719, 0.612],
            radius: 0.075
        }
    );
    // The capsules are the whole model: ee_link's URDF box and base_link's
    // mesh are gone.
    for link in ["ee_link", "base_link"] {
        let e = ur10.chain.link_index(link).unwrap();
        assert!(ur10.chain.links[e].colliders.is_empty(), "{link}");
    }
    let count: usize = ur10.chain.links.iter().map(|l| l.colliders.len()).sum();
    assert_eq!(count, 7);

    // The GraphIK environments, in file order, with our robots.
    let graphik = dir.join("graphik-envs-v1.json");
    let envs = load_any(&graphik, Some(&robots_dir())).unwrap();
    assert_eq!(envs.len(), 9);
    assert_eq!(envs[0].name, "ur10/octahedron");
    assert!(envs.iter().all(|s| s.random_goals
        == Some(RandomGoals {
            count: 100,
            seed: 0
        })));
    assert!(envs[0].chain.source_dir.as_deref() == Some(robots_dir().as_path()));
    // Our scenes are these, shifted up to the first joint.
    for s in &envs {
        let (robot, env) = s.name.split_once('/').unwrap();
        let ours = Scene::load(scenes_dir().join(format!("{robot}-{env}.toml"))).unwrap();
        let h = ROBOTS.iter().find(|r| r.0 == robot).unwrap().1;
        assert_eq!(ours.obstacles.len(), s.obstacles.len());
        for (a, b) in ours.obstacles.iter().zip(&s.obstacles) {
            let (
                Obstacle::Sphere {
                    center: ca,
                    radius: ra,
                },
                Obstacle::Sphere {
                    center: cb,
                    radius: rb,
                },
            ) = (a, b)
            else {
                panic!()
            };
            assert!(
                (ca - cb - Vector3::new(0.0, 0.0, h)).norm() < 1e-5,
                "{}",
                s.name
            );
            assert_eq!(ra, rb);
        }
        let q = vec![0.3; ours.chain.dof()];
        let (a, b) = (
            world_capsules(&ours.chain, &q),
            world_capsules(&s.chain, &q),
        );
        assert_eq!(a.len(), b.len(), "{}", s.name);
        for ((a0, a1, ar), (b0, b1, br)) in a.iter().zip(&b) {
            assert!((a0 - b0).norm() < 1e-12 && (a1 - b1).norm() < 1e-12 && ar == br);
        }
    }

    // At the base link, as given, the iiwa and the Panda octahedra leave
    // nothing free (the file's own notes), with the shared robots.
    let at_base = load_reference(&graphik, None).unwrap();
    for name in ["iiwa14/octahedron", "panda/octahedron"] {
        let s = at_base.iter().find(|s| s.name == name).unwrap();
        assert_eq!(free_fraction(s, 2000), 0.0, "{name}");
    }

    // A robot file that is nowhere.
    let tmp = common::scratch("ref");
    std::fs::create_dir_all(&tmp).unwrap();
    let f = tmp.join("r.json");
    std::fs::write(
        &f,
        r#"{"format": "spheres-v1", "scenes": {"x": {"robot_urdf": "gone.urdf", "base_link": "a", "tip_link": "b", "spheres": []}}}"#,
    )
    .unwrap();
    let m = load_reference(&f, None).unwrap_err().to_string();
    assert_has(&m, &["scenes[\"x\"].robot_urdf", "gone.urdf"]);
    std::fs::remove_dir_all(&tmp).ok();
}

// ---------------------------------------------------------------------------
// Bundled robots against the published models

fn fk_agrees(ours: &Chain, theirs: &Chain, name: &str) {
    assert_eq!(ours.dof(), theirs.dof(), "{name}: dof");
    for (a, b) in ours.joints.iter().zip(&theirs.joints) {
        assert_eq!(a.name, b.name, "{name}: joint names");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..500 {
        let q: Vec<f64> = if k == 0 {
            vec![0.0; ours.dof()]
        } else {
            (0..ours.dof())
                .map(|_| rng.random_range(-3.2..3.2))
                .collect()
        };
        let a = ours.fk(&q);
        let b = theirs.fk(&q);
        let dp = (a.translation.vector - b.translation.vector).norm();
        let dr = a.rotation.angle_to(&b.rotation);
        worst = (worst.0.max(dp), worst.1.max(dr));
    }
    println!(
        "{name}: worst FK difference {:.1e} m, {:.1e} rad",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-9 && worst.1 < 1e-9, "{name}: {worst:?}");
}

#[test]
fn bundled_ur10_matches_ur_description() {
    let ours = Chain::from_urdf_file(robots_dir().join("ur10.urdf"), "world", "ee_link").unwrap();
    let limits: Vec<(f64, f64)> = ours
        .joints
        .iter()
        .map(|j| j.limits.map(|l| (l.lower, l.upper)).unwrap())
        .collect();
    let tau = std::f64::consts::TAU;
    let pi = std::f64::consts::PI;
    for (i, (lo, hi)) in limits.iter().enumerate() {
        let w = if i == 2 { pi } else { tau };
        assert!(
            (lo + w).abs() < 1e-10 && (hi - w).abs() < 1e-10,
            "joint {i}"
        );
    }
}

#[test]
#[ignore = "needs ../shared"]
fn bundled_ur10_fk_matches_ur_description() {
    for tip in ["ee_link", "tool0", "wrist_2_link"] {
        let ours = Chain::from_urdf_file(robots_dir().join("ur10.urdf"), "world", tip).unwrap();
        let theirs = common::shared_arm("ur10.urdf", "world", tip);
        fk_agrees(&ours, &theirs, &format!("ur10 → {tip}"));
    }
}

#[test]
fn bundled_iiwa14_matches_kuka_description() {
    let ours =
        Chain::from_urdf_file(robots_dir().join("iiwa14.urdf"), "base_link", "tool0").unwrap();
    let deg = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0];
    for (j, d) in ours.joints.iter().zip(deg) {
        let l = j.limits.unwrap();
        assert!((l.upper - f64::to_radians(d)).abs() < 1e-10 && (l.lower + l.upper).abs() < 1e-12);
    }
    assert!((ours.reach() - (0.36 + 0.42 + 0.40 + 0.126)).abs() < 1e-6);
}

#[test]
#[ignore = "needs ../shared"]
fn bundled_iiwa14_fk_matches_kuka_description() {
    let ours =
        Chain::from_urdf_file(robots_dir().join("iiwa14.urdf"), "base_link", "tool0").unwrap();
    let theirs = common::shared_arm("iiwa14.urdf", "base_link", "tool0");
    fk_agrees(&ours, &theirs, "iiwa14 → tool0");
}

#[test]
fn bundled_panda_matches_franka_description() {
    let ours = Chain::from_urdf_file(
        robots_dir().join("panda.urdf"),
        "panda_link0",
        "panda_link8",
    )
    .unwrap();
    let want = [
        (-2.8973, 2.8973),
        (-1.7628, 1.7628),
        (-2.8973, 2.8973),
        (-3.0718, -0.0698),
        (-2.8973, 2.8973),
        (-0.0175, 3.7525),
        (-2.8973, 2.8973),
    ];
    for (j, (lo, hi)) in ours.joints.iter().zip(want) {
        let l = j.limits.unwrap();
        assert_eq!((l.lower, l.upper), (lo, hi), "{}", j.name);
    }
}

#[test]
#[ignore = "needs ../shared"]
fn bundled_panda_fk_and_limits_match_franka_description() {
    let ours = Chain::from_urdf_file(
        robots_dir().join("panda.urdf"),
        "panda_link0",
        "panda_link8",
    )
    .unwrap();
    let theirs = common::shared_arm("panda.urdf", "panda_link0", "panda_link8");
    fk_agrees(&ours, &theirs, "panda → panda_link8");
    for (a, b) in ours.joints.iter().zip(&theirs.joints) {
        assert_eq!(a.limits, b.limits, "{}", a.name);
    }
}

// ---------------------------------------------------------------------------
// Covering spheres

fn covered(balls: &[(Point3<f64>, f64)], p: &Point3<f64>) -> bool {
    balls.iter().any(|(c, r)| (p - c).norm() <= r + 1e-12)
}

#[test]
fn covering_spheres_contain_the_box() {
    let boxes = [
        (
            Vector3::new(0.4, 0.6, 0.02),
            UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0),
        ),
        (Vector3::new(0.05, 0.05, 0.05), UnitQuaternion::identity()),
        (
            Vector3::new(1.0, 1.0, 1.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
        ),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (half, rotation) in boxes {
        let center = Point3::new(0.5, -0.2, 0.3);
        let o = Obstacle::Box {
            center,
            half_extents: half,
            rotation,
        };
        for max_radius in [0.05, 0.1, 0.3, 1e-4, 0.0] {
            let balls = o.covering_spheres(max_radius);
            assert_eq!(balls, o.covering_spheres(max_radius), "deterministic");
            assert!(balls.len() <= edmik::obstacle::MAX_COVERING_SPHERES);
            if max_radius >= 0.05 && 2 * balls.len() < edmik::obstacle::MAX_COVERING_SPHERES {
                assert!(balls.iter().all(|b| b.1 <= max_radius + 1e-12));
            }
            let mut points: Vec<Vector3<f64>> = Vec::new();
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        points.push(half.component_mul(&Vector3::new(sx, sy, sz)));
                    }
                }
            }
            for _ in 0..1000 {
                let u = Vector3::from_fn(|_, _| rng.random_range(-1.0..=1.0));
                points.push(half.component_mul(&u));
            }
            for p in points {
                let p = center + rotation * p;
                assert!(covered(&balls, &p), "{p} outside, max radius {max_radius}");
            }
        }
    }
    // A 1.2 × 0.8 table top at 0.1: about 60 balls, none above 0.1.
    let table = Obstacle::Box {
        center: Point3::origin(),
        half_extents: Vector3::new(0.6, 0.4, 0.02),
        rotation: UnitQuaternion::identity(),
    };
    let n = table.covering_spheres(0.1).len();
    assert!((20..=100).contains(&n), "{n} balls");
}

#[test]
fn covering_spheres_contain_the_capsule() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let cases = [
        (Point3::new(0.0, 0.0, 0.0), Point3::new(0.3, 0.4, 1.2), 0.05),
        (Point3::new(1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.2), 0.4),
        (Point3::new(1.0, 2.0, 3.0), Point3::new(1.0, 2.0, 3.0), 0.2),
    ];
    for (a, b, radius) in cases {
        let o = Obstacle::Capsule { a, b, radius };
        for max_radius in [0.06, 0.2, 1.0, 0.0] {
            let balls = o.covering_spheres(max_radius);
            assert_eq!(balls, o.covering_spheres(max_radius));
            let cap = max_radius.max(radius * 1.25f64.sqrt());
            if max_radius > 0.0 {
                assert!(balls.iter().all(|&(_, r)| r <= cap + 1e-12));
            }
            let lo = a.coords.inf(&b.coords) - Vector3::repeat(radius);
            let hi = a.coords.sup(&b.coords) + Vector3::repeat(radius);
            let mut n = 0;
            while n < 1000 {
                let p = Point3::from(Vector3::from_fn(|i, _| rng.random_range(lo[i]..=hi[i])));
                let d = point_segment(&p, &a, &b);
                if d > radius {
                    continue;
                }
                // Push half of them to the surface.
                let p = if n % 2 == 0 && d > 0.0 {
                    let ab = b - a;
                    let t = if ab.norm() > 0.0 {
                        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let foot = a + ab * t;
                    foot + (p - foot) * (radius / d)
                } else {
                    p
                };
                assert!(covered(&balls, &p), "{p} outside, max radius {max_radius}");
                n += 1;
            }
        }
    }
    // A sphere is itself.
    let s = Obstacle::Sphere {
        center: Point3::new(1.0, 2.0, 3.0),
        radius: 0.5,
    };
    assert_eq!(
        s.covering_spheres(0.1),
        vec![(Point3::new(1.0, 2.0, 3.0), 0.5)]
    );
}

#[test]
fn goal_queries_are_read_with_their_defaults() {
    let text = r#"
[robot]
urdf = "robots/ur10.urdf"
base = "world"
tip = "tool0"
[options]
prefer = "clearance"
clearance_slack = 0.001
tolerance = { position = 1e-4 }
[[goals]]
position = [0.6, 0.2, 0.4]
direction = [0, 0, -1]
[[goals]]
position = [0.6, 0.2, 0.4]
rpy = [3.14, 0, 0]
tolerance = { position_box = [0.01, 0.01, 0.002], free_axis = 0.01 }
prefer = "nearest"
reference = [0, -1, 1, 0, 1, 0]
consistency = 0.5
solutions = 4
min_separation = 0.3
"#;
    let s = Scene::from_str_as(text, SceneFormat::Toml, "q.toml", &scenes_dir()).unwrap();
    assert!(
        matches!(s.goals[0], Goal::Aim { .. }),
        "direction goals for arms"
    );
    assert_eq!(s.options.prefer, edmik::Prefer::Clearance);
    assert_eq!(s.options.clearance_slack, 0.001);
    assert_eq!(
        s.options.tolerance.position,
        edmik::PositionTolerance::Ball(1e-4)
    );
    assert_eq!(s.query(0), edmik::scene::GoalQuery::default());
    let q = s.query(1);
    assert_eq!(
        q.tolerance.unwrap().position,
        edmik::PositionTolerance::Box([0.01, 0.01, 0.002])
    );
    assert_eq!(
        q.tolerance.unwrap().orientation,
        edmik::OrientationTolerance::FreeAxis { within: 0.01 }
    );
    assert_eq!(q.prefer, Some(edmik::Prefer::Nearest));
    assert_eq!(
        q.reference.as_deref(),
        Some(&[0.0, -1.0, 1.0, 0.0, 1.0, 0.0][..])
    );
    assert_eq!(q.consistency, Some(vec![0.5]));
    assert_eq!((q.solutions, q.min_separation), (4, 0.3));
    // The goal's query over the scene's options.
    let o = q.options(&s.options.options(edmik::Options::default()));
    assert_eq!(o.prefer, edmik::Prefer::Nearest);
    assert_eq!(o.clearance_slack, 0.001);
    assert_eq!(o.consistency, Some(vec![0.5]));
}

// ---------------------------------------------------------------------------
// Paths

/// The pose of goal `g`, which must be a full pose.
fn pose_of(g: &Goal) -> Isometry3<f64> {
    match g {
        Goal::Pose(p) => *p,
        other => panic!("not a pose: {other:?}"),
    }
}

#[test]
fn paths_are_read_as_lines_waypoints_and_from_the_start() {
    let q0 = [0.3, -1.2, 1.4, -1.8, -1.5, 0.2];
    let text = with_ur10(&format!(
        r#"
[options]
tolerance = {{ position = 1e-4 }}

[[paths]]
name = "line"
from = {{ position = [0.5, 0.0, 0.3], rpy = [3.14159, 0, 0] }}
to = {{ position = [0.5, 0.2, 0.3], rpy = [3.14159, 0, 0] }}
step = 0.01
turn = 0.05
tolerance = {{ position = 1e-3, orientation = 1e-2 }}
max_joint_step = [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
jump_factor = 0
refinements = 3
start_candidates = 2
start_separation = 0.25

[[paths]]
waypoints = [
  {{ position = [0.5, 0.0, 0.3] }},
  {{ position = [0.5, 0.1, 0.3] }},
  {{ position = [0.4, 0.1, 0.3] }},
]

[[paths]]
name = "up"
start = {q0:?}
to = {{ position = [0.6, 0.1, 0.5], quaternion = [0, 1, 0, 0] }}
max_joint_step = 0.05
"#
    ));
    let s = Scene::from_toml_str(&text, "paths.toml", &scenes_dir()).unwrap();
    assert_eq!(s.paths.len(), 3);
    // A line: 20 cm at 1 cm, both ends included, the orientation held.
    let line = &s.paths[0];
    assert_eq!(line.name, "line");
    assert_eq!(line.waypoints.len(), 21);
    let first = pose_of(&line.waypoints[0]);
    let last = pose_of(&line.waypoints[20]);
    assert!((first.translation.vector - Vector3::new(0.5, 0.0, 0.3)).norm() < 1e-12);
    assert!((last.translation.vector - Vector3::new(0.5, 0.2, 0.3)).norm() < 1e-12);
    let gap = (pose_of(&line.waypoints[1]).translation.vector - first.translation.vector).norm();
    assert!((gap - 0.01).abs() < 1e-12, "{gap}");
    assert!(first.rotation.angle_to(&last.rotation) < 1e-12);
    assert_eq!(line.start, None);
    let t = line.tolerance.expect("its own tolerance");
    assert_eq!(t.position, edmik::PositionTolerance::Ball(1e-3));
    assert_eq!(t.orientation, edmik::OrientationTolerance::Angle(1e-2));
    assert_eq!(
        line.settings,
        edmik::PathSettings {
            max_joint_step: vec![0.1, 0.1, 0.1, 0.2, 0.2, 0.2],
            jump_factor: 0.0,
            refinements: 3,
            start_candidates: 2,
            start_separation: 0.25,
        }
    );
    // The path's tolerance over the scene's.
    let o = line.options(&s.options.options(edmik::Options::default()));
    assert_eq!(o.tolerance, t);
    // Explicit waypoints, position-only, as written; defaults elsewhere.
    let explicit = &s.paths[1];
    assert_eq!(explicit.name, "path-1");
    assert_eq!(
        explicit.waypoints,
        vec![
            Goal::Position(Point3::new(0.5, 0.0, 0.3)),
            Goal::Position(Point3::new(0.5, 0.1, 0.3)),
            Goal::Position(Point3::new(0.4, 0.1, 0.3)),
        ]
    );
    assert_eq!(explicit.settings, edmik::PathSettings::default());
    assert_eq!(explicit.tolerance, None);
    let o = explicit.options(&s.options.options(edmik::Options::default()));
    assert_eq!(o.tolerance.position, edmik::PositionTolerance::Ball(1e-4));
    // `from` left out: the line starts at the tool pose of `start`, 1 mm
    // and 0.01 rad a step by default.
    let up = &s.paths[2];
    assert_eq!(up.start.as_deref(), Some(&q0[..]));
    assert_eq!(up.settings.max_joint_step, vec![0.05]);
    let tip = s.chain.fk(&q0);
    let a = pose_of(&up.waypoints[0]);
    assert!((a.translation.vector - tip.translation.vector).norm() < 1e-12);
    assert!(a.rotation.angle_to(&tip.rotation) < 1e-12);
    let b = pose_of(up.waypoints.last().unwrap());
    assert!((b.translation.vector - Vector3::new(0.6, 0.1, 0.5)).norm() < 1e-12);
    let half_turn_about_y =
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
    assert!(b.rotation.angle_to(&half_turn_about_y) < 1e-12);
    let length = (b.translation.vector - a.translation.vector).norm();
    let turn = a.rotation.angle_to(&b.rotation);
    let pieces = ((length / 0.001).max(turn / 0.01) - 1e-9).ceil() as usize;
    assert_eq!(up.waypoints.len(), pieces + 1, "{length} m, {turn} rad");
    // The same in JSON.
    let json = r#"{"robot": {"urdf": "robots/ur10.urdf", "base": "world", "tip": "ee_link"},
      "paths": [{"to": {"position": [0.5, 0.0, 0.3]}, "from": {"position": [0.5, 0.0, 0.2]},
                 "step": 0.02}]}"#;
    let j = Scene::from_json_str(json, "paths.json", &scenes_dir()).unwrap();
    assert_eq!(j.paths[0].waypoints.len(), 6);
    assert!(matches!(j.paths[0].waypoints[3], Goal::Position(_)));
}

#[test]
fn the_bundled_path_scene_holds_a_20_cm_line() {
    let s = Scene::load(scenes_dir().join("ur10-path.toml")).unwrap();
    assert_eq!(s.paths.len(), 1);
    let p = &s.paths[0];
    assert_eq!(p.name, "down-20cm");
    assert_eq!(p.waypoints.len(), 201);
    let (a, b) = (pose_of(&p.waypoints[0]), pose_of(&p.waypoints[200]));
    assert!(((a.translation.vector - b.translation.vector).norm() - 0.2).abs() < 1e-12);
    assert_eq!(p.start.as_ref().map(Vec::len), Some(s.chain.dof()));
    assert!(!s.obstacles.is_empty() && s.options.margin > 0.0);
}

#[test]
fn path_errors_name_the_path_and_the_field() {
    let good = "[[paths]]\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n";
    let line = "from = { position = [0.5, 0, 0.3] }\nto = { position = [0.5, 0.1, 0.3] }\n";
    // A step of 0, or negative, on the second path.
    assert_eq!(
        err(&with_ur10(&format!("{good}[[paths]]\n{line}step = 0\n"))),
        "paths[1].step: must be positive and at most 1000000 m, got 0"
    );
    assert_has(
        &err(&with_ur10(&format!(
            "{good}[[paths]]\n{line}step = -0.001\n"
        ))),
        &["paths[1].step", "positive", "-0.001"],
    );
    assert_has(
        &err(&with_ur10(&format!("[[paths]]\n{line}turn = 0\n"))),
        &["paths[0].turn", "positive"],
    );
    // A waypoint without its position, in TOML and in JSON.
    assert_has(
        &err(&with_ur10(
            "[[paths]]\nwaypoints = [{ position = [0.5, 0, 0.3] }, { rpy = [0, 0, 0] }]\n",
        )),
        &["paths[0].waypoints[1]", "missing field `position`"],
    );
    assert_has(
        &err_as(
            r#"{"robot": {"builtin": "planar-3"}, "paths": [{"waypoints": [{"heading": 1}]}]}"#,
            SceneFormat::Json,
        ),
        &["paths[0].waypoints[0]", "missing field `position`"],
    );
    // A start that is not one angle per joint.
    assert_eq!(
        err(&with_ur10(&format!(
            "[[paths]]\nstart = [0, 0, 0, 0, 0]\n{line}"
        ))),
        "paths[0].start: 5 values given, the robot has 6 joints"
    );
    // Unknown fields, in the path and in a pose.
    assert_has(
        &err(&with_ur10(&format!("[[paths]]\n{line}speed = 1\n"))),
        &["paths[0].speed", "unknown field"],
    );
    assert_has(
        &err(&with_ur10(
            "[[paths]]\nwaypoints = [{ position = [0.5, 0, 0.3], prefer = \"fast\" }]\n",
        )),
        &["paths[0].waypoints[0].prefer", "unknown field"],
    );
    // Missing and conflicting parts.
    let cases: &[(&str, &[&str])] = &[
        (
            "[[paths]]\nname = \"x\"\n",
            &["paths[0]", "`to`", "`waypoints`"],
        ),
        (
            "[[paths]]\nto = { position = [0.5, 0, 0.3] }\n",
            &["paths[0].from", "missing", "start"],
        ),
        (
            "[[paths]]\nfrom = { position = [0.5, 0, 0.3] }\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].from", "only for a line"],
        ),
        (
            "[[paths]]\nto = { position = [0.5, 0, 0.3] }\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0]", "both"],
        ),
        (
            "[[paths]]\nwaypoints = []\n",
            &["paths[0].waypoints", "empty"],
        ),
        (
            "[[paths]]\nwaypoints = [{ position = [0.5, 0, 0.3] }, { position = [0.5, 0, 0.3], rpy = [0, 0, 0] }]\n",
            &["paths[0].waypoints[1]", "one kind"],
        ),
        (
            "[[paths]]\nfrom = { position = [0.5, 0, 0.3] }\nto = { position = [0.5, 0.1, 0.3], rpy = [0, 0, 0] }\n",
            &["paths[0].from", "same orientation"],
        ),
        (
            "[[paths]]\nfrom = { position = [0.5, 0, 0.3], direction = [0, 0, 1] }\nto = { position = [0.5, 0.1, 0.3], direction = [0, 0, 1] }\n",
            &["paths[0].to", "waypoints"],
        ),
        (
            "[[paths]]\nwaypoints = [{ position = [0.5, 0, 0.3], heading = 1 }]\n",
            &["paths[0].waypoints[0].heading", "not for"],
        ),
        (
            "[[paths]]\nfrom = { position = [0, 0, 0] }\nto = { position = [100, 0, 0] }\nstep = 0.00001\n",
            &["paths[0]", "more than a million"],
        ),
        (
            "[[paths]]\nmax_joint_step = [0.1, 0.1]\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].max_joint_step", "2 values", "6"],
        ),
        (
            "[[paths]]\nmax_joint_step = [0.1, 0.1, 0.1, 0, 0.1, 0.1]\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].max_joint_step[3]", "positive"],
        ),
        (
            "[[paths]]\njump_factor = -1\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].jump_factor", "≥ 0"],
        ),
        (
            "[[paths]]\nrefinements = 31\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].refinements", "30"],
        ),
        (
            "[[paths]]\nstart_candidates = 0\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].start_candidates", "at least 1"],
        ),
        (
            "[[paths]]\ntolerance = { position = 0 }\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].tolerance.position", "positive"],
        ),
        (
            "[[paths]]\nstart = [0, 0, nan, 0, 0, 0]\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[0].start[2]", "finite"],
        ),
        (
            "[[paths]]\nname = \"a\"\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n[[paths]]\nname = \"a\"\nwaypoints = [{ position = [0.5, 0, 0.3] }]\n",
            &["paths[1].name", "paths[0]"],
        ),
    ];
    for (text, parts) in cases {
        assert_has(&err(&with_ur10(text)), parts);
    }
}

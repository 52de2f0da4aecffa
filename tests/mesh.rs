//! URDF collision meshes: read when the chain is built (STL, OBJ, COLLADA),
//! kept as scaled convex hulls that reach the collision model, and dropped
//! with a warning naming the link, the file and why when they cannot be
//! used. Fixtures: tests/data/meshes/ (urdf/fixtures.urdf puts each mesh on
//! a link of its own, 3 m apart along x at zero).

use std::path::{Path, PathBuf};

use edmik::collision::{CollisionModel, CollisionSettings};
use edmik::nalgebra::{Isometry3, Point3};
use edmik::robot::MeshWarning;
use edmik::{Body, Chain, Config, Obstacle, Scene, Shape, Solver};

fn meshes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes")
}

fn fixtures() -> Chain {
    Chain::from_urdf_file(meshes().join("urdf/fixtures.urdf"), "base", "tip").unwrap()
}

fn link<'a>(chain: &'a Chain, name: &str) -> &'a edmik::Link {
    &chain.links[chain.link_index(name).unwrap()]
}

/// The hull points of the single collider of `name`.
fn hull<'a>(chain: &'a Chain, name: &str) -> &'a [[f64; 3]] {
    match &link(chain, name).colliders[..] {
        [c] => match &c.shape {
            Shape::Hull { points } => points,
            other => panic!("{name}: {other:?}"),
        },
        other => panic!("{name}: {other:?}"),
    }
}

/// Whether `points` are `expected` in some order, each coordinate within
/// 1e-6 (the files hold f32).
fn assert_same_points(points: &[[f64; 3]], expected: &[[f64; 3]]) {
    assert_eq!(points.len(), expected.len(), "{points:?}");
    for e in expected {
        assert!(
            points
                .iter()
                .any(|p| p.iter().zip(e).all(|(a, b)| (a - b).abs() < 1e-6)),
            "{e:?} not among {points:?}"
        );
    }
}

/// Corners of the box `[-h, h]` (per axis).
fn corners(h: [f64; 3]) -> Vec<[f64; 3]> {
    (0..8)
        .map(|i| {
            let s = |bit: usize, k: usize| if i & bit == 0 { -h[k] } else { h[k] };
            [s(1, 0), s(2, 1), s(4, 2)]
        })
        .collect()
}

/// Clearance between `ball` and the link `name` alone (every other link's
/// geometry removed) at the zero configuration.
fn clearance_of(chain: &Chain, name: &str, ball: Obstacle) -> f64 {
    let mut only = chain.clone();
    for l in &mut only.links {
        if l.name != name {
            l.colliders.clear();
        }
    }
    let model = CollisionModel::new(&only, &[ball], &CollisionSettings::default());
    let mut frames = vec![Isometry3::identity(); only.dof() + 1];
    only.body_frames(&vec![0.0; only.dof()], &mut frames);
    let c = model.clearance(&only, &frames).unwrap();
    assert_eq!(c.link, only.link_index(name).unwrap());
    c.distance
}

fn ball(x: f64, y: f64, z: f64) -> Obstacle {
    Obstacle::Sphere {
        center: Point3::new(x, y, z),
        radius: 0.1,
    }
}

#[test]
fn a_collada_mesh_is_a_scaled_hull_when_the_chain_is_built() {
    let chain = fixtures();
    // cube.dae: the cube [-0.5, 0.5]³, scale 1 2 0.5, relative to the URDF.
    assert_same_points(hull(&chain, "cube_dae"), &corners([0.5, 1.0, 0.25]));
    // Its top face is 0.25 above the link origin (x = 0).
    let d = clearance_of(&chain, "cube_dae", ball(0.0, 0.0, 1.0));
    assert!((d - 0.65).abs() < 1e-6, "{d}");
}

#[test]
fn a_collada_unit_is_applied() {
    // cube_cm.dae: the cube [-50, 50]³ in centimetres.
    let chain = fixtures();
    assert_same_points(hull(&chain, "cube_cm_dae"), &corners([0.5; 3]));
    let d = clearance_of(&chain, "cube_cm_dae", ball(12.0, 0.0, 1.0));
    assert!((d - 0.4).abs() < 1e-6, "{d}");
}

#[test]
fn ascii_and_binary_stl_meshes_are_scaled_hulls() {
    let chain = fixtures();
    let tetrahedron = [
        [0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0],
        [0.0, 0.5, 0.0],
        [0.0, 0.0, 0.5],
    ];
    // Found through package:// from an ancestor of the URDF's directory.
    assert_same_points(hull(&chain, "tetra_stl"), &tetrahedron);
    assert_same_points(hull(&chain, "tetra_binary_stl"), &tetrahedron);
    // The apex (0, 0, 0.5) is nearest to a ball above it.
    let d = clearance_of(&chain, "tetra_stl", ball(3.0, 0.0, 1.0));
    assert!((d - 0.4).abs() < 1e-6, "{d}");
    let d = clearance_of(&chain, "tetra_binary_stl", ball(6.0, 0.0, 1.0));
    assert!((d - 0.4).abs() < 1e-6, "{d}");
}

#[test]
fn an_obj_mesh_is_the_hull_of_its_vertices() {
    let chain = fixtures();
    // box.obj: the box ±1 × ±2 × ±3 and a vertex inside it, which the hull
    // leaves out; scale 0.5 0.25 0.1.
    assert_same_points(hull(&chain, "box_obj"), &corners([0.5, 0.5, 3.0 * 0.1]));
    let d = clearance_of(&chain, "box_obj", ball(9.0, 0.0, 1.0));
    assert!((d - 0.6).abs() < 1e-6, "{d}");
}

#[test]
fn unusable_meshes_are_dropped_with_a_warning_and_the_chain_loads() {
    let chain = fixtures();
    let expected = [
        (
            "box_and_missing",
            "package://nowhere/meshes/missing.stl",
            "not found",
        ),
        ("garbage_stl", "../garbage.stl", "could not be parsed"),
        ("garbage_dae", "../garbage.dae", "could not be parsed"),
        ("flat_stl", "../flat.stl", "spans no volume"),
        ("ply", "../cube.ply", "is not STL, OBJ or COLLADA"),
    ];
    let got: Vec<(&str, &str)> = chain
        .mesh_warnings
        .iter()
        .map(|w| (w.link.as_str(), w.filename.as_str()))
        .collect();
    let want: Vec<(&str, &str)> = expected.iter().map(|&(l, f, _)| (l, f)).collect();
    assert_eq!(got, want);
    for (w, (name, file, why)) in chain.mesh_warnings.iter().zip(expected) {
        assert!(w.reason.contains(why), "{w}");
        let text = w.to_string();
        assert!(text.contains(&format!("`{name}`")), "{text}");
        assert!(text.contains(file), "{text}");
        if name != "box_and_missing" {
            assert!(link(&chain, name).colliders.is_empty(), "{name}");
        }
    }
    // The missing mesh says where it was looked for.
    let missing = &chain.mesh_warnings[0].reason;
    assert!(
        missing.contains("nowhere/meshes/missing.stl") && missing.contains("meshes/missing.stl"),
        "{missing}"
    );
    // The link's other collider stays.
    assert!(matches!(
        link(&chain, "box_and_missing").colliders[..],
        [edmik::Collider {
            shape: Shape::Box { .. },
            ..
        }]
    ));
}

#[test]
fn a_solver_repeats_the_mesh_warnings_before_its_fallbacks() {
    let chain = fixtures();
    let mesh: Vec<String> = chain.mesh_warnings.iter().map(|w| w.to_string()).collect();
    let mut solver =
        Solver::with_obstacles(chain.clone(), &[ball(1.5, 0.0, 0.0)], Config::default()).unwrap();
    let warnings = solver.warnings().to_vec();
    assert_eq!(warnings.len(), mesh.len() + 1, "{warnings:#?}");
    assert_eq!(warnings[..mesh.len()], mesh[..]);
    let fallback = &warnings[mesh.len()];
    assert!(
        fallback.ends_with("base, garbage_stl, garbage_dae, flat_stl, ply, tip"),
        "{fallback}"
    );

    // The hull reaches the solver's collision model: 0.5 from the cube's
    // side at zero, 1 (its y half-extent) once the cube has turned a
    // quarter.
    let cube = chain.link_index("cube_dae").unwrap();
    let mut q = vec![0.0; chain.dof()];
    let c = solver.clearance(&q).unwrap();
    assert_eq!((c.link, c.other), (cube, Body::Obstacle(0)));
    assert!((c.distance - 0.9).abs() < 1e-6, "{c:?}");
    q[0] = std::f64::consts::FRAC_PI_2;
    let c = solver.clearance(&q).unwrap();
    assert_eq!(c.link, cube);
    assert!((c.distance - 0.4).abs() < 1e-6, "{c:?}");

    // Without collision checks the meshes do not matter, and nothing warns.
    let free = Solver::new(chain, Config::default()).unwrap();
    assert!(free.warnings().is_empty(), "{:?}", free.warnings());
}

fn one_mesh(filename: &str) -> String {
    format!(
        r#"<robot name="one">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="{filename}"/></geometry></collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#
    )
}

#[test]
fn urdf_text_reads_absolute_file_and_relative_paths() {
    let dae = meshes().join("cube.dae").display().to_string();
    for name in [dae.clone(), format!("file://{dae}")] {
        let chain = Chain::from_urdf_text(&one_mesh(&name), "base", "arm", "<string>").unwrap();
        assert!(chain.mesh_warnings.is_empty(), "{:?}", chain.mesh_warnings);
        assert_same_points(hull(&chain, "arm"), &corners([0.5; 3]));
    }
    // Relative to the current directory (cargo runs tests in the crate's).
    let rel = "tests/data/meshes/box.obj";
    let chain = Chain::from_urdf_text(&one_mesh(rel), "base", "arm", "<string>").unwrap();
    assert_same_points(hull(&chain, "arm"), &corners([1.0, 2.0, 3.0]));

    // package:// needs the URDF's directory.
    let pkg = "package://meshes/cube.dae";
    let chain = Chain::from_urdf_text(&one_mesh(pkg), "base", "arm", "<string>").unwrap();
    assert!(link(&chain, "arm").colliders.is_empty());
    let [
        MeshWarning {
            link,
            filename,
            reason,
        },
    ] = &chain.mesh_warnings[..]
    else {
        panic!("{:?}", chain.mesh_warnings);
    };
    assert_eq!((link.as_str(), filename.as_str()), ("arm", pkg));
    assert!(reason.contains("not found"), "{reason}");
}

#[test]
fn a_scene_that_replaces_a_links_geometry_drops_its_mesh_warnings() {
    let toml = r#"
[robot]
urdf = "fixtures.urdf"
base = "base"
tip = "tip"

[[robot.capsules]]
link = "garbage_stl"
a = [0.0, 0.0, 0.0]
b = [1.0, 0.0, 0.0]
radius = 0.1

[[goals]]
position = [20.0, 0.0, 0.0]
"#;
    let scene = Scene::from_toml_str(toml, "<test>", &meshes().join("urdf")).unwrap();
    let links: Vec<&str> = scene
        .chain
        .mesh_warnings
        .iter()
        .map(|w| w.link.as_str())
        .collect();
    assert_eq!(links, ["box_and_missing", "garbage_dae", "flat_stl", "ply"]);
}

#[test]
fn a_collada_index_past_its_positions_is_a_warning_not_a_crash() {
    // bad_index.dae: cube.dae with a triangle naming vertex 99 of 8, on which
    // mesh-loader 0.1 panics.
    let dae = meshes().join("bad_index.dae").display().to_string();
    let chain = Chain::from_urdf_text(&one_mesh(&dae), "base", "arm", "<string>").unwrap();
    assert!(link(&chain, "arm").colliders.is_empty());
    let [w] = &chain.mesh_warnings[..] else {
        panic!("{:?}", chain.mesh_warnings);
    };
    assert_eq!(w.filename, dae);
    assert!(w.reason.starts_with("could not be parsed"), "{w}");
}

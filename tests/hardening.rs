//! Regression tests for bad input, one a case, each named for its input:
//! every one once crashed edmik, answered wrongly or was accepted silently.
//! Each now gets an error naming the file and the field (or the joint or
//! link), a correct answer, or bounded resources.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use edmik::nalgebra::{Point3, UnitQuaternion, Vector3};
use edmik::{
    Chain, Config, Goal, Obstacle, Options, PositionTolerance, Scene, Solver, Status, Tolerance,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn edmik(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_edmik"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

/// The error of a TOML scene (robot: the project's UR10), which must name
/// the scene and contain every one of `words`.
fn scene_error(body: &str, words: &[&str]) {
    let text = format!(
        "[robot]\nurdf = \"robots/ur10.urdf\"\nbase = \"world\"\ntip = \"ee_link\"\n{body}"
    );
    let err = Scene::from_toml_str(&text, "bad.toml", &root().join("scenes"))
        .err()
        .unwrap_or_else(|| panic!("accepted:\n{text}"))
        .to_string();
    assert!(err.contains("bad.toml"), "{err}");
    for w in words {
        assert!(err.contains(w), "{w:?} not in {err}");
    }
}

/// The error of a URDF text, which must name the file and contain `words`.
fn urdf_error(urdf: &str, words: &[&str]) {
    let err = Chain::from_urdf_text(urdf, "base", "tip", "bad.urdf")
        .err()
        .unwrap_or_else(|| panic!("accepted:\n{urdf}"))
        .to_string();
    assert!(err.contains("bad.urdf"), "{err}");
    for w in words {
        assert!(err.contains(w), "{w:?} not in {err}");
    }
}

/// A two-joint URDF with `extra` inside `<robot>` and `joint2` as its
/// second joint's body.
fn urdf(extra: &str, joint2: &str) -> String {
    format!(
        r#"<robot name="t">
  <link name="base"/><link name="mid"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="mid"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="mid"/><child link="tip"/>{joint2}</joint>
  {extra}
</robot>"#
    )
}

const J2: &str = r#"<origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

#[test]
fn the_two_joint_urdf_of_these_tests_loads() {
    // The URDF the cases below break is itself good.
    let chain = Chain::from_urdf_text(&urdf("", J2), "base", "tip", "good.urdf").unwrap();
    assert_eq!(chain.dof(), 2);
}

#[test]
fn time_budget_ms_1e23_is_an_error() {
    scene_error(
        "[options]\ntime_budget_ms = 1e23\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["options.time_budget_ms", "at most"],
    );
}

#[test]
fn box_of_size_1e154_is_an_error() {
    scene_error(
        "[[obstacles]]\nshape = \"box\"\ncenter = [0, 0, -1.5]\nsize = [1e154, 1e154, 1]\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["obstacles[0].size[0]", "at most"],
    );
}

#[test]
fn box_of_size_1e10_is_an_error() {
    // It used to give a false collision with a slab far below the arm.
    scene_error(
        "[[obstacles]]\nshape = \"box\"\ncenter = [0, 0, -1.5]\nsize = [1e10, 1e10, 0.1]\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["obstacles[0].size[0]"],
    );
}

#[test]
fn capsule_obstacle_at_z_minus_1e155_is_an_error() {
    scene_error(
        "[[obstacles]]\nshape = \"capsule\"\na = [0, 0, -1e155]\nb = [0, 0, -1e155]\nradius = 0.1\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["obstacles[0].a", "within"],
    );
}

#[test]
fn robot_capsule_endpoint_at_1e155_is_an_error() {
    scene_error(
        "[[robot.capsules]]\nlink = \"forearm_link\"\na = [0, 0, 0]\nb = [1e155, 0, 0]\nradius = 0.05\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["robot.capsules[0].b"],
    );
}

#[test]
fn toml_position_with_four_numbers_is_an_error() {
    scene_error(
        "[[goals]]\nposition = [0.5, 0.2, 0.5, 9]",
        &["goals[0].position", "3 numbers, got 4"],
    );
}

#[test]
fn toml_center_with_six_numbers_is_an_error() {
    scene_error(
        "[[obstacles]]\ncenter = [1, 2, 3, 4, 5, 6]\nradius = 0.1\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["obstacles[0].center", "got 6"],
    );
}

#[test]
fn toml_quaternion_with_five_numbers_is_an_error() {
    scene_error(
        "[[goals]]\nposition = [0.5, 0.2, 0.5]\nquaternion = [0, 0, 0, 1, 0]",
        &["goals[0].quaternion", "4 numbers, got 5"],
    );
}

#[test]
fn json_position_with_four_numbers_names_the_field() {
    let text = r#"{"robot": {"builtin": "planar-3"}, "goals": [{"position": [1, 0.5, 0, 7]}]}"#;
    let err = Scene::from_json_str(text, "bad.json", &root())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.json") && err.contains("goals[0].position"),
        "{err}"
    );
}

#[test]
fn margin_1e308_is_an_error() {
    scene_error(
        "[options]\nmargin = 1e308\n[[goals]]\nposition = [0.5, 0.2, 0.5]",
        &["options.margin"],
    );
}

#[test]
fn urdf_joint_naming_an_undeclared_link_is_an_error() {
    let u = urdf(
        r#"<joint name="j3" type="fixed"><parent link="tip"/><child link="ghost"/></joint>"#,
        J2,
    );
    urdf_error(&u, &["j3", "ghost", "not declared"]);
}

#[test]
fn urdf_link_declared_twice_is_an_error() {
    urdf_error(
        &urdf(r#"<link name="mid"/>"#, J2),
        &["mid", "declared 2 times"],
    );
}

#[test]
fn urdf_link_with_two_parents_is_an_error() {
    let u = urdf(
        r#"<joint name="j3" type="fixed"><parent link="base"/><child link="tip"/></joint>"#,
        J2,
    );
    urdf_error(&u, &["tip", "two parent joints", "j2", "j3"]);
}

#[test]
fn urdf_cycle_back_to_the_root_is_an_error() {
    let u = urdf(
        r#"<joint name="j3" type="fixed"><parent link="tip"/><child link="base"/></joint>"#,
        J2,
    );
    urdf_error(&u, &["cycle"]);
}

#[test]
fn urdf_mimic_joint_is_an_error() {
    let j2 = format!(r#"{J2}<mimic joint="j1" multiplier="1"/>"#);
    urdf_error(&urdf("", &j2), &["j2", "mimic"]);
}

#[test]
fn urdf_revolute_joint_without_limit_is_an_error() {
    urdf_error(
        &urdf("", r#"<origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>"#),
        &["j2", "cannot move", "continuous"],
    );
}

#[test]
fn urdf_nan_in_a_joint_origin_is_an_error() {
    let j2 = J2.replace("0.3 0 0", "nan 0 0");
    urdf_error(&urdf("", &j2), &["j2", "origin", "finite"]);
}

#[test]
fn urdf_negative_collision_radius_is_an_error() {
    let u = urdf("", J2).replace(
        r#"<link name="tip"/>"#,
        r#"<link name="tip"><collision><geometry><sphere radius="-0.1"/></geometry></collision></link>"#,
    );
    urdf_error(&u, &["link `tip`", "radius"]);
}

#[test]
fn urdf_nan_collision_radius_is_an_error() {
    let u = urdf("", J2).replace(
        r#"<link name="tip"/>"#,
        r#"<link name="tip"><collision><geometry><cylinder radius="nan" length="0.2"/></geometry></collision></link>"#,
    );
    urdf_error(&u, &["link `tip`", "radius"]);
}

#[test]
fn urdf_negative_box_size_is_an_error() {
    let u = urdf("", J2).replace(
        r#"<link name="mid"/>"#,
        r#"<link name="mid"><collision><geometry><box size="0.1 -0.2 0.1"/></geometry></collision></link>"#,
    );
    urdf_error(&u, &["link `mid`", "box size"]);
}

#[test]
fn a_wrong_length_start_is_an_error_not_a_panic() {
    let chain = Chain::planar(3);
    let goal = Goal::reached_in_full(&chain, &[0.1, 0.2, 0.3]);
    let mut solver = Solver::new(chain, Config::default()).unwrap();
    let err = solver.solve_from(&goal, &[0.0; 2]).unwrap_err().to_string();
    assert!(
        err.contains("2 angles") && err.contains("3 joints"),
        "{err}"
    );
    let err = solver
        .track(&goal, &[0.0, f64::NAN, 0.0])
        .unwrap_err()
        .to_string();
    assert!(err.contains("angle 1"), "{err}");
}

#[test]
fn zero_attempts_bad_tolerances_and_wrong_lengths_are_errors() {
    let mut solver = Solver::new(Chain::planar(3), Config::default()).unwrap();
    let before = solver.options().clone();
    for bad in [
        Options {
            max_attempts: 0,
            ..Options::default()
        },
        Options {
            tolerance: Tolerance::new(-1.0, 0.1),
            ..Options::default()
        },
        Options {
            tolerance: Tolerance::new(0.1, f64::NAN),
            ..Options::default()
        },
        Options {
            tolerance: Tolerance {
                position: PositionTolerance::Box([0.1, 0.0, 0.1]),
                ..Tolerance::default()
            },
            ..Options::default()
        },
        Options {
            consistency: Some(vec![]),
            ..Options::default()
        },
        Options {
            consistency: Some(vec![0.1, 0.2]),
            ..Options::default()
        },
        Options {
            reference: Some(vec![0.0; 4]),
            ..Options::default()
        },
        Options {
            joint_weights: Some(vec![1.0, -1.0, 1.0]),
            ..Options::default()
        },
        Options {
            clearance_slack: f64::INFINITY,
            ..Options::default()
        },
    ] {
        assert!(solver.set_options(bad).is_err());
    }
    // The options in force stay.
    assert_eq!(solver.options(), &before);
}

#[test]
fn an_obstacle_of_size_1e154_is_rejected_by_the_solver() {
    let huge = Obstacle::Box {
        center: Point3::new(0.0, 0.0, -2.0),
        half_extents: Vector3::new(1e154, 1e154, 0.5),
        rotation: UnitQuaternion::identity(),
    };
    let err = Solver::with_obstacles(Chain::planar(3), &[huge], Config::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("obstacles[0].half_extents[0]"), "{err}");
}

#[test]
fn a_goal_off_a_planar_chains_plane_is_unreachable() {
    let mut solver = Solver::new(Chain::planar(3), Config::default()).unwrap();
    let sol = solver.solve(&Goal::position([1.0, 1.0, 0.5]).unwrap());
    assert_eq!(sol.status, Status::Unreachable { excess: 0.5 });
    // In the plane, the same point solves.
    let sol = solver.solve(&Goal::position([1.0, 1.0, 0.0]).unwrap());
    assert_eq!(sol.status, Status::Solved);
}

#[test]
fn a_4_km_robot_capsule_builds_a_small_graph() {
    // Samples along link capsules were spaced by the obstacles' size: a
    // 4 km capsule took 28 MB and 0.3 s, 866 km aborted allocating 4.4 GB.
    use edmik::graph::{Graph, MAX_CAPSULE_SAMPLES, Sphere};
    let path = root().join("scenes/ur10-cube.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let long = text.replacen(
        "[[obstacles]]",
        "[[robot.capsules]]\nlink = \"forearm_link\"\na = [0, 0, 0]\nb = [4000, 0, 0]\nradius = 0.05\n\n[[obstacles]]",
        1,
    );
    let graph = |text: &str| {
        let scene = Scene::from_toml_str(text, "cube.toml", &root().join("scenes")).unwrap();
        let spheres: Vec<Sphere> = scene
            .obstacles
            .iter()
            .flat_map(|o| edmik::obstacle::cover(o, 0.1, 24))
            .map(|(center, radius)| Sphere { center, radius })
            .collect();
        let g = Graph::new(
            &scene.chain,
            edmik::GoalKind::Pose,
            &spheres,
            &edmik::solver::GraphSettings::default(),
        );
        (g.bounds.len(), spheres.len())
    };
    let (short, spheres) = graph(&text);
    let (long, _) = graph(&long);
    assert!(
        long > short,
        "the long capsule adds bounds: {long} against {short}"
    );
    assert!(
        long <= short + (MAX_CAPSULE_SAMPLES + 1) * spheres,
        "{long} bounds against {short}"
    );
}

#[test]
fn ten_million_random_goals_are_drawn_lazily() {
    // `count = 10000000` once grew to 24 GB with --json: the goals are now
    // drawn as they are solved.
    let scene = Scene::load(root().join("scenes/iiwa14-free.toml")).unwrap();
    let solver = Solver::from_scene(&scene).unwrap();
    let t = std::time::Instant::now();
    let first: Vec<Goal> = edmik::eval::GoalDraws::new(&solver, 10_000_000, 1)
        .take(3)
        .map(|(_, g)| g)
        .collect();
    assert_eq!(first.len(), 3);
    assert!(t.elapsed().as_secs() < 5);
}

#[test]
fn a_closed_pipe_ends_the_cli_quietly() {
    // `edmik solve scenes/panda-table.toml | head -1` panicked with
    // "failed printing to stdout: Broken pipe".
    for args in [
        ["solve", "scenes/panda-table.toml"],
        ["batch", "scenes/panda-table.toml"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_edmik"))
            .args(args)
            .args(["--time-budget-ms", "0"])
            .current_dir(root())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        // The reader goes away after one line.
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!first.is_empty());
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(out.status.code(), Some(0), "{stderr}");
    }
}

#[test]
fn cli_time_budget_ms_1e22_is_bad_input() {
    let out = edmik(&[
        "solve",
        "--builtin",
        "planar-3",
        "--position",
        "1,1,0",
        "--time-budget-ms",
        "1e22",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("between 0 and 1000000000"), "{stderr}");
}

#[test]
fn cli_table_rows_foo_is_bad_input() {
    let out = edmik(&["table", "--rows", "foo"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("\"foo\"") && stderr.contains("planar-10"),
        "{stderr}"
    );
}

#[test]
fn cli_table_trials_0_is_bad_input() {
    let out = edmik(&["table", "--rows", "planar-10", "--trials", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn cli_table_outside_the_checkout_names_the_ur10_option() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let out = Command::new(env!("CARGO_BIN_EXE_edmik"))
        .args(["table", "--rows", "ur10", "--trials", "1"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--ur10"), "{stderr}");
}

#[test]
fn a_scene_with_no_collision_free_configuration_says_so_in_its_json() {
    // The Panda in the bundled octahedron: no goal can be drawn.
    let out = edmik(&["solve", "scenes/panda-octahedron.toml", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let scene = &v["scenes"][0];
    assert_eq!(scene["goals"].as_array().unwrap().len(), 0);
    let warnings = scene["warnings"].to_string();
    assert!(warnings.contains("no goal can be drawn"), "{warnings}");
}

#[test]
fn a_scene_without_goals_is_bad_input_for_solve() {
    // It printed "0 goal(s)" and exited 0.
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no-goals.toml");
    std::fs::write(&path, "[robot]\nbuiltin = \"planar-3\"\n").unwrap();
    let out = edmik(&["solve", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no-goals.toml") && stderr.contains("neither goals"),
        "{stderr}"
    );
}

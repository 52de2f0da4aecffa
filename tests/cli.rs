//! The `edmik` binary: its JSON fields are a contract, bad input is a clear
//! error with a non-zero exit status, and a bad scene does not stop a batch.

mod common;

use std::process::Command;

fn edmik(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_edmik"))
        .args(args)
        .output()
        .expect("run edmik");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

#[test]
fn table_json_has_the_documented_fields() {
    let (code, out, err) = edmik(&[
        "table",
        "--trials",
        "5",
        "--rows",
        "planar-10,ur10",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        for f in [
            "robot",
            "limits",
            "trials",
            "success_rate",
            "mean_ms",
            "median_ms",
            "p95_ms",
            "mean_iterations",
            "mean_attempts",
            "first_attempt_rate",
            "start_probe_rate",
            "pool_probe_rate",
            "start",
            "max_position_error",
            "max_orientation_error",
        ] {
            assert!(!r[f].is_null(), "missing {f} in {r}");
        }
        // The paper's protocol: one attempt from the zero configuration.
        assert_eq!(r["start"], "zero");
        assert_eq!(r["first_attempt_rate"], r["success_rate"]);
        // The method itself, not a probe from the start.
        assert_eq!(r["start_probe_rate"], 0.0);
        assert_eq!(r["pool_probe_rate"], 0.0);
        assert!(r["paper_success_rate"].is_number() && r["paper_mean_ms"].is_number());
        let s = r["success_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&s));
        assert_eq!(r["trials"], 5);
    }
    assert_eq!(rows[1]["limits"], true);
}

#[test]
fn batch_json_has_the_documented_fields_and_a_bad_scene_does_not_stop_it() {
    let dir = common::scratch("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[robot]\nbuiltin = \"planar-10\"\ncolour = 3\n").unwrap();
    let (code, out, err) = edmik(&[
        "batch",
        bad.to_str().unwrap(),
        "scenes/planar-10-spheres.toml",
        "--json",
    ]);
    assert_eq!(code, 2, "a bad scene makes the exit status non-zero");
    assert!(err.contains("bad.toml") && err.contains("colour"), "{err}");
    let v = json(&out);
    let scenes = v["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 1, "the good scene still ran");
    let s = &scenes[0];
    for f in [
        "scene",
        "robot",
        "goals",
        "success_rate",
        "collision_free_rate",
        "mean_ms",
        "median_ms",
        "p95_ms",
    ] {
        assert!(!s[f].is_null(), "missing {f}");
    }
    for stage in ["edm_only", "edm_polish", "default"] {
        assert!(
            s["ablation"][stage]["success_rate"].is_number(),
            "ablation {stage}"
        );
    }
    assert_eq!(v["errors"].as_array().unwrap().len(), 1);
}

#[test]
fn batch_only_runs_the_named_scenes() {
    let (code, out, _) = edmik(&[
        "batch",
        "scenes/example.toml",
        "scenes/planar-10-spheres.toml",
        "--only",
        "planar-10-spheres",
        "--no-ablation",
        "--json",
    ]);
    assert_eq!(code, 0);
    let v = json(&out);
    let names: Vec<&str> = v["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["scene"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["planar-10-spheres"]);
    // A name that no file holds is bad input: reported, exit status 2.
    let (code, out, err) = edmik(&[
        "batch",
        "scenes/planar-10-spheres.toml",
        "--only",
        "planar-10-spheres,no-such-scene",
        "--no-ablation",
        "--json",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no-such-scene"), "{err}");
    let v = json(&out);
    assert_eq!(v["scenes"].as_array().unwrap().len(), 1);
    assert_eq!(v["errors"].as_array().unwrap().len(), 1);
}

#[test]
fn the_paper_suite_makes_one_attempt_unless_asked_for_more() {
    let rows = |extra: &[&str]| {
        let mut args = vec!["table", "--rows", "planar-10", "--json"];
        args.extend_from_slice(extra);
        let (code, out, _) = edmik(&args);
        assert_eq!(code, 0);
        json(&out)["rows"].as_array().unwrap().clone()
    };
    let one = rows(&[]);
    assert!(one.iter().all(|r| r["mean_attempts"] == 1.0));
    let more = rows(&["--attempts", "50"]);
    // planar-10* has local minima that one attempt does not leave.
    let (a, b) = (&one[1], &more[1]);
    assert_eq!(
        (a["limits"].as_bool(), b["limits"].as_bool()),
        (Some(true), Some(true))
    );
    assert!(b["mean_attempts"].as_f64().unwrap() > 1.0);
    assert!(b["success_rate"].as_f64().unwrap() > a["success_rate"].as_f64().unwrap());
}

#[test]
fn the_goal_path_can_be_switched_off_or_gated() {
    // The project's own Panda: from the zero configuration, the goal path
    // solves more goals (98.6 against 94.0 % of 1000 at this seed); a gate
    // beyond half a turn is never passed, so it solves as many as without
    // the path.
    let row = |extra: &[&str]| {
        let mut args = vec![
            "table",
            "--rows",
            "panda",
            "--robots",
            "scenes/robots",
            "--trials",
            "1000",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, _) = edmik(&args);
        assert_eq!(code, 0);
        json(&out)["rows"][0].clone()
    };
    let on = row(&[]);
    let off = row(&["--continuation", "off"]);
    let shut = row(&["--continuation-gate", "4"]);
    assert_eq!(on["robot"], "panda");
    let rate = |r: &serde_json::Value| r["success_rate"].as_f64().unwrap();
    assert!(rate(&on) > rate(&off), "{on} {off}");
    assert_eq!(shut["mean_iterations"], off["mean_iterations"]);
    for bad in [
        ["--continuation", "sometimes"],
        ["--continuation-gate", "-1"],
    ] {
        let (code, _, err) = edmik(&["table", bad[0], bad[1]]);
        assert_eq!(code, 2);
        assert!(err.contains(bad[1]), "{err}");
    }
}

#[test]
fn solve_reports_unreachable_goals_and_exits_non_zero() {
    let (code, out, _) = edmik(&["solve", "scenes/ur10-unreachable.toml", "--json"]);
    assert_eq!(code, 1);
    let v = json(&out);
    let goals = v["scenes"][0]["goals"].as_array().unwrap();
    let unreachable: Vec<_> = goals
        .iter()
        .filter(|g| g["status"] == "unreachable")
        .collect();
    assert_eq!(unreachable.len(), 1);
    assert!(unreachable[0]["unreachable_by"].as_f64().unwrap() > 0.0);
    assert!(goals.iter().any(|g| g["status"] == "solved"));
}

#[test]
fn solve_from_the_command_line() {
    let (code, out, err) = edmik(&[
        "solve",
        "--urdf",
        "scenes/robots/ur10.urdf",
        "--base",
        "world",
        "--tip",
        "ee_link",
        "--position",
        "0.5,-0.3,0.6",
        "--rpy",
        "3.14159,0,0",
        "--json",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let g = &json(&out)["goals"][0];
    assert_eq!(g["status"], "solved");
    assert_eq!(g["q"].as_array().unwrap().len(), 6);
    assert!(g["position_error"].as_f64().unwrap() < 1e-6);
}

#[test]
fn bad_input_names_the_file_and_what_is_wrong() {
    let (code, _, err) = edmik(&[
        "solve",
        "--urdf",
        "no/such.urdf",
        "--base",
        "a",
        "--tip",
        "b",
        "--position",
        "1,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no/such.urdf"), "{err}");
    let (code, _, err) = edmik(&[
        "solve",
        "--urdf",
        "scenes/robots/ur10.urdf",
        "--base",
        "world",
        "--tip",
        "hand",
        "--position",
        "1,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("hand") && err.contains("ur10.urdf"), "{err}");
    // A prismatic joint on the way to the tip.
    let dir = common::scratch("cli-prismatic");
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("slider.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="slider">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="turn" type="revolute">
    <parent link="a"/><child link="b"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="b"/><child link="c"/><origin xyz="1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#,
    )
    .unwrap();
    let (code, _, err) = edmik(&[
        "solve",
        "--urdf",
        urdf.to_str().unwrap(),
        "--base",
        "a",
        "--tip",
        "c",
        "--position",
        "1,0,1",
    ]);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, 2);
    assert!(
        err.contains("slide") && err.contains("prismatic") && err.contains("slider.urdf"),
        "{err}"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn the_makers_panda_fingers_are_bad_input() {
    common::shared();
    let (code, _, err) = edmik(&[
        "solve",
        "--urdf",
        "../shared/robots/panda.urdf",
        "--base",
        "panda_link0",
        "--tip",
        "panda_leftfinger",
        "--position",
        "0.5,0,0.5",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("panda_finger_joint1") && err.contains("prismatic"),
        "{err}"
    );
}

#[test]
fn a_rows_goals_do_not_depend_on_the_other_rows() {
    let run = |rows: &str| {
        let (code, out, err) = edmik(&["table", "--trials", "20", "--rows", rows, "--json"]);
        assert_eq!(code, 0, "{err}");
        json(&out)["rows"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["robot"] == "planar-10")
            .map(|r| {
                (
                    r["limits"].clone(),
                    r["success_rate"].clone(),
                    r["mean_iterations"].clone(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run("planar-10"), run("spherical-10,planar-10"));
}

#[test]
fn attempts_and_time_budget_override_the_scenes_options() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "batch",
            "scenes/ur10-icosahedron.toml",
            "--no-ablation",
            "--no-polish",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = edmik(&args);
        assert_eq!(code, 0, "{err}");
        json(&out)["scenes"][0].clone()
    };
    // The scene allows 50 attempts; without polish (and so without probes)
    // its goals need more than one on average (4.2 measured; with polish
    // every goal is solved by its first attempt).
    assert!(run(&[])["mean_attempts"].as_f64().unwrap() > 1.0);
    assert_eq!(run(&["--attempts", "1"])["mean_attempts"], 1.0);
    // Without a wall-clock budget the answers repeat exactly.
    let a = run(&["--time-budget-ms", "0"]);
    let b = run(&["--time-budget-ms", "0"]);
    assert_eq!(a["success_rate"], b["success_rate"]);
    assert_eq!(a["mean_attempts"], b["mean_attempts"]);
    let (code, _, err) = edmik(&["batch", "scenes/ur10-cube.toml", "--time-budget-ms=-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("time-budget-ms"), "{err}");
}

#[test]
fn attempts_and_threads_of_zero_are_bad_input() {
    for args in [
        &["batch", "scenes/planar-10-spheres.toml", "--attempts", "0"][..],
        &["batch", "scenes/planar-10-spheres.toml", "--threads", "0"][..],
        &["table", "--rows", "planar-10", "--attempts", "0"][..],
    ] {
        let (code, out, err) = edmik(args);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(out.is_empty(), "{args:?}: {out}");
        let flag = args[args.len() - 2];
        assert!(err.contains(flag) && err.contains('0'), "{args:?}: {err}");
    }
}

#[test]
fn free_space_rows_count_first_attempts_apart_from_restarts() {
    // The project's Panda: about one goal in ten thousand needs a restart
    // (measured: first attempts 99.985 %, success 99.995 % of 20 000 goals
    // with 5 attempts).
    let (code, out, err) = edmik(&[
        "table",
        "--suite",
        "free-space",
        "--robots",
        "scenes/robots",
        "--rows",
        "panda",
        "--trials",
        "20000",
        "--attempts",
        "5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    check_first_attempts(&json(&out)["rows"][0]);
}

#[test]
#[ignore = "needs ../shared"]
fn free_space_rows_count_first_attempts_apart_from_restarts_on_the_puma560() {
    common::shared();
    let (code, out, err) = edmik(&[
        "table",
        "--suite",
        "free-space",
        "--rows",
        "puma560",
        "--trials",
        "20000",
        "--attempts",
        "5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    check_first_attempts(&json(&out)["rows"][0]);
}

fn check_first_attempts(row: &serde_json::Value) {
    let row = row.clone();
    assert_eq!(row["start"], "default");
    let (first, success) = (
        row["first_attempt_rate"].as_f64().unwrap(),
        row["success_rate"].as_f64().unwrap(),
    );
    let attempts = row["mean_attempts"].as_f64().unwrap();
    // Some goals need a restart (measured: PUMA 560 first attempts 99.995 %
    // of 20 000 goals, Panda 99.985 %).
    assert!(attempts > 1.0, "{row}");
    assert!(first < success, "{row}");
    // A success here is precise.
    assert!(row["max_position_error"].as_f64().unwrap() <= 1e-6, "{row}");
    assert!(
        row["max_orientation_error"].as_f64().unwrap() <= 1e-6,
        "{row}"
    );
}

#[test]
fn solve_answers_several_solutions_a_free_axis_and_nearest_in_json() {
    let ur10 = common::robots().join("ur10.urdf");
    let ur10 = ur10.to_str().unwrap();
    let base = [
        "solve",
        "--urdf",
        ur10,
        "--base",
        "world",
        "--tip",
        "tool0",
        "--position",
        "0.6,0.2,0.4",
        "--rpy",
        "3.1,0.2,0.5",
        "--time-budget-ms",
        "0",
        "--json",
    ];
    let run = |extra: &[&str]| {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let (code, out, err) = edmik(&args);
        assert_eq!(code, 0, "{err}");
        let v = json(&out);
        v["goals"][0].clone()
    };
    let g = run(&["--solutions", "8", "--min-separation", "0.05"]);
    assert_eq!(g["status"], "solved");
    let sols = g["solutions"].as_array().unwrap();
    assert!(sols.len() >= 4 && sols.len() <= 8, "{g}");
    for s in sols {
        assert_eq!(s["status"], "solved");
        assert!(s["position_error"].as_f64().unwrap() <= 1e-6);
        assert!(s["travel"].as_f64().is_some());
    }
    assert!(g["setup_ms"].as_f64().is_some(), "{g}");
    // A free tool axis reports the roll; one answer has no `solutions`.
    let g = run(&["--free-axis", "1e-6"]);
    assert_eq!(g["status"], "solved");
    assert!(g["roll"].as_f64().is_some(), "{g}");
    assert!(g.get("solutions").is_none());
    // Nearest to a reference travels no farther than the fast answer.
    let reference = ["--reference", "0.3,-1.2,1.4,-1.7,-1.6,0.2"];
    let fast = run(&reference);
    let near = run(&[reference[0], reference[1], "--prefer", "nearest"]);
    assert!(near["travel"].as_f64().unwrap() <= fast["travel"].as_f64().unwrap() + 1e-9);
    // A bad preference is a clear error.
    let bad: Vec<&str> = base[..11]
        .iter()
        .chain(&["--prefer", "closest"])
        .copied()
        .collect();
    let (code, _, err) = edmik(&bad);
    assert_ne!(code, 0);
    assert!(err.contains("closest"), "{err}");
}

#[test]
fn path_json_follows_the_bundled_line() {
    let dof = edmik::Scene::load("scenes/ur10-path.toml")
        .unwrap()
        .chain
        .dof();
    let (code, out, err) = edmik(&[
        "path",
        "scenes/ur10-path.toml",
        "--json",
        "--time-budget-ms",
        "0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["scene"], "ur10-path");
    assert_eq!(v["robot"], "ur10");
    let paths = v["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 1);
    let p = &paths[0];
    assert_eq!(p["name"], "down-20cm");
    assert_eq!(p["index"], 0);
    assert_eq!(p["status"], "complete", "{p}");
    assert!(p["stop"].is_null());
    assert_eq!(p["waypoints"], 201);
    assert_eq!(p["reached"], 201);
    assert_eq!(p["fraction"], 1.0);
    for f in [
        "min_clearance",
        "min_clearance_s",
        "min_clearance_between",
        "clearance_bound",
        "largest_joint_step",
        "refined",
        "starts_tried",
        "sweep_queries",
        "time_ms",
        "setup_ms",
        "us_per_waypoint",
    ] {
        assert!(!p[f].is_null(), "missing {f} in {p}");
    }
    // The scene's margin (1 cm) holds over the whole motion, and no joint
    // moves more than the path's max_joint_step (0.05) a point.
    assert!(p["clearance_bound"].as_f64().unwrap() >= 0.01, "{p}");
    assert!(p["min_clearance"].as_f64().unwrap() >= p["clearance_bound"].as_f64().unwrap());
    assert!(p["largest_joint_step"].as_f64().unwrap() <= 0.05);
    let points = p["points"].as_array().unwrap();
    assert!(points.len() > 200, "{} points", points.len());
    for pt in points {
        assert_eq!(pt["q"].as_array().unwrap().len(), dof, "{pt}");
        for f in ["s", "position_error", "orientation_error", "clearance"] {
            assert!(pt[f].is_number(), "missing {f} in {pt}");
        }
    }
    // The start (6 mm from the line) first, then every waypoint in order.
    assert_eq!(points[0]["s"], -1.0);
    let reached: Vec<u64> = points
        .iter()
        .filter_map(|pt| pt["waypoint"].as_u64())
        .collect();
    assert_eq!(reached, (0..201).collect::<Vec<u64>>());
    // The text summary; a path picked by name or index.
    let (code, out, err) = edmik(&["path", "scenes/ur10-path.toml", "--path", "down-20cm"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("path down-20cm: complete, 201/201 waypoints"),
        "{out}"
    );
    assert!(
        out.contains("least clearance") && out.contains("µs per waypoint"),
        "{out}"
    );
    let (code, out, err) = edmik(&["path", "scenes/ur10-path.toml", "--path", "0", "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(json(&out)["paths"][0]["name"], "down-20cm");
    let (code, _, err) = edmik(&["path", "scenes/ur10-path.toml", "--path", "sideways"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("sideways") && err.contains("down-20cm"),
        "{err}"
    );
    // The command line's settings over the scene's: smaller joint steps,
    // the steps that break them halved.
    let (code, out, err) = edmik(&[
        "path",
        "scenes/ur10-path.toml",
        "--json",
        "--time-budget-ms",
        "0",
        "--max-joint-step",
        "0.002",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let p = &json(&out)["paths"][0];
    assert!(p["largest_joint_step"].as_f64().unwrap() <= 0.002, "{p}");
    assert!(p["refined"].as_u64().unwrap() > 0, "{p}");
    let (code, _, err) = edmik(&[
        "path",
        "scenes/ur10-path.toml",
        "--max-joint-step",
        "0.1,0.1",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--max-joint-step") && err.contains("2 values"),
        "{err}"
    );
}

#[test]
fn a_partial_path_exits_non_zero_and_says_where_it_stopped() {
    let dir = common::scratch("cli-path");
    let urdf = common::robots().join("ur10.urdf");
    let scene = dir.join("far.toml");
    // A position-only line from the start's tool position to 3 m away: the
    // UR10 reaches about 1.3 m.
    std::fs::write(
        &scene,
        format!(
            "[robot]\nurdf = {:?}\nbase = \"world\"\ntip = \"ee_link\"\n\
             [[paths]]\nname = \"too-far\"\nstart = [0.3, -1.2, 1.4, -1.8, -1.5, 0.2]\n\
             to = {{ position = [3.0, 0.0, 0.5] }}\nstep = 0.01\n",
            urdf.display().to_string()
        ),
    )
    .unwrap();
    let (code, out, err) = edmik(&["path", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code, 1, "{err}");
    let p = &json(&out)["paths"][0];
    assert_eq!(p["status"], "partial", "{p}");
    let (reached, asked) = (
        p["reached"].as_u64().unwrap(),
        p["waypoints"].as_u64().unwrap(),
    );
    assert!(reached < asked, "{reached} of {asked}");
    assert_eq!(p["stop"]["waypoint"].as_u64(), Some(reached));
    assert!(
        p["stop"]["message"].as_str().unwrap().contains("waypoint"),
        "{p}"
    );
    assert!(
        p["clearance_bound"].is_null(),
        "no collision checks in free space"
    );
    let (code, out, _) = edmik(&["path", scene.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        out.contains("too-far: partial") && out.contains("stopped:"),
        "{out}"
    );
    // A bad path is bad input, the file and field named.
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        format!(
            "[robot]\nurdf = {:?}\nbase = \"world\"\ntip = \"ee_link\"\n\
             [[paths]]\nfrom = {{ position = [0.5, 0, 0.3] }}\nto = {{ position = [0.5, 0.1, 0.3] }}\nstep = 0\n",
            urdf.display().to_string()
        ),
    )
    .unwrap();
    let (code, _, err) = edmik(&["path", bad.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.toml") && err.contains("paths[0].step"),
        "{err}"
    );
}

#[test]
fn a_scene_without_paths_is_bad_input_for_edmik_path() {
    let (code, out, err) = edmik(&["path", "scenes/ur10-cube.toml", "--json"]);
    assert_eq!(code, 2);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("scenes/ur10-cube.toml") && err.contains("no [[paths]]"),
        "{err}"
    );
}

#[test]
fn path_lines_benchmark_reports_independent_checks() {
    let (code, out, err) = edmik(&[
        "path",
        "scenes/ur10-path.toml",
        "--lines",
        "3",
        "--length",
        "0.05",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["robot"], "ur10");
    assert_eq!(v["obstacles"], 8);
    assert_eq!(v["cases"], 3);
    assert_eq!(v["drawn"], 3);
    assert_eq!(v["completed"], 3, "{v}");
    assert_eq!(v["jumps_above_threshold"], 0);
    assert_eq!(v["dense_collisions"], 0);
    assert_eq!(v["waypoints_off"], 0);
    assert!(v["least_dense_clearance"].as_f64().unwrap() >= 0.0);
    // Free space: no obstacles, no clearance.
    let (code, out, err) = edmik(&[
        "path",
        "scenes/ur10-path.toml",
        "--lines",
        "2",
        "--length",
        "0.05",
        "--free-space",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["obstacles"], 0);
    assert!(v["least_dense_clearance"].is_null());
    assert_eq!(v["completed"], 2);
    // Text output names the checks.
    let (code, out, _) = edmik(&[
        "path",
        "scenes/ur10-path.toml",
        "--lines",
        "1",
        "--length",
        "0.02",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("independent checks"), "{out}");
}

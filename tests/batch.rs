//! Batch runs at scale: per-goal records (`--jsonl`), shards (`--shard`),
//! their merge (`edmik merge`), resuming a killed shard, and answers that do
//! not depend on the thread count.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("batch");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn bundled() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.display().to_string())
        .collect();
    v.sort();
    v
}

/// Runs edmik; its status and standard output.
fn edmik(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_edmik"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn batch(scenes: &[String], extra: &[&str]) -> (Option<i32>, String, String) {
    let mut args = vec!["batch", "--time-budget-ms", "0", "--quiet"];
    args.extend(scenes.iter().map(String::as_str));
    args.extend(extra);
    edmik(&args)
}

/// `v` without the fields that hold wall-clock times.
fn timeless(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !k.ends_with("_ms"))
                .map(|(k, v)| (k.clone(), timeless(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(timeless).collect()),
        v => v.clone(),
    }
}

fn records(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| timeless(&serde_json::from_str(l).unwrap()))
        .collect()
}

#[test]
fn three_shards_merged_equal_one_run_on_the_bundled_scenes() {
    let scenes = bundled();
    let (code, one, err) = batch(&scenes, &["--json"]);
    assert_eq!(code, Some(0), "{err}");
    let one: Value = serde_json::from_str(&one).unwrap();
    let files: Vec<PathBuf> = (0..3)
        .map(|k| scratch(&format!("shard-{k}.jsonl")))
        .collect();
    let mut goals = 0;
    for (k, f) in files.iter().enumerate() {
        let shard = format!("{k}/3");
        let (code, _, err) = batch(
            &scenes,
            &["--shard", &shard, "--jsonl", f.to_str().unwrap()],
        );
        assert_eq!(code, Some(0), "{err}");
        let r = records(f);
        let mine = r.iter().filter(|r| r["record"] == "goal").count();
        assert!(mine > 200, "shard {k} ran {mine} goals");
        goals += mine;
    }
    let total: u64 = one["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["goals"].as_u64().unwrap())
        .sum();
    assert_eq!(goals as u64, total, "the shards ran every goal once");
    // In another order too.
    let names: Vec<&str> = [2, 0, 1].map(|k| files[k].to_str().unwrap()).to_vec();
    let mut args = vec!["merge", "--json"];
    args.extend(&names);
    let (code, merged, err) = edmik(&args);
    assert_eq!(code, Some(0), "{err}");
    let merged: Value = serde_json::from_str(&merged).unwrap();
    assert_eq!(timeless(&merged), timeless(&one));
    // Two shards of three: the merge says what is missing.
    let (code, _, err) = edmik(&["merge", names[0], names[1]]);
    assert_eq!(code, Some(0));
    assert!(err.contains("have no record"), "{err}");
}

#[test]
fn a_killed_shard_resumes_from_its_file() {
    let scenes: Vec<String> = [
        "ur10-octahedron.toml",
        "panda-table.toml",
        "iiwa14-free.toml",
    ]
    .map(|s| root().join("scenes").join(s).display().to_string())
    .to_vec();
    let whole = scratch("whole.jsonl");
    let (code, summary, err) = batch(
        &scenes,
        &[
            "--shard",
            "1/2",
            "--jsonl",
            whole.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    // A run killed after 60 records, in the middle of the 61st line.
    let text = std::fs::read_to_string(&whole).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() > 100, "{} records", lines.len());
    let killed = scratch("killed.jsonl");
    std::fs::write(
        &killed,
        format!("{}\n{}", lines[..60].join("\n"), &lines[60][..40]),
    )
    .unwrap();
    let (code, resumed, err) = batch(
        &scenes,
        &[
            "--shard",
            "1/2",
            "--jsonl",
            killed.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    // Nothing lost, nothing twice: the same records in the same order, and
    // the same summary.
    assert_eq!(records(&killed), records(&whole));
    let (a, b): (Value, Value) = (
        serde_json::from_str(&summary).unwrap(),
        serde_json::from_str(&resumed).unwrap(),
    );
    assert_eq!(timeless(&a)["scenes"], timeless(&b)["scenes"]);
    // A finished file resumed runs nothing and keeps its records.
    let (code, _, _) = batch(
        &scenes,
        &["--shard", "1/2", "--jsonl", killed.to_str().unwrap()],
    );
    assert_eq!(code, Some(0));
    assert_eq!(records(&killed), records(&whole));
    // Another shard's file is refused.
    let (code, _, err) = batch(
        &scenes,
        &["--shard", "0/2", "--jsonl", killed.to_str().unwrap()],
    );
    assert_eq!(code, Some(2));
    assert!(err.contains("shard 1/2"), "{err}");
}

#[test]
fn records_hold_each_goal_and_do_not_depend_on_the_thread_count() {
    let scenes = vec![root().join("scenes/ur10-cube.toml").display().to_string()];
    let (one, two) = (scratch("t1.jsonl"), scratch("t2.jsonl"));
    for (file, threads) in [(&one, "1"), (&two, "2")] {
        let (code, _, err) = batch(
            &scenes,
            &["--threads", threads, "--jsonl", file.to_str().unwrap()],
        );
        assert_eq!(code, Some(0), "{err}");
    }
    let r = records(&one);
    assert_eq!(r, records(&two));
    assert_eq!(r[0]["record"], "scene");
    let goals: Vec<&Value> = r.iter().filter(|r| r["record"] == "goal").collect();
    assert_eq!(goals.len(), 100);
    for (i, g) in goals.iter().enumerate() {
        assert_eq!(g["goal"], i);
        assert_eq!(g["q"].as_array().unwrap().len(), 6);
        assert!(g["quaternion"].is_array() && g["position"].is_array());
        assert!(g["status"].is_string() && g["seed"].is_u64());
        assert!(g["ablation"]["edm_only"]["status"].is_string());
    }
    // Every goal of this scene is solved and clear, and its record says so.
    assert!(
        goals
            .iter()
            .all(|g| g["status"] == "solved" && g["collision_free"] == true)
    );
}

#[test]
fn records_on_standard_output_leave_the_summary_to_standard_error() {
    let scenes = vec![root().join("scenes/panda-table.toml").display().to_string()];
    let (code, out, err) = batch(&scenes, &["--jsonl", "-", "--json", "--no-ablation"]);
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 5, "a header and four goals");
    let summary: Value = serde_json::from_str(err.trim()).unwrap();
    assert_eq!(summary["scenes"][0]["goals"], 4);
}

#[test]
fn bad_shards_and_foreign_records_are_bad_input() {
    let scenes = vec![root().join("scenes/panda-table.toml").display().to_string()];
    for bad in ["3/3", "1", "a/b", "0/0"] {
        let (code, _, err) = batch(&scenes, &["--shard", bad]);
        assert_eq!(code, Some(2), "--shard {bad}: {err}");
    }
    // Records of two different batches under one scene index.
    let (a, b) = (scratch("a.jsonl"), scratch("b.jsonl"));
    batch(&scenes, &["--jsonl", a.to_str().unwrap(), "--no-ablation"]);
    let other = vec![
        root()
            .join("scenes/ur10-unreachable.toml")
            .display()
            .to_string(),
    ];
    batch(&other, &["--jsonl", b.to_str().unwrap(), "--no-ablation"]);
    let (code, _, err) = edmik(&["merge", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("b.jsonl") && err.contains("different"),
        "{err}"
    );
    // A file that is not records names its line.
    let (code, _, err) = edmik(&["merge", root().join("Cargo.toml").to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("Cargo.toml") && err.contains("line 1"),
        "{err}"
    );
}

#[test]
fn generated_scenes_are_reproducible_and_each_has_free_space() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("generated");
    let again = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("generated-again");
    for d in [&dir, &again] {
        let _ = std::fs::remove_dir_all(d);
        let (code, _, err) = edmik(&[
            "scenes",
            "generate",
            "--urdf",
            "scenes/robots/panda.urdf",
            "--base",
            "panda_link0",
            "--tip",
            "panda_link8",
            "--spheres",
            "5",
            "--count",
            "12",
            "--seed",
            "9",
            "--goals",
            "3",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert_eq!(code, Some(0), "{err}");
    }
    let files: Vec<PathBuf> = (0..12)
        .map(|i| dir.join(format!("scene-{i:05}.toml")))
        .collect();
    for f in &files {
        let name = f.file_name().unwrap();
        assert_eq!(
            std::fs::read_to_string(f).unwrap(),
            std::fs::read_to_string(again.join(name)).unwrap(),
            "the same seed writes the same scene"
        );
        let scene = edmik::Scene::load(f).unwrap();
        assert_eq!(scene.obstacles.len(), 5);
        // Free space: the scene's random goals can be drawn.
        let mut solver = edmik::Solver::from_scene(&scene).unwrap();
        assert!(
            edmik::eval::probe_free_space(&mut solver, 1).is_ok(),
            "{}",
            f.display()
        );
    }
    // Different scenes, not one scene twelve times.
    let centers = |f: &PathBuf| {
        let text = std::fs::read_to_string(f).unwrap();
        text.lines()
            .filter(|l| l.starts_with("center"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_ne!(centers(&files[0]), centers(&files[1]));
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let (code, out, err) = batch(&names, &["--no-ablation", "--json"]);
    assert_eq!(code, Some(0), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["scenes"].as_array().unwrap().len(), 12);
    assert!(
        v["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["goals"] == 3)
    );
}

#[test]
fn a_report_of_records_plots_each_scenes_time_distribution() {
    let scenes: Vec<String> = ["ur10-octahedron.toml", "panda-table.toml"]
        .map(|s| root().join("scenes").join(s).display().to_string())
        .to_vec();
    let records = scratch("report.jsonl");
    let (code, _, err) = batch(
        &scenes,
        &["--no-ablation", "--jsonl", records.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{err}");
    let page = scratch("report.html");
    let (code, _, err) = edmik(&[
        "report",
        records.to_str().unwrap(),
        "-o",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains(edmik::report::CDF_FIGURE));
    for f in edmik::report::FIGURES {
        assert!(html.contains(f), "{f}");
    }
    // The records' summary: both scenes, with their goal counts.
    let batch = edmik::report::Batch::read(&records).unwrap();
    let counts: Vec<(String, usize)> = batch
        .scenes
        .iter()
        .map(|s| (s.scene.clone(), s.goals))
        .collect();
    assert_eq!(
        counts,
        [
            ("ur10-octahedron".to_string(), 100),
            ("panda-table".to_string(), 4)
        ]
    );
    assert_eq!(
        batch.times.iter().map(Vec::len).collect::<Vec<_>>(),
        [100, 4]
    );
    assert!(
        batch
            .times
            .iter()
            .all(|t| t.windows(2).all(|w| w[0] <= w[1]))
    );
}

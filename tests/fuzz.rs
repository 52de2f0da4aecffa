//! A seeded mutation fuzzer over the project's own inputs: the bundled scene
//! files (as TOML and as JSON), their robots' URDFs, a reference file of the
//! `spheres-v1` format, and the command line's arguments.
//!
//! Each case mutates a few tokens, lines or bytes, then loads the result as a
//! user would and, where it loads, builds its solver and solves up to two
//! goals with a small budget. It asserts: no panic; every error names the
//! file it came from; every answer's JSON parses and has a status; every
//! case ends (attempts and iterations are bounded). The command line runs
//! as a subprocess, whose status must be 0, 1 or 2, never a panic.
//!
//! `EDMIK_FUZZ_CASES` sets the number of in-process cases (default 2000),
//! `EDMIK_FUZZ_CLI_CASES` the number of command-line cases (default 150),
//! `EDMIK_FUZZ_SEED` the seed (default 1). The long run of `docs/limits.md`:
//! `EDMIK_FUZZ_CASES=100000 EDMIK_FUZZ_CLI_CASES=5000 cargo test --release
//! --test fuzz -- --nocapture`.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use edmik::eval::draw_goal;
use edmik::{Chain, Config, Goal, Options, Scene, Solver};
use rand::prelude::*;
use rand_chacha::ChaCha8Rng;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Numbers that have broken parsers and geometry code before.
const EXTREMES: [&str; 18] = [
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e23",
    "1e154",
    "-1e155",
    "nan",
    "inf",
    "-inf",
    "1e-320",
    "4294967296",
    "18446744073709551616",
    "2.5",
    "1e10",
    "-7",
    "0.0001",
];

/// One input file to mutate: its text, the name errors must carry, and
/// what it is.
#[derive(Clone)]
struct Seed {
    name: String,
    text: String,
    kind: Kind,
    /// A URDF's base and tip links.
    chain: (&'static str, &'static str),
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Toml,
    Json,
    Urdf,
    Reference,
}

fn seeds() -> Vec<Seed> {
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p).unwrap();
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        let value: toml::Value = toml::from_str(&text).unwrap();
        out.push(Seed {
            name: format!("fuzz-{stem}.json"),
            text: serde_json::to_string_pretty(&value).unwrap(),
            kind: Kind::Json,
            chain: ("", ""),
        });
        out.push(Seed {
            name: format!("fuzz-{stem}.toml"),
            text,
            kind: Kind::Toml,
            chain: ("", ""),
        });
    }
    for arm in ["ur10", "panda", "iiwa14"].map(|n| edmik::eval::Arm::named(n).unwrap()) {
        out.push(Seed {
            name: format!("fuzz-{}", arm.file),
            text: std::fs::read_to_string(root().join("scenes/robots").join(arm.file)).unwrap(),
            kind: Kind::Urdf,
            chain: (arm.base, arm.tip),
        });
    }
    out.push(Seed {
        name: "fuzz-reference.json".into(),
        text: r#"{"format": "spheres-v1", "description": "fuzz seed",
  "scenes": {"ur10/two": {"robot_urdf": "ur10.urdf", "base_link": "world", "tip_link": "ee_link",
    "scene_seed": 3, "spheres": [{"center": [0.5, 0.0, 0.5], "radius": 0.1},
                                  {"center": [-0.4, 0.3, 0.6], "radius": 0.15}],
    "robot_capsules": [{"link": "forearm_link", "a": [0, 0, 0], "b": [0.57, 0, 0], "radius": 0.06}]}}}"#
            .into(),
        kind: Kind::Reference,
        chain: ("", ""),
    });
    out
}

/// Byte offsets of the numbers in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b"eE.+-".contains(&b[j])) {
                j += 1;
            }
            if b[i..j].iter().any(u8::is_ascii_digit) {
                out.push((i, j));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(text: &str, kind: Kind, rng: &mut ChaCha8Rng) -> String {
    let mut t = text.to_string();
    for _ in 0..rng.random_range(1..=3) {
        t = match rng.random_range(0..10) {
            0..=3 => {
                // A number replaced by an extreme one.
                let nums = numbers(&t);
                let Some(&(a, b)) = nums.choose(rng) else {
                    continue;
                };
                let x = EXTREMES.choose(rng).unwrap();
                // JSON has no nan or inf: an out-of-range number instead.
                let x = if kind == Kind::Json && x.chars().any(char::is_alphabetic) {
                    "1e999"
                } else {
                    x
                };
                format!("{}{x}{}", &t[..a], &t[b..])
            }
            4 => {
                // An extra element after a number.
                let nums = numbers(&t);
                let Some(&(_, b)) = nums.choose(rng) else {
                    continue;
                };
                format!("{}, 1.0{}", &t[..b], &t[b..])
            }
            5 => {
                // A line dropped or doubled.
                let mut lines: Vec<&str> = t.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let i = rng.random_range(0..lines.len());
                if rng.random_bool(0.5) {
                    lines.remove(i);
                } else {
                    lines.insert(i, lines[i]);
                }
                lines.join("\n")
            }
            6 => {
                // A character changed, inserted or removed.
                let chars: Vec<char> = t.chars().collect();
                if chars.is_empty() {
                    continue;
                }
                let i = rng.random_range(0..chars.len());
                let c = *b"xyz019-.\"[]{}<>=/ \n".choose(rng).unwrap() as char;
                let mut chars = chars;
                match rng.random_range(0..3) {
                    0 => chars[i] = c,
                    1 => chars.insert(i, c),
                    _ => {
                        chars.remove(i);
                    }
                }
                chars.into_iter().collect()
            }
            7 => {
                // Truncated.
                let n = t.chars().count();
                t.chars().take(rng.random_range(0..=n)).collect()
            }
            8 if kind == Kind::Urdf => {
                // A joint of another type, or without its limit.
                let types = [
                    "revolute",
                    "continuous",
                    "prismatic",
                    "fixed",
                    "floating",
                    "planar",
                    "bogus",
                ];
                let to = types.choose(rng).unwrap();
                let from = types.choose(rng).unwrap();
                if rng.random_bool(0.3) {
                    t.replacen("<limit", "<nolimit", 1)
                } else {
                    t.replacen(&format!("type=\"{from}\""), &format!("type=\"{to}\""), 1)
                }
            }
            _ => {
                // A name changed: a link, a field, a shape.
                let words = [
                    ("shape", "shap"),
                    ("sphere", "box"),
                    ("box", "capsule"),
                    ("radius", "size"),
                    ("link", "lnk"),
                    ("base", "tip"),
                    ("count", "cnt"),
                    ("quaternion", "rpy"),
                    ("_link", "_lnk"),
                    ("child", "parent"),
                ];
                let (a, b) = words.choose(rng).unwrap();
                t.replacen(a, b, 1)
            }
        };
    }
    t
}

/// Loads one mutated input and, where it loads, solves up to two goals.
/// `Err` names what the case did wrong.
fn run_case(seed: &Seed, text: &str) -> Result<Outcome, String> {
    let scenes_dir = root().join("scenes");
    let named = |e: edmik::Error| {
        let m = e.to_string();
        if m.contains(&seed.name) {
            Ok(Outcome::Rejected)
        } else {
            Err(format!("an error that does not name {}: {m}", seed.name))
        }
    };
    let scenes: Vec<Scene> = match seed.kind {
        Kind::Toml => match Scene::from_toml_str(text, &seed.name, &scenes_dir) {
            Ok(s) => vec![s],
            Err(e) => return named(e),
        },
        Kind::Json => match Scene::from_json_str(text, &seed.name, &scenes_dir) {
            Ok(s) => vec![s],
            Err(e) => return named(e),
        },
        Kind::Urdf => {
            let chain = match Chain::from_urdf_text(text, seed.chain.0, seed.chain.1, &seed.name) {
                Ok(c) => c,
                Err(e) => return named(e),
            };
            let mut solver = Solver::new(chain.clone(), small()).map_err(|e| e.to_string())?;
            solver.set_options(few()).map_err(|e| e.to_string())?;
            let q = chain.neutral();
            let goal = Goal::reached_in_full(&chain, &q);
            check(&solver.solve(&goal))?;
            return Ok(Outcome::Solved(1));
        }
        Kind::Reference => {
            let dir = scratch();
            let path = dir.join(&seed.name);
            std::fs::write(&path, text).unwrap();
            match edmik::scene::load_reference(&path, Some(&root().join("scenes/robots"))) {
                Ok(s) => s,
                Err(e) => return named(e),
            }
        }
    };
    let mut solved = 0;
    for scene in &scenes {
        let config = scene.options.config(small());
        let mut solver = match Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config)
        {
            Ok(s) => s,
            Err(e) => {
                // Library-level checks (an obstacle or margin out of range)
                // are reached only by values the scene reader let through.
                return Err(format!("a loaded scene whose solver fails: {e}"));
            }
        };
        solver.set_options(few()).map_err(|e| e.to_string())?;
        let goals: Vec<Goal> = if scene.goals.is_empty() {
            let rg = scene.random_goals.map_or((0, 0), |r| (r.count, r.seed));
            let mut s = solver.clone();
            (0..rg.0.min(2) as u64)
                .filter_map(|i| draw_goal(&mut s, rg.1, i, 2000).ok().map(|d| d.0))
                .collect()
        } else {
            scene.goals.iter().take(2).copied().collect()
        };
        for g in &goals {
            check(&solver.solve(g))?;
            solved += 1;
        }
    }
    Ok(Outcome::Solved(solved))
}

/// How a case ended.
enum Outcome {
    /// The input was rejected with an error naming its file.
    Rejected,
    /// It loaded, and this many goals were solved (whatever their status).
    Solved(usize),
}

/// A solver config that keeps each case small.
fn small() -> Config {
    let mut c = Config::default();
    c.tuning.trust_region.max_iterations = 40;
    c.start_pool = 8;
    c.tuning.start_pool_draws = 200;
    c
}

fn few() -> Options {
    Options {
        max_attempts: 2,
        ..Options::default()
    }
}

fn check(sol: &edmik::Solution) -> Result<(), String> {
    let text = serde_json::to_string(sol).map_err(|e| format!("unserializable answer: {e}"))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("answer JSON does not parse: {e}"))?;
    if v["status"].as_str().is_none() {
        return Err(format!("answer without a status: {text}"));
    }
    Ok(())
}

fn scratch() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `f` with panics caught and their message returned. The default hook
/// stays quiet meanwhile, so a long run's log shows only findings.
fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic".into())
    })
}

#[test]
fn mutated_scenes_urdfs_and_reference_files_never_panic() {
    let cases = env_usize("EDMIK_FUZZ_CASES", 2000);
    let seed = env_usize("EDMIK_FUZZ_SEED", 1) as u64;
    let seeds = seeds();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut failures = Vec::new();
    let (mut rejected, mut loaded, mut goals, mut slowest) = (0, 0, 0, Duration::ZERO);
    let t0 = Instant::now();
    for case in 0..cases {
        let s = seeds.choose(&mut rng).unwrap();
        let text = mutate(&s.text, s.kind, &mut rng);
        let t = Instant::now();
        match caught(|| run_case(s, &text)) {
            Ok(Ok(Outcome::Rejected)) => rejected += 1,
            Ok(Ok(Outcome::Solved(n))) => {
                loaded += 1;
                goals += n;
            }
            Ok(Err(why)) => failures.push(format!("case {case} ({}): {why}", s.name)),
            Err(panic) => failures.push(format!("case {case} ({}): panicked: {panic}", s.name)),
        }
        slowest = slowest.max(t.elapsed());
        if failures.len() >= 10 {
            break;
        }
    }
    std::panic::set_hook(hook);
    println!(
        "{cases} cases (seed {seed}): {rejected} rejected with the file named, {loaded} loaded ({goals} goals solved), {} failed; slowest case {:.1} ms; {:.1} s in all",
        failures.len(),
        slowest.as_secs_f64() * 1e3,
        t0.elapsed().as_secs_f64()
    );
    // A hang shows as a case far slower than any solve with this budget.
    assert!(slowest < Duration::from_secs(20), "a case took {slowest:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Random command lines for the `edmik` binary, from its own switches and
/// values that have broken it before.
fn command_line(rng: &mut ChaCha8Rng) -> Vec<String> {
    let num = |rng: &mut ChaCha8Rng| -> String {
        if rng.random_bool(0.5) {
            EXTREMES.choose(rng).unwrap().to_string()
        } else {
            format!("{:.3}", rng.random_range(-2.0..2.0))
        }
    };
    let mut args: Vec<String> = Vec::new();
    match rng.random_range(0..4) {
        0 => {
            args.extend(["solve", "--builtin"].map(String::from));
            args.push(
                [
                    "planar-3",
                    "planar-0",
                    "spherical-4",
                    "planar-x",
                    "planar-100000000",
                ]
                .choose(rng)
                .unwrap()
                .to_string(),
            );
            args.push("--position".into());
            let n = rng.random_range(1..=4);
            args.push((0..n).map(|_| num(rng)).collect::<Vec<_>>().join(","));
        }
        1 => {
            args.push("solve".into());
            args.push(
                [
                    "scenes/panda-table.toml",
                    "scenes/ur10-unreachable.toml",
                    "nowhere.toml",
                ]
                .choose(rng)
                .unwrap()
                .to_string(),
            );
        }
        2 => {
            args.extend(["table", "--rows", "planar-10", "--trials"].map(String::from));
            args.push(["1", "2", "0", "-1", "x"].choose(rng).unwrap().to_string());
        }
        _ => {
            args.push("batch".into());
            args.push(
                [
                    "scenes/panda-table.toml",
                    "scenes/ur10-unreachable.toml",
                    "Cargo.toml",
                ]
                .choose(rng)
                .unwrap()
                .to_string(),
            );
            args.push("--no-ablation".into());
        }
    }
    for _ in 0..rng.random_range(0..4) {
        let flag = [
            "--attempts",
            "--time-budget-ms",
            "--limit-weight",
            "--max-iterations",
            "--continuation-gate",
            "--threads",
            "--seed",
            "--quaternion",
            "--rpy",
        ]
        .choose(rng)
        .unwrap();
        args.push(flag.to_string());
        args.push(num(rng));
    }
    for flag in ["--json", "--no-polish", "--free-anchors", "--warm-start"] {
        if rng.random_bool(0.2) {
            args.push(flag.into());
        }
    }
    if !args.iter().any(|a| a == "--time-budget-ms") {
        args.extend(["--time-budget-ms", "0"].map(String::from));
    }
    args
}

#[test]
fn random_command_lines_exit_0_1_or_2_and_never_panic() {
    let cases = env_usize("EDMIK_FUZZ_CLI_CASES", 150);
    let seed = env_usize("EDMIK_FUZZ_SEED", 1) as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xc11);
    let mut failures = Vec::new();
    for case in 0..cases {
        let args = command_line(&mut rng);
        let out = Command::new(env!("CARGO_BIN_EXE_edmik"))
            .args(&args)
            .current_dir(root())
            .stdin(Stdio::null())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        let json = args.iter().any(|a| a == "--json");
        let fine = matches!(code, Some(0..=2)) && !stderr.contains("panicked");
        let parses = !json
            || code == Some(2)
            || String::from_utf8_lossy(&out.stdout)
                .lines()
                .all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok());
        if !fine || !parses {
            failures.push(format!(
                "case {case}: edmik {} → {code:?}: {}",
                args.join(" "),
                stderr.lines().take(3).collect::<Vec<_>>().join(" / ")
            ));
        }
    }
    println!(
        "{cases} command lines (seed {seed}): {} failed",
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_seeds_themselves_load_and_solve() {
    // The mutations start from valid inputs: a seed that did not load would
    // make every case an error case.
    for s in seeds() {
        match run_case(&s, &s.text) {
            Ok(Outcome::Solved(_)) => {}
            Ok(Outcome::Rejected) => panic!("{}: rejected", s.name),
            Err(e) => panic!("{}: {e}", s.name),
        }
    }
    assert!(Path::new(&root().join("scenes/robots/ur10.urdf")).is_file());
}

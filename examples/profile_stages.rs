//! Goals split by how their first attempt ends, for profiling the stages
//! (docs/profile.md).
//!
//! The goals are those of `edmik table --suite free-space` (one arm of the
//! free-space suite, `--trials`, `--seed`) or `edmik batch` (one scene of a
//! scene or reference file, no time budget), solved the same way. A first
//! pass solves every goal and sorts it: `solved` where the first attempt
//! gave the answer, `failed` where it did not (restarts followed). A second
//! pass solves the goals of one class again inside [`measured`], the
//! function to collect under callgrind; with `--first` it stops each solve
//! after its first attempt (a time budget of 1 ns, which the restart loop
//! checks after an attempt; the attempt itself is the same as in the full
//! solve). The second pass gives the same answers as the first (checked).
//!
//! ```sh
//! cargo build --release --example profile_stages
//! valgrind --tool=callgrind --dump-instr=yes --toggle-collect='profile_stages::measured' \
//!   --callgrind-out-file=ur10-failed.cg \
//!   target/release/examples/profile_stages free-space ur10 --trials 1000 --seed 11 --class failed
//! python3 examples/profile_stages.py target/release/examples/profile_stages ur10-failed.cg
//! target/release/examples/profile_stages scene ../shared/scenes-reference/spheres-v1.json panda
//! ```
//!
//! `examples/profile_stages.py` splits a profile into the stages (most of
//! them are inlined into one function, which callgrind_annotate cannot
//! split). Under `--toggle-collect` callgrind's call counts include the
//! uncollected first pass; the counts this program prints are the second
//! pass's own.
//!
//! Arguments: `free-space ARM` or `scene FILE NAME`; `--trials N` (free
//! space, default 1000), `--seed S` (free space, default 11), `--robots DIR`
//! (default `../shared/robots`), `--class solved|failed|all` (default all),
//! `--first`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use edmik::eval::{self, Overrides};
use edmik::{Config, Goal, Options, Solution, Solver, Status};

/// One goal as the suite or batch solves it: the goal and the seed of its
/// random restarts.
struct Case {
    goal: Goal,
    seed: u64,
}

/// Solves `case` as the table or batch does, its default start included.
/// Not inlined: the function callgrind collects.
#[inline(never)]
fn measured(solver: &mut Solver, case: &Case) -> Solution {
    solver.set_seed(case.seed);
    let start = solver.start_for(&case.goal);
    solver
        .solve_from(&case.goal, &start)
        .expect("a start per joint")
}

/// Solves `case` outside [`measured`] (the first pass).
fn unmeasured(solver: &mut Solver, case: &Case) -> Solution {
    solver.set_seed(case.seed);
    solver.prepare(&case.goal);
    let start = solver.start_for(&case.goal);
    solver
        .solve_from(&case.goal, &start)
        .expect("a start per joint")
}

fn value(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1).cloned())
}

fn usage() -> ! {
    eprintln!(
        "usage: profile_stages (free-space ARM | scene FILE NAME) [--trials N] [--seed S] \
         [--robots DIR] [--class solved|failed|all] [--first]"
    );
    std::process::exit(2)
}

/// The solver and goals of one free-space arm, as `edmik table --suite
/// free-space` has them.
fn free_space(arm: &str, trials: usize, seed: u64, robots: &Path) -> (Solver, Vec<Case>) {
    let (specs, _) = eval::free_space_rows(robots).expect("the robots folder");
    let spec = specs
        .into_iter()
        .find(|s| s.robot == arm)
        .unwrap_or_else(|| usage());
    let mut solver = Solver::new(spec.chain.clone(), Config::default()).expect("a solver");
    solver.set_options(Options::default()).expect("options");
    let mut cases = Vec::new();
    eval::for_each_trial(&spec, trials, eval::row_seed(seed, &spec), |_, _, goal| {
        cases.push(Case {
            goal: *goal,
            seed: Options::default().seed,
        })
    });
    (solver, cases)
}

/// The solver and random goals of scene `name` in `file`, as `edmik batch
/// FILE --time-budget-ms 0` has them.
fn scene(file: &str, name: &str, robots: &Path) -> (Solver, Vec<Case>) {
    let scenes = edmik::scene::load_any(file, Some(robots)).expect("a scene file");
    let scene = scenes
        .into_iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| usage());
    let overrides = Overrides {
        time_budget: Some(None),
        ..Overrides::default()
    };
    let (config, options) = eval::scene_pipeline(
        &scene,
        (&Config::default(), &Options::default()),
        &overrides,
    );
    let mut solver =
        Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config).expect("a solver");
    solver.set_options(options.clone()).expect("options");
    let rg = scene.random_goals.expect("random goals");
    let cases = (0..rg.count)
        .filter_map(|i| {
            eval::draw_goal(&mut solver, rg.seed, i as u64, eval::MAX_GOAL_DRAWS)
                .ok()
                .map(|(goal, _)| Case {
                    goal,
                    seed: eval::goal_seed(options.seed, i),
                })
        })
        .collect();
    (solver, cases)
}

fn first_solved(s: &Solution) -> bool {
    s.status == Status::Solved && s.attempts == 1
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let robots = PathBuf::from(value(&args, "--robots").unwrap_or("../shared/robots".into()));
    let (mut solver, cases) = match args.first().map(String::as_str) {
        Some("free-space") => {
            let arm = args.get(1).unwrap_or_else(|| usage());
            let trials = value(&args, "--trials").map_or(1000, |t| t.parse().expect("--trials"));
            let seed = value(&args, "--seed").map_or(11, |s| s.parse().expect("--seed"));
            free_space(arm, trials, seed, &robots)
        }
        Some("scene") => {
            let (Some(file), Some(name)) = (args.get(1), args.get(2)) else {
                usage()
            };
            scene(file, name, &robots)
        }
        _ => usage(),
    };
    let class = value(&args, "--class").unwrap_or("all".into());
    let keep = |s: &Solution| match class.as_str() {
        "solved" => first_solved(s),
        "failed" => !first_solved(s),
        "all" => true,
        _ => usage(),
    };
    let first = args.iter().any(|a| a == "--first");

    // First pass: every goal, sorted by its first attempt.
    let answers: Vec<Solution> = cases.iter().map(|c| unmeasured(&mut solver, c)).collect();
    let picked: Vec<usize> = (0..cases.len()).filter(|&i| keep(&answers[i])).collect();
    let n_first = answers.iter().filter(|s| first_solved(s)).count();
    let mean_ms = |ix: &[usize]| {
        ix.iter()
            .map(|&i| answers[i].time.as_secs_f64() * 1e3)
            .sum::<f64>()
            / ix.len().max(1) as f64
    };
    let (solved, failed): (Vec<usize>, Vec<usize>) =
        (0..cases.len()).partition(|&i| first_solved(&answers[i]));
    println!(
        "{} goals: first attempt solved {n_first} ({:.1} %), mean {:.3} ms; failed {}, mean \
         {:.3} ms; all solved: {} (first pass; wall-clock solve time, start excluded, as the table's)",
        cases.len(),
        100.0 * n_first as f64 / cases.len().max(1) as f64,
        mean_ms(&solved),
        failed.len(),
        mean_ms(&failed),
        answers
            .iter()
            .filter(|s| s.status == Status::Solved)
            .count(),
    );

    // Second pass: the class picked, inside `measured`.
    if first {
        let mut options = solver.options().clone();
        options.time_budget = Some(Duration::from_nanos(1));
        solver.set_options(options).expect("options");
    }
    let (mut attempts, mut iterations, mut inner) = (0, 0, 0);
    for &i in &picked {
        let s = measured(&mut solver, &cases[i]);
        if first {
            assert_eq!(s.attempts, 1, "goal {i}: more than the first attempt");
        } else {
            let a = &answers[i];
            assert!(
                s.status == a.status && s.attempts == a.attempts && s.q == a.q,
                "goal {i}: the second pass answered differently"
            );
        }
        attempts += s.attempts;
        iterations += s.iterations;
        inner += s.inner_iterations;
    }
    let n = picked.len().max(1) as f64;
    println!(
        "measured: class {class}{}, {} goals; per goal {:.2} attempts, {:.1} iterations, {:.1} inner (CG) iterations",
        if first { " (first attempt only)" } else { "" },
        picked.len(),
        attempts as f64 / n,
        iterations as f64 / n,
        inner as f64 / n,
    );
}

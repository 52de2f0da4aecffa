//! The commands: `table`, `solve`, `batch`, `path`.

use std::path::Path;
use std::process::ExitCode;

use edmik::eval::{self, GoalAnswer, Row};
use edmik::{Chain, Goal, Solution, Solver, Status};

use crate::args::{
    self, BatchArgs, GenerateArgs, MergeArgs, PathArgs, SolveArgs, StartArg, Suite, TableArgs,
};
use crate::print;

/// `edmik table`: the paper's Table 1, or the free-space suite.
pub(crate) fn table(a: TableArgs) -> edmik::Result<ExitCode> {
    let (mut config, mut options) = a.pipeline.pipeline();
    let (mut specs, notes) = match a.suite {
        Suite::Paper => {
            // The protocol: one attempt, unless asked otherwise, and the
            // paper's success criterion of 0.01 m and rad; the method itself
            // times each goal, not a probe from the zero configuration.
            if a.pipeline.attempts.is_none() {
                options.max_attempts = 1;
            }
            config.tuning.start_probe = false;
            options.tolerance = edmik::Tolerance::new(0.01, 0.01);
            eval::table_rows(&a.ur10, Some(a.robots.as_path())).map_err(|e| {
                edmik::Error::Invalid(format!(
                    "{e} (the paper rows' UR10: run from the edmik checkout, or give --ur10 PATH)"
                ))
            })?
        }
        // A success here is precise: the default tolerance, what polish
        // reaches.
        Suite::FreeSpace => eval::free_space_rows(&a.robots)?,
    };
    let start = match (a.start, a.suite) {
        (Some(StartArg::Zero), _) | (None, Suite::Paper) => eval::Start::Zero,
        (Some(StartArg::Default), _) | (None, Suite::FreeSpace) => eval::Start::Default,
    };
    if !a.rows.is_empty() {
        let known = eval::row_names(a.suite == Suite::FreeSpace);
        if let Some(bad) = a.rows.iter().find(|r| !known.contains(&r.as_str())) {
            return Err(edmik::Error::Invalid(format!(
                "--rows: no row named {bad:?} in this suite (rows: {})",
                known.join(", ")
            )));
        }
        specs.retain(|s| a.rows.iter().any(|r| r == &s.robot));
        if specs.is_empty() {
            return Err(edmik::Error::Invalid(format!(
                "--rows: none of {} can run here (see the notes above)",
                a.rows.join(", ")
            )));
        }
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    let mut rows: Vec<Row> = Vec::new();
    let mut lines = Vec::new();
    let progress = print::Progress::new(specs.len() * a.trials, a.quiet);
    for (k, spec) in specs.iter().enumerate() {
        progress.scene(k, specs.len(), &spec.robot);
        let row = eval::run_row(
            spec,
            a.trials,
            eval::row_seed(a.seed, spec),
            (&config, &options),
            start,
        )?;
        progress.goals((k + 1) * a.trials);
        let name = format!(
            "{}{}{}",
            row.robot,
            if spec.random_limits { "*" } else { "" },
            if row.extra { " (extra)" } else { "" }
        );
        lines.push(vec![
            name,
            row.trials.to_string(),
            print::pct(row.success_rate),
            print::pct(row.first_attempt_rate),
            print::pct(row.start_probe_rate),
            print::pct(row.pool_probe_rate),
            format!("{:.3}", row.timing.mean_ms),
            format!("{:.3}", row.timing.median_ms),
            format!("{:.3}", row.timing.p95_ms),
            row.paper_success_rate.map_or("-".into(), print::pct),
            row.paper_mean_ms.map_or("-".into(), |m| format!("{m:.1}")),
            format!("{:.2}", row.mean_attempts),
            format!("{:.1e}", row.max_position_error),
        ]);
        rows.push(row);
    }
    progress.finish();
    if !a.json {
        let header = [
            "robot",
            "trials",
            "success%",
            "1st try%",
            "probe%",
            "pool%",
            "mean ms",
            "median",
            "p95",
            "paper%",
            "paper ms",
            "attempts",
            "max err m",
        ];
        outln!("{}", print::text_table(&header, 1, &lines));
    }
    if a.json {
        print::json(&eval::TableReport { rows, notes });
    } else {
        outln!(
            "* random symmetric joint limits (≥ 0.2 rad about 0); (extra) = the robot's own URDF limits"
        );
        outln!(
            "first attempts start from {}",
            match start {
                eval::Start::Zero => "the zero configuration (clamped into the limits)",
                eval::Start::Default => "the solver's default start for the goal",
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `edmik solve`: one goal from the command line, or a scene's goals.
pub(crate) fn solve(a: SolveArgs) -> edmik::Result<ExitCode> {
    if let Some(path) = &a.scene {
        return solve_scenes(path, &a);
    }
    let chain = match (&a.urdf, &a.builtin) {
        (Some(u), _) => {
            let (Some(b), Some(t)) = (&a.base, &a.tip) else {
                return Err(edmik::Error::Invalid(
                    "--urdf needs --base and --tip".into(),
                ));
            };
            Chain::from_urdf_file(u, b, t)?
        }
        (None, Some(b)) => Chain::builtin_by_name(b)?,
        (None, None) => {
            return Err(edmik::Error::Invalid(
                "give a scene file, or --urdf FILE --base LINK --tip LINK, or --builtin NAME"
                    .into(),
            ));
        }
    };
    let goal = args::goal_from_args(&chain, &a)?;
    let (config, options) = a.pipeline.pipeline();
    let overrides = a.query.fill(a.pipeline.overrides())?;
    let mut solver = Solver::new(chain, config)?;
    let query = cli_query(&a, eval::GoalQuery::default());
    solver.set_options(overrides.apply(query.options(&options)))?;
    let setup = solver.prepare(&goal);
    let start = solver.start_for(&goal);
    let sols = answers(&mut solver, &goal, &start, &query)?;
    let code = exit_for(&sols[..1]);
    if a.json {
        print::json(&print::Goals {
            goals: vec![answer_json(&solver, sols)],
        });
    } else {
        outln!(
            "setup {:.3} ms (graphs, start pool)",
            setup.as_secs_f64() * 1e3
        );
        print_answers(&solver, "goal 0", &sols);
    }
    Ok(code)
}

/// `query` with what the command line sets in place of it.
fn cli_query(a: &SolveArgs, mut query: eval::GoalQuery) -> eval::GoalQuery {
    if a.reference.is_some() {
        query.reference.clone_from(&a.reference);
    }
    if a.consistency.is_some() {
        query.consistency.clone_from(&a.consistency);
    }
    if let Some(k) = a.solutions {
        query.solutions = k;
    }
    if let Some(d) = a.min_separation {
        query.min_separation = d;
    }
    query
}

/// The answers to `goal` from `start`: one, or with several solutions asked
/// for, up to that many ([`Solver::solve_many`]).
fn answers(
    solver: &mut Solver,
    goal: &Goal,
    start: &[f64],
    query: &eval::GoalQuery,
) -> edmik::Result<Vec<Solution>> {
    if query.solutions > 1 {
        solver.solve_many(goal, start, query.solutions, query.min_separation)
    } else {
        Ok(vec![solver.solve_from(goal, start)?])
    }
}

/// The JSON of a goal's answers: the first's fields, and with several all
/// of them under `solutions`.
fn answer_json(solver: &Solver, sols: Vec<Solution>) -> GoalAnswer {
    let several = sols.len() > 1;
    let all: Vec<GoalAnswer> = sols
        .iter()
        .map(|s| GoalAnswer::new(solver, s.clone()))
        .collect();
    let mut first = GoalAnswer::new(solver, sols.into_iter().next().expect("an answer"));
    if several {
        first.solutions = all;
    }
    first
}

/// Prints a goal's answers, numbered where there are several.
fn print_answers(solver: &Solver, label: &str, sols: &[Solution]) {
    if sols.len() == 1 {
        print::solution(solver, label, &sols[0]);
        return;
    }
    outln!("{label}: {} solutions", sols.len());
    for (k, sol) in sols.iter().enumerate() {
        print::solution(solver, &format!("{label} solution {k}"), sol);
    }
}

/// 0 when every goal is solved, else 1.
fn exit_for(sols: &[Solution]) -> ExitCode {
    if sols.iter().all(|s| s.status == Status::Solved) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn solve_scenes(path: &Path, a: &SolveArgs) -> edmik::Result<ExitCode> {
    if a.urdf.is_some() || a.builtin.is_some() || a.position.is_some() {
        return Err(edmik::Error::Invalid(
            "a scene file brings its own robot and goals: drop --urdf/--builtin/--position".into(),
        ));
    }
    let scenes = edmik::scene::load_any(path, a.robots.as_deref())?;
    let mut json = a.json.then(print::SceneStream::new);
    let mut solved = true;
    for scene in &scenes {
        if scene.goals.is_empty() && scene.random_goals.is_none() {
            return Err(edmik::Error::Scene {
                path: scene.path.display().to_string(),
                message: "the scene has neither goals nor random_goals: nothing to solve".into(),
            });
        }
        let (config, options) = a.pipeline.pipeline();
        let overrides = a.query.fill(a.pipeline.overrides())?;
        let (config, options) = eval::scene_pipeline(scene, (&config, &options), &overrides);
        let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config)?;
        solver.set_options(options.clone())?;
        let mut warnings = solver.warnings().to_vec();
        // One-time setup before the first goal's clock starts, timed apart.
        let setup = match (scene.goals.first(), scene.random_goals) {
            (Some(g), _) => solver.prepare(g),
            (None, Some(_)) => {
                solver.prepare(&Goal::reached_in_full(&scene.chain, &scene.chain.neutral()))
            }
            (None, None) => std::time::Duration::ZERO,
        };
        // Random goals are drawn one at a time as they are solved: memory
        // does not grow with their number.
        let mut draws = None;
        let goals: Box<dyn Iterator<Item = (usize, Goal)>> = match scene.random_goals {
            Some(rg) if scene.goals.is_empty() => {
                draws = Some(eval::GoalDraws::new(&solver, rg.count, rg.seed));
                Box::new(std::iter::from_fn(|| draws.as_mut()?.next()))
            }
            _ => Box::new(scene.goals.iter().copied().enumerate()),
        };
        let asked = match scene.random_goals {
            Some(rg) if scene.goals.is_empty() => rg.count,
            _ => scene.goals.len(),
        };
        match json.as_mut() {
            Some(j) => j.scene(&scene.name, &scene.chain.name, setup),
            None => {
                outln!(
                    "scene {} ({}): {asked} goal(s); setup {:.3} ms (graphs, start pool)",
                    scene.name,
                    scene.chain.name,
                    setup.as_secs_f64() * 1e3
                );
                for w in &warnings {
                    outln!("  warning: {w}");
                }
            }
        }
        let mut previous: Option<Vec<f64>> = None;
        let base_seed = solver.options().seed;
        let mut made = 0;
        for (i, goal) in goals {
            made += 1;
            // The goal's own query, then the command line's over it.
            let query = cli_query(a, scene.query(i));
            let mut goal_options = overrides.apply(query.options(&options));
            goal_options.seed = eval::goal_seed(base_seed, i);
            solver.set_options(goal_options)?;
            let sols = match (&previous, a.warm_start) {
                (Some(p), true) if query.solutions == 1 => vec![solver.track(&goal, p)?],
                _ => {
                    let start = solver.start_for(&goal);
                    answers(&mut solver, &goal, &start, &query)?
                }
            };
            solved &= sols[0].status == Status::Solved;
            if sols[0].status == Status::Solved {
                previous = Some(sols[0].q.clone());
            }
            match json.as_mut() {
                Some(j) => j.goal(&answer_json(&solver, sols)),
                None => print_answers(&solver, &format!("  goal {i}"), &sols),
            }
        }
        if let Some(d) = &draws {
            let more = eval::draw_warnings(asked, made, d.no_free_configuration());
            solved &= made > 0;
            warnings.extend(more);
        }
        match json.as_mut() {
            Some(j) => j.end_scene(&warnings),
            None => {
                for w in &warnings[solver.warnings().len()..] {
                    outln!("  warning: {w}");
                }
            }
        }
    }
    if let Some(j) = json {
        j.finish();
    }
    Ok(if solved {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `edmik batch`: every scene's goals, a summary per scene; with `--jsonl`
/// a record per goal as it finishes, with `--shard` a part of the batch.
pub(crate) fn batch(a: BatchArgs) -> edmik::Result<ExitCode> {
    let (config, options) = a.pipeline.pipeline();
    let mut merge = eval::Merge::default();
    let mut sink = match &a.jsonl {
        Some(path) if path.as_os_str() == "-" => print::Records::stdout(),
        Some(path) => print::Records::resume(path, &mut merge, a.shard)?,
        None => print::Records::none(),
    };
    let mut scenes = Vec::new();
    let mut errors = Vec::new();
    for path in &a.scenes {
        match edmik::scene::load_any(path, a.robots.as_deref()) {
            Ok(s) => scenes.extend(s),
            Err(e) => {
                eprintln!("edmik: {e}");
                errors.push(eval::SceneError {
                    scene: path.display().to_string(),
                    error: e.to_string(),
                });
            }
        }
    }
    if !a.only.is_empty() {
        let mut named = vec![false; a.only.len()];
        scenes.retain(|scene| match a.only.iter().position(|n| *n == scene.name) {
            Some(k) => {
                named[k] = true;
                true
            }
            None => false,
        });
        for (name, _) in a.only.iter().zip(&named).filter(|(_, found)| !**found) {
            let e = format!("--only: no scene named {name:?} in the files given");
            eprintln!("edmik: {e}");
            errors.push(eval::SceneError {
                scene: name.clone(),
                error: e,
            });
        }
    }
    for e in errors {
        let r = eval::Record::Error(e);
        sink.write(&r)
            .map_err(|e| edmik::Error::Invalid(format!("writing the records: {e}")))?;
        merge.absorb(&r).map_err(edmik::Error::Invalid)?;
    }
    let total: usize = scenes.iter().map(eval::goal_count).sum::<usize>() / a.shard.count.max(1);
    let progress = print::Progress::new(total, a.quiet);
    let mut before = 0;
    let mut at = usize::MAX;
    let counts: Vec<usize> = scenes
        .iter()
        .map(|s| eval::goal_count(s) / a.shard.count.max(1))
        .collect();
    let run = eval::run_batch(
        &scenes,
        ((&config, &options), &a.pipeline.overrides()),
        &eval::BatchOptions {
            threads: a.threads,
            ablation: !a.no_ablation,
            shard: a.shard,
        },
        &mut merge,
        &mut |r| sink.write(r),
        &mut |k, done| {
            if k != at {
                if at != usize::MAX {
                    before += counts[at];
                }
                at = k;
                progress.scene(k, scenes.len(), &scenes[k].name);
            }
            progress.goals(before + done);
        },
    );
    progress.finish();
    sink.finish()?;
    run.map_err(|e| edmik::Error::Invalid(format!("writing the records: {e}")))?;
    let report = merge.report();
    let failed = !report.errors.is_empty();
    // With the records on standard output, the summary goes to standard error.
    print::batch_report(&report, a.json, a.jsonl.as_deref() == Some(Path::new("-")));
    Ok(if failed {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}

/// `edmik path`: follows a scene's paths (or the one `--path` names) among
/// its obstacles, with its options, each path's tolerance and settings, and
/// the command line's over them. Exit status 1 where a path is partial.
pub(crate) fn path(a: PathArgs) -> edmik::Result<ExitCode> {
    let scene = edmik::Scene::load(&a.scene)?;
    let file = scene.path.display().to_string();
    if let Some(n) = a.lines {
        return lines(&a, &scene, n);
    }
    if scene.paths.is_empty() {
        return Err(edmik::Error::Scene {
            path: file,
            message: "the scene has no [[paths]]: nothing to follow (docs/scene-format.md has the `[[paths]]` table)".into(),
        });
    }
    let chosen: Vec<(usize, &edmik::scene::ScenePath)> = match &a.path {
        None => scene.paths.iter().enumerate().collect(),
        Some(want) => {
            let by_name = scene.paths.iter().position(|p| p.name == *want);
            let by_index = want
                .parse::<usize>()
                .ok()
                .filter(|&i| i < scene.paths.len());
            let Some(i) = by_name.or(by_index) else {
                let names: Vec<&str> = scene.paths.iter().map(|p| p.name.as_str()).collect();
                return Err(edmik::Error::Invalid(format!(
                    "--path: no path named {want:?} in {file}, and not an index below {} (paths: {})",
                    scene.paths.len(),
                    names.join(", ")
                )));
            };
            vec![(i, &scene.paths[i])]
        }
    };
    let dof = scene.chain.dof();
    if let Some(steps) = &a.max_joint_step
        && steps.len() != 1
        && steps.len() != dof
    {
        return Err(edmik::Error::Invalid(format!(
            "--max-joint-step: {} values given: give one, or one per joint (the robot has {dof})",
            steps.len()
        )));
    }
    let (config, options) = a.pipeline.pipeline();
    let overrides = a.query.fill(a.pipeline.overrides())?;
    let (config, mut options) = eval::scene_pipeline(&scene, (&config, &options), &overrides);
    if let Some(seed) = a.seed {
        options.seed = seed;
    }
    let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config)?;
    solver.set_options(options.clone())?;
    if !a.json {
        outln!(
            "scene {} ({}): {} path(s)",
            scene.name,
            scene.chain.name,
            chosen.len()
        );
        for w in solver.warnings() {
            outln!("  warning: {w}");
        }
    }
    let mut complete = true;
    let mut answers = Vec::with_capacity(chosen.len());
    for (i, p) in chosen {
        // The path's tolerance over the scene's, the command line's over it.
        solver.set_options(overrides.apply(p.options(&options)))?;
        let mut settings = p.settings.clone();
        if let Some(steps) = &a.max_joint_step {
            settings.max_joint_step.clone_from(steps);
        }
        if let Some(f) = a.jump_factor {
            settings.jump_factor = f;
        }
        let answer = solver.path(&p.waypoints, p.start.as_deref(), &settings)?;
        complete &= answer.complete();
        if !a.json {
            print::path(&p.name, &answer);
        }
        answers.push(print::NamedPath {
            name: p.name.clone(),
            index: i,
            answer,
        });
    }
    if a.json {
        print::json(&print::Paths {
            scene: &scene.name,
            robot: &scene.chain.name,
            warnings: solver.warnings(),
            paths: answers,
        });
    }
    Ok(if complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `edmik path --lines N`: the path benchmark on the scene's robot (and
/// obstacles, unless `--free-space`).
fn lines(a: &PathArgs, scene: &edmik::Scene, n: usize) -> edmik::Result<ExitCode> {
    let (config, options) = a.pipeline.pipeline();
    let overrides = a.query.fill(a.pipeline.overrides())?;
    let (config, options) = eval::scene_pipeline(scene, (&config, &options), &overrides);
    let obstacles: &[edmik::Obstacle] = if a.free_space { &[] } else { &scene.obstacles };
    let mut solver = Solver::with_obstacles(scene.chain.clone(), obstacles, config)?;
    solver.set_options(options)?;
    let mut settings = edmik::PathSettings::default();
    if let Some(steps) = &a.max_joint_step {
        settings.max_joint_step.clone_from(steps);
    }
    if let Some(f) = a.jump_factor {
        settings.jump_factor = f;
    }
    let seed = a.seed.unwrap_or(0);
    let report = eval::run_lines(&mut solver, n, a.length, a.step, seed, &settings)?;
    if a.json {
        print::json(&report);
    } else {
        print::lines(&scene.name, &report);
    }
    Ok(ExitCode::SUCCESS)
}

/// `edmik merge`: the summary of shards' records, as one unsharded batch
/// would print it.
pub(crate) fn merge(a: MergeArgs) -> edmik::Result<ExitCode> {
    let mut merge = eval::Merge::default();
    for path in &a.files {
        print::Records::read(path, &mut merge)?;
    }
    let mut report = merge.report();
    for (scene, missing) in merge.incomplete() {
        let w = format!(
            "{missing} goals have no record: a shard not merged, or not finished (rerun it with the same arguments to resume it)"
        );
        eprintln!("edmik: {scene}: {w}");
        if let Some(run) = report.scenes.iter_mut().find(|r| r.scene == scene) {
            run.warnings.push(w);
        }
    }
    let failed = !report.errors.is_empty();
    print::batch_report(&report, a.json, false);
    Ok(if failed {
        ExitCode::from(2)
    } else {
        ExitCode::SUCCESS
    })
}

/// `edmik scenes generate`: random sphere scenes with free space.
pub(crate) fn generate(a: GenerateArgs) -> edmik::Result<ExitCode> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |e| edmik::Error::Io { path, source: e }
    };
    std::fs::create_dir_all(&a.out).map_err(io(&a.out))?;
    let (chain, robot) = match (&a.urdf, &a.builtin) {
        (Some(u), _) => {
            let (base, tip) = (
                a.base.as_deref().unwrap_or(""),
                a.tip.as_deref().unwrap_or(""),
            );
            let chain = Chain::from_urdf_file(u, base, tip)?;
            let urdf = relative_to(u, &a.out).map_err(io(u))?;
            let table = format!(
                "urdf = {}\nbase = {}\ntip = {}",
                toml_string(&urdf),
                toml_string(base),
                toml_string(tip)
            );
            (chain, table)
        }
        (None, Some(b)) => (
            Chain::builtin_by_name(b)?,
            format!("builtin = {}", toml_string(b)),
        ),
        (None, None) => {
            return Err(edmik::Error::Invalid(
                "give --urdf FILE --base LINK --tip LINK, or --builtin NAME".into(),
            ));
        }
    };
    let set = edmik::scene::SceneSet {
        spheres: a.spheres,
        radius: (a.radius[0], a.radius[1]),
        clearance: a.clearance,
        goals: a.goals,
        seed: a.seed,
    };
    for i in 0..a.count {
        let name = format!("scene-{i:05}");
        let text = set.scene_toml(&chain, &robot, &name, i as u64)?;
        let path = a.out.join(format!("{name}.toml"));
        std::fs::write(&path, text).map_err(io(&path))?;
    }
    outln!(
        "{} scenes of {} spheres for {} in {}",
        a.count,
        a.spheres,
        chain.name,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `path` relative to the folder `dir` (both made absolute first).
fn relative_to(path: &Path, dir: &Path) -> std::io::Result<String> {
    let (path, dir) = (path.canonicalize()?, dir.canonicalize()?);
    let common = path
        .components()
        .zip(dir.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut rel = std::path::PathBuf::new();
    for _ in dir.components().skip(common) {
        rel.push("..");
    }
    rel.extend(path.components().skip(common));
    Ok(rel.display().to_string())
}

/// `s` as a TOML string.
fn toml_string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| format!("{s:?}"))
}

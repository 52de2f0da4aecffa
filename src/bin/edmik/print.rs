//! Output: text tables and answers, and JSON from the library's reports.

use edmik::eval::GoalAnswer;
use edmik::{PathAnswer, Solution, Solver};
use serde::Serialize;

/// `edmik solve --json` with a goal from the command line.
#[derive(Serialize)]
pub(crate) struct Goals {
    pub(crate) goals: Vec<GoalAnswer>,
}

/// `edmik solve --json` with a scene file, streamed: one JSON document
/// `{"scenes":[{"scene","robot","goals":[…],"warnings":[…]},…]}` written a
/// goal at a time, each part from the library's serializable types, so
/// memory does not grow with the number of goals.
pub(crate) struct SceneStream {
    scenes: usize,
    goals: usize,
}

impl SceneStream {
    /// Opens the document.
    pub(crate) fn new() -> SceneStream {
        write(format_args!("{{\"scenes\":["));
        SceneStream {
            scenes: 0,
            goals: 0,
        }
    }

    /// Opens a scene's object.
    pub(crate) fn scene(&mut self, scene: &str, robot: &str, setup: std::time::Duration) {
        let sep = if self.scenes > 0 { "," } else { "" };
        write(format_args!(
            "{sep}{{\"scene\":{},\"robot\":{},\"setup_ms\":{},\"goals\":[",
            to_json(&scene),
            to_json(&robot),
            setup.as_secs_f64() * 1e3
        ));
        self.scenes += 1;
        self.goals = 0;
    }

    /// One goal's answer.
    pub(crate) fn goal(&mut self, answer: &GoalAnswer) {
        let sep = if self.goals > 0 { "," } else { "" };
        write(format_args!("{sep}{}", to_json(answer)));
        self.goals += 1;
    }

    /// Closes a scene's object with its warnings.
    pub(crate) fn end_scene(&mut self, warnings: &[String]) {
        write(format_args!("],\"warnings\":{}}}", to_json(&warnings)));
    }

    /// Closes the document.
    pub(crate) fn finish(self) {
        line(format_args!("]}}"));
    }
}

fn to_json(value: &impl Serialize) -> String {
    serde_json::to_string(value).unwrap_or_else(|e| {
        eprintln!("edmik: cannot write JSON: {e}");
        std::process::exit(2);
    })
}

/// Prints one line to standard output. Where the reader has gone (a closed
/// pipe, as with `| head`), the program ends quietly with status 0; any
/// other write error ends it with a message and status 2.
pub(crate) fn line(args: std::fmt::Arguments) {
    write(format_args!("{args}\n"));
}

/// Prints to standard output, as [`line`] but without the line break.
pub(crate) fn write(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("edmik: cannot write to standard output: {e}");
        std::process::exit(2);
    }
}

/// Prints `value` as one line of JSON.
pub(crate) fn json(value: &impl Serialize) {
    match serde_json::to_string(value) {
        Ok(text) => line(format_args!("{text}")),
        Err(e) => eprintln!("edmik: cannot write JSON: {e}"),
    }
}

/// A fraction as a percentage with one decimal.
pub(crate) fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

/// Prints one goal's answer as text.
pub(crate) fn solution(solver: &Solver, label: &str, sol: &Solution) {
    let chain = solver.chain();
    outln!("{label}: {}", sol.status.as_str());
    if let edmik::Status::Unreachable { excess } = sol.status {
        outln!("  the goal lies {excess:.4} m beyond what the chain can reach");
        return;
    }
    for (j, q) in chain.joints.iter().zip(&sol.q) {
        outln!("  {:<24} {:>+10.6} rad", j.name, q);
    }
    outln!(
        "  position error {:.3e} m, orientation error {:.3e} rad",
        sol.position_error,
        sol.orientation_error
    );
    if let Some(c) = sol.clearance {
        outln!(
            "  min clearance {:+.4} m ({})",
            c.distance,
            solver.describe(&c)
        );
    }
    let probe = match sol.pool_probe {
        Some(rank) => format!(" (probe from start-pool entry {rank})"),
        None if sol.warm => " (warm start: polish only)".into(),
        None if sol.start_probe => " (probe from the start)".into(),
        None => String::new(),
    };
    outln!(
        "  {} attempt(s){}, {} iterations, {:.3} ms",
        sol.attempts,
        probe,
        sol.iterations,
        sol.time.as_secs_f64() * 1e3
    );
    let f = sol.failures.names();
    if !f.is_empty() {
        outln!("  failed: {}", f.join(", "));
    }
}

/// `edmik path --json`: `{"scene","robot","warnings","paths":[…]}`.
#[derive(Serialize)]
pub(crate) struct Paths<'a> {
    pub(crate) scene: &'a str,
    pub(crate) robot: &'a str,
    pub(crate) warnings: &'a [String],
    pub(crate) paths: Vec<NamedPath>,
}

/// One path's answer with its name and index in the scene: `name`,
/// `index`, then the [`PathAnswer`]'s fields.
#[derive(Serialize)]
pub(crate) struct NamedPath {
    pub(crate) name: String,
    pub(crate) index: usize,
    #[serde(flatten)]
    pub(crate) answer: PathAnswer,
}

/// Prints the path benchmark's report as text.
pub(crate) fn lines(scene: &str, r: &edmik::eval::LinesReport) {
    outln!(
        "{scene} ({}, {} obstacles): {} of {} lines drawn ({} m at {} m)",
        r.robot,
        r.obstacles,
        r.drawn,
        r.cases,
        r.length,
        r.step
    );
    let stops: Vec<String> = r.stops.iter().map(|(s, n)| format!("{s} {n}")).collect();
    outln!(
        "  completed {} ({}%){}",
        r.completed,
        pct(r.completion_rate),
        if stops.is_empty() {
            String::new()
        } else {
            format!("; stopped: {}", stops.join(", "))
        }
    );
    outln!(
        "  independent checks: {} steps above the joint threshold, {} waypoints off, {} dense samples in collision, {} below the margin{}",
        r.jumps_above_threshold,
        r.waypoints_off,
        r.dense_collisions,
        r.dense_below_margin,
        r.least_dense_clearance
            .map_or(String::new(), |c| format!(" (least {c:.4} m)"))
    );
    let t = &r.us_per_waypoint;
    outln!(
        "  µs a waypoint: mean {:.2}, median {:.2}, p95 {:.2}; sweep queries a waypoint {:.4}; refined points a line {:.2}",
        t.mean_ms,
        t.median_ms,
        t.p95_ms,
        r.sweep_queries_per_waypoint,
        r.refined_per_line
    );
}

/// Prints one path's answer as text: complete or partial, how far, why it
/// stopped, clearance, joint steps, points and time.
pub(crate) fn path(name: &str, p: &PathAnswer) {
    outln!(
        "  path {name}: {}, {}/{} waypoints ({}%)",
        if p.complete() { "complete" } else { "partial" },
        p.reached,
        p.waypoints,
        pct(p.fraction)
    );
    if let Some(f) = &p.failure {
        outln!("    stopped: {}", f.message);
    }
    match (&p.least_clearance, p.clearance_bound) {
        (Some(c), bound) => outln!(
            "    least clearance {:+.4} m at s = {:.3} ({}); clearance bound {} over the whole motion",
            c.distance,
            c.s,
            c.between,
            bound.map_or("-".into(), |b| format!("{b:+.4} m"))
        ),
        (None, _) => outln!("    no collision checks (no obstacles, no self-collision)"),
    }
    outln!(
        "    largest joint step {:.4} rad; {} points ({} added by refinement); {} start(s) tried",
        p.largest_joint_step,
        p.points.len(),
        p.refined,
        p.starts_tried
    );
    outln!(
        "    {:.1} µs per waypoint ({:.3} ms; setup {:.3} ms)",
        p.time.as_secs_f64() * 1e6 / p.waypoints.max(1) as f64,
        p.time.as_secs_f64() * 1e3,
        p.setup_time.as_secs_f64() * 1e3
    );
}

/// A progress bar on standard error for a batch or a table: goals (trials)
/// done of the total, the rate and the time left, and the scene (row)
/// running. Drawn only when
/// standard error is a terminal and not `quiet`.
pub(crate) struct Progress {
    bar: indicatif::ProgressBar,
}

impl Progress {
    /// A bar over `total` goals.
    pub(crate) fn new(total: usize, quiet: bool) -> Progress {
        use std::io::IsTerminal;
        let bar = if quiet || !std::io::stderr().is_terminal() {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::new(total as u64)
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{prefix} {msg:24!} [{bar:30}] {human_pos}/{human_len} goals, {per_sec}, {eta} left",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress { bar }
    }

    /// Part `k` of `n` (a scene, a row), named `name`, begins.
    pub(crate) fn scene(&self, k: usize, n: usize, name: &str) {
        self.bar.set_prefix(format!("{}/{n}", k + 1));
        self.bar.set_message(name.to_string());
    }

    /// `done` goals of the batch are done.
    pub(crate) fn goals(&self, done: usize) {
        self.bar.set_position(done as u64);
    }

    /// Removes the bar.
    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Where a batch's records go: nowhere, standard output, or a file (a file
/// of the same batch and shard is resumed).
pub(crate) enum Records {
    None,
    Stdout,
    File {
        path: std::path::PathBuf,
        out: std::io::BufWriter<std::fs::File>,
    },
}

impl Records {
    pub(crate) fn none() -> Records {
        Records::None
    }

    pub(crate) fn stdout() -> Records {
        Records::Stdout
    }

    /// Appends to `path`, after reading its records into `merge` (a torn last
    /// line, from a run that was killed, is cut off). An error where the file
    /// holds another shard's records.
    pub(crate) fn resume(
        path: &std::path::Path,
        merge: &mut edmik::eval::Merge,
        shard: edmik::eval::Shard,
    ) -> edmik::Result<Records> {
        let io = |e| edmik::Error::Io {
            path: path.display().to_string(),
            source: e,
        };
        if path.exists() {
            let good = Records::read(path, merge)?;
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(io)?;
            file.set_len(good).map_err(io)?;
            if let Some(other) = merge.shard()
                && other != shard.to_string()
            {
                return Err(edmik::Error::Invalid(format!(
                    "{}: holds the records of shard {other}, not {shard}: give another --jsonl file",
                    path.display()
                )));
            }
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        Ok(Records::File {
            path: path.to_path_buf(),
            out: std::io::BufWriter::new(file),
        })
    }

    /// Reads the records of `path` into `merge`; the length of its complete
    /// records in bytes (a torn last line is left out).
    pub(crate) fn read(
        path: &std::path::Path,
        merge: &mut edmik::eval::Merge,
    ) -> edmik::Result<u64> {
        use std::io::BufRead;
        let io = |e| edmik::Error::Io {
            path: path.display().to_string(),
            source: e,
        };
        let mut reader = std::io::BufReader::new(std::fs::File::open(path).map_err(io)?);
        let (mut good, mut line, mut n) = (0u64, String::new(), 0usize);
        loop {
            line.clear();
            let len = reader.read_line(&mut line).map_err(io)?;
            if len == 0 {
                return Ok(good);
            }
            n += 1;
            let complete = line.ends_with('\n');
            let bad = |message: String| edmik::Error::Scene {
                path: path.display().to_string(),
                message,
            };
            match serde_json::from_str::<edmik::eval::Record>(&line) {
                Ok(r) if complete => {
                    merge
                        .absorb(&r)
                        .map_err(|e| bad(format!("line {n}: {e}")))?;
                    good += len as u64;
                }
                // A last line without its end: the run was killed while writing.
                _ if !complete => return Ok(good),
                Ok(_) => unreachable!("complete lines are matched above"),
                Err(e) => return Err(bad(format!("line {n}: not a batch record: {e}"))),
            }
        }
    }

    /// Writes one record as a line.
    pub(crate) fn write(&mut self, r: &edmik::eval::Record) -> std::io::Result<()> {
        use std::io::Write;
        match self {
            Records::None => Ok(()),
            Records::Stdout => {
                line(format_args!("{}", to_json(r)));
                Ok(())
            }
            Records::File { out, .. } => {
                serde_json::to_writer(&mut *out, r)?;
                out.write_all(b"\n")
            }
        }
    }

    /// Flushes a file's records.
    pub(crate) fn finish(&mut self) -> edmik::Result<()> {
        use std::io::Write;
        if let Records::File { path, out } = self {
            out.flush().map_err(|e| edmik::Error::Io {
                path: path.display().to_string(),
                source: e,
            })?;
        }
        Ok(())
    }
}

/// Prints a batch's summary: a table, or with `json` the JSON document; on
/// standard error where `to_stderr`.
pub(crate) fn batch_report(report: &edmik::eval::BatchReport, json: bool, to_stderr: bool) {
    let say = |text: String| {
        if to_stderr {
            eprintln!("{text}");
        } else {
            line(format_args!("{text}"));
        }
    };
    if json {
        say(to_json(report));
        return;
    }
    let rows: Vec<Vec<String>> = report
        .scenes
        .iter()
        .map(|run| {
            let ab = |f: fn(&edmik::eval::Ablation) -> f64| {
                run.ablation.as_ref().map_or("-".to_string(), |x| pct(f(x)))
            };
            vec![
                run.scene.clone(),
                run.robot.clone(),
                run.goals.to_string(),
                pct(run.success_rate),
                pct(run.collision_free_rate),
                format!("{:.3}", run.timing.mean_ms),
                format!("{:.3}", run.timing.median_ms),
                format!("{:.3}", run.timing.p95_ms),
                ab(|x| x.edm_only.success_rate),
                ab(|x| x.edm_polish.success_rate),
            ]
        })
        .collect();
    let header = [
        "scene", "robot", "goals", "success%", "free%", "mean ms", "median", "p95", "EDM%",
        "+polish%",
    ];
    say(text_table(&header, 2, &rows));
    for run in &report.scenes {
        for w in &run.warnings {
            say(format!("warning: {}: {w}", run.scene));
        }
    }
    for e in &report.errors {
        say(format!("error: {}: {}", e.scene, e.error));
    }
}

/// A plain text table (comfy-table, no borders): `header`, then `rows`; the
/// first `left` columns aligned left, numbers right.
pub(crate) fn text_table(header: &[&str], left: usize, rows: &[Vec<String>]) -> String {
    use comfy_table::{CellAlignment, Table, presets};
    let mut t = Table::new();
    t.load_style(presets::NOTHING).set_header(header.to_vec());
    for r in rows {
        t.add_row(r.clone());
    }
    for (i, c) in t.column_iter_mut().enumerate() {
        if i >= left {
            c.set_cell_alignment(CellAlignment::Right);
        }
    }
    t.to_string()
}

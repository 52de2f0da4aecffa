//! Output: text tables and answers, and JSON from the library's reports.

use edmik::eval::GoalAnswer;
use edmik::{Solution, Solver};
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
    pub(crate) fn scene(&mut self, scene: &str, robot: &str) {
        let sep = if self.scenes > 0 { "," } else { "" };
        write(format_args!(
            "{sep}{{\"scene\":{},\"robot\":{},\"goals\":[",
            to_json(&scene),
            to_json(&robot)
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
    outln!(
        "  {} attempt(s){}, {} iterations, {:.3} ms",
        sol.attempts,
        if sol.warm {
            " (warm start: polish only)"
        } else {
            ""
        },
        sol.iterations,
        sol.time.as_secs_f64() * 1e3
    );
    let f = sol.failures.names();
    if !f.is_empty() {
        outln!("  failed: {}", f.join(", "));
    }
}

/// A progress bar on standard error for a batch: goals done of the total,
/// the rate and the time left, and the scene running. Drawn only when
/// standard error is a terminal and not `quiet`.
pub(crate) struct Progress {
    bar: indicatif::ProgressBar,
    /// Goals of the scenes finished.
    before: std::cell::Cell<u64>,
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
        Progress {
            bar,
            before: std::cell::Cell::new(0),
        }
    }

    /// Scene `k` of `n`, named `name`, begins.
    pub(crate) fn scene(&self, k: usize, n: usize, name: &str) {
        self.bar.set_prefix(format!("scene {}/{n}", k + 1));
        self.bar.set_message(name.to_string());
    }

    /// `done` goals of the running scene are done.
    pub(crate) fn goals(&self, done: usize) {
        self.bar.set_position(self.before.get() + done as u64);
    }

    /// The running scene, of `goals` goals, is done.
    pub(crate) fn scene_done(&self, goals: usize) {
        self.before.set(self.before.get() + goals as u64);
        self.bar.set_position(self.before.get());
    }

    /// Runs `f` (which prints) with the bar out of the way.
    pub(crate) fn suspend(&self, f: impl FnOnce()) {
        self.bar.suspend(f);
    }

    /// Removes the bar.
    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

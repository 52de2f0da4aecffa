//! Output: text tables and answers, and JSON from the library's reports.

use edmik::eval::{GoalAnswer, SceneAnswers};
use edmik::{Solution, Solver};
use serde::Serialize;

/// `edmik solve --json` with a goal from the command line.
#[derive(Serialize)]
pub(crate) struct Goals {
    pub(crate) goals: Vec<GoalAnswer>,
}

/// `edmik solve --json` with a scene file.
#[derive(Serialize)]
pub(crate) struct Scenes {
    pub(crate) scenes: Vec<SceneAnswers>,
}

/// Prints one line to standard output. Where the reader has gone (a closed
/// pipe, as with `| head`), the program ends quietly with status 0; any
/// other write error ends it with a message and status 2.
pub(crate) fn line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.write_all(b"\n")) {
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
        outln!("  the goal lies {excess:.4} m beyond the chain's reach");
        return;
    }
    for (j, q) in chain.joints.iter().zip(&sol.q) {
        outln!("  {:<24} {:>+10.6} rad", j.name, q);
    }
    outln!(
        "  position error {:.3e} m, orientation error {:.3e} rad",
        sol.position_error, sol.orientation_error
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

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

/// Prints `value` as one line of JSON.
pub(crate) fn json(value: &impl Serialize) {
    match serde_json::to_string(value) {
        Ok(text) => println!("{text}"),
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
    println!("{label}: {}", sol.status.as_str());
    if let edmik::Status::Unreachable { excess } = sol.status {
        println!("  the goal lies {excess:.4} m beyond the chain's reach");
        return;
    }
    for (j, q) in chain.joints.iter().zip(&sol.q) {
        println!("  {:<24} {:>+10.6} rad", j.name, q);
    }
    println!(
        "  position error {:.3e} m, orientation error {:.3e} rad",
        sol.position_error, sol.orientation_error
    );
    if let Some(c) = sol.clearance {
        println!(
            "  min clearance {:+.4} m ({})",
            c.distance,
            solver.describe(&c)
        );
    }
    println!(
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
        println!("  failed: {}", f.join(", "));
    }
}

//! The `edmik` command line: `table`, `solve`, `batch`, `path` (each with
//! `--json`), and the pictures: `render`, `report`.

/// `println!` through [`print::line`]: a closed pipe ends the program
/// quietly instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::print::line(format_args!($($t)*))
    };
}

mod args;
mod commands;
mod pictures;
mod print;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Table(a) => commands::table(a),
        Command::Solve(a) => commands::solve(a),
        Command::Batch(a) => commands::batch(a),
        Command::Path(a) => commands::path(a),
        Command::Merge(a) => commands::merge(a),
        Command::Scenes(args::ScenesCommand::Generate(a)) => commands::generate(a),
        Command::Render(a) => pictures::render(a),
        Command::Report(a) => pictures::report(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("edmik: {e}");
            ExitCode::from(2)
        }
    }
}

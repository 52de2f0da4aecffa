//! The picture commands: `render` (SVG of a scene's answers) and `report`
//! (HTML page of a batch), with their arguments.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use edmik::eval;
use edmik::render::{self, Shot};
use edmik::{Goal, Solution, Solver, Status};

use crate::args::PipelineArgs;

#[derive(clap::Args)]
pub(crate) struct RenderArgs {
    /// Scene file (TOML/JSON), or a reference file (`spheres-v1` JSON: its
    /// first scene, or the one `--only` names).
    pub(crate) scene: PathBuf,
    /// Folder of the URDFs named by a reference file.
    #[arg(long)]
    pub(crate) robots: Option<PathBuf>,
    /// The scene to draw, by name as `edmik batch` prints it (a reference
    /// file's `panda/icosahedron`); default: the file's first scene.
    #[arg(long)]
    pub(crate) only: Option<String>,
    /// The goal to draw: its index, from 0, in file order (random goals: in
    /// the order they are drawn). Default 0.
    #[arg(long, conflicts_with_all = ["all", "hardest"])]
    pub(crate) goal: Option<usize>,
    /// Every goal, one picture each: FILE-0.svg, FILE-1.svg, … for `-o FILE.svg`.
    #[arg(long, conflicts_with = "hardest")]
    pub(crate) all: bool,
    /// The hardest goal: the first one not solved, else the one that took
    /// the most attempts (then iterations; then the smallest clearance).
    #[arg(long)]
    pub(crate) hardest: bool,
    /// The SVG file to write.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Leave the solve's time out of the title: with `--time-budget-ms 0`,
    /// the same command then writes the same bytes every run.
    #[arg(long)]
    pub(crate) no_time: bool,
    #[command(flatten)]
    pub(crate) pipeline: PipelineArgs,
}

#[derive(clap::Args)]
pub(crate) struct ReportArgs {
    /// What `edmik batch --json` printed.
    pub(crate) batch: PathBuf,
    /// The HTML file to write.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Folder of example pictures, `NAME.svg` per scene (its name with `/`
    /// as `-`, as `edmik render --hardest -o DIR/NAME.svg` writes them):
    /// each one found is embedded and linked from its scene's row.
    #[arg(long)]
    pub(crate) examples: Option<PathBuf>,
}

/// `edmik render`: pictures of a scene's answers.
pub(crate) fn render(a: RenderArgs) -> edmik::Result<ExitCode> {
    let scenes = edmik::scene::load_any(&a.scene, a.robots.as_deref())?;
    let scene = match &a.only {
        Some(name) => scenes.iter().find(|s| s.name == *name).ok_or_else(|| {
            edmik::Error::Invalid(format!(
                "--only: no scene named {name:?} in {} (scenes: {})",
                a.scene.display(),
                scenes
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?,
        None => scenes.first().ok_or_else(|| edmik::Error::Scene {
            path: a.scene.display().to_string(),
            message: "the file holds no scene".into(),
        })?,
    };
    let (config, options) = a.pipeline.pipeline();
    let (config, options) =
        eval::scene_pipeline(scene, (&config, &options), &a.pipeline.overrides());
    let mut solver = Solver::with_obstacles(scene.chain.clone(), &scene.obstacles, config)?;
    solver.set_options(options)?;
    // The goals as `edmik solve` and `edmik batch` see them: the explicit
    // ones, else the random ones, drawn one at a time.
    let asked = eval::goal_count(scene);
    let goals: Box<dyn Iterator<Item = (usize, Goal)>> = match scene.random_goals {
        _ if !scene.goals.is_empty() => Box::new(scene.goals.clone().into_iter().enumerate()),
        Some(rg) => Box::new(eval::GoalDraws::new(&solver, rg.count, rg.seed)),
        None => {
            return Err(edmik::Error::Scene {
                path: scene.path.display().to_string(),
                message: "the scene has neither goals nor random_goals: nothing to draw".into(),
            });
        }
    };
    let pick = a.goal.unwrap_or(0);
    if !a.all && !a.hardest && pick >= asked {
        return Err(edmik::Error::Invalid(format!(
            "--goal {pick}: scene {} has {asked} goal(s), numbered from 0",
            scene.name
        )));
    }
    let base_seed = solver.options().seed;
    let solve = |solver: &mut Solver, i: usize, goal: &Goal| {
        // Goal i's seed, as `edmik solve` and `edmik batch` give it.
        solver.set_seed(eval::goal_seed(base_seed, i));
        solver.solve(goal)
    };
    let mut answers: Vec<(usize, Goal, Solution)> = Vec::new();
    let mut hardest: Option<(usize, Goal, Solution)> = None;
    let mut seen = 0;
    for (i, goal) in goals {
        seen = i + 1;
        if !a.all && !a.hardest {
            if i == pick {
                let sol = solve(&mut solver, i, &goal);
                answers.push((i, goal, sol));
                break;
            }
            continue;
        }
        let sol = solve(&mut solver, i, &goal);
        if a.all {
            answers.push((i, goal, sol));
        } else if hardest.as_ref().is_none_or(|(_, _, h)| harder(&sol, h)) {
            hardest = Some((i, goal, sol));
        }
    }
    answers.extend(hardest);
    if answers.is_empty() {
        return Err(edmik::Error::Invalid(match seen {
            0 => format!(
                "scene {}: no goal could be drawn (no collision-free configuration within the joint limits)",
                scene.name
            ),
            _ => format!(
                "--goal {pick}: scene {} has only {seen} goal(s) (collision-free configurations are rare), numbered from 0",
                scene.name
            ),
        }));
    }
    for (i, goal, sol) in &answers {
        let label = format!("{}, goal {i} of {asked}", scene.name);
        let shot = Shot::of_answer(&solver, goal, sol, &label, !a.no_time);
        let picture = render::draw(&shot)?;
        let path = if a.all {
            numbered(&a.output, *i)
        } else {
            a.output.clone()
        };
        write(&path, &picture.svg)?;
        outln!(
            "{}: {}, goal {i}: {}",
            path.display(),
            scene.name,
            sol.status.as_str()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether answer `a` was harder to find than `b`: not solved where `b` is,
/// else more attempts, then more iterations, then a smaller clearance.
fn harder(a: &Solution, b: &Solution) -> bool {
    let solved = |s: &Solution| s.status == Status::Solved;
    if solved(a) != solved(b) {
        return !solved(a);
    }
    let clearance = |s: &Solution| s.clearance.map_or(f64::INFINITY, |c| c.distance);
    (a.attempts, a.iterations)
        .cmp(&(b.attempts, b.iterations))
        .then(clearance(b).total_cmp(&clearance(a)))
        .is_gt()
}

/// `FILE.svg` → `FILE-i.svg`.
fn numbered(path: &Path, i: usize) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("render".into(), |s| s.to_string_lossy());
    let name = match path.extension() {
        Some(e) => format!("{stem}-{i}.{}", e.to_string_lossy()),
        None => format!("{stem}-{i}"),
    };
    path.with_file_name(name)
}

fn write(path: &Path, text: &str) -> edmik::Result<()> {
    std::fs::write(path, text).map_err(|e| {
        edmik::Error::Invalid(format!("-o {}: cannot write the file: {e}", path.display()))
    })
}

/// `edmik report`: one HTML page of a batch's results.
pub(crate) fn report(a: ReportArgs) -> edmik::Result<ExitCode> {
    let batch = edmik::report::Batch::read(&a.batch)?;
    let examples = match &a.examples {
        Some(dir) => edmik::report::Examples::read(dir, &batch)?,
        None => edmik::report::Examples::default(),
    };
    let html = edmik::report::html(&batch, &examples)?;
    write(&a.output, &html)?;
    outln!(
        "{}: {} scene(s), {} example(s)",
        a.output.display(),
        batch.scenes.len(),
        examples.len()
    );
    Ok(ExitCode::SUCCESS)
}

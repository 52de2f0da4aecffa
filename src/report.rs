//! The HTML report of a batch: one self-contained page with the summary
//! table and its plots as inline SVG (drawn with `plotters`' SVG backend),
//! and, where given, a picture of each scene's hardest goal.
//!
//! The scheme: [`Batch::read`] reads what `edmik batch --json` printed into
//! per-scene [`SceneSummary`]s (fields it does not know are ignored, so the
//! batch may gain fields); [`Examples::read`] finds the example pictures
//! `DIR/NAME.svg` that `edmik render` wrote; [`html`] writes the page. The
//! page needs no network: its style is inline and its pictures are embedded
//! as data URLs. The same inputs give the same bytes.
//!
//! The batch JSON holds one summary per scene, so the time figure plots its
//! mean, median and 95th percentile per scene on a log axis; a distribution
//! of solve times (a CDF) needs per-goal records. A reader of those (JSON
//! lines of per-goal answers) would be a second arm of [`Batch::parse`]: it
//! tells the formats apart by their first line and fills the same [`Batch`].
//!
//! This module is the outer ring: it uses the library as a user does, and
//! nothing in the pipeline imports it.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentedCoord;
use plotters::coord::types::RangedCoordusize;
use plotters::element::BackendCoordOnly;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Deserialize;

use crate::error::{Error, Result};
use crate::render::escape;

/// One scene's summary, as `edmik batch --json` prints it
/// ([`SceneRun`](crate::eval::SceneRun)).
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct SceneSummary {
    /// Scene name.
    pub scene: String,
    /// Robot name.
    pub robot: String,
    /// Goals run.
    pub goals: usize,
    /// Fraction solved (0 … 1).
    pub success_rate: f64,
    /// Fraction whose answer is collision-free (0 … 1).
    pub collision_free_rate: f64,
    /// Mean time per goal, ms.
    pub mean_ms: f64,
    /// Median time per goal, ms.
    pub median_ms: f64,
    /// 95th percentile of the time per goal, ms.
    pub p95_ms: f64,
    /// Goals per status.
    #[serde(default)]
    pub statuses: BTreeMap<String, usize>,
    /// Smallest clearance among solved goals, m (`None`: no obstacles).
    #[serde(default)]
    pub min_clearance: Option<f64>,
    /// Mean attempts per goal.
    pub mean_attempts: f64,
    /// The one-attempt ablation, if the batch ran it.
    #[serde(default)]
    pub ablation: Option<Ablation>,
    /// The scene's warnings.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// The success rates of the batch's ablation.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct Ablation {
    /// The Riemannian solve alone, one attempt.
    pub edm_only: Rates,
    /// Plus polish, one attempt.
    pub edm_polish: Rates,
}

/// A success rate.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
pub struct Rates {
    /// Fraction solved.
    pub success_rate: f64,
}

/// A scene or file that could not run.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct SceneFailure {
    /// The scene's name or the file's path.
    pub scene: String,
    /// What went wrong.
    pub error: String,
}

/// A batch's results, as the report reads them.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    /// Where they came from (a path, for the page and for errors).
    pub source: String,
    /// One summary per scene that ran, in batch order.
    pub scenes: Vec<SceneSummary>,
    /// The scenes that could not run.
    pub errors: Vec<SceneFailure>,
    /// Per scene (in `scenes` order), every goal's solve time in ms, sorted,
    /// where the batch came as per-goal records (`edmik batch --jsonl`);
    /// empty for a summary.
    pub times: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct BatchJson {
    scenes: Vec<SceneSummary>,
    #[serde(default)]
    errors: Vec<SceneFailure>,
}

impl Batch {
    /// Reads a file of `edmik batch --json` output, or of `edmik batch
    /// --jsonl` records (one shard's, or a whole batch's): then the summary
    /// is the records' [`Merge`](crate::eval::Merge) and every goal's time
    /// is kept for the distribution. An error naming the file where it
    /// cannot be read, is neither, or holds no scene.
    pub fn read(path: impl AsRef<Path>) -> Result<Batch> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let source = path.display().to_string();
        let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        let records = serde_json::from_str::<serde_json::Value>(first)
            .is_ok_and(|v| v.get("record").is_some());
        if records {
            Batch::from_records(&text, &source)
        } else {
            Batch::parse(&text, &source)
        }
    }

    /// Batch results from `edmik batch --jsonl` records.
    pub fn from_records(text: &str, source: &str) -> Result<Batch> {
        use crate::eval::{Merge, Record};
        let bad = |message: String| Error::Invalid(format!("{source}: {message}"));
        let mut merge = Merge::default();
        let mut times: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
        for (n, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let r: Record = serde_json::from_str(line)
                .map_err(|e| bad(format!("line {}: not a batch record: {e}", n + 1)))?;
            let fresh = match &r {
                Record::Goal(g) => !merge.has_goal(g.scene_index, g.goal),
                _ => false,
            };
            merge
                .absorb(&r)
                .map_err(|e| bad(format!("line {}: {e}", n + 1)))?;
            if let (Record::Goal(g), true) = (&r, fresh) {
                times.entry(g.scene_index).or_default().push(g.time_ms);
            }
        }
        let summary = serde_json::to_string(&merge.report())
            .map_err(|e| bad(format!("cannot summarise the records: {e}")))?;
        let mut batch = Batch::parse(&summary, source)?;
        // Scenes with a header, in batch order: as the summary lists them.
        batch.times = merge
            .scene_indices()
            .into_iter()
            .map(|k| {
                let mut t = times.remove(&k).unwrap_or_default();
                t.sort_by(f64::total_cmp);
                t
            })
            .collect();
        Ok(batch)
    }

    /// Parses batch results; `source` names them in errors and on the page.
    pub fn parse(text: &str, source: &str) -> Result<Batch> {
        let bad = |message: String| Error::Invalid(format!("{source}: {message}"));
        let mut de = serde_json::Deserializer::from_str(text);
        let json: BatchJson = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            bad(format!(
                "not an `edmik batch --json` report ({{\"scenes\":[…],\"errors\":[…]}}): at {}: {}",
                e.path(),
                e.inner()
            ))
        })?;
        de.end()
            .map_err(|e| bad(format!("more after the batch report: {e}")))?;
        if json.scenes.is_empty() {
            return Err(bad(format!(
                "the batch holds no scene that ran ({} error(s)): nothing to report",
                json.errors.len()
            )));
        }
        Ok(Batch {
            source: source.to_string(),
            scenes: json.scenes,
            errors: json.errors,
            times: Vec::new(),
        })
    }
}

/// The file name of a scene's example picture: its name with every
/// character but letters, digits, `.`, `_` and `-` as `-`, then `.svg`
/// (`panda/icosahedron` → `panda-icosahedron.svg`).
pub fn example_name(scene: &str) -> String {
    let stem: String = scene
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '-'
            }
        })
        .collect();
    format!("{stem}.svg")
}

/// Example pictures found for a batch's scenes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Examples {
    /// Scene name → the SVG's text.
    found: BTreeMap<String, String>,
}

impl Examples {
    /// The pictures `dir/`[`example_name`]`(scene)` of `batch`'s scenes that
    /// exist. An error where `dir` is not a folder or a picture cannot be
    /// read.
    pub fn read(dir: &Path, batch: &Batch) -> Result<Examples> {
        if !dir.is_dir() {
            return Err(Error::Invalid(format!(
                "--examples {}: not a folder",
                dir.display()
            )));
        }
        let mut found = BTreeMap::new();
        for s in &batch.scenes {
            let path = dir.join(example_name(&s.scene));
            if path.is_file() {
                let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
                found.insert(s.scene.clone(), text);
            }
        }
        Ok(Examples { found })
    }

    /// An example for `scene`.
    pub fn insert(&mut self, scene: &str, svg: String) {
        self.found.insert(scene.to_string(), svg);
    }

    /// How many scenes have an example.
    pub fn len(&self) -> usize {
        self.found.len()
    }

    /// Whether no scene has one.
    pub fn is_empty(&self) -> bool {
        self.found.is_empty()
    }
}

/// The figures of a report, by their element ids, in page order.
pub const FIGURES: [&str; 4] = ["fig-rates", "fig-times", "fig-attempts", "fig-clearance"];

/// The id of the figure a report of per-goal records adds: the cumulative
/// distribution of each scene's solve times.
pub const CDF_FIGURE: &str = "fig-times-cdf";

/// The element id of a scene's row in the summary table.
pub fn row_id(scene: &str) -> String {
    format!("scene-{}", example_name(scene).trim_end_matches(".svg"))
}

/// The page: the summary table (a row per scene, with a link to its
/// example where there is one), the four figures ([`FIGURES`]), the
/// errors, and the examples.
pub fn html(batch: &Batch, examples: &Examples) -> Result<String> {
    let mut h = String::with_capacity(256 * 1024);
    let goals: usize = batch.scenes.iter().map(|s| s.goals).sum();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!(
        "<title>edmik batch report: {}</title>\n",
        escape(&batch.source)
    ));
    h.push_str(STYLE);
    h.push_str("</head>\n<body>\n<h1>edmik batch report</h1>\n");
    h.push_str(&format!(
        "<p>From <code>{}</code>: {} scene(s), {} goal(s){}.</p>\n",
        escape(&batch.source),
        batch.scenes.len(),
        goals,
        if batch.errors.is_empty() {
            String::new()
        } else {
            format!(", {} scene(s) that could not run", batch.errors.len())
        }
    ));
    summary_table(&mut h, batch, examples);
    let names: Vec<String> = batch.scenes.iter().map(|s| s.scene.clone()).collect();
    let figures: [(&str, &str, String); 4] = [
        (
            "Success and collision-free rate",
            "Per scene: the share of goals solved (pose, limits and clearance checked) and the share whose answer parry found collision-free.",
            rates_plot(batch, &names)?,
        ),
        (
            "Solve time",
            "Per scene, on a log axis: the mean, the median and the 95th percentile of the time per goal (a report of per-goal records, `edmik batch --jsonl`, adds their whole distribution).",
            times_plot(batch, &names)?,
        ),
        (
            "Attempts per goal",
            "Per scene: the mean number of attempts (the first start plus restarts) a goal took.",
            bars_plot(
                batch,
                &names,
                &batch
                    .scenes
                    .iter()
                    .map(|s| Some(s.mean_attempts))
                    .collect::<Vec<_>>(),
                Axis::Linear,
                "mean attempts per goal",
                RGBColor(0x4c, 0x78, 0xa8),
                |x| format!("{x:.2}"),
                "",
            )?,
        ),
        (
            "Minimum clearance",
            "Per scene, on a log axis: the smallest clearance among the solved goals' answers, metres (clearances under 1e-6 m are drawn at 1e-6 m and labelled with their value).",
            bars_plot(
                batch,
                &names,
                &batch
                    .scenes
                    .iter()
                    .map(|s| s.min_clearance)
                    .collect::<Vec<_>>(),
                Axis::Log(CLEARANCE_FLOOR),
                "smallest clearance among solved goals, m (log scale)",
                RGBColor(0x2a, 0x9d, 0x5c),
                |x| format!("{x:.2e} m"),
                "none (no obstacles, or no goal solved)",
            )?,
        ),
    ];
    for (id, (title, caption, svg)) in FIGURES.iter().zip(figures) {
        h.push_str(&format!(
            "<figure id=\"{id}\">\n<h2>{}</h2>\n{svg}\n<figcaption>{}</figcaption>\n</figure>\n",
            escape(title),
            escape(caption)
        ));
        if *id == "fig-times" && !batch.times.is_empty() {
            h.push_str(&format!(
                "<figure id=\"{CDF_FIGURE}\">\n<h2>Distribution of solve times</h2>\n{}\n<figcaption>Per scene, from its per-goal records: the share of goals solved within a time (a cumulative distribution, log time axis).</figcaption>\n</figure>\n",
                cdf_plot(batch, &names)?
            ));
        }
    }
    if !batch.errors.is_empty() {
        h.push_str("<h2 id=\"errors\">Scenes that could not run</h2>\n<ul>\n");
        for e in &batch.errors {
            h.push_str(&format!(
                "<li><b>{}</b>: {}</li>\n",
                escape(&e.scene),
                escape(&e.error)
            ));
        }
        h.push_str("</ul>\n");
    }
    if !examples.is_empty() {
        h.push_str("<h2 id=\"examples\">Hardest goals</h2>\n<p>The pictures given with <code>--examples</code>, as <code>edmik render --hardest</code> draws them: each scene's hardest goal (the first not solved, else the one that took the most attempts).</p>\n");
        for s in &batch.scenes {
            if let Some(svg) = examples.found.get(&s.scene) {
                h.push_str(&format!(
                    "<section id=\"example-{}\">\n<h3>{}</h3>\n<img alt=\"{}\" src=\"data:image/svg+xml;base64,{}\">\n</section>\n",
                    row_id(&s.scene),
                    escape(&s.scene),
                    escape(&format!("the hardest goal of {}", s.scene)),
                    base64(svg.as_bytes())
                ));
            }
        }
    }
    h.push_str("</body>\n</html>\n");
    Ok(h)
}

const STYLE: &str = "<style>
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1250px; color: #222; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border-bottom: 1px solid #ddd; padding: 3px 8px; text-align: right; }
th { background: #f2f2f2; }
td.name, th.name { text-align: left; }
tr.failing td { background: #fff2f0; }
figure { margin: 2em 0; }
figcaption { font-size: 13px; color: #555; max-width: 850px; }
section img { max-width: 100%; border: 1px solid #ddd; }
code { background: #f4f4f4; padding: 0 3px; }
</style>
";

/// A clearance for the table: four decimals, or three digits in scientific
/// notation below a millimetre.
fn metres(x: f64) -> String {
    if x.abs() >= 1e-3 || x == 0.0 {
        format!("{x:.4}")
    } else {
        format!("{x:.2e}")
    }
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn summary_table(h: &mut String, batch: &Batch, examples: &Examples) {
    let ablation = batch.scenes.iter().any(|s| s.ablation.is_some());
    h.push_str("<h2 id=\"summary\">Summary</h2>\n<table>\n<tr><th class=\"name\">scene</th><th class=\"name\">robot</th><th>goals</th><th>success %</th><th>collision-free %</th><th>mean ms</th><th>median ms</th><th>p95 ms</th><th>attempts</th><th>min clearance m</th>");
    if ablation {
        h.push_str("<th>EDM %</th><th>+polish %</th>");
    }
    h.push_str("<th class=\"name\">statuses</th><th class=\"name\">example</th></tr>\n");
    for s in &batch.scenes {
        let statuses: Vec<String> = s.statuses.iter().map(|(k, n)| format!("{k} {n}")).collect();
        h.push_str(&format!(
            "<tr id=\"{}\"{}><td class=\"name\">{}</td><td class=\"name\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.2}</td><td>{}</td>",
            row_id(&s.scene),
            if s.success_rate < 1.0 { " class=\"failing\"" } else { "" },
            escape(&s.scene),
            escape(&s.robot),
            s.goals,
            pct(s.success_rate),
            pct(s.collision_free_rate),
            s.mean_ms,
            s.median_ms,
            s.p95_ms,
            s.mean_attempts,
            s.min_clearance.map_or("–".to_string(), metres),
        ));
        if ablation {
            let (e, p) = s.ablation.map_or(("–".into(), "–".into()), |a| {
                (pct(a.edm_only.success_rate), pct(a.edm_polish.success_rate))
            });
            h.push_str(&format!("<td>{e}</td><td>{p}</td>"));
        }
        let example = if examples.found.contains_key(&s.scene) {
            format!("<a href=\"#example-{}\">hardest goal</a>", row_id(&s.scene))
        } else {
            "–".to_string()
        };
        h.push_str(&format!(
            "<td class=\"name\">{}</td><td class=\"name\">{example}</td></tr>\n",
            escape(&statuses.join(", "))
        ));
    }
    h.push_str("</table>\n");
    let warned: Vec<&SceneSummary> = batch
        .scenes
        .iter()
        .filter(|s| !s.warnings.is_empty())
        .collect();
    if !warned.is_empty() {
        h.push_str("<p>Warnings:</p>\n<ul>\n");
        for s in warned {
            for w in &s.warnings {
                h.push_str(&format!(
                    "<li><b>{}</b>: {}</li>\n",
                    escape(&s.scene),
                    escape(w)
                ));
            }
        }
        h.push_str("</ul>\n");
    }
}

/// Standard base64 of `bytes`, padded.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

// ---------------------------------------------------------------------------
// Plots: horizontal, a row per scene, top to bottom in batch order.
// ---------------------------------------------------------------------------

const PLOT_W: u32 = 900;
const FONT: &str = "sans-serif";

fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::Invalid(format!("report: cannot draw a plot: {e}"))
}

/// The plot's height for `rows` rows of `row` pixels.
fn plot_height(rows: usize, row: u32) -> u32 {
    70 + row * rows as u32
}

/// Room for the scene names, pixels.
fn label_room(names: &[String]) -> u32 {
    let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(4);
    (longest as u32 * 7 + 16).clamp(60, 320)
}

/// Draws into an SVG string with `f`.
fn svg_plot(
    (w, h): (u32, u32),
    f: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> Result<()>,
) -> Result<String> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        f(&root)?;
        root.present().map_err(plot_error)?;
    }
    Ok(buf)
}

/// Rows on a plot of `n` scenes: one a scene, and at least two (a segmented
/// axis of one value has no width).
fn rows(n: usize) -> usize {
    n.max(2)
}

/// The row of scene `i` of `n` on a segmented axis (the first on top).
fn row(i: usize, n: usize) -> usize {
    rows(n) - 1 - i
}

/// The segmented axis of `n` scenes' rows.
fn row_axis(n: usize) -> SegmentedCoord<RangedCoordusize> {
    (0..rows(n) - 1).into_segmented()
}

/// The clearance axis' floor, metres.
const CLEARANCE_FLOOR: f64 = 1e-6;

/// Room on a plot's right for its legend, pixels.
const LEGEND_ROOM: u32 = 150;

type Rows = SegmentedCoord<RangedCoordusize>;

/// The text style of a note on a plot: left-aligned, centred on its row.
fn note_style() -> TextStyle<'static> {
    TextStyle::from((FONT, 11).into_font()).pos(Pos::new(HPos::Left, VPos::Center))
}

/// "no goals" on the rows of the scenes that ran none, at `x`.
fn no_goals<'a, X: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Rows>>,
    batch: &Batch,
    x: f64,
) -> Result<()> {
    let n = batch.scenes.len();
    chart
        .draw_series::<BackendCoordOnly, _, _, _>(
            batch
                .scenes
                .iter()
                .enumerate()
                .filter(|(_, s)| s.goals == 0)
                .map(|(i, _)| {
                    Text::new(
                        " no goals",
                        (x, SegmentValue::CenterOf(row(i, n))),
                        note_style(),
                    )
                }),
        )
        .map_err(plot_error)?;
    Ok(())
}

fn rates_plot(batch: &Batch, names: &[String]) -> Result<String> {
    let n = names.len();
    svg_plot((PLOT_W, plot_height(n, 30)), |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .margin_right(LEGEND_ROOM)
            .x_label_area_size(40)
            .y_label_area_size(label_room(names))
            .build_cartesian_2d(0f64..100f64, row_axis(n))
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(rows(n))
            .y_label_formatter(&|v| label_of(v, names))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("percent of the scene's goals")
            .label_style((FONT, 12))
            .draw()
            .map_err(plot_error)?;
        let (_, height) = chart.plotting_area().dim_in_pixel();
        let half = (height as f64 / rows(n) as f64 / 2.0).floor() as u32;
        let series = [
            ("solved", RGBColor(0x2a, 0x9d, 0x5c), true),
            ("collision-free", RGBColor(0x4c, 0x78, 0xa8), false),
        ];
        let mut legend_items = Vec::new();
        for (label, colour, solved) in series {
            // Two bars a row: solved above, collision-free below.
            let (top, bottom) = if solved { (3, half) } else { (half, 3) };
            chart
                .draw_series(
                    batch
                        .scenes
                        .iter()
                        .enumerate()
                        .filter(|(_, s)| s.goals > 0)
                        .map(|(i, s)| {
                            let rate = if solved {
                                s.success_rate
                            } else {
                                s.collision_free_rate
                            };
                            let r = row(i, n);
                            let mut bar = Rectangle::new(
                                [
                                    (0.0, SegmentValue::Exact(r + 1)),
                                    ((100.0 * rate).clamp(0.0, 100.0), SegmentValue::Exact(r)),
                                ],
                                colour.filled(),
                            );
                            bar.set_margin(top, bottom, 0, 0);
                            bar
                        }),
                )
                .map_err(plot_error)?;
            legend_items.push((label, Mark::Square, colour));
        }
        no_goals(&mut chart, batch, 0.0)?;
        legend(root, &legend_items)
    })
}

/// The whole decades that hold the positive finite `values` (at least one
/// decade; 1e-3 … 1 where there are none), for a log axis.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, 0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf((hi.log10() + 1e-9).ceil());
    (lo, if hi <= lo { lo * 10.0 } else { hi })
}

/// One line a scene: the share of its goals done within each time, on a log
/// time axis.
fn cdf_plot(batch: &Batch, names: &[String]) -> Result<String> {
    let (lo, hi) = decades(batch.times.iter().flatten().copied());
    const PALETTE: [RGBColor; 8] = [
        RGBColor(0x4c, 0x78, 0xa8),
        RGBColor(0xf5, 0x8b, 0x1f),
        RGBColor(0x2a, 0x9d, 0x5c),
        RGBColor(0xd6, 0x27, 0x28),
        RGBColor(0x94, 0x67, 0xbd),
        RGBColor(0x8c, 0x56, 0x4b),
        RGBColor(0xe3, 0x77, 0xc2),
        RGBColor(0x7f, 0x7f, 0x7f),
    ];
    svg_plot((PLOT_W, 420), |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .margin_right(LEGEND_ROOM)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|x| trim_number(*x))
            .x_desc("time per goal, ms (log scale)")
            .y_desc("share of goals")
            .label_style((FONT, 12))
            .draw()
            .map_err(plot_error)?;
        for (k, t) in batch.times.iter().enumerate() {
            let n = t.len().max(1) as f64;
            let colour = PALETTE[k % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    t.iter()
                        .enumerate()
                        .map(|(i, &x)| (x.clamp(lo, hi), (i + 1) as f64 / n)),
                    colour.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(names.get(k).cloned().unwrap_or_default())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(plot_error)?;
        Ok(())
    })
}

fn times_plot(batch: &Batch, names: &[String]) -> Result<String> {
    let n = names.len();
    let ran = || batch.scenes.iter().enumerate().filter(|(_, s)| s.goals > 0);
    let (lo, hi) = decades(ran().flat_map(|(_, s)| [s.mean_ms, s.median_ms, s.p95_ms]));
    let at = |x: f64| x.clamp(lo, hi);
    svg_plot((PLOT_W, plot_height(n, 24)), |root| {
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .margin_right(LEGEND_ROOM)
            .x_label_area_size(40)
            .y_label_area_size(label_room(names))
            .build_cartesian_2d((lo..hi).log_scale(), row_axis(n))
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .y_labels(rows(n))
            .y_label_formatter(&|v| label_of(v, names))
            .x_label_formatter(&|x| trim_number(*x))
            .x_desc("time per goal, ms (log scale)")
            .label_style((FONT, 12))
            .draw()
            .map_err(plot_error)?;
        let grey = RGBColor(0x88, 0x88, 0x88);
        chart
            .draw_series(ran().map(|(i, s)| {
                let y = SegmentValue::CenterOf(row(i, n));
                PathElement::new(
                    vec![(at(s.median_ms), y.clone()), (at(s.p95_ms), y)],
                    grey.stroke_width(2),
                )
            }))
            .map_err(plot_error)?;
        let median = RGBColor(0x4c, 0x78, 0xa8);
        let mean = RGBColor(0xf5, 0x8b, 0x1f);
        let p95 = RGBColor(0xd6, 0x27, 0x28);
        chart
            .draw_series(ran().map(|(i, s)| {
                Circle::new(
                    (at(s.median_ms), SegmentValue::CenterOf(row(i, n))),
                    5,
                    median.filled(),
                )
            }))
            .map_err(plot_error)?;
        chart
            .draw_series(ran().map(|(i, s)| {
                TriangleMarker::new(
                    (at(s.mean_ms), SegmentValue::CenterOf(row(i, n))),
                    6,
                    mean.filled(),
                )
            }))
            .map_err(plot_error)?;
        chart
            .draw_series(ran().map(|(i, s)| {
                Cross::new(
                    (at(s.p95_ms), SegmentValue::CenterOf(row(i, n))),
                    5,
                    p95.stroke_width(2),
                )
            }))
            .map_err(plot_error)?;
        no_goals(&mut chart, batch, lo)?;
        legend(
            root,
            &[
                ("median", Mark::Dot, median),
                ("mean", Mark::Triangle, mean),
                ("95th percentile", Mark::Cross, p95),
                ("median to p95", Mark::Square, grey),
            ],
        )
    })
}

/// How a bar plot's value axis runs.
#[derive(Clone, Copy)]
enum Axis {
    /// Linear from 0 (or the smallest value, if negative).
    Linear,
    /// Logarithmic from this floor; smaller values are drawn at it.
    Log(f64),
}

/// One bar a row, `values[i]` for scene `i`, labelled with `label` of it
/// (`None`: no bar, `missing` as the label; a scene with no goals: "no
/// goals").
#[allow(clippy::too_many_arguments)]
fn bars_plot(
    batch: &Batch,
    names: &[String],
    values: &[Option<f64>],
    axis: Axis,
    x_desc: &str,
    colour: RGBColor,
    label: impl Fn(f64) -> String,
    missing: &str,
) -> Result<String> {
    let n = names.len();
    let finite: Vec<f64> = values
        .iter()
        .flatten()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    let (lo, hi) = finite
        .iter()
        .fold((0f64, 0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    let bars = |base: f64| {
        values
            .iter()
            .enumerate()
            .filter(|(i, _)| batch.scenes[*i].goals > 0)
            .map(move |(i, v)| (i, v.filter(|x| x.is_finite()), base))
    };
    let draw = |root: &DrawingArea<SVGBackend, Shift>| -> Result<()> {
        let builder = |root| {
            let mut b = ChartBuilder::on(root);
            b.margin(12)
                .margin_right(LEGEND_ROOM)
                .x_label_area_size(40)
                .y_label_area_size(label_room(names));
            b
        };
        match axis {
            Axis::Linear => {
                let hi = if hi > lo { hi * 1.15 } else { lo + 1.0 };
                let mut chart = builder(root)
                    .build_cartesian_2d(lo..hi, row_axis(n))
                    .map_err(plot_error)?;
                chart
                    .configure_mesh()
                    .disable_y_mesh()
                    .y_labels(rows(n))
                    .y_label_formatter(&|v| label_of(v, names))
                    .x_desc(x_desc)
                    .label_style((FONT, 12))
                    .draw()
                    .map_err(plot_error)?;
                draw_bars(&mut chart, bars(0.0), n, colour, &label, missing)?;
                no_goals(&mut chart, batch, 0f64.max(lo))
            }
            Axis::Log(floor) => {
                let top = 10f64.powf((hi.max(floor * 10.0).log10() + 1e-9).ceil());
                let mut chart = builder(root)
                    .build_cartesian_2d((floor..top).log_scale(), row_axis(n))
                    .map_err(plot_error)?;
                chart
                    .configure_mesh()
                    .disable_y_mesh()
                    .y_labels(rows(n))
                    .y_label_formatter(&|v| label_of(v, names))
                    .x_label_formatter(&|x| trim_number(*x))
                    .x_desc(x_desc)
                    .label_style((FONT, 12))
                    .draw()
                    .map_err(plot_error)?;
                draw_bars(&mut chart, bars(floor), n, colour, &label, missing)?;
                no_goals(&mut chart, batch, floor)
            }
        }
    };
    svg_plot((PLOT_W, plot_height(n, 24)), draw)
}

/// Bars from `base` to each value (clamped into the axis), each labelled.
fn draw_bars<'a, X: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Rows>>,
    bars: impl Iterator<Item = (usize, Option<f64>, f64)> + Clone,
    n: usize,
    colour: RGBColor,
    label: &dyn Fn(f64) -> String,
    missing: &str,
) -> Result<()> {
    let range = chart.x_range();
    let clamp = |x: f64| x.clamp(range.start, range.end);
    chart
        .draw_series(bars.clone().filter_map(|(i, v, base)| {
            let r = row(i, n);
            let mut bar = Rectangle::new(
                [
                    (clamp(base), SegmentValue::Exact(r + 1)),
                    (clamp(v?), SegmentValue::Exact(r)),
                ],
                colour.filled(),
            );
            bar.set_margin(4, 4, 0, 0);
            Some(bar)
        }))
        .map_err(plot_error)?;
    chart
        .draw_series::<BackendCoordOnly, _, _, _>(bars.map(|(i, v, base)| {
            let (x, text) = match v {
                Some(v) => (clamp(v.max(base)), format!(" {}", label(v))),
                None => (clamp(base), format!(" {missing}")),
            };
            Text::new(text, (x, SegmentValue::CenterOf(row(i, n))), note_style())
        }))
        .map_err(plot_error)?;
    Ok(())
}

/// A legend mark.
#[derive(Clone, Copy)]
enum Mark {
    Square,
    Dot,
    Triangle,
    Cross,
}

/// The legend in the plot's right margin: a mark and a label a line.
fn legend(root: &DrawingArea<SVGBackend, Shift>, items: &[(&str, Mark, RGBColor)]) -> Result<()> {
    let x = (PLOT_W - LEGEND_ROOM + 24) as i32;
    for (k, (label, mark, colour)) in items.iter().enumerate() {
        let y = 24 + 20 * k as i32;
        let c = (x + 6, y);
        match mark {
            Mark::Square => root.draw(&Rectangle::new(
                [(x, y - 5), (x + 12, y + 5)],
                colour.filled(),
            )),
            Mark::Dot => root.draw(&Circle::new(c, 5, colour.filled())),
            Mark::Triangle => root.draw(&TriangleMarker::new(c, 6, colour.filled())),
            Mark::Cross => root.draw(&Cross::new(c, 5, colour.stroke_width(2))),
        }
        .map_err(plot_error)?;
        root.draw(&Text::new(label.to_string(), (x + 20, y), note_style()))
            .map_err(plot_error)?;
    }
    Ok(())
}

/// The scene name at a row's centre; nothing elsewhere.
fn label_of(v: &SegmentValue<usize>, names: &[String]) -> String {
    match v {
        SegmentValue::CenterOf(r) if *r < rows(names.len()) => names
            .get(rows(names.len()) - 1 - r)
            .cloned()
            .unwrap_or_default(),
        _ => String::new(),
    }
}

/// `0.001`, `0.1`, `10`, `1000` for log-axis ticks.
fn trim_number(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_standard() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[0xff, 0xfe, 0x00, 0x10]), "//4AEA==");
    }

    #[test]
    fn example_names_are_file_names() {
        assert_eq!(example_name("panda/icosahedron"), "panda-icosahedron.svg");
        assert_eq!(example_name("ur10-cube"), "ur10-cube.svg");
        assert_eq!(example_name("a b<c"), "a-b-c.svg");
        assert_eq!(row_id("panda/icosahedron"), "scene-panda-icosahedron");
    }

    #[test]
    fn an_empty_or_foreign_batch_is_an_error_naming_its_source() {
        let e = Batch::parse(r#"{"scenes":[],"errors":[]}"#, "b.json").unwrap_err();
        assert!(
            e.to_string().contains("b.json") && e.to_string().contains("no scene"),
            "{e}"
        );
        let e = Batch::parse(r#"{"rows":[]}"#, "t.json").unwrap_err();
        assert!(e.to_string().contains("t.json"), "{e}");
        let e = Batch::parse(r#"{"scenes":[{"scene":"x"}]}"#, "c.json").unwrap_err();
        assert!(e.to_string().contains("scenes[0]"), "{e}");
        assert!(Batch::parse("not json", "d.json").is_err());
    }
}

//! Pictures: `edmik render`'s SVG parses, and rasterised (resvg, tiny-skia)
//! the robot's pixels lie where forward kinematics puts its links and move
//! with its joints; `edmik report`'s page of the bundled batch holds a plot
//! per figure and a row per scene; bad input is exit 2 naming the option or
//! file; the same input writes the same bytes.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use edmik::collision::{CollisionSettings, resolve_colliders};
use edmik::nalgebra::{Isometry3, Point3};
use edmik::render::{self, Picture, Rgb, Shot, View};
use edmik::{Chain, Obstacle, Shape};
use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg;

fn edmik(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_edmik"))
        .current_dir(common::root())
        .args(args)
        .output()
        .expect("run edmik");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh folder under the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn parse(svg: &str) -> usvg::Tree {
    usvg::Tree::from_str(svg, &usvg::Options::default())
        .unwrap_or_else(|e| panic!("the SVG does not parse: {e}"))
}

/// The picture rasterised at one pixel per SVG unit.
fn raster(svg: &str) -> Pixmap {
    let tree = parse(svg);
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, Transform::default(), &mut pixmap.as_mut());
    pixmap
}

/// The colour of the pixel holding point `[x, y]` (the picture is opaque:
/// its background is a white rectangle).
fn colour_at(pixmap: &Pixmap, [x, y]: [f64; 2]) -> [u8; 3] {
    let p = pixmap
        .pixel(x.floor() as u32, y.floor() as u32)
        .unwrap_or_else(|| panic!("({x}, {y}) lies outside the picture"));
    assert_eq!(p.alpha(), 255, "the picture is opaque");
    [p.red(), p.green(), p.blue()]
}

fn near(a: [u8; 3], b: Rgb) -> bool {
    a.iter().zip(b.0).all(|(&x, y)| x.abs_diff(y) <= 2)
}

/// Each link's capsule, as the solver sees it, placed by forward
/// kinematics: the ends of its segment in the base frame.
fn link_segments(chain: &Chain, q: &[f64], radius: f64) -> Vec<(Point3<f64>, Point3<f64>)> {
    let mut chain = chain.clone();
    let settings = CollisionSettings {
        default_radius: radius,
        self_collision: false,
    };
    resolve_colliders(&mut chain, &settings);
    let mut frames = vec![Isometry3::identity(); chain.dof() + 1];
    chain.body_frames(q, &mut frames);
    (0..chain.links.len())
        .map(|i| {
            let pose = chain.link_pose(&frames, i);
            let c = &chain.links[i].colliders[0];
            let (a, b) = match &c.shape {
                Shape::Segment { a, b, .. } => (Point3::from(*a), Point3::from(*b)),
                Shape::Capsule { length, .. } => (
                    Point3::new(0.0, 0.0, -0.5 * length),
                    Point3::new(0.0, 0.0, 0.5 * length),
                ),
                other => panic!("link {i}: a capsule was expected, got {other:?}"),
            };
            (pose * c.origin * a, pose * c.origin * b)
        })
        .collect()
}

/// `p` lands where an orthographic view onto the axes `plane` picks puts
/// it: right by `scale` pixels a metre of the first, up by the second,
/// from where the base frame's origin lands.
fn assert_orthographic(
    picture: &Picture,
    view: View,
    p: &Point3<f64>,
    plane: impl Fn(&Point3<f64>) -> [f64; 2],
) {
    let o = picture.layout.pixel(view, &Point3::origin());
    let at = picture.layout.pixel(view, p);
    let [u, v] = plane(p);
    let s = picture.layout.scale;
    assert!(
        (at[0] - (o[0] + s * u)).abs() < 1e-6 && (at[1] - (o[1] - s * v)).abs() < 1e-6,
        "{view:?}: {p} lands at {at:?}, not {:?}",
        [o[0] + s * u, o[1] - s * v]
    );
}

fn midpoint((a, b): (Point3<f64>, Point3<f64>)) -> Point3<f64> {
    edmik::nalgebra::center(&a, &b)
}

/// A planar-3 chain with fat capsules (its links: `link0`, a ball at the
/// base, then `link1` … `link3`, the unit segments).
fn planar_shot<'a>(chain: &'a Chain, balls: &'a [Obstacle], q: &'a [f64]) -> Shot<'a> {
    Shot {
        fallback_radius: 0.15,
        ..Shot::new(chain, balls, q)
    }
}

/// A ball of radius 0.2 below the middle of segment `k` (of the stretched
/// planar-3), leaving it `gap` metres of clearance.
fn ball_below(k: usize, gap: f64) -> Obstacle {
    Obstacle::Sphere {
        center: Point3::new(k as f64 + 0.5, -(0.15 + gap + 0.2), 0.0),
        radius: 0.2,
    }
}

#[test]
fn planar_links_are_where_forward_kinematics_puts_them_and_move_with_a_joint() {
    let chain = Chain::planar(3);
    // Three balls leave the three segments 2, 8 and 15 cm: three colours.
    let balls = [
        ball_below(0, 0.02),
        ball_below(1, 0.08),
        ball_below(2, 0.15),
    ];
    let q = [0.0, 0.0, 0.0];
    let picture = render::draw(&planar_shot(&chain, &balls, &q)).unwrap();
    for (link, gap) in [(1, 0.02), (2, 0.08), (3, 0.15)] {
        let d = picture.clearances[link].unwrap();
        assert!((d - gap).abs() < 1e-9, "link {link}: clearance {d}");
    }
    let colours = &picture.colours;
    assert!(colours[1] != colours[2] && colours[2] != colours[3] && colours[1] != colours[3]);
    let pixmap = raster(&picture.svg);
    let segments = link_segments(&chain, &q, 0.15);
    for (i, s) in segments.iter().enumerate().skip(1) {
        let at = picture.layout.pixel(View::Top, &midpoint(*s));
        // The top view is x to the right, y up, at one scale.
        assert_orthographic(&picture, View::Top, &midpoint(*s), |p| [p.x, p.y]);
        let found = colour_at(&pixmap, at);
        assert!(
            near(found, colours[i]),
            "link {i}: the pixel at its midpoint {at:?} is {found:?}, its colour {}",
            colours[i].hex()
        );
    }
    // Turn the last joint: the last link leaves its old place and shows at
    // its new one.
    let moved = [0.0, 0.0, 1.2];
    let after = render::draw(&planar_shot(&chain, &balls, &moved)).unwrap();
    let pixmap_after = raster(&after.svg);
    let old = after.layout.pixel(View::Top, &midpoint(segments[3]));
    let new = after
        .layout
        .pixel(View::Top, &midpoint(link_segments(&chain, &moved, 0.15)[3]));
    let found_old = colour_at(&pixmap_after, old);
    assert!(
        !after.colours.iter().any(|&c| near(found_old, c)),
        "no link is left at the last link's old place {old:?}: found {found_old:?}"
    );
    assert!(near(colour_at(&pixmap_after, new), after.colours[3]));
    // The links before the joint stayed.
    for (i, s) in segments.iter().enumerate().take(3).skip(1) {
        let at = after.layout.pixel(View::Top, &midpoint(*s));
        assert!(
            near(colour_at(&pixmap_after, at), after.colours[i]),
            "link {i}"
        );
    }
}

#[test]
fn ur10_links_are_where_forward_kinematics_puts_them_in_the_front_view() {
    let chain = common::ur10();
    let q = [0.0, -0.6, 1.2, -0.3, 0.8, 0.0];
    let picture = render::draw(&Shot::new(&chain, &[], &q)).unwrap();
    let pixmap = raster(&picture.svg);
    // No obstacles: every link is drawn in the neutral colour.
    assert!(picture.colours.iter().all(|&c| c == render::NEUTRAL));
    let segments = link_segments(&chain, &q, 0.05);
    let forearm = chain.link_index("forearm_link").unwrap();
    let upper = chain.link_index("upper_arm_link").unwrap();
    for link in [upper, forearm] {
        let at = picture.layout.pixel(View::Front, &midpoint(segments[link]));
        // The front view is x to the right, z up, at one scale.
        assert_orthographic(&picture, View::Front, &midpoint(segments[link]), |p| {
            [p.x, p.z]
        });
        let found = colour_at(&pixmap, at);
        assert!(
            near(found, render::NEUTRAL),
            "{}: the pixel at {at:?} is {found:?}",
            chain.links[link].name
        );
    }
    // Bend the elbow the other way: the forearm leaves its old place.
    let bent = [0.0, -0.6, -0.9, -0.3, 0.8, 0.0];
    let after = render::draw(&Shot::new(&chain, &[], &bent)).unwrap();
    let pixmap_after = raster(&after.svg);
    let old = after
        .layout
        .pixel(View::Front, &midpoint(segments[forearm]));
    let new = after.layout.pixel(
        View::Front,
        &midpoint(link_segments(&chain, &bent, 0.05)[forearm]),
    );
    assert!(!near(colour_at(&pixmap_after, old), render::NEUTRAL));
    assert!(near(colour_at(&pixmap_after, new), render::NEUTRAL));
}

#[test]
fn a_colliding_answer_marks_its_pair_in_red() {
    let chain = Chain::planar(3);
    // A ball through the second segment (link2).
    let ball = [Obstacle::Sphere {
        center: Point3::new(1.5, 0.1, 0.0),
        radius: 0.3,
    }];
    let q = [0.0, 0.0, 0.0];
    let picture = render::draw(&planar_shot(&chain, &ball, &q)).unwrap();
    let closest = picture.closest.unwrap();
    assert!(closest.distance < 0.0);
    assert_eq!(closest.link, 2);
    assert_eq!(closest.other, edmik::Body::Obstacle(0));
    assert_eq!(picture.colours[2], render::COLLIDING);
    assert!(picture.clearances[2].unwrap() < 0.0);
    assert!(picture.clearances[1].unwrap() > 0.0);
    assert_ne!(picture.colours[1], render::COLLIDING);
    // The colliding pair's segment and outlines are drawn in red.
    assert!(
        picture
            .svg
            .contains(&format!("stroke=\"{}\"", render::COLLIDING.hex()))
    );
    // Clear of it, nothing is red.
    let clear = [Obstacle::Sphere {
        center: Point3::new(1.5, 2.0, 0.0),
        radius: 0.3,
    }];
    let picture = render::draw(&planar_shot(&chain, &clear, &q)).unwrap();
    assert!(picture.closest.unwrap().distance > 0.0);
    assert!(
        !picture
            .svg
            .contains(&format!("stroke=\"{}\"", render::COLLIDING.hex()))
    );
}

#[test]
fn mesh_hulls_are_drawn_as_outlines_where_they_are() {
    let mut chain = Chain::planar(2);
    // Link 1 carries a box-shaped hull around its segment.
    let mut points = Vec::new();
    for x in [0.0, 1.0] {
        for y in [-0.2, 0.2] {
            for z in [-0.2, 0.2] {
                points.push([x, y, z]);
            }
        }
    }
    chain.links[1].colliders = vec![edmik::Collider {
        origin: Isometry3::identity(),
        shape: Shape::Hull { points },
    }];
    let q = [0.4, 0.0];
    let picture = render::draw(&Shot::new(&chain, &[], &q)).unwrap();
    assert!(
        picture.svg.contains("fill-opacity=\"0.3\""),
        "the hull is an outline"
    );
    let pixmap = raster(&picture.svg);
    let mut frames = vec![Isometry3::identity(); 3];
    chain.body_frames(&q, &mut frames);
    let pose = chain.link_pose(&frames, 1);
    // Inside the hull: a tint of the link's colour, lighter than it; well
    // outside it: the panel's background.
    let inside = colour_at(
        &pixmap,
        picture
            .layout
            .pixel(View::Top, &(pose * Point3::new(0.5, 0.0, 0.0))),
    );
    let outside = colour_at(
        &pixmap,
        picture
            .layout
            .pixel(View::Top, &(pose * Point3::new(0.5, 0.6, 0.0))),
    );
    assert_ne!(inside, outside);
    assert!(inside[2] > inside[0], "a blue tint: {inside:?}");
    assert!(
        near(outside, Rgb([0xf8, 0xf8, 0xf6])),
        "background: {outside:?}"
    );
}

#[test]
fn render_writes_a_parsing_svg_of_the_title_and_every_view() {
    let dir = scratch("render-panda");
    let out = dir.join("panda.svg");
    let (code, stdout, stderr) = edmik(&[
        "render",
        "scenes/panda-table.toml",
        "--goal",
        "1",
        "--time-budget-ms",
        "0",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("goal 1: solved"), "{stdout}");
    let svg = std::fs::read_to_string(&out).unwrap();
    let tree = parse(&svg);
    assert_eq!(tree.size().width(), render::WIDTH as f32);
    for view in View::ALL {
        assert!(
            svg.contains(&render::escape(view.name())),
            "{}",
            view.name()
        );
    }
    assert!(svg.contains("panda-table, goal 1 of 4: solved"));
    assert!(svg.contains("position error") && svg.contains(" ms"));
    assert!(svg.len() < 200_000, "{} bytes", svg.len());
}

#[test]
fn render_all_writes_one_file_per_goal_and_the_same_bytes_twice() {
    let dir = scratch("render-all");
    let run = |name: &str| {
        let out = dir.join(name);
        let (code, _, stderr) = edmik(&[
            "render",
            "scenes/planar-10-spheres.toml",
            "--all",
            "--no-time",
            "--time-budget-ms",
            "0",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{stderr}");
    };
    run("a.svg");
    run("b.svg");
    for i in 0..3 {
        let a = std::fs::read(dir.join(format!("a-{i}.svg"))).unwrap();
        let b = std::fs::read(dir.join(format!("b-{i}.svg"))).unwrap();
        assert_eq!(a, b, "goal {i}: the same command wrote different bytes");
        let text = String::from_utf8(a).unwrap();
        parse(&text);
        assert!(text.contains(&format!("goal {i} of 3")));
        assert!(!text.contains(" ms<"), "--no-time leaves the time out");
    }
    assert!(!dir.join("a-3.svg").exists());
}

#[test]
fn render_of_a_failed_goal_draws_its_best_attempt() {
    let dir = scratch("render-unreachable");
    let out = dir.join("u.svg");
    let (code, _, stderr) = edmik(&[
        "render",
        "scenes/ur10-unreachable.toml",
        "--goal",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let svg = std::fs::read_to_string(&out).unwrap();
    parse(&svg);
    assert!(svg.contains("unreachable") && svg.contains("the start is drawn"));
}

#[test]
fn render_of_bad_input_is_exit_2_naming_the_option_or_file() {
    let dir = scratch("render-bad");
    let out = dir.join("x.svg");
    let o = out.to_str().unwrap();
    let (code, _, err) = edmik(&["render", "scenes/panda-table.toml", "--goal", "4", "-o", o]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--goal 4") && err.contains("4 goal(s)"),
        "{err}"
    );
    let (code, _, err) = edmik(&["render", "scenes/no-such-scene.toml", "-o", o]);
    assert_eq!(code, 2);
    assert!(err.contains("no-such-scene.toml"), "{err}");
    let (code, _, err) = edmik(&[
        "render",
        "scenes/panda-table.toml",
        "--only",
        "nope",
        "-o",
        o,
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--only") && err.contains("nope"), "{err}");
    let bad_out = dir.join("no-such-folder").join("x.svg");
    let (code, _, err) = edmik(&[
        "render",
        "scenes/panda-table.toml",
        "-o",
        bad_out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("-o") && err.contains("no-such-folder"),
        "{err}"
    );
    assert!(!out.exists());
}

/// The bundled batch, as the issue runs it.
fn bundled_batch(dir: &Path) -> PathBuf {
    let mut args = vec!["batch".to_string()];
    let mut scenes: Vec<String> = std::fs::read_dir(common::root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| format!("scenes/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    scenes.sort();
    args.extend(scenes);
    args.extend(["--json", "--time-budget-ms", "0"].map(String::from));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = edmik(&args);
    assert_eq!(code, 0, "{err}");
    let path = dir.join("batch.json");
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn the_report_of_the_bundled_batch_has_every_figure_and_every_scene() {
    let dir = scratch("report");
    let batch = bundled_batch(&dir);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&batch).unwrap()).unwrap();
    let names: Vec<String> = json["scenes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["scene"].as_str().unwrap().to_string())
        .collect();
    assert!(names.len() >= 10, "{names:?}");
    // An example for one scene: its hardest goal.
    let examples = dir.join("examples");
    std::fs::create_dir_all(&examples).unwrap();
    let example = examples.join(edmik::report::example_name("panda-table"));
    let (code, _, err) = edmik(&[
        "render",
        "scenes/panda-table.toml",
        "--hardest",
        "-o",
        example.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let html_path = dir.join("report.html");
    let run = || {
        let (code, out, err) = edmik(&[
            "report",
            batch.to_str().unwrap(),
            "--examples",
            examples.to_str().unwrap(),
            "-o",
            html_path.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("1 example(s)"), "{out}");
        std::fs::read_to_string(&html_path).unwrap()
    };
    let html = run();
    assert!(html.starts_with("<!DOCTYPE html>"));
    // A plot per figure, each an inline SVG that parses.
    for id in edmik::report::FIGURES {
        let at = html
            .find(&format!("<figure id=\"{id}\">"))
            .unwrap_or_else(|| panic!("no figure {id}"));
        let figure = &html[at..at + html[at..].find("</figure>").unwrap()];
        let start = figure
            .find("<svg")
            .unwrap_or_else(|| panic!("{id}: no plot"));
        let end = figure.rfind("</svg>").unwrap() + "</svg>".len();
        let tree = parse(&figure[start..end]);
        assert!(tree.root().has_children(), "{id}: an empty plot");
    }
    // A row per scene, named in it.
    for name in &names {
        let id = edmik::report::row_id(name);
        let at = html
            .find(&format!("<tr id=\"{id}\""))
            .unwrap_or_else(|| panic!("no row for {name}"));
        let row = &html[at..at + html[at..].find("</tr>").unwrap()];
        assert!(row.contains(&format!(">{name}<")), "{row}");
    }
    // Every plot names every scene on its axis.
    for id in edmik::report::FIGURES {
        let at = html.find(&format!("<figure id=\"{id}\">")).unwrap();
        let figure = &html[at..at + html[at..].find("</figure>").unwrap()];
        for name in &names {
            assert!(
                figure.lines().any(|l| l.trim() == name.as_str()),
                "{id} does not name {name}"
            );
        }
    }
    // The example is linked from its row and embedded.
    let row_at = html.find("<tr id=\"scene-panda-table\"").unwrap();
    let row = &html[row_at..row_at + html[row_at..].find("</tr>").unwrap()];
    assert!(row.contains("href=\"#example-scene-panda-table\""), "{row}");
    assert!(html.contains("<section id=\"example-scene-panda-table\">"));
    assert!(html.contains("src=\"data:image/svg+xml;base64,"));
    assert_eq!(html.matches("data:image/svg+xml").count(), 1);
    // Self-contained: nothing is fetched.
    for fetch in [
        "<script",
        "<link",
        "src=\"http",
        "href=\"http",
        "url(http",
        "@import",
    ] {
        assert!(!html.contains(fetch), "the page fetches: {fetch}");
    }
    // The same inputs, the same bytes.
    assert_eq!(html, run());
}

#[test]
fn report_of_bad_input_is_exit_2_naming_the_file() {
    let dir = scratch("report-bad");
    let out = dir.join("r.html");
    let o = out.to_str().unwrap();
    let empty = dir.join("empty.json");
    std::fs::write(&empty, r#"{"scenes":[],"errors":[]}"#).unwrap();
    let (code, _, err) = edmik(&["report", empty.to_str().unwrap(), "-o", o]);
    assert_eq!(code, 2);
    assert!(
        err.contains("empty.json") && err.contains("no scene"),
        "{err}"
    );
    let missing = dir.join("missing.json");
    let (code, _, err) = edmik(&["report", missing.to_str().unwrap(), "-o", o]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.json"), "{err}");
    let table = dir.join("table.json");
    std::fs::write(&table, r#"{"rows":[],"notes":[]}"#).unwrap();
    let (code, _, err) = edmik(&["report", table.to_str().unwrap(), "-o", o]);
    assert_eq!(code, 2);
    assert!(
        err.contains("table.json") && err.contains("edmik batch --json"),
        "{err}"
    );
    let one = dir.join("one.json");
    std::fs::write(
        &one,
        r#"{"scenes":[{"scene":"s","robot":"r","goals":1,"success_rate":1.0,"collision_free_rate":1.0,"mean_ms":0.1,"median_ms":0.1,"p95_ms":0.1,"mean_attempts":1.0}],"errors":[]}"#,
    )
    .unwrap();
    let (code, _, err) = edmik(&[
        "report",
        one.to_str().unwrap(),
        "--examples",
        dir.join("nowhere").to_str().unwrap(),
        "-o",
        o,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--examples") && err.contains("nowhere"),
        "{err}"
    );
    assert!(!out.exists());
    // One scene is enough for a page.
    let (code, _, err) = edmik(&["report", one.to_str().unwrap(), "-o", o]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert_eq!(html.matches("<svg").count(), 4);
}

#[test]
fn an_empty_picture_is_well_formed() {
    // A picture is drawn from the library too: no goal, no title.
    let chain = Chain::planar(2);
    let p: Picture = render::draw(&Shot::new(&chain, &[], &[0.0, 0.0])).unwrap();
    parse(&p.svg);
    assert!(p.closest.is_none() && p.clearances.iter().all(Option::is_none));
}

#[test]
#[ignore = "needs ../shared"]
fn render_picks_a_reference_scene_by_name_or_takes_the_first() {
    let shared = common::shared();
    let file = shared.join("scenes-reference/graphik-envs-v1.json");
    let robots = shared.join("robots");
    let dir = scratch("render-reference");
    let out = dir.join("r.svg");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "render",
            file.to_str().unwrap(),
            "--robots",
            robots.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        edmik(&args)
    };
    let (code, stdout, err) = run(&["--only", "panda/icosahedron"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("panda/icosahedron, goal 0"), "{stdout}");
    let svg = std::fs::read_to_string(&out).unwrap();
    parse(&svg);
    assert!(svg.contains("panda/icosahedron, goal 0 of "));
    // Without --only: the file's first scene.
    let (code, stdout, err) = run(&[]);
    assert_eq!(code, 0, "{err}");
    let first = edmik::scene::load_any(&file, Some(&robots)).unwrap()[0]
        .name
        .clone();
    assert!(stdout.contains(&format!("{first}, goal 0")), "{stdout}");
    let (code, _, err) = run(&["--only", "panda/nowhere"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("panda/nowhere") && err.contains("panda/icosahedron"),
        "{err}"
    );
}

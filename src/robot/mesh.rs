//! URDF collision meshes: where a mesh file name points, and the convex hull
//! of the file's vertices (read with `mesh-loader`, hulled with parry; no
//! parry type leaves this module).

use std::io;
use std::path::{Path, PathBuf};

use mesh_loader::Loader;
use parry3d_f64::math::Vector;
use parry3d_f64::shape::ConvexPolyhedron;

/// The vertices of the convex hull of mesh `filename` (as written in the
/// URDF, resolved against `dir`), scaled by `scale`; or why it cannot be
/// used, as words that follow the file's name.
pub(super) fn hull(
    filename: &str,
    scale: [f64; 3],
    dir: Option<&Path>,
) -> Result<Vec<[f64; 3]>, String> {
    let path = resolve(filename, dir)?;
    let at = path.display();
    let bytes = std::fs::read(&path).map_err(|e| format!("could not be read ({at}): {e}"))?;
    let loader = Loader::default();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let parse = || match ext.as_deref() {
        Some("stl") => loader.load_stl_from_slice(&bytes, &path),
        Some("dae") => loader.load_collada_from_slice(&bytes, &path),
        Some("obj") => loader.load_obj_from_slice(&bytes, &path),
        // Told by its content, if it is one of the three.
        _ => loader.load_from_slice(&bytes, &path),
    };
    // mesh-loader 0.1 panics on some malformed files (a COLLADA index past
    // its positions): a bad mesh must not stop the URDF from loading.
    let scene = std::panic::catch_unwind(std::panic::AssertUnwindSafe(parse))
        .map_err(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("the parser panicked");
            format!("could not be parsed ({at}): {what}")
        })?
        .map_err(|e| match e.kind() {
            io::ErrorKind::Unsupported => format!("({at}) is not STL, OBJ or COLLADA (.dae)"),
            // mesh-loader's messages name the file for some formats.
            _ if e.to_string().contains(&at.to_string()) => format!("could not be parsed: {e}"),
            _ => format!("could not be parsed ({at}): {e}"),
        })?;
    let points: Vec<Vector> = scene
        .meshes
        .iter()
        .flat_map(|m| &m.vertices)
        .map(|v| {
            Vector::new(
                f64::from(v[0]) * scale[0],
                f64::from(v[1]) * scale[1],
                f64::from(v[2]) * scale[2],
            )
        })
        .filter(|p| p.is_finite())
        .collect();
    if points.is_empty() {
        return Err(format!("({at}) has no vertices"));
    }
    let flat = || {
        format!(
            "({at}) spans no volume ({} vertices, scale {scale:?})",
            points.len()
        )
    };
    if !spans_volume(&points) {
        return Err(flat());
    }
    let hull = ConvexPolyhedron::from_convex_hull(&points).ok_or_else(flat)?;
    Ok(hull.points().iter().map(|p| p.to_array()).collect())
}

/// Whether `points` are thicker than a millionth of their size: a point far
/// from the first, then one far from the line through both, then the largest
/// distance from the plane through the three (parry hulls flat point sets
/// too, and the files hold f32, good to about 1e-7).
fn spans_volume(points: &[Vector]) -> bool {
    let Some(&a) = points.first() else {
        return false;
    };
    let farthest = |f: &dyn Fn(Vector) -> f64| {
        points
            .iter()
            .map(|&p| (f(p), p))
            .max_by(|x, y| x.0.total_cmp(&y.0))
            .unwrap_or((0.0, a))
    };
    let (size, b) = farthest(&|p| (p - a).length());
    if size == 0.0 {
        return false;
    }
    let tol = 1e-6 * size;
    let u = (b - a) / size;
    let (across, c) = farthest(&|p| (p - a).cross(u).length());
    if across <= tol {
        return false;
    }
    let n = u.cross(c - a).normalize();
    farthest(&|p| (p - a).dot(n).abs()).0 > tol
}

/// The file a URDF mesh name refers to: `package://pkg/rest` is looked up
/// as `pkg/rest` and as `rest` in `dir` and each of its ancestors; `file://`
/// and absolute paths are taken as they are; other relative paths are
/// relative to `dir` (or to the current directory without one).
fn resolve(filename: &str, dir: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let Some(dir) = dir else {
            return Err("not found (a package:// path is looked up from the URDF's \
                        directory; this URDF was not read from a file)"
                .to_string());
        };
        // Absolute, so that the lookup climbs above the current directory
        // (and `..` is a real parent).
        let dir = dir
            .canonicalize()
            .or_else(|_| std::path::absolute(dir))
            .unwrap_or_else(|_| dir.to_path_buf());
        let tail = rest.split_once('/').map(|(_, t)| t);
        for d in dir.ancestors() {
            for name in std::iter::once(rest).chain(tail) {
                let p = d.join(name);
                if p.is_file() {
                    return Ok(p);
                }
            }
        }
        let also = tail.map(|t| format!(" and `{t}`")).unwrap_or_default();
        return Err(format!(
            "not found (looked for `{rest}`{also} in {} and its ancestors)",
            dir.display()
        ));
    }
    let name = filename.strip_prefix("file://").unwrap_or(filename);
    let path = match dir {
        Some(dir) if !Path::new(name).is_absolute() => dir.join(name),
        _ => PathBuf::from(name),
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!("not found ({})", path.display()))
    }
}

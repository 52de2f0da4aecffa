//! The `spheres-v1` reference format: several named scenes of spheres
//! (lenient: unknown fields are ignored).

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::Point3;
use serde::Deserialize;

use super::schema::{Ctx, RawCapsule, apply_capsules, exact, from_json, load_chain, read};
use super::{RandomGoals, Scene, SceneOptions};
use crate::error::Result;
use crate::obstacle::Obstacle;
use crate::robot::Chain;

/// Reads a `spheres-v1` reference file into one [`Scene`] per entry, in file
/// order, named by the entry's key (`ur10/octahedron`): its spheres as
/// obstacles, its `robot_capsules` as the robot's whole collision model (the
/// format's definition of collision-free is "every capsule clear of every
/// sphere", so every URDF collision element is dropped, also on links with no
/// capsule), `random_goals` of 100 from the entry's `scene_seed` (0 when
/// null), default options. The entry's `robot_urdf` is looked for in `robots_dir` if given,
/// else beside the JSON file, else in `../robots/` from it.
pub fn load_reference(path: &Path, robots_dir: Option<&Path>) -> Result<Vec<Scene>> {
    let text = read(path)?;
    let origin = path.display().to_string();
    let ctx = Ctx(&origin);
    let file: RefFile = from_json(&text).map_err(|e| ctx.plain(e))?;
    if file.format != "spheres-v1" {
        return Err(ctx.field(
            "format",
            format!("expected \"spheres-v1\", got {:?}", file.format),
        ));
    }
    let json_dir = path.parent().unwrap_or(Path::new(""));
    let mut dirs: Vec<PathBuf> = robots_dir.map(Path::to_path_buf).into_iter().collect();
    dirs.push(json_dir.to_path_buf());
    dirs.push(json_dir.join("..").join("robots"));
    let mut chains: HashMap<(PathBuf, String, String), Chain> = HashMap::new();
    let mut scenes = Vec::with_capacity(file.scenes.0.len());
    for (key, entry) in file.scenes.0 {
        let at = |field: &str| format!("scenes[{key:?}].{field}");
        let urdf = dirs
            .iter()
            .map(|d| d.join(&entry.robot_urdf))
            .find(|p| p.is_file())
            .ok_or_else(|| {
                let tried: Vec<String> = dirs
                    .iter()
                    .map(|d| d.join(&entry.robot_urdf).display().to_string())
                    .collect();
                ctx.field(
                    at("robot_urdf"),
                    format!(
                        "file `{}` not found (looked for {})",
                        entry.robot_urdf,
                        tried.join(", ")
                    ),
                )
            })?;
        let cache_key = (
            urdf.clone(),
            entry.base_link.clone(),
            entry.tip_link.clone(),
        );
        let mut chain = match chains.get(&cache_key) {
            Some(c) => c.clone(),
            None => {
                let c = load_chain(
                    &ctx,
                    &urdf,
                    &entry.base_link,
                    &entry.tip_link,
                    &at("base_link"),
                    &at("tip_link"),
                )?;
                chains.insert(cache_key, c.clone());
                c
            }
        };
        let mut obstacles = Vec::with_capacity(entry.spheres.len());
        for (i, s) in entry.spheres.iter().enumerate() {
            let f = |name: &str| at(&format!("spheres[{i}].{name}"));
            obstacles.push(Obstacle::Sphere {
                center: Point3::from(ctx.vec3(f("center"), s.center)?),
                radius: ctx.length(f("radius"), s.radius)?,
            });
        }
        let capsules = entry
            .robot_capsules
            .iter()
            .enumerate()
            .map(|(i, c)| c.check(&ctx, &at(&format!("robot_capsules[{i}]"))))
            .collect::<Result<Vec<_>>>()?;
        for link in &mut chain.links {
            link.colliders.clear();
        }
        chain.mesh_warnings.clear();
        apply_capsules(&ctx, &mut chain, &capsules)?;
        scenes.push(Scene {
            path: path.to_path_buf(),
            name: key.clone(),
            description: entry.note.or_else(|| file.description.clone()),
            chain,
            obstacles,
            goals: Vec::new(),
            queries: Vec::new(),
            random_goals: Some(RandomGoals {
                count: 100,
                seed: entry.scene_seed.unwrap_or(0),
            }),
            options: SceneOptions::default(),
            paths: Vec::new(),
        });
    }
    Ok(scenes)
}

#[derive(Deserialize)]
struct RefFile {
    format: String,
    description: Option<String>,
    scenes: Entries,
}

#[derive(Deserialize)]
struct RefEntry {
    robot_urdf: String,
    base_link: String,
    tip_link: String,
    scene_seed: Option<u64>,
    spheres: Vec<RefSphere>,
    #[serde(default)]
    robot_capsules: Vec<RawCapsule>,
    note: Option<String>,
}

#[derive(Deserialize)]
struct RefSphere {
    #[serde(deserialize_with = "exact")]
    center: [f64; 3],
    radius: f64,
}

/// The `scenes` object, in file order.
struct Entries(Vec<(String, RefEntry)>);

impl<'de> Deserialize<'de> for Entries {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Entries;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object of named scenes")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Entries, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    out.push(entry);
                }
                Ok(Entries(out))
            }
        }
        d.deserialize_map(Visitor)
    }
}

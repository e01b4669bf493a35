//! `cargo xtask docs [--check]`: the pictures in the README, made from the shipped fixtures with
//! the library and the `strata-cli` renderer, so that they show what the code does today.
//!
//! | file | what |
//! |---|---|
//! | `docs/images/demo.png` | the demo stack (`fixtures/demo.json`) reconstructed, three-quarter view |
//! | `docs/images/demo-dihedral.svg` | the demo mesh's dihedral angles, α/8 marked |
//! | `docs/images/torus-classes.png` | the torus fixture coloured by vertex class |
//! | `docs/images/y-branch-layer.svg` | the y-branch's branching layer, as `strata inspect` draws it |
//!
//! Generation is deterministic (the reconstruction and the renderer are, and nothing depends on
//! the clock or the machine's paths), so a rerun writes the same bytes. `--check` regenerates in
//! memory and lists the files that are missing or differ.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use strata::core::NamedMesh;
use strata::{Options, Reconstruction};
use strata_cli::render::command::all_dihedral_angles_deg;
use strata_cli::render::{Colouring, HistogramOptions, RenderOptions, histogram_svg, render_png};

/// One generated picture: its path below the repository root and its bytes.
pub struct Generated {
    /// Path relative to the repository root.
    pub path: PathBuf,
    /// The file's contents.
    pub bytes: Vec<u8>,
}

/// The layer of `fixtures/y-branch.json` that is drawn: between slice 13 (one contour) and
/// slice 14 (two), where the vessel branches.
const Y_BRANCH_LAYER: usize = 13;

/// Every picture, in a fixed order. `root` is the repository root (the fixtures are read from
/// `root/fixtures`).
pub fn generate(root: &Path) -> Result<Vec<Generated>, String> {
    let fixtures = root.join("fixtures");
    let mut files = Vec::new();

    let demo = reconstruct(&fixtures, "demo.json")?;
    let demo_meshes = named_meshes(&demo);
    let view = RenderOptions {
        width: 900,
        height: 600,
        ..RenderOptions::default()
    };
    files.push(Generated {
        path: PathBuf::from("docs/images/demo.png"),
        bytes: render_png(&demo_meshes, &view).map_err(|e| format!("demo.png: {e}"))?,
    });

    let angles = all_dihedral_angles_deg(&demo_meshes);
    // The bound of Theorem 3 for the object whose bound is smallest (the weakest guarantee).
    let bound = demo
        .objects
        .iter()
        .filter_map(|o| o.report.alpha_over_8)
        .reduce(f64::min);
    let histogram = histogram_svg(
        &angles,
        "Dihedral angles of the demo mesh",
        &HistogramOptions {
            width: 800,
            height: 360,
            bound_deg: bound,
            ..HistogramOptions::default()
        },
    );
    files.push(Generated {
        path: PathBuf::from("docs/images/demo-dihedral.svg"),
        bytes: histogram.into_bytes(),
    });

    let torus = reconstruct(&fixtures, "torus.json")?;
    files.push(Generated {
        path: PathBuf::from("docs/images/torus-classes.png"),
        bytes: render_png(
            &named_meshes(&torus),
            &RenderOptions {
                width: 900,
                height: 600,
                colouring: Colouring::Class,
                edges: true,
                ..RenderOptions::default()
            },
        )
        .map_err(|e| format!("torus-classes.png: {e}"))?,
    });

    let y_branch = read(&fixtures, "y-branch.json")?;
    let object = y_branch
        .objects
        .first()
        .ok_or("fixtures/y-branch.json holds no object")?;
    let inspection = strata::inspect_layer(object, Y_BRANCH_LAYER, &Options::default())
        .map_err(|e| format!("fixtures/y-branch.json layer {Y_BRANCH_LAYER}: {e}"))?;
    files.push(Generated {
        path: PathBuf::from("docs/images/y-branch-layer.svg"),
        bytes: strata_cli::layer::layer_svg(&inspection).into_bytes(),
    });
    Ok(files)
}

/// Writes every picture below `root`, each atomically; returns the paths written.
pub fn write(root: &Path) -> Result<Vec<PathBuf>, String> {
    let files = generate(root)?;
    for file in &files {
        let path = root.join(&file.path);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        strata::io::write_atomically(&path, true, |w| w.write_all(&file.bytes))
            .map_err(|e| e.to_string())?;
    }
    Ok(files.into_iter().map(|f| f.path).collect())
}

/// The pictures that are missing below `root` or differ from what this code makes (empty when
/// everything is up to date).
pub fn stale(root: &Path) -> Result<Vec<PathBuf>, String> {
    Ok(generate(root)?
        .into_iter()
        .filter(|file| std::fs::read(root.join(&file.path)).ok().as_ref() != Some(&file.bytes))
        .map(|file| file.path)
        .collect())
}

fn read(fixtures: &Path, name: &str) -> Result<strata::core::ContourStack, String> {
    let bytes = std::fs::read(fixtures.join(name))
        .map_err(|e| format!("cannot read fixtures/{name}: {e}"))?;
    // Name the source relative to the repository, so nothing machine-specific can leak in.
    strata::io::parse_contours_json(&bytes, &format!("fixtures/{name}"))
        .map(|read| read.stack)
        .map_err(|e| e.to_string())
}

fn reconstruct(fixtures: &Path, name: &str) -> Result<Reconstruction, String> {
    let stack = read(fixtures, name)?;
    strata::reconstruct(&stack, &Options::default())
        .map_err(|e| format!("fixtures/{name} does not reconstruct: {e}"))
}

fn named_meshes(result: &Reconstruction) -> Vec<NamedMesh> {
    result
        .objects
        .iter()
        .map(|o| NamedMesh {
            name: o.name.clone(),
            mesh: o.mesh.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Also the committed pictures are what the generator makes now (what `cargo xtask docs
    /// --check` says), so that a change to the pipeline cannot leave the README's pictures stale.
    #[test]
    fn generation_is_deterministic_and_the_committed_pictures_are_current() {
        let root = crate::repo_root();
        let (a, b) = (generate(&root), generate(&root));
        let (a, b) = (
            a.expect("the pictures are made"),
            b.expect("the pictures are made"),
        );
        assert_eq!(a.len(), 4);
        assert_eq!(a.len(), b.len());
        for (a, b) in a.iter().zip(&b) {
            assert_eq!(a.path, b.path);
            assert!(
                a.bytes == b.bytes,
                "{} differs between runs",
                a.path.display()
            );
            let committed = std::fs::read(root.join(&a.path)).unwrap_or_default();
            assert!(
                committed == a.bytes,
                "{} is stale: run `cargo xtask docs`",
                a.path.display()
            );
        }
    }
}

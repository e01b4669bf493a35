//! End to end: `strata render` on mesh files written here (OBJ and binary PLY in the layout of
//! the strata-io writers), checking pictures, exit codes, messages, and that nothing is written
//! on failure.

mod common;

use common::{listing, scratch, strata, text};

const SUITE: &str = "render_cli";

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use strata::core::checks::samples::{cuboid, torus};
use strata::core::{DVec3, TriMesh};

fn two_objects() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("ring", torus(3.0, 1.0, 32, 16)),
        (
            "post",
            cuboid(DVec3::new(2.0, -0.5, -1.0), DVec3::new(3.0, 0.5, 3.0)),
        ),
    ]
}

fn write_obj(path: &Path, objects: &[(&str, TriMesh)]) {
    let mut out = String::from("# written by the render_cli test\n");
    let mut first = 1;
    for (name, mesh) in objects {
        writeln!(out, "o {name}").expect("test setup");
        for p in &mesh.positions {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z).expect("test setup");
        }
        for t in &mesh.triangles {
            writeln!(out, "f {} {} {}", first + t[0], first + t[1], first + t[2])
                .expect("test setup");
        }
        first += mesh.positions.len() as u32;
    }
    fs::write(path, out).expect("test setup");
}

fn write_ply(path: &Path, objects: &[(&str, TriMesh)]) {
    let vertices: usize = objects.iter().map(|(_, m)| m.positions.len()).sum();
    let faces: usize = objects.iter().map(|(_, m)| m.triangles.len()).sum();
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    let (mut v0, mut f0) = (0, 0);
    for (i, (name, mesh)) in objects.iter().enumerate() {
        let (v, f) = (mesh.positions.len(), mesh.triangles.len());
        writeln!(
            header,
            "comment strata object {i} vertices {v0} {v} faces {f0} {f} name {name}"
        )
        .expect("test setup");
        v0 += v;
        f0 += f;
    }
    write!(
        header,
        "element vertex {vertices}\nproperty double x\nproperty double y\nproperty double z\n\
         property uchar class\nelement face {faces}\nproperty list uchar uint vertex_indices\n\
         end_header\n"
    )
    .expect("test setup");
    let mut bytes = header.into_bytes();
    for (_, mesh) in objects {
        for p in &mesh.positions {
            for x in p.to_array() {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
            // Steiner, as the sample torus has it.
            bytes.push(2);
        }
    }
    let mut offset = 0u32;
    for (_, mesh) in objects {
        for t in &mesh.triangles {
            bytes.push(3);
            for &v in t {
                bytes.extend_from_slice(&(offset + v).to_le_bytes());
            }
        }
        offset += mesh.positions.len() as u32;
    }
    fs::write(path, bytes).expect("test setup");
}

#[test]
fn renders_an_obj_to_svg() {
    let dir = scratch(SUITE, "svg");
    write_obj(&dir.join("scene.obj"), &two_objects());
    let output = strata(&["render", "scene.obj", "-o", "view.svg"], &dir);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    assert_eq!(
        text(&output.stdout),
        "wrote view.svg (800×600, 2 objects, 1036 triangles)\n"
    );
    let svg = fs::read_to_string(dir.join("view.svg")).unwrap();
    assert!(
        svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"800\" height=\"600\"")
    );
    assert!(svg.contains("<title>ring, post</title>"));
    assert!(svg.matches("<polygon").count() > 300);
    assert_eq!(listing(&dir), ["scene.obj", "view.svg"]);
}

#[test]
fn renders_a_ply_to_png_with_a_histogram() {
    let dir = scratch(SUITE, "png");
    write_ply(&dir.join("scene.ply"), &two_objects());
    let output = strata(
        &[
            "render",
            "scene.ply",
            "-o",
            "view.png",
            "--width",
            "320",
            "--height",
            "200",
            "--azimuth",
            "-60",
            "--elevation",
            "30",
            "--colour",
            "class",
            "--histogram",
            "angles.svg",
            "--bound",
            "2.5",
        ],
        &dir,
    );
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    assert!(
        stdout.contains("wrote view.png (320×200, 2 objects, 1036 triangles)\n"),
        "{stdout}"
    );
    // Every edge of the two closed meshes: 3/2 per triangle.
    assert!(
        stdout.contains("wrote angles.svg (1554 dihedral angles)\n"),
        "{stdout}"
    );
    let png = tiny_skia::Pixmap::decode_png(&fs::read(dir.join("view.png")).unwrap()).unwrap();
    assert_eq!((png.width(), png.height()), (320, 200));
    // Class colouring: every vertex is a Steiner point, so every painted pixel is green.
    let white = tiny_skia::ColorU8::from_rgba(255, 255, 255, 255);
    let painted: Vec<_> = png
        .pixels()
        .iter()
        .map(|p| p.demultiply())
        .filter(|&p| p != white)
        .collect();
    assert!(painted.len() > 320 * 200 / 4, "{}", painted.len());
    assert!(
        painted
            .iter()
            .all(|p| p.green() > p.red() && p.green() > p.blue())
    );
    let histogram = fs::read_to_string(dir.join("angles.svg")).unwrap();
    assert!(histogram.contains("bound α/8 = 2.50°"));
    assert!(histogram.contains("Dihedral angles: scene.ply"));
    assert_eq!(listing(&dir), ["angles.svg", "scene.ply", "view.png"]);
}

#[test]
fn bad_input_exits_1_and_writes_nothing() {
    let dir = scratch(SUITE, "bad");
    fs::write(dir.join("notes.txt"), "this is not a mesh\n").unwrap();
    fs::write(dir.join("broken.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap();
    fs::write(dir.join("points.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
    write_obj(&dir.join("good.obj"), &two_objects());
    // An earlier picture that a failed run must leave alone.
    fs::write(dir.join("old.png"), "the old picture").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["render", "notes.txt", "-o", "old.png"],
            "error: notes.txt: this is not a mesh file strata can read (glb, OBJ, PLY or STL)\n  help: ",
        ),
        (
            &["render", "broken.obj", "-o", "old.png"],
            "error: broken.obj: line 3: OBJ: a face uses vertex 3, but there are 2 vertices\n  help: ",
        ),
        (
            &["render", "points.obj", "-o", "old.png"],
            "error: points.obj holds no triangles, so there is nothing to draw",
        ),
        (
            &["render", "missing.ply", "-o", "old.png"],
            "error: missing.ply: cannot read the file",
        ),
        (
            &["render", "good.obj", "-o", "view.jpg"],
            "error: cannot tell the picture format of view.jpg\n  help: name the output .svg or .png",
        ),
        (
            &[
                "render",
                "good.obj",
                "-o",
                "old.png",
                "--histogram",
                "h.png",
            ],
            "error: the histogram h.png must be an .svg file",
        ),
        (
            &["render", "good.obj", "-o", "old.png", "--azimuth", "NaN"],
            "error: --azimuth NaN is not an angle",
        ),
        (
            &["render", "good.obj", "-o", "old.png", "--width", "0"],
            "error: invalid value '0'",
        ),
        (
            &["render", "good.obj", "-o", "old.png", "--bound", "3"],
            "error: the following required arguments",
        ),
        (
            &["render", "good.obj"],
            "error: the following required arguments were not provided",
        ),
    ];
    for (args, expected) in cases {
        let output = strata(args, &dir);
        let stderr = text(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.starts_with(expected),
            "{args:?}:\n{stderr}\ndoes not start with\n{expected}"
        );
        assert!(output.stdout.is_empty(), "{args:?}");
    }
    assert_eq!(
        fs::read_to_string(dir.join("old.png")).unwrap(),
        "the old picture"
    );
    assert_eq!(
        listing(&dir),
        [
            "broken.obj",
            "good.obj",
            "notes.txt",
            "old.png",
            "points.obj"
        ]
    );
}

#[test]
fn an_unwritable_output_exits_1_and_leaves_nothing() {
    let dir = scratch(SUITE, "unwritable");
    write_obj(&dir.join("good.obj"), &two_objects());
    let output = strata(&["render", "good.obj", "-o", "no-such-dir/view.png"], &dir);
    assert_eq!(output.status.code(), Some(1));
    let stderr = text(&output.stderr);
    assert!(
        stderr.starts_with("error: cannot write the output: no-such-dir/view.png: "),
        "{stderr}"
    );
    // A directory where the picture should go: the rename fails, the temporary file is removed.
    fs::create_dir(dir.join("taken.svg")).unwrap();
    fs::write(dir.join("taken.svg").join("inside"), "x").unwrap();
    let output = strata(&["render", "good.obj", "-o", "taken.svg"], &dir);
    assert_eq!(output.status.code(), Some(1), "{}", text(&output.stderr));
    assert_eq!(listing(&dir), ["good.obj", "taken.svg"]);
}

#[test]
fn help_has_an_example() {
    let output = strata(&["render", "--help"], Path::new("."));
    assert_eq!(output.status.code(), Some(0));
    let help = text(&output.stdout);
    assert!(
        help.contains("Examples:\n  strata render liver.glb -o liver.png\n"),
        "{help}"
    );
    for flag in [
        "--azimuth",
        "--elevation",
        "--width",
        "--height",
        "--colour",
        "--histogram",
    ] {
        assert!(help.contains(flag), "{flag} missing from\n{help}");
    }
    let top = text(&strata(&["--help"], Path::new(".")).stdout);
    assert!(top.contains("render"), "{top}");
}

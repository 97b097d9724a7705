//! Counts, sizes and costs out of range, flags that do not apply, and an output
//! that is the scene, a folder or in no folder are refused as usage errors, naming
//! the flag, before anything is built or written. Outputs through links, special
//! files as inputs, and what the messages show of hostile input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

#[test]
fn counts_and_sizes_out_of_range_are_refused_before_any_work() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bspc-arguments");
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("never.png");
    let png = png.to_str().unwrap();
    let golden = concat!(env!("CARGO_MANIFEST_DIR"), "/../../format/golden.bsp");
    let cases: [&[&str]; 29] = [
        &["render", "spd:balls:2", "-o", png, "--size", "0"],
        &["render", "spd:balls:2", "-o", png, "--size", "16385"],
        &["render", "spd:balls:2", "-o", png, "--depth", "0"],
        &["render", "spd:balls:2", "-o", png, "--depth", "17"],
        &["measure", "spd:balls:2", "--size", "0"],
        &["measure", "spd:balls:2", "--depth", "0"],
        &["measure", "spd:balls:2", "--reps", "0"],
        &["build", "spd:balls:2", "-o", png, "--threads", "0"],
        &["stats", "spd:balls:2", "--threads", "100000"],
        &["bench", "spd:balls:2", "--threads", "1,5000"],
        &["bench", "spd:balls:2", "--size", "16385"],
        &["bench", "spd:balls:2", "--rays", "100000001"],
        &["check", "spd:balls:2", "--size", "0"],
        &["check", "spd:balls:2", "--size", "16385"],
        &["check", "spd:balls:2", "--rays", "100000001"],
        &["build", "spd:balls:2", "-o", png, "--cost-intersection", "nan"],
        &["build", "spd:balls:2", "-o", png, "--cost-traversal", "0"],
        &["build", "spd:balls:2", "-o", png, "--cost-parent", "inf"],
        &["build", "spd:balls:2", "-o", png, "--structure", "median", "--termination", "auto"],
        &["render", "spd:balls:2", "-o", png, "--termination", "both"],
        &["check", "spd:balls:2", "--sah-only", "--grid-res", "2,2,2"],
        &["stats", "spd:balls:2", "--grid-density", "4"],
        &["check", "spd:balls:2", "--grid-density", "0"],
        &["check", "spd:balls:2", "--grid-res", "4,0,4"],
        &["build", "spd:balls:2", "-o", png, "--structure", "grid", "--grid-density", "inf"],
        &["stats", "spd:balls:2", "--all-methods", "--termination", "auto"],
        &["stats", golden, "--splits", "boxes"],
        &["check", golden, "--termination", "paper"],
        &["check", golden, "--sah-only", "--splits", "boxes"],
    ];
    for args in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_bspc")).args(args).output().expect("bspc runs");
        let err = String::from_utf8_lossy(&o.stderr);
        let flag = args[args.len() - 2];
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?} did work: {}", String::from_utf8_lossy(&o.stdout));
        assert!(!std::path::Path::new(png).exists(), "{args:?} wrote {png}");
    }
}

#[test]
fn all_methods_of_a_file_is_a_usage_error() {
    let golden = concat!(env!("CARGO_MANIFEST_DIR"), "/../../format/golden.bsp");
    let o =
        Command::new(env!("CARGO_BIN_EXE_bspc")).args(["stats", golden, "--all-methods"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--all-methods") && o.stdout.is_empty(), "{err}");
}

#[test]
fn an_output_that_cannot_be_written_is_refused_before_any_work() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bspc-arguments-overwrite");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("one.obj");
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(&scene, text).unwrap();
    let path = scene.to_str().unwrap();
    // The same file, also by another name.
    let other = format!("{}/./one.obj", dir.display());
    for args in [["build", path, "-o", path], ["render", path, "-o", &other]] {
        let o = Command::new(env!("CARGO_BIN_EXE_bspc")).args(args).output().expect("bspc runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("-o") && err.contains("scene being read"), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?} did work");
        assert_eq!(std::fs::read_to_string(&scene).unwrap(), text, "{args:?} replaced the scene");
    }
    // A folder, and a file in a folder that does not exist.
    let missing = dir.join("no-such-folder").join("x.bsp");
    for (out, says) in [(dir.to_str().unwrap(), "is a folder"), (missing.to_str().unwrap(), "does not exist")]
    {
        for command in ["build", "render"] {
            let o =
                Command::new(env!("CARGO_BIN_EXE_bspc")).args([command, path, "-o", out]).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{command} -o {out}: {err}");
            assert!(err.contains(says) && o.stdout.is_empty(), "{command} -o {out}: {err}");
        }
    }
    // A pipe (as a device would be), which the rename of a new file would replace.
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let pipe = dir.join("pipe.bsp");
        let _ = std::fs::remove_file(&pipe);
        assert!(Command::new("mkfifo").arg(&pipe).status().expect("mkfifo runs").success());
        for command in ["build", "render"] {
            let o = Command::new(env!("CARGO_BIN_EXE_bspc"))
                .args([command, path, "-o", pipe.to_str().unwrap()])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{command} -o pipe: {err}");
            assert!(err.contains("not a regular file") && o.stdout.is_empty(), "{command} -o pipe: {err}");
            assert!(std::fs::metadata(&pipe).unwrap().file_type().is_fifo(), "{command} replaced the pipe");
        }
    }
}

/// A fresh folder for the files of test `name`.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bspc-hostile").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `bspc args` run in `dir`, killed and failing the test after `limit`.
fn bspc_within(dir: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_bspc"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("bspc runs");
    // Drained as it runs, so that a full pipe never stops it.
    let drain = |mut pipe: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            let _ = pipe.read_to_end(&mut bytes);
            bytes
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("bspc {args:?} ran longer than {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output { status, stdout: stdout.join().unwrap(), stderr: stderr.join().unwrap() }
}

fn bspc(dir: &Path, args: &[&str]) -> Output {
    bspc_within(dir, args, Duration::from_secs(60))
}

const NFF: &str = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 30\nhither 1\nresolution 8 8\nl 0 0 5\nf 1 0 0 1 0 0 0 1\ns 0 0 0 1\n";

#[cfg(unix)]
#[test]
fn an_output_naming_an_input_through_a_symlink_is_refused() {
    let dir = scratch("input-by-link");
    std::fs::write(dir.join("scene.nff"), NFF).unwrap();
    std::os::unix::fs::symlink("scene.nff", dir.join("link.nff")).unwrap();
    std::fs::hard_link(dir.join("scene.nff"), dir.join("hard.nff")).unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    std::os::unix::fs::symlink("m.mtl", dir.join("out.png")).unwrap();
    for (command, scene, out, says) in [
        ("build", "link.nff", "scene.nff", "the scene being read"),
        ("render", "link.nff", "scene.nff", "the scene being read"),
        ("build", "scene.nff", "link.nff", "the scene being read"),
        ("render", "hard.nff", "scene.nff", "the scene being read"),
        ("build", "m.obj", "m.mtl", "m.mtl, which the scene reads"),
        ("render", "m.obj", "out.png", "m.mtl, which the scene reads"),
    ] {
        let mut args = vec![command, scene, "-o", out];
        if command == "render" {
            args.extend(["--size", "8"]);
        }
        let o = bspc(&dir, &args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{command} {scene} -o {out}: {err}");
        assert!(err.contains(says), "{command} {scene} -o {out}: {err}");
        assert_eq!(std::fs::read_to_string(dir.join("scene.nff")).unwrap(), NFF);
        assert!(std::fs::read_to_string(dir.join("m.mtl")).unwrap().starts_with("newmtl red"));
    }
}

#[cfg(unix)]
#[test]
fn an_output_through_a_symlink_replaces_the_file_it_points_to() {
    let dir = scratch("output-by-link");
    std::fs::write(dir.join("target.bsp"), b"stale").unwrap();
    std::os::unix::fs::symlink("target.bsp", dir.join("link.bsp")).unwrap();
    let o = bspc(&dir, &["build", "spd:tetra:1", "-o", "link.bsp"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::symlink_metadata(dir.join("link.bsp")).unwrap().file_type().is_symlink());
    assert!(std::fs::read(dir.join("target.bsp")).unwrap().starts_with(&ropebsp::file::MAGIC));
    let help = String::from_utf8_lossy(&bspc(&dir, &["build", "--help"]).stdout).into_owned();
    assert!(help.contains("symbolic link is followed"), "{help}");
}

#[cfg(unix)]
#[test]
fn a_fifo_as_input_is_refused_at_once() {
    let dir = scratch("fifo-input");
    for name in ["pipe.bsp", "pipe.nff", "pipe.obj"] {
        assert!(Command::new("mkfifo").arg(dir.join(name)).status().unwrap().success());
    }
    let cases: [&[&str]; 7] = [
        &["info", "pipe.bsp"],
        &["info", "pipe.bsp", "--verify"],
        &["check", "pipe.bsp"],
        &["stats", "pipe.bsp"],
        &["mem", "pipe.bsp"],
        &["stats", "pipe.nff"],
        &["build", "pipe.obj", "-o", "x.bsp"],
    ];
    for args in cases {
        let o = bspc_within(&dir, args, Duration::from_secs(10));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains("pipe.") && err.contains("not a regular file (a FIFO)"), "{args:?}: {err}");
    }
}

#[test]
fn a_30000_vertex_obj_face_builds_in_under_2_s() {
    let dir = scratch("large-face");
    let n = 30_000;
    let mut text = String::new();
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        text += &format!("v {} {} 0\n", a.cos(), a.sin());
    }
    text += &format!("f {}\n", (1..=n).map(|i| i.to_string()).collect::<Vec<_>>().join(" "));
    std::fs::write(dir.join("face.obj"), text).unwrap();
    let start = Instant::now();
    let o = bspc_within(&dir, &["build", "face.obj", "-o", "f.bsp"], Duration::from_secs(30));
    let took = start.elapsed();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("1 primitives (1 polygons)"), "{out}");
    assert!(took < Duration::from_secs(2), "took {took:?}");
}

#[test]
fn grid_best_writes_the_same_file_every_run() {
    let dir = scratch("grid-best");
    let runs: Vec<Vec<u8>> = (0..6)
        .map(|i| {
            let out = format!("g{i}.bsp");
            let o = bspc(&dir, &["build", "spd:gears:2", "--structure", "grid", "--grid-best", "-o", &out]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            std::fs::read(dir.join(out)).unwrap()
        })
        .collect();
    assert!(runs.iter().all(|r| r == &runs[0]), "the runs wrote different files");
}

#[test]
fn a_megabyte_bad_token_is_cut_short_on_stderr() {
    let dir = scratch("long-token");
    std::fs::write(dir.join("long.nff"), format!("s 0 0 0 {}\n", "9".repeat(1 << 20) + "x")).unwrap();
    let o = bspc(&dir, &["stats", "long.nff"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.len() < 400 && err.contains('…'), "{} bytes", err.len());
}

#[test]
fn the_utf8_warning_names_the_file_once() {
    let dir = scratch("utf8");
    std::fs::write(dir.join("latin1.nff"), b"# caf\xe9\ns 0 0 0 1\n").unwrap();
    let o = bspc(&dir, &["stats", "latin1.nff"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && err.contains("not valid UTF-8"), "{err}");
    assert_eq!(err.matches("latin1.nff").count(), 1, "{err}");
}

#[test]
fn a_gzipped_obj_is_an_error_not_an_empty_scene() {
    let dir = scratch("gzip");
    std::fs::write(dir.join("mesh.obj"), [0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3]).unwrap();
    let o = bspc(&dir, &["build", "mesh.obj", "-o", "m.bsp"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("mesh.obj:1:") && err.contains("gzip"), "{err}");
    assert!(!dir.join("m.bsp").exists());
}

#[test]
fn a_negative_generator_size_says_which_sizes_there_are() {
    let o = bspc(Path::new("."), &["stats", "spd:tetra:-1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("sizes are 1 to 10"), "{err}");
    assert!(!err.contains("whole number"), "{err}");
}

#[test]
fn info_escapes_control_bytes_of_the_tool_name() {
    let dir = scratch("tool-name");
    let scene = ropebsp::scene::spd::generate("tetra", 1).unwrap();
    let bsp = ropebsp::build::sah::build(&scene.geometry.view(), &Default::default());
    let record = ropebsp::layout::BuildRecord::sah(&Default::default(), scene.len(), "evil\x1b]0;owned\x07");
    ropebsp::file::write(
        dir.join("evil.bsp"),
        &ropebsp::file::Contents::of_tree(scene.view(), &bsp, &record),
    )
    .unwrap();
    let o = bspc(&dir, &["info", "evil.bsp"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && out.contains("built by evil\\u{1b}]0;owned\\u{7}"), "{out}");
    assert!(!out.contains('\x1b') && !out.contains('\x07'), "{out}");
}

#[test]
fn the_help_says_mapped_files_are_replaced_by_rename() {
    for args in [&["--help"][..], &["info", "--help"]] {
        let help = String::from_utf8_lossy(
            &Command::new(env!("CARGO_BIN_EXE_bspc")).args(args).output().unwrap().stdout,
        )
        .into_owned();
        assert!(help.contains("SIGBUS") && help.contains("renaming it over the old"), "{args:?}: {help}");
    }
}

/// Tiny inputs that ask for gigabytes are refused before anything is allocated:
/// a scene of two spheres and a thousand lights (its shadow rays), and the largest
/// image size (its eye rays, its pixels), each within seconds, naming what to change.
#[test]
fn amplified_inputs_are_refused_before_allocating() {
    let dir = scratch("amplified");
    let mut nff = String::from("v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 30\nhither 1\nresolution 8 8\n");
    for i in 0..1000 {
        nff += &format!("l {} {} 5\n", i % 40 - 20, i / 40 - 12);
    }
    nff += "f 1 0 0 1 0 0 0 1\ns 0 0 0 1\ns 2 0 0 1\n";
    std::fs::write(dir.join("lights.nff"), &nff).unwrap();
    let png = dir.join("x.png");
    let png = png.to_str().unwrap();
    for (args, says) in [
        (&["check", "lights.nff", "--sah-only", "--quiet"][..], "fewer lights"),
        (&["measure", "lights.nff", "--methods", "B", "--runs", "1"][..], "fewer lights"),
        (&["check", "spd:tetra:1", "--size", "16384", "--quiet"][..], "smaller --size"),
        (&["render", "spd:tetra:1", "--size", "16384", "-o", png, "--quiet"][..], "smaller --size"),
    ] {
        let o = bspc_within(&dir, args, Duration::from_secs(10));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("GiB") && err.contains(says), "{args:?}: {err}");
    }
    assert!(!Path::new(png).exists(), "nothing is written");
}

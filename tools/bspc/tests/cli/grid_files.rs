//! `bspc build --structure grid` and the commands that read its files: `info`, `check`,
//! `stats` and `mem`; flags that do not go together are usage errors; a corrupt grid
//! file is refused with the file, section and element at fault.

use crate::{bspc, tempdir, text};
use serde_json::{Value, json};

#[test]
fn grid_files_are_built_described_and_checked() {
    let dir = tempdir("grid_files-grid");
    let out = dir.join("balls.bsp");
    let path = out.to_str().unwrap();
    let built =
        bspc(&["build", "spd:balls:2", "-o", path, "--structure", "grid", "--grid-res", "9,9,2", "--clean"]);
    assert!(built.status.success(), "{}", text(&built));
    let t = text(&built);
    assert!(t.contains("grid chosen: as given, resolution 9,9,2"), "{t}");
    assert!(t.contains("grid: 9x9x2 cells") && t.contains("cleaning removed"), "{t}");

    let info = bspc(&["info", path, "--json", "--verify"]);
    assert!(info.status.success(), "{}", text(&info));
    let v: Value = serde_json::from_slice(&info.stdout).expect("one JSON object");
    // Built with --clean: 1.3, the flag that says so.
    assert!(v["version"] == "1.3" && v["cleaned"] == true && v["tree"].is_null(), "{v}");
    assert!(v["build"]["method"] == "grid" && v["build"]["grid_resolution"] == json!([9, 9, 2]), "{v}");
    assert!(v["grid"]["resolution"] == json!([9, 9, 2]) && v["checksums_ok"] == true, "{v}");

    // A flipped header byte that opening does not read: the checksum names the file.
    let mut bytes = std::fs::read(&out).unwrap();
    bytes[40] ^= 1;
    let flipped = dir.join("flipped.bsp");
    std::fs::write(&flipped, &bytes).unwrap();
    let bad = bspc(&["info", flipped.to_str().unwrap(), "--verify"]);
    assert!(!bad.status.success(), "{}", text(&bad));
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(e.contains(&format!("bspc: {}: checksums do not match", flipped.display())), "{e}");
    assert!(text(&bad).contains("checksums: FAILED"), "{}", text(&bad));

    let check = bspc(&["check", path, "--size", "16", "--rays", "500", "--sah-only", "--quiet"]);
    assert!(check.status.success(), "{}", text(&check));
    let t = text(&check);
    // The grid without and with each mailbox, on five kinds of ray.
    assert_eq!(t.lines().filter(|l| l.starts_with("grid") && l.contains("/file")).count(), 3 * 5, "{t}");
    assert!(t.contains("all methods agree with brute force"), "{t}");

    let stats = bspc(&["stats", path]);
    assert!(stats.status.success(), "{}", text(&stats));
    assert!(text(&stats).contains("resolution       9x9x2"), "{}", text(&stats));

    // The default density, and the fastest one, with the density in the build record.
    for (flags, density) in [(&[][..], Some(8.0)), (&["--grid-best"][..], None)] {
        let mut args = vec!["build", "spd:tetra:3", "-o", path, "--structure", "grid", "--quiet"];
        args.extend_from_slice(flags);
        let built = bspc(&args);
        assert!(built.status.success(), "{}", text(&built));
        let v: Value = serde_json::from_slice(&bspc(&["info", path, "--json"]).stdout).expect("JSON");
        let k = v["build"]["grid_density"].as_f64().unwrap_or_else(|| panic!("a density: {v}"));
        assert!(density.is_none_or(|d| d == k), "{v}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn flags_that_do_not_go_together_are_usage_errors() {
    let dir = tempdir("grid_files-flags");
    let out = dir.join("x.bsp");
    let path = out.to_str().unwrap();
    for (args, says) in [
        (
            &["--structure", "sah", "--grid-res", "4,4,4"][..],
            "--grid-res applies to --structure grid, not to --structure sah",
        ),
        (&["--grid-best"][..], "--grid-best applies to --structure grid"),
        (&["--structure", "median", "--grid-density", "2"][..], "--grid-density applies to --structure grid"),
        (
            &["--structure", "grid", "--ropes", "none"][..],
            "--ropes applies to trees, not to --structure grid",
        ),
        (
            &["--structure", "grid", "--termination", "paper"][..],
            "--termination applies to --structure sah, not to --structure grid",
        ),
        (&["--structure", "grid", "--splits", "boxes"][..], "--splits applies to --structure sah"),
        (
            &["--structure", "grid", "--cost-intersection", "3"][..],
            "a --cost-* flag applies to --structure sah",
        ),
        (
            &["--structure", "median", "--splits", "boxes"][..],
            "--splits applies to --structure sah, not to --structure median",
        ),
        (&["--structure", "grid", "--grid-res", "4,4,4", "--grid-best"][..], "cannot be used with"),
        (&["--structure", "grid", "--grid-res", "4,4"][..], "is not a resolution such as 64,64,32"),
    ] {
        let mut all = vec!["build", "spd:tetra:2", "-o", path];
        all.extend_from_slice(args);
        let o = bspc(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?}: {}", text(&o));
        // clap's own value errors show no usage line; the combinations do.
        assert!(says.contains("resolution") || text(&o).contains("Usage: bspc build"), "{}", text(&o));
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_corrupt_grid_file_is_refused_by_name() {
    let dir = tempdir("grid_files-corrupt");
    let out = dir.join("g.bsp");
    let path = out.to_str().unwrap();
    let built =
        bspc(&["build", "spd:tetra:2", "-o", path, "--structure", "grid", "--grid-res", "3,3,3", "--quiet"]);
    assert!(built.status.success(), "{}", text(&built));
    // The first cell start, from the section table's entry of kind 65.
    let mut bytes = std::fs::read(&out).unwrap();
    let n = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
    let entry = (0..n).map(|i| 64 + 40 * i).find(|&e| bytes[e..e + 4] == 65u32.to_le_bytes()).unwrap();
    let offset = u64::from_le_bytes(bytes[entry + 16..entry + 24].try_into().unwrap()) as usize;
    bytes[offset..offset + 4].copy_from_slice(&7u32.to_le_bytes());
    std::fs::write(&out, &bytes).unwrap();
    for command in ["info", "check", "stats", "mem"] {
        let o = bspc(&[command, path]);
        assert_eq!(o.status.code(), Some(2), "{command}");
        let t = text(&o);
        assert!(
            t.contains(&format!(
                "{path}: grid cell starts section (kind 65): element 0: the first cell starts at 7, not 0"
            )),
            "{command}: {t}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

//! `bspc mem`: a scene's structures and a file's agree array by array, and every
//! build's heap peak holds at least what it built.

use crate::bspc;
use serde_json::Value;

/// The one line of `bspc mem --json`, parsed.
fn mem_json(args: &[&str]) -> Value {
    let o = bspc(args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(out.lines().count(), 1, "{out}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

/// The structures of `bspc mem --json`: name, bytes, peak build bytes.
fn structures(args: &[&str]) -> Vec<(String, usize, Option<usize>)> {
    let v = mem_json(args);
    let rows = v["structures"].as_array().unwrap_or_else(|| panic!("structures in {v}"));
    rows.iter()
        .map(|s| {
            let bytes = s["bytes"].as_u64().unwrap_or_else(|| panic!("bytes of {s}")) as usize;
            let peak = s["peak_build_bytes"].as_u64().map(|p| p as usize);
            (s["name"].as_str().unwrap().to_string(), bytes, peak)
        })
        .collect()
}

#[test]
fn a_file_holds_the_arrays_of_the_same_build_and_builds_peak_above_what_they_keep() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bspc-mem");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("tetra.bsp");
    let path = file.to_str().unwrap();
    let built = bspc(&["build", "spd:tetra:4", "-o", path, "--quiet"]);
    assert!(built.status.success(), "{}", String::from_utf8_lossy(&built.stderr));

    let scene = structures(&["mem", "spd:tetra:4", "--json"]);
    let names: Vec<&str> = scene.iter().map(|s| s.0.as_str()).collect();
    for want in
        ["geometry", "kd-tree", "kd-tree + ropes", "kd-tree + rope trees", "median kd-tree (method A)"]
    {
        assert!(names.contains(&want), "{want} in {names:?}");
    }
    for (name, bytes, peak) in &scene {
        assert!(*bytes > 0, "{name}");
        if name != "geometry" {
            let peak = peak.unwrap_or_else(|| panic!("{name} has no peak"));
            assert!(peak >= *bytes, "{name}: peak {peak} below its {bytes} bytes");
        }
    }
    let bytes_of = |rows: &[(String, usize, Option<usize>)], name: &str| {
        rows.iter().find(|r| r.0 == name).unwrap_or_else(|| panic!("{name} in {rows:?}")).1
    };
    let ropes = bytes_of(&scene, "kd-tree + rope trees");
    assert!(
        ropes > bytes_of(&scene, "kd-tree + ropes")
            && bytes_of(&scene, "kd-tree + ropes") > bytes_of(&scene, "kd-tree")
    );

    let mapped = structures(&["mem", path, "--json"]);
    assert_eq!(bytes_of(&mapped, "geometry"), bytes_of(&scene, "geometry"));
    assert_eq!(bytes_of(&mapped, "kd-tree + rope trees (file)"), ropes);
    let on_disk = std::fs::metadata(&file).unwrap().len() as usize;
    assert_eq!(bytes_of(&mapped, "whole file"), on_disk);
    assert!(on_disk > ropes + bytes_of(&scene, "geometry"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn names_are_json_strings_and_an_empty_scene_has_no_bytes_per_primitive() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bspc-mem-names");
    std::fs::create_dir_all(&dir).unwrap();
    let one = dir.join("q\"t\tx.obj");
    std::fs::write(&one, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let v = mem_json(&["mem", one.to_str().unwrap(), "--json"]);
    assert_eq!((v["scene"].as_str(), v["primitives"].as_u64()), (Some("q\"t\tx"), Some(1)), "{v}");

    let empty = dir.join("empty.obj");
    std::fs::write(&empty, "v 0 0 0\n").unwrap();
    let v = mem_json(&["mem", empty.to_str().unwrap(), "--json"]);
    let rows = v["structures"].as_array().unwrap();
    assert!(!rows.is_empty(), "{v}");
    for r in rows {
        assert!(r["bytes"].is_u64() && r["bytes_per_primitive"].is_null(), "{r}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

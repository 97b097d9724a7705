//! Every `--json` output (`docs/json.md`) is strict JSON, one object per line, on
//! an ordinary scene, on one whose numbers overflow (a sphere at 3e38, build costs
//! of 3e38 that make the SAH cost infinite) and on an empty one; the key fields
//! have their types and values.

use crate::{bspc, tempdir};
use serde_json::Value;

/// The small ray counts of the commands that cast rays.
const CHECK: [&str; 6] = ["--size", "16", "--rays", "200", "--quiet", "--sah-only"];
#[cfg(feature = "obvhs")]
const BENCH: [&str; 8] = ["--size", "16", "--rays", "200", "--reps", "1", "--threads", "1"];
const MEASURE: [&str; 8] = ["--size", "16", "--runs", "1", "--min-seconds", "0", "--methods", "A,B,G"];

/// The standard output of a successful `bspc args`, each line parsed strictly;
/// `lines` of them.
fn objects(args: &[&str], lines: usize) -> Vec<Value> {
    let o = bspc(args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{args:?}: {out}{}", String::from_utf8_lossy(&o.stderr));
    let parsed: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{args:?}: {e} in {l}")))
        .collect();
    assert_eq!(parsed.len(), lines, "{args:?}: {out}");
    assert!(parsed.iter().all(Value::is_object), "{args:?}: {out}");
    parsed
}

/// The one object of `bspc args`.
fn object(args: &[&str]) -> Value {
    objects(args, 1).remove(0)
}

/// Builds `scene` into `dir/name` with `flags`; its path.
fn build(dir: &std::path::Path, scene: &str, name: &str, flags: &[&str]) -> String {
    let file = dir.join(name).to_str().unwrap().to_string();
    let o = bspc(&[&["build", scene, "-o", &file, "--quiet"][..], flags].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    file
}

#[cfg(feature = "obvhs")]
/// Runs every command with `--json` on `scene` (and `info` on its built `file`),
/// each output strict JSON of one line; the objects by command.
fn every_command(scene: &str, file: &str) -> [Value; 6] {
    let with = |args: &[&str], flags: &[&str]| object(&[args, flags, &["--json"]].concat());
    [
        with(&["info", file, "--verify"], &[]),
        with(&["mem", scene, "--threads", "1"], &[]),
        with(&["stats", scene, "--threads", "1"], &[]),
        with(&["check", scene, "--threads", "1"], &CHECK),
        with(&["measure", scene, "--threads", "1"], &MEASURE),
        with(&["bench", scene, "--baseline", "obvhs"], &BENCH),
    ]
}

#[test]
#[cfg(feature = "obvhs")]
fn every_command_writes_one_object_with_typed_fields() {
    let dir = tempdir("json-tetra");
    let scene = "spd:tetra:2";
    let file = build(&dir, scene, "tetra.bsp", &[]);
    let [info, mem, stats, check, measure, bench] = every_command(scene, &file);

    assert_eq!(info["primitives"], 16, "{info}");
    assert!(info["version"].is_string() && info["checksums_ok"] == true, "{info}");
    assert!(info["checksum_error"].is_null() && info["verify_gb_per_s"].is_f64(), "{info}");
    assert_eq!(info["bounds"], serde_json::json!([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]), "{info}");
    assert!(info["tree"]["nodes"].is_u64() && info["tree"]["sah_cost"].is_f64(), "{info}");
    assert_eq!(info["build"]["cost_traversal"], 1.0, "{info}");
    assert!(info["sections"].as_array().is_some_and(|s| s.iter().any(|s| s["name"] == "nodes")), "{info}");

    assert_eq!(mem["primitives"], 16, "{mem}");
    let geometry = &mem["structures"][0];
    assert!(geometry["name"] == "geometry" && geometry["arrays"]["triangles"] == 16 * 36, "{mem}");
    assert!(geometry["bytes"] == 16 * 36 && geometry["bytes_per_primitive"] == 36.0, "{mem}");

    let tree = &stats["trees"][0];
    assert!(tree["termination"] == "paper" && tree["build_ms"].is_f64(), "{stats}");
    assert_eq!(tree["leaves"], tree["nodes"].as_u64().unwrap() - tree["interior"].as_u64().unwrap());
    assert!(tree["bytes"].as_u64() > tree["bytes_without_ropes"].as_u64(), "{stats}");
    assert!(stats["all_methods"].is_null() && stats["sections"].is_null(), "{stats}");

    assert_eq!(check["agree"], true, "{check}");
    let results = check["results"].as_array().unwrap();
    // Stack, ropes and rope trees in both termination modes, on five kinds of ray.
    assert_eq!(results.len(), 2 * 3 * 5, "{check}");
    for r in results {
        assert!(r["disagreements"] == 0 && r["errors"] == 0 && r["first_disagreement"].is_null(), "{r}");
        assert!(r["mrays_per_s"].as_f64().is_some_and(|x| x > 0.0), "{r}");
    }
    let eye = results.iter().find(|r| r["kind"] == "eye").unwrap();
    assert_eq!(eye["rays"], check["oracle"]["eye"], "{check}");
    assert_eq!(eye["rays"], 17 * 17, "{check}");
    // The oracle's blocked share is the share of blocked answers each traversal agreed on.
    for kind in ["shadow", "segment"] {
        let r = results.iter().find(|r| r["kind"] == kind).unwrap();
        let share = r["hits"].as_f64().unwrap() / r["rays"].as_f64().unwrap();
        assert_eq!(check["oracle"]["blocked_share"][kind].as_f64(), Some(share), "{check}");
        assert_eq!(check["oracle"][kind], r["rays"], "{check}");
    }

    let methods = measure["methods"].as_array().unwrap();
    let names: Vec<&str> = methods.iter().map(|m| m["method"].as_str().unwrap()).collect();
    assert_eq!(names, ["A", "B", "G"], "{measure}");
    for m in methods {
        assert!(m["ours"]["NC"].is_u64() && m["ours"]["TTR"].is_f64() && m["rays"]["eye"] == 289, "{m}");
    }
    assert!(measure["ratios"].as_array().unwrap().iter().any(|r| r["ratio"] == "B/A"), "{measure}");

    assert_eq!(bench["hits_agree"], true, "{bench}");
    assert_eq!(bench["rays"]["random"], 200, "{bench}");
    let stack = &bench["structures"][0];
    assert!(stack["name"] == "stack" && stack["mrays_per_s"]["1"]["eye"].is_f64(), "{bench}");
    assert!(stack["build_ms"].is_f64() && stack["hits"]["eye"].is_u64(), "{bench}");
}

/// The numbers that overflow are `null`: the SAH cost of a tree over a sphere at
/// 3e38 (its box's area is infinite) and of one built with costs of 3e38.
#[test]
fn numbers_that_overflow_are_null() {
    let dir = tempdir("json-far");
    let nff = dir.join("far.nff");
    std::fs::write(
        &nff,
        "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 45\nhither 1\nresolution 16 16\nl 1 1 1\n\
         f 1 1 1 0 0 0 0 0\ns 0 0 0 1\ns 3e38 0 0 1\n",
    )
    .unwrap();
    let scene = nff.to_str().unwrap();
    let file = build(&dir, scene, "far.bsp", &[]);
    let with = |args: &[&str], flags: &[&str]| object(&[args, flags, &["--json"]].concat());
    let info = with(&["info", &file], &[]);
    assert!(info["tree"]["sah_cost"].is_null() && info["bounds"][1][0] == 3e38, "{info}");
    let stats = with(&["stats", scene], &[]);
    assert!(stats["trees"][0]["sah_cost"].is_null() && stats["trees"][0]["nodes"].is_u64(), "{stats}");
    assert!(with(&["stats", scene, "--all-methods"], &[])["all_methods"]["methods"].is_array());
    assert!(with(&["check", scene], &CHECK)["agree"] == true);
    assert!(with(&["measure", scene], &MEASURE)["methods"][0]["ours"]["NC"].is_u64());
    assert_eq!(with(&["mem", scene], &[])["primitives"], 2);

    let costs = ["--cost-traversal", "3e38", "--cost-intersection", "3e38"];
    let file = build(&dir, "spd:tetra:2", "costly.bsp", &costs);
    let info = with(&["info", &file], &[]);
    assert!(info["tree"]["sah_cost"].is_null() && info["build"]["cost_traversal"] == 3e38, "{info}");
    let stats = with(&["stats", "spd:tetra:2"], &costs);
    assert!(stats["trees"][0]["sah_cost"].is_null(), "{stats}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scene without primitives: no box, no bytes per primitive, no hits.
#[test]
#[cfg(feature = "obvhs")]
fn an_empty_scene_is_valid_json() {
    let dir = tempdir("json-empty");
    let nff = dir.join("empty.nff");
    std::fs::write(&nff, "# nothing here\n").unwrap();
    let scene = nff.to_str().unwrap();
    let file = build(&dir, scene, "empty.bsp", &[]);
    let [info, mem, stats, check, measure, bench] = every_command(scene, &file);
    assert!(info["primitives"] == 0 && info["bounds"].is_null() && info["tree"]["leaves"] == 1, "{info}");
    for s in mem["structures"].as_array().unwrap() {
        assert!(s["bytes_per_primitive"].is_null(), "{s}");
    }
    assert_eq!(stats["trees"][0]["empty_leaves"], 1, "{stats}");
    assert!(check["agree"] == true && check["oracle"]["shadow"] == 0, "{check}");
    assert_eq!(
        check["oracle"]["blocked_share"],
        serde_json::json!({"shadow": null, "segment": null}),
        "{check}"
    );
    let shadow = check["results"].as_array().unwrap().iter().find(|r| r["kind"] == "shadow").unwrap();
    assert!(shadow["rays"] == 0 && shadow["mrays_per_s"].is_null(), "{shadow}");
    assert_eq!(measure["methods"][0]["rays"]["eye_hits"], 0, "{measure}");
    let stack = &bench["structures"][0];
    assert!(stack["hits"]["eye"] == 0 && stack["mrays_per_s"]["1"]["shadow"].is_null(), "{bench}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A command of several scenes writes one object per scene, in their order.
#[test]
#[cfg(feature = "obvhs")]
fn several_scenes_make_one_line_each() {
    let scenes = ["spd:tetra:1", "spd:tetra:2"];
    let bench = objects(&[&["bench"][..], &scenes, &BENCH, &["--json"]].concat(), 2);
    let measure = objects(&[&["measure"][..], &scenes, &MEASURE, &["--json"]].concat(), 2);
    for (b, m) in bench.iter().zip(&measure) {
        assert_eq!(b["scene"], m["scene"]);
    }
    assert_eq!(bench[0]["primitives"], 4);
    assert_eq!(measure[1]["source"], "spd:tetra:2");
}

//! `bspc bench`: every structure answers the same rays with the same hits, the
//! ratio rows follow from the structures' rows, the tests per ray are those of
//! the traversals, and bad arguments are refused.
//! No figure of speed is asserted. (The tables are measured against obvhs.)
#![cfg(feature = "obvhs")]

use crate::bspc;
use serde_json::Value;
use std::collections::HashMap;

const SMALL: [&str; 8] = ["--size", "16", "--rays", "500", "--reps", "1", "--threads", "1"];

/// Our structures, in the order `bspc bench` lists them.
const OURS: [&str; 11] = [
    "stack",
    "ropes",
    "rope-trees",
    "stack+hashed",
    "rope-trees+hashed",
    "stack-packet8",
    "stack-packet4",
    "stack-stream",
    "rope-trees-packet8",
    "rope-trees-packet4",
    "rope-trees-stream",
];

/// Our traversals in packets and by the stream query, and the one-ray traversal
/// each answers as.
const PACKETS: [(&str, &str); 6] = [
    ("stack-packet8", "stack"),
    ("stack-packet4", "stack"),
    ("stack-stream", "stack"),
    ("rope-trees-packet8", "rope-trees"),
    ("rope-trees-packet4", "rope-trees"),
    ("rope-trees-stream", "rope-trees"),
];

/// The ratio rows of one scene's table, by label: one figure per ray kind.
fn ratio_rows(table: &str) -> HashMap<String, Vec<f64>> {
    table
        .lines()
        .filter_map(|l| {
            let (label, figures) = l.split_once(" / best obvhs")?;
            let figures = figures.split('(').next().unwrap_or("");
            Some((label.to_string(), figures.split_whitespace().map(|f| f.parse().expect(f)).collect()))
        })
        .collect()
}

/// The figures of the rows of one scene's table after the header that starts
/// with `header`, up to the line that `ends`, by name: the fields from `first` on,
/// NaN for a figure not counted ("-").
fn rows_after(
    table: &str,
    header: &str,
    ends: impl Fn(&str) -> bool,
    first: usize,
) -> HashMap<String, Vec<f64>> {
    table
        .lines()
        .skip_while(|l| !l.starts_with(header))
        .skip(1)
        .take_while(|l| !ends(l))
        .map(|l| {
            let fields: Vec<&str> = l.split_whitespace().collect();
            let figure = |f: &&str| if *f == "-" { f64::NAN } else { f.parse().expect(f) };
            (fields[0].to_string(), fields[first..].iter().map(figure).collect())
        })
        .collect()
}

/// The Mrays/s of each structure's row of one scene's table, by name.
fn speed_rows(table: &str) -> HashMap<String, Vec<f64>> {
    rows_after(table, "structure", |l| l.contains(" / best "), 5)
}

/// The intersection tests per ray of each structure, by name: one figure per ray kind.
fn test_rows(table: &str) -> HashMap<String, Vec<f64>> {
    rows_after(table, "tests per ray", |l| l.starts_with("steps per ray"), 1)
}

/// The traversal steps per ray of each structure, by name: one figure per ray kind.
fn step_rows(table: &str) -> HashMap<String, Vec<f64>> {
    rows_after(table, "steps per ray", |l| l.starts_with("building"), 1)
}

#[test]
fn every_structure_agrees_and_the_ratio_rows_follow_from_them() {
    let mut args = vec!["bench", "spd:balls:2", "spd:tetra:3"];
    args.extend(SMALL);
    let o = bspc(&args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    let tables: Vec<&str> = out.split("\n\n").filter(|t| !t.trim().is_empty()).collect();
    assert_eq!(tables.len(), 2, "one table per scene:\n{out}");
    for table in tables {
        assert!(table.contains("hits agree across all structures"), "{table}");
        for name in OURS.iter().chain(&["obvhs-bvh2-medium", "obvhs-cwbvh-very-slow"]) {
            assert!(table.lines().any(|l| l.split_whitespace().next() == Some(name)), "{name} in\n{table}");
        }
        let rows = ratio_rows(table);
        let row = |label: &str| rows.get(label).unwrap_or_else(|| panic!("{label} / best obvhs in\n{table}"));
        let speeds = speed_rows(table);
        for k in 0..4 {
            let best =
                speeds.iter().filter(|(n, _)| n.starts_with("obvhs")).map(|(_, v)| v[k]).fold(0.0, f64::max);
            for name in OURS {
                // Printed to 3 decimals, the ratio to 2: within their rounding.
                let (mine, ratio) = (speeds[name][k], row(name)[k]);
                let bound = 0.005 + 0.0005 * (1.0 + ratio) / best;
                assert!(
                    (mine / best - ratio).abs() <= bound,
                    "{name}, kind {k}: {mine} / {best} against {ratio}"
                );
            }
            let of = |names: &[&str]| names.iter().map(|n| row(n)[k]).collect::<Vec<f64>>();
            let plain = of(&OURS[..3]);
            let all = of(&OURS);
            assert_eq!(row("slowest")[k], plain.iter().cloned().fold(f64::INFINITY, f64::min), "{table}");
            assert_eq!(row("fastest")[k], all.iter().cloned().fold(0.0, f64::max), "{table}");
        }
        // Our three traversals visit the same leaves, so they test alike, but for
        // the few rays a rope walk hands to the stack traversal at a cell edge (its
        // tests so far counted too); a mailbox only skips repeats; a baseline tests
        // something on rays that hit.
        let tests = test_rows(table);
        assert_eq!(tests.len(), OURS.len() + 4, "{table}");
        for k in 0..4 {
            let of = |name: &str| tests.get(name).unwrap_or_else(|| panic!("{name} tests in\n{table}"))[k];
            assert!(of("stack") > 0.0, "{table}");
            for rope in ["ropes", "rope-trees"] {
                assert!(of(rope) >= of("stack") && of(rope) <= of("stack") * 1.02 + 0.01, "{rope}: {table}");
            }
            assert!(
                of("stack+hashed") <= of("stack") && of("rope-trees+hashed") <= of("rope-trees"),
                "{table}"
            );
            assert!(of("obvhs-cwbvh-medium") > 0.0 && of("obvhs-bvh2-very-slow") > 0.0, "{table}");
            // Counted one ray at a time: a packet tests what its lanes' rays test.
            for (packet, one) in PACKETS {
                assert_eq!(of(packet), of(one), "{packet}: {table}");
            }
        }
        // Steps where counted: a mailbox changes no cell visited; obvhs's BVH2
        // traverses inside the library, uncounted.
        let steps = step_rows(table);
        assert_eq!(steps.len(), OURS.len() + 4, "{table}");
        for k in 0..4 {
            let of = |name: &str| steps.get(name).unwrap_or_else(|| panic!("{name} steps in\n{table}"))[k];
            assert!(of("stack") > 0.0 && of("ropes") > 0.0 && of("rope-trees") > 0.0, "{table}");
            assert_eq!(of("stack+hashed"), of("stack"), "{table}");
            assert_eq!(of("rope-trees+hashed"), of("rope-trees"), "{table}");
            assert!(of("obvhs-cwbvh-very-slow") > 0.0 && of("obvhs-bvh2-medium").is_nan(), "{table}");
        }
    }
}

#[test]
fn json_gives_every_structure_the_same_hits() {
    let mut args = vec!["bench", "spd:balls:2", "--json"];
    args.extend(SMALL);
    let o = bspc(&args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(out.lines().count(), 1, "one object for the one scene: {out}");
    let v: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert_eq!(v["hits_agree"], Value::Bool(true), "{v}");
    let structures = v["structures"].as_array().expect("structures");
    for s in structures {
        assert!(s["tests_per_ray"]["eye"].is_f64(), "tests per ray of {s}");
        assert!(s.get("steps_per_ray").is_some(), "steps per ray of {s}");
        assert!(s["mrays_per_s"]["1"]["eye"].as_f64().is_some_and(|x| x > 0.0), "Mrays/s of {s}");
    }
    let names: Vec<&str> = structures.iter().map(|s| s["name"].as_str().unwrap()).collect();
    for name in OURS.iter().chain(&["obvhs-bvh2-medium", "obvhs-cwbvh-medium"]) {
        assert!(names.contains(name), "{name} in {names:?}");
    }
    let hits = &structures[0]["hits"];
    assert!(hits["eye"].as_u64().is_some_and(|h| h > 0), "{} hits nothing", names[0]);
    for s in structures {
        assert_eq!(&s["hits"], hits, "{} against {}", s["name"], names[0]);
    }
}

#[test]
fn bad_arguments_are_refused_with_the_reason() {
    let missing = bspc(&["bench", "no-such-scene.obj"]);
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(!missing.status.success() && err.contains("no-such-scene.obj"), "{err}");
    for (flag, value) in [("--threads", "0"), ("--reps", "0"), ("--size", "0"), ("--threads", "one")] {
        let o = bspc(&["bench", "spd:balls:2", flag, value]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(err.contains(flag), "{flag} {value}: {err}");
    }
    let o = bspc(&["bench", "spd:balls:2", "--baseline", "obvhs,nothing"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("'nothing'"), "{err}");
    assert!(o.stdout.is_empty(), "nothing is measured before the baselines are known");
}

#[test]
fn a_kind_without_rays_shows_no_figure() {
    let args = ["bench", "spd:balls:2", "--size", "8", "--rays", "0", "--reps", "1", "--threads", "1"];
    let o = bspc(&args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains(" 0 random"), "{out}");
    // The random column (the last) of every structure and ratio row.
    let rows = out.lines().skip_while(|l| !l.starts_with("structure")).skip(1).take_while(|l| !l.is_empty());
    let header = |l: &str| l.starts_with("tests per ray") || l.starts_with("steps per ray");
    let mut seen = 0;
    for row in rows.filter(|l| !l.starts_with("building") && !header(l)) {
        let figures: Vec<&str> = row.split('(').next().unwrap().split_whitespace().collect();
        assert_eq!(figures.last(), Some(&"-"), "{row}");
        seen += 1;
    }
    assert!(seen >= 5, "the rows of our structures and the baselines: {out}");
    let json = bspc(&[&args[..], &["--json"]].concat());
    let v: Value = serde_json::from_slice(&json.stdout).expect("one JSON object");
    assert_eq!(v["rays"]["random"], 0, "{v}");
    for s in v["structures"].as_array().unwrap() {
        assert!(s["mrays_per_s"]["1"]["random"].is_null() && s["tests_per_ray"]["random"].is_null(), "{s}");
        assert!(s["mrays_per_s"]["1"]["eye"].is_f64(), "{s}");
    }
}

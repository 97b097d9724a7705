//! `bspc measure --mailbox`: the stamp mailbox, the paper's, never tests a
//! primitive twice for one ray, so no method makes more tests with it than with
//! the hashed one; the trees and their traversal steps are the same (the grid is
//! left out: its density is chosen by timing).

use serde_json::Value;
use std::process::Command;

/// Our rows of `bspc measure --tsv`: method, NC, NRPRT, NAT.
fn rows(mailbox: &str) -> Vec<(String, String, f64, String)> {
    let args = [
        "measure",
        "spd:balls:2",
        "--size",
        "24",
        "--methods",
        "A,B,C",
        "--runs",
        "1",
        "--min-seconds",
        "0",
        "--tsv",
    ];
    let o =
        Command::new(env!("CARGO_BIN_EXE_bspc")).args(args).args(["--mailbox", mailbox]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("ours\t"))
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[2].to_string(), f[4].to_string(), f[9].parse().unwrap(), f[10].to_string())
        })
        .collect()
}

#[test]
fn the_stamp_mailbox_tests_no_more_than_the_hashed_one() {
    let (hashed, stamps) = (rows("hashed"), rows("stamps"));
    assert_eq!((hashed.len(), stamps.len()), (3, 3));
    let mut fewer = 0;
    for (h, s) in hashed.iter().zip(&stamps) {
        assert_eq!((&h.0, &h.1, &h.3), (&s.0, &s.1, &s.3), "the same method, cells and steps");
        assert!(s.2 <= h.2, "{}: NRPRT {} with stamps, {} hashed", h.0, s.2, h.2);
        fewer += (s.2 < h.2) as usize;
    }
    assert!(fewer > 0, "the hashed mailbox loses some entries on balls: {hashed:?} {stamps:?}");
}

#[test]
fn two_scenes_of_one_name_keep_their_own_ratios() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bspc-measure-names");
    let mut scenes = Vec::new();
    for (sub, triangles) in [("a", 1), ("b", 40)] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        let text: String = (0..triangles)
            .map(|i| {
                format!("v 0 0 {i}\nv 1 0 {i}\nv 0 1 {i}\nf {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3)
            })
            .collect();
        let path = dir.join(sub).join("scene.obj");
        std::fs::write(&path, text).unwrap();
        scenes.push(path.to_str().unwrap().to_string());
    }
    let args = ["measure", "--size", "16", "--methods", "A,B", "--runs", "1", "--min-seconds", "0", "--json"];
    let o = Command::new(env!("CARGO_BIN_EXE_bspc")).args(args).args(&scenes).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<Value> = out.lines().map(|l| serde_json::from_str(l).expect(l)).collect();
    assert_eq!(lines.len(), 2, "one object per scene: {out}");
    for (v, source) in lines.iter().zip(&scenes) {
        assert_eq!(
            (v["source"].as_str(), v["scene"].as_str()),
            (Some(source.as_str()), Some("scene")),
            "{v}"
        );
        let ttr = |method: &str| -> f64 {
            let row = v["methods"].as_array().unwrap().iter().find(|m| m["method"] == method);
            row.unwrap_or_else(|| panic!("no row {method}: {v}"))["ours"]["TTR"].as_f64().unwrap()
        };
        let ratio = v["ratios"].as_array().unwrap().iter().find(|r| r["ratio"] == "B/A");
        let ratio = ratio.unwrap_or_else(|| panic!("no B/A of {source}: {v}"))["ours"].as_f64().unwrap();
        assert_eq!(ratio, ttr("B") / ttr("A"), "{source}: {v}");
    }
}

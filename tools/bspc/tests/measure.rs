//! `bspc measure --mailbox`: the stamp mailbox, the paper's, never tests a
//! primitive twice for one ray, so no method makes more tests with it than with
//! the hashed one; the trees and their traversal steps are the same (the grid is
//! left out: its density is chosen by timing).

use std::process::Command;

/// Our rows of `bspc measure --tsv`: method, NC, NRPRT, NAT.
fn rows(mailbox: &str) -> Vec<(String, String, f64, String)> {
    let args = ["measure", "spd:balls:2", "--size", "24", "--methods", "A,B,C", "--reps", "1", "--tsv"];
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
    assert_eq!(hashed.len(), 3);
    let mut fewer = 0;
    for (h, s) in hashed.iter().zip(&stamps) {
        assert_eq!((&h.0, &h.1, &h.3), (&s.0, &s.1, &s.3), "the same method, cells and steps");
        assert!(s.2 <= h.2, "{}: NRPRT {} with stamps, {} hashed", h.0, s.2, h.2);
        fewer += (s.2 < h.2) as usize;
    }
    assert!(fewer > 0, "the hashed mailbox loses some entries on balls: {hashed:?} {stamps:?}");
}

//! Leaves by depth of the median tree (A, Ae) and of the SAH tree (B) of a scene:
//! per depth the leaves, the empty ones and the references of the full ones, and
//! how many interior nodes split at their cell's spatial median.
//!
//! `cargo run --release --example depth_profile -- spd:tetra:8`

use ropebsp::build::median::{self, MedianOptions};
use ropebsp::build::sah::{self, SahOptions};
use ropebsp::build::{Bsp, CostModel, Termination};

fn profile(name: &str, bsp: &Bsp) {
    let v = bsp.view(Default::default());
    let b = bsp.bounds;
    let root = ([b.min[0], b.min[1], b.min[2]], [b.max[0], b.max[1], b.max[2]]);
    let mut rows: Vec<[usize; 4]> = Vec::new(); // leaves, empty, refs, interior
    let (mut interior, mut at_median) = (0usize, 0usize);
    let mut todo = vec![(0u32, root, 0usize)];
    while let Some((i, (lo, hi), d)) = todo.pop() {
        if rows.len() <= d {
            rows.resize(d + 1, [0; 4]);
        }
        let n = v.nodes[i as usize];
        if n.is_leaf() {
            let c = v.node_refs(n).len();
            rows[d][0] += 1;
            rows[d][1] += usize::from(c == 0);
            rows[d][2] += c;
        } else {
            rows[d][3] += 1;
            interior += 1;
            let (a, s) = (n.axis(), n.split);
            if s == lo[a] * 0.5 + hi[a] * 0.5 {
                at_median += 1;
            }
            let (mut bh, mut al) = (hi, lo);
            bh[a] = s;
            al[a] = s;
            todo.push((i + 1, (lo, bh), d + 1));
            todo.push((n.index(), (al, hi), d + 1));
        }
    }
    let leaves: usize = rows.iter().map(|r| r[0]).sum();
    let empty: usize = rows.iter().map(|r| r[1]).sum();
    println!(
        "{name}: {} nodes, {leaves} leaves ({empty} empty), depth {}, {interior} interior of which {at_median} ({:.1}%) split at the cell's middle",
        v.nodes.len(),
        rows.len() - 1,
        100.0 * at_median as f64 / interior.max(1) as f64
    );
    println!("  depth  interior  leaves  empty  full  refs/full-leaf");
    for (d, r) in rows.iter().enumerate() {
        let full = r[0] - r[1];
        let rpl = if full > 0 { format!("{:.2}", r[2] as f64 / full as f64) } else { "-".into() };
        println!("  {d:5} {:9} {:7} {:6} {:5} {rpl:>8}", r[3], r[0], r[1], full);
    }
}

fn main() {
    let spec = std::env::args().nth(1).unwrap_or_else(|| "spd:tetra:8".into());
    let scene = ropebsp::scene::load(&spec).expect("scene");
    let g = scene.geometry.view();
    println!("{spec}: {} primitives", scene.len());
    profile("A (median, paper termination)", &median::build(&g, &MedianOptions::default()));
    profile(
        "Ae (median, box grown 0.1%)",
        &median::build(&g, &MedianOptions { box_epsilon: 0.001, ..Default::default() }),
    );
    let b = sah::build(&g, &SahOptions::paper());
    profile("B (SAH, paper termination)", &b);
    ties(&b, &g, &CostModel::PAPER);
    let unbounded = SahOptions {
        cost: CostModel::PAPER,
        termination: Termination::Auto,
        perfect_splits: false,
        ..SahOptions::default()
    };
    profile(
        "B, paper cost and whole boxes, depth bound 8 + 1.3 log2 N, leaf size 1",
        &sah::build(&g, &unbounded),
    );
    profile("B (SAH, auto termination)", &sah::build(&g, &SahOptions::default()));
}

/// For every interior node of `bsp` not split at its cell's middle, the cost of
/// formula 3 of its split and of the middle split on the same axis, whole boxes.
pub fn ties(bsp: &Bsp, g: &ropebsp::geom::GeometryView<'_>, cost: &CostModel) {
    let v = bsp.view(Default::default());
    let b = bsp.bounds;
    let root = ([b.min[0], b.min[1], b.min[2]], [b.max[0], b.max[1], b.max[2]]);
    // The primitives under every node: the union of its leaves' references.
    fn under(v: &ropebsp::view::BspView<'_>, i: u32, out: &mut Vec<Vec<u32>>) -> Vec<u32> {
        let n = v.nodes[i as usize];
        let p = if n.is_leaf() {
            v.node_refs(n).to_vec()
        } else {
            let mut p = under(v, i + 1, out);
            p.extend(under(v, n.index(), out));
            p.sort_unstable();
            p.dedup();
            p
        };
        out[i as usize] = p.clone();
        p
    }
    let mut prims = vec![Vec::new(); v.nodes.len()];
    under(&v, 0, &mut prims);
    let area = |lo: [f32; 3], hi: [f32; 3]| {
        let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
    };
    let (mut off, mut tie, mut cheaper, mut dearer) = (0, 0, 0, 0);
    let mut todo = vec![(0u32, root)];
    while let Some((i, (lo, hi))) = todo.pop() {
        let n = v.nodes[i as usize];
        if n.is_leaf() {
            continue;
        }
        let (a, s) = (n.axis(), n.split);
        let mid = lo[a] * 0.5 + hi[a] * 0.5;
        let c = |pos: f32| {
            let (mut nb, mut na) = (0, 0);
            for &p in &prims[i as usize] {
                let bx = g.bounds(p);
                if bx.max[a] <= pos {
                    nb += 1
                } else if bx.min[a] >= pos {
                    na += 1
                } else {
                    nb += 1;
                    na += 1
                }
            }
            let (mut bh, mut al) = (hi, lo);
            bh[a] = pos;
            al[a] = pos;
            cost.split(area(lo, hi), area(lo, bh), nb, area(al, hi), na)
        };
        if s != mid {
            off += 1;
            let (cs, cm) = (c(s), c(mid));
            if (cs - cm).abs() <= 1e-4 * cm.abs() {
                tie += 1
            } else if cm < cs {
                cheaper += 1
            } else {
                dearer += 1
            }
        }
        let (mut bh, mut al) = (hi, lo);
        bh[a] = s;
        al[a] = s;
        todo.push((i + 1, (lo, bh)));
        todo.push((n.index(), (al, hi)));
    }
    println!(
        "  splits off the middle: {off}; the middle split on the same axis costs the same (to 1e-4): {tie}, more: {dearer}, less: {cheaper}"
    );
}

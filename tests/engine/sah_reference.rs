//! The O(N log N) SAH builder makes exactly the tree of a naive reference builder
//! that counts the primitives on each side of every candidate plane from scratch,
//! with whole boxes and with perfect splits (straddlers clipped to each half).

use glam::Vec3;
use ropebsp::build::stats::TreeStats;
use ropebsp::build::{CostModel, Termination, sah};
use ropebsp::geom::{Aabb, GeometryView, overlap};
use ropebsp::layout::{Leaf, Node, Sphere};
use ropebsp::rays::Rng;
use ropebsp::scene::{Scene, SceneBuilder, load};

/// The naive builder: every candidate plane of every axis, counted by a pass over
/// all primitives of the cell, each with its box in that cell. Same candidates,
/// same tie rules, same layout.
struct Naive<'a> {
    /// The geometry, when straddlers are clipped to each half.
    clip: Option<GeometryView<'a>>,
    cost: CostModel,
    termination: Termination,
    max_depth: usize,
    nodes: Vec<Node>,
    leaves: Vec<Leaf>,
    refs: Vec<u32>,
}

impl Naive<'_> {
    fn build(&mut self, cell: Aabb, prims: Vec<(u32, Aabb)>, depth: usize) {
        let n = prims.len();
        let best = if n <= self.termination.leaf_size() || depth >= self.max_depth {
            None
        } else {
            self.best(cell, &prims).filter(|b| b.2 < self.cost.leaf(n))
        };
        let Some((axis, pos, _, flat_below)) = best else {
            let mut ids: Vec<u32> = prims.iter().map(|p| p.0).collect();
            ids.sort_unstable();
            self.nodes.push(Node::leaf(self.leaves.len() as u32));
            self.leaves.push(Leaf { first: self.refs.len() as u32, count: n as u32 });
            self.refs.extend(ids);
            return;
        };
        let (mut cb, mut ca) = (cell, cell);
        cb.max[axis] = pos;
        ca.min[axis] = pos;
        let (mut below, mut above) = (Vec::new(), Vec::new());
        for &(p, b) in &prims {
            let flat_here = b.min[axis] == b.max[axis] && b.min[axis] == pos;
            if flat_here {
                if flat_below {
                    below.push((p, b))
                } else {
                    above.push((p, b))
                }
                continue;
            }
            let straddles = b.min[axis] < pos && b.max[axis] > pos;
            for (half, goes, out) in
                [(cb, b.min[axis] < pos, &mut below), (ca, b.max[axis] > pos, &mut above)]
            {
                match self.clip {
                    Some(g) if straddles => out.extend(overlap::clipped_bounds(&g, p, &half).map(|c| (p, c))),
                    _ if goes => out.push((p, b)),
                    _ => {}
                }
            }
        }
        let me = self.nodes.len();
        self.nodes.push(Node::default());
        self.build(cb, below, depth + 1);
        self.nodes[me] = Node::interior(axis, pos, self.nodes.len() as u32);
        self.build(ca, above, depth + 1);
    }

    fn best(&self, cell: Aabb, prims: &[(u32, Aabb)]) -> Option<(usize, f32, f32, bool)> {
        let area = cell.surface_area();
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let mut best: Option<(usize, f32, f32, bool)> = None;
        for axis in 0..3 {
            let mut cands: Vec<f32> = prims
                .iter()
                .flat_map(|(_, b)| [b.min[axis], b.max[axis]])
                .filter(|&x| x > cell.min[axis] && x < cell.max[axis])
                .collect();
            cands.sort_by(f32::total_cmp);
            cands.dedup();
            for pos in cands {
                let (mut b, mut a, mut flat) = (0, 0, 0);
                for &(_, bx) in prims {
                    if bx.min[axis] == bx.max[axis] && bx.min[axis] == pos {
                        flat += 1;
                        continue;
                    }
                    b += usize::from(bx.min[axis] < pos);
                    a += usize::from(bx.max[axis] > pos);
                }
                let (mut cb, mut ca) = (cell, cell);
                cb.max[axis] = pos;
                ca.min[axis] = pos;
                let (sb, sa) = (cb.surface_area(), ca.surface_area());
                let cost_b = self.cost.split(area, sb, b + flat, sa, a);
                let cost_a = self.cost.split(area, sb, b, sa, a + flat);
                let (cost, fb) = if cost_b <= cost_a { (cost_b, true) } else { (cost_a, false) };
                if best.is_none_or(|x| cost < x.2) {
                    best = Some((axis, pos, cost, fb));
                }
            }
        }
        best
    }
}

/// Compares the builders; returns the (nodes, references) of each tree built,
/// whole boxes before perfect splits, per termination.
fn compare(scene: &Scene) -> Vec<(usize, usize)> {
    let g = scene.geometry.view();
    let prims: Vec<(u32, Aabb)> = (0..g.len() as u32).map(|i| (i, g.bounds(i))).collect();
    let mut sizes = Vec::new();
    for termination in [Termination::Paper, Termination::Auto] {
        for perfect_splits in [false, true] {
            let opts = sah::SahOptions { termination, perfect_splits, ..Default::default() };
            let fast = sah::build(&g, &opts);
            let mut naive = Naive {
                clip: perfect_splits.then_some(g),
                cost: opts.cost,
                termination,
                max_depth: termination.max_depth(g.len()),
                nodes: vec![],
                leaves: vec![],
                refs: vec![],
            };
            naive.build(g.bounds_all(), prims.clone(), 0);
            let what = format!("{} {termination:?}, perfect splits {perfect_splits}", scene.name);
            // The naive builder keeps leaf records; the fast one's are inline.
            let mut indexed = fast.clone();
            indexed.index_leaves();
            assert_eq!(&indexed.nodes[..], &naive.nodes[..], "{what}: nodes");
            assert_eq!(&indexed.leaves[..], &naive.leaves[..], "{what}: leaves");
            assert_eq!(&fast.refs[..], &naive.refs[..], "{what}: references");
            let s = TreeStats::of(&fast, g.len(), &opts.cost);
            assert!(s.sah_cost > 0.0 && s.sah_cost < opts.cost.leaf(g.len()) as f64);
            sizes.push((s.nodes, s.refs));
        }
    }
    sizes
}

#[test]
fn matches_the_naive_builder_on_generated_scenes() {
    compare(&load("spd:tetra:4").unwrap());
    compare(&load("spd:balls:2").unwrap());
    let mut rng = Rng::new(12);
    let mut b = SceneBuilder::default();
    for i in 0..600 {
        let c = Vec3::new(rng.range(0.0, 4.0), rng.range(0.0, 1.0), rng.range(0.0, 2.0));
        match i % 3 {
            0 => b.sphere(Sphere { center: c.to_array(), radius: rng.range(0.01, 0.3) }, 0),
            // Axis-aligned flat quads: planar events on shared planes.
            1 => {
                let z = (c.z * 4.0).round() / 4.0;
                b.polygon(
                    &[[c.x, c.y, z], [c.x + 0.2, c.y, z], [c.x + 0.2, c.y + 0.2, z], [c.x, c.y + 0.2, z]],
                    0,
                );
            }
            _ => b.triangle(std::array::from_fn(|_| (c + rng.unit_vector() * 0.2).to_array()), 0),
        }
    }
    let sizes = compare(&b.finish("mixed"));
    // Clipping changes the trees: a straddler counts by its part in each half.
    assert!(sizes[0] != sizes[1] && sizes[2] != sizes[3], "nodes and references {sizes:?}");
}

#[test]
fn the_tree_does_not_depend_on_the_thread_count() {
    let scene = load("spd:tetra:7").unwrap();
    let g = scene.geometry.view();
    let opts = sah::SahOptions { parallel_above: 256, ..Default::default() };
    let build = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| sah::build(&g, &opts))
    };
    let (one, three) = (build(1), build(3));
    // Bit for bit: the nodes hold the leaves' ranges (inline) too.
    let bits =
        |t: &ropebsp::build::Bsp| t.nodes.iter().map(|n| (n.split.to_bits(), n.bits)).collect::<Vec<_>>();
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(&one.refs[..], &three.refs[..]);
    assert_eq!(&one.refs[..], &sah::build(&g, &sah::SahOptions::default()).refs[..]);
}

//! The O(N log N) SAH builder makes exactly the tree of a naive reference builder
//! that counts the primitives on each side of every candidate plane from scratch.

use glam::Vec3;
use ropebsp::build::stats::TreeStats;
use ropebsp::build::{CostModel, Termination, sah};
use ropebsp::geom::Aabb;
use ropebsp::layout::{Leaf, Node, Sphere};
use ropebsp::rays::Rng;
use ropebsp::scene::{Scene, SceneBuilder, load};

/// The naive builder: every candidate plane of every axis, counted by a pass over
/// all primitives of the cell. Same candidates, same tie rules, same layout.
struct Naive<'a> {
    boxes: &'a [Aabb],
    cost: CostModel,
    termination: Termination,
    max_depth: usize,
    nodes: Vec<Node>,
    leaves: Vec<Leaf>,
    refs: Vec<u32>,
}

impl Naive<'_> {
    fn build(&mut self, cell: Aabb, mut prims: Vec<u32>, depth: usize) {
        let n = prims.len();
        let best = if n <= self.termination.leaf_size() || depth >= self.max_depth {
            None
        } else {
            self.best(cell, &prims).filter(|b| b.2 < self.cost.leaf(n))
        };
        let Some((axis, pos, _, flat_below)) = best else {
            prims.sort_unstable();
            self.nodes.push(Node::leaf(self.leaves.len() as u32));
            self.leaves.push(Leaf { first: self.refs.len() as u32, count: n as u32 });
            self.refs.extend(prims);
            return;
        };
        let (mut below, mut above) = (Vec::new(), Vec::new());
        for &p in &prims {
            let b = self.boxes[p as usize];
            let flat_here = b.min[axis] == b.max[axis] && b.min[axis] == pos;
            if flat_here {
                if flat_below { below.push(p) } else { above.push(p) }
            } else {
                if b.min[axis] < pos {
                    below.push(p);
                }
                if b.max[axis] > pos {
                    above.push(p);
                }
            }
        }
        let (mut cb, mut ca) = (cell, cell);
        cb.max[axis] = pos;
        ca.min[axis] = pos;
        let me = self.nodes.len();
        self.nodes.push(Node::default());
        self.build(cb, below, depth + 1);
        self.nodes[me] = Node::interior(axis, pos, self.nodes.len() as u32);
        self.build(ca, above, depth + 1);
    }

    fn best(&self, cell: Aabb, prims: &[u32]) -> Option<(usize, f32, f32, bool)> {
        let area = cell.surface_area();
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let mut best: Option<(usize, f32, f32, bool)> = None;
        for axis in 0..3 {
            let mut cands: Vec<f32> = prims
                .iter()
                .flat_map(|&p| [self.boxes[p as usize].min[axis], self.boxes[p as usize].max[axis]])
                .filter(|&x| x > cell.min[axis] && x < cell.max[axis])
                .collect();
            cands.sort_by(f32::total_cmp);
            cands.dedup();
            for pos in cands {
                let (mut b, mut a, mut flat) = (0, 0, 0);
                for &p in prims {
                    let bx = self.boxes[p as usize];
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

fn compare(scene: &Scene) {
    let g = scene.view();
    let boxes: Vec<Aabb> = (0..g.len() as u32).map(|i| g.bounds(i)).collect();
    for termination in [Termination::Paper, Termination::Auto] {
        let opts = sah::SahOptions { termination, ..Default::default() };
        let fast = sah::build(&g, &opts);
        let mut naive = Naive {
            boxes: &boxes,
            cost: opts.cost,
            termination,
            max_depth: termination.max_depth(g.len()),
            nodes: vec![],
            leaves: vec![],
            refs: vec![],
        };
        naive.build(g.bounds_all(), (0..g.len() as u32).collect(), 0);
        assert_eq!(&fast.nodes[..], &naive.nodes[..], "{} {termination:?}: nodes", scene.name);
        assert_eq!(&fast.leaves[..], &naive.leaves[..]);
        assert_eq!(&fast.refs[..], &naive.refs[..]);
        let s = TreeStats::of(&fast, g.len(), &opts.cost);
        assert!(s.sah_cost > 0.0 && s.sah_cost < opts.cost.leaf(g.len()) as f64);
    }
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
    compare(&b.finish("mixed"));
}

#[test]
fn the_tree_does_not_depend_on_the_thread_count() {
    let scene = load("spd:tetra:7").unwrap();
    let g = scene.view();
    let opts = sah::SahOptions { parallel_above: 256, ..Default::default() };
    let build = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| sah::build(&g, &opts))
    };
    let (one, three) = (build(1), build(3));
    assert_eq!(&one.nodes[..], &three.nodes[..]);
    assert_eq!(&one.leaves[..], &three.leaves[..]);
    assert_eq!(&one.refs[..], &three.refs[..]);
    assert_eq!(&one.refs[..], &sah::build(&g, &sah::SahOptions::default()).refs[..]);
}

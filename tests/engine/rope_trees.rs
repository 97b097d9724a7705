//! The rope trees (section 3): every face's rope tree, though faces and trees share
//! stored subtrees, is its neighbour subtree pruned to that face, and no subtree a
//! pointer can reach is stored twice.
//! Rays from a point inside the scene start in that point's leaf, and a walk ends
//! in the leaf that holds its hit, where the rays it spawns start (section 4); an
//! eye ray from outside can start where the ray beside it entered the scene.

use crate::common;

use std::collections::{HashMap, HashSet};

use glam::Vec3;
use ropebsp::build::ropes::{face_rect, set_ropes};
use ropebsp::build::{Bsp, sah};
use ropebsp::geom::{Aabb, Ray};
use ropebsp::layout::{Node, ROPE_INDIRECT, Rope};
use ropebsp::rays::eye_rays;
use ropebsp::scene::{Scene, load};
use ropebsp::trace::{NoCounters, Stats, brute, rope};
use ropebsp::view::RopeMode;

/// The leaves of the subtree of `node` whose cells meet the face `rect`, in order.
fn leaves_at(nodes: &[Node], node: u32, rect: Aabb, out: &mut Vec<u32>) {
    let n = nodes[node as usize];
    if n.is_leaf() {
        out.push(n.index());
        return;
    }
    let (axis, split) = (n.axis(), n.split);
    if rect.max[axis] <= split {
        leaves_at(nodes, node + 1, rect, out);
    } else if rect.min[axis] >= split {
        leaves_at(nodes, n.index(), rect, out);
    } else {
        let (mut below, mut above) = (rect, rect);
        below.max[axis] = split;
        above.min[axis] = split;
        leaves_at(nodes, node + 1, below, out);
        leaves_at(nodes, n.index(), above, out);
    }
}

/// The leaves of the rope tree rooted at `root`, in order.
fn tree_leaves(forest: &[Node], root: u32, out: &mut Vec<u32>) {
    let n = forest[root as usize];
    if n.is_leaf() {
        out.push(n.index());
    } else {
        tree_leaves(forest, root + 1, out);
        tree_leaves(forest, n.index(), out);
    }
}

/// The node count of the rope tree rooted at `root`.
fn tree_len(forest: &[Node], root: u32) -> u32 {
    let n = forest[root as usize];
    if n.is_leaf() { 1 } else { 1 + tree_len(forest, root + 1) + tree_len(forest, n.index()) }
}

fn check(scene: &Scene) {
    let base = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    let roped = |mode| {
        let mut b: Bsp = base.clone();
        set_ropes(&mut b, mode);
        b
    };
    let (ropes, trees) = (roped(RopeMode::Ropes), roped(RopeMode::Trees));
    let (mut indirect, mut roots) = (0, HashSet::new());
    for (leaf, (plain, shared)) in ropes.ropes.iter().zip(trees.ropes.iter()).enumerate() {
        for f in 0..6 {
            let (Rope(p), Rope(t)) = (plain[f], shared[f]);
            if plain[f] == Rope::NONE || p & ROPE_INDIRECT == 0 {
                assert_eq!(p, t, "{}: leaf {leaf} face {f}: no rope, or a direct one", scene.name);
                continue;
            }
            assert!(t & ROPE_INDIRECT != 0, "{}: leaf {leaf} face {f}: no rope tree", scene.name);
            let rect = face_rect(Aabb::from(ropes.leaf_boxes[leaf]), f);
            let (mut want, mut got) = (Vec::new(), Vec::new());
            leaves_at(&ropes.nodes, p & !ROPE_INDIRECT, rect, &mut want);
            tree_leaves(&trees.rope_nodes, t & !ROPE_INDIRECT, &mut got);
            assert_eq!(got, want, "{}: leaf {leaf} face {f}: the rope tree's leaves", scene.name);
            indirect += 1;
            roots.insert(t & !ROPE_INDIRECT);
        }
    }
    // Equal subtrees are stored once wherever a pointer can reach them: no two of
    // the nodes that ropes and second children point to hold equal subtrees.
    let forest = &trees.rope_nodes;
    for (i, n) in forest.iter().enumerate().filter(|(_, n)| !n.is_leaf()) {
        assert!(n.index() as usize > i + 1, "{}: rope-tree node {i} points back", scene.name);
    }
    let mut shape = vec![0u32; forest.len()];
    let mut shapes = HashMap::new();
    for (i, n) in forest.iter().enumerate().rev() {
        let key = if n.is_leaf() {
            (n.bits, 0, u32::MAX, u32::MAX)
        } else {
            (n.axis() as u32, n.split.to_bits(), shape[i + 1], shape[n.index() as usize])
        };
        let next = shapes.len() as u32;
        shape[i] = *shapes.entry(key).or_insert(next);
    }
    let pointed: HashSet<u32> =
        roots.iter().copied().chain(forest.iter().filter(|n| !n.is_leaf()).map(|n| n.index())).collect();
    let mut stored_at = HashMap::new();
    for &at in &pointed {
        let first = *stored_at.entry(shape[at as usize]).or_insert(at);
        assert_eq!(first, at, "{}: equal subtrees stored at {first} and {at}", scene.name);
    }
    // Every node belongs to some face's tree, and shared subtrees make the forest
    // smaller than its trees one after another.
    let mut reached = vec![false; forest.len()];
    let mut todo: Vec<u32> = roots.iter().copied().collect();
    while let Some(i) = todo.pop() {
        if !std::mem::replace(&mut reached[i as usize], true) && !forest[i as usize].is_leaf() {
            todo.extend([i + 1, forest[i as usize].index()]);
        }
    }
    assert!(reached.iter().all(|&r| r), "{}: nodes no rope tree reaches", scene.name);
    let unshared: u32 = roots.iter().map(|&r| tree_len(forest, r)).sum();
    assert!(indirect > roots.len(), "{}: {indirect} rope trees, none shared", scene.name);
    assert!((forest.len() as u32) < unshared, "{}: no subtree shared", scene.name);
}

#[test]
fn every_face_gets_its_pruned_subtree_and_subtrees_are_stored_once() {
    for spec in ["spd:balls:2", "spd:tetra:5"] {
        check(&load(spec).unwrap());
    }
    check(&common::lattice());
    if let Some(dir) = common::shared_dir("rope trees on the SPD scenes") {
        for name in ["gears", "rings", "tree"] {
            check(&load(dir.join("spd").join(format!("{name}.nff")).to_str().unwrap()).unwrap());
        }
    }
}

/// The generated scene `spec` and its SAH tree with rope trees.
fn with_rope_trees(spec: &str) -> (Scene, Bsp) {
    let scene = load(spec).unwrap();
    let mut bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Trees);
    (scene, bsp)
}

#[test]
fn rays_from_a_viewpoint_inside_start_in_its_leaf() {
    for spec in ["spd:balls:2", "spd:tetra:5"] {
        let (scene, bsp) = with_rope_trees(spec);
        let v = bsp.view(scene.geometry.view());
        let b = Aabb::from(bsp.bounds);
        assert_eq!(rope::leaf_at(&v, b.max + Vec3::ONE), None, "{spec}: a point outside the scene");
        let (mut from_root, mut from_leaf) = (Stats::default(), Stats::default());
        for k in 1..8 {
            let p = b.min + (b.max - b.min) * Vec3::new((k as f32 + 0.29) / 8.3, 0.37, 0.61);
            let leaf = rope::leaf_at(&v, p).unwrap();
            assert!(
                Aabb::from(bsp.leaf_boxes[leaf as usize]).contains(p),
                "{spec}: {p} is not in leaf {leaf}"
            );
            for i in 0..400 {
                let (a, z) = (i as f32 * 2.399_963, 1.0 - (i as f32 + 0.5) / 200.0);
                let r = (1.0 - z * z).sqrt();
                let ray = Ray::new(p, Vec3::new(r * a.cos(), r * a.sin(), z));
                let want = brute::closest(&v.geometry, &ray, &mut NoCounters);
                let got = rope::closest(&v, &ray, Some(leaf), &mut from_leaf).unwrap().hit;
                assert_eq!(got, want, "{spec}: {ray:?} from leaf {leaf}");
                assert_eq!(
                    rope::closest(&v, &ray, None, &mut from_root).unwrap().hit,
                    want,
                    "{spec}: {ray:?}"
                );
            }
        }
        assert!(
            from_leaf.traversal_steps < from_root.traversal_steps,
            "{spec}: {from_leaf:?} from the leaf, {from_root:?} from the root"
        );
    }
}

#[test]
fn eye_rays_start_where_the_ray_beside_them_entered_the_scene() {
    for spec in ["spd:balls:2", "spd:balls:3", "spd:tetra:5"] {
        let (scene, bsp) = with_rope_trees(spec);
        let v = bsp.view(scene.geometry.view());
        let camera = scene.view().camera_or_default();
        assert_eq!(rope::leaf_at(&v, Vec3::from_array(camera.from)), None, "{spec}: the camera is outside");
        let leaves = bsp.leaf_boxes.len() as u32;
        let (mut from_root, mut from_beside) = (Stats::default(), Stats::default());
        let mut beside = None;
        for (i, ray) in eye_rays(&camera, 64).iter().enumerate() {
            let want = rope::closest(&v, ray, None, &mut from_root).unwrap();
            assert_eq!(want.hit, brute::closest(&v.geometry, ray, &mut NoCounters), "{spec}: {ray:?}");
            // The same hit, terminating leaf and entry leaf from the leaf where the
            // ray before entered, and from any leaf at all.
            let got = rope::closest(&v, ray, beside, &mut from_beside).unwrap();
            assert_eq!(got, want, "{spec}: {ray:?} from leaf {beside:?}");
            let any = (i as u32).wrapping_mul(7919) % leaves;
            assert_eq!(
                rope::closest(&v, ray, Some(any), &mut NoCounters).unwrap(),
                want,
                "{spec}: from {any}"
            );
            beside = got.entry;
        }
        assert!(
            from_beside.traversal_steps < from_root.traversal_steps,
            "{spec}: {from_beside:?} from beside, {from_root:?} from the root"
        );
    }
}

#[test]
fn general_rays_walk_the_ropes_to_the_leaf_of_their_hit() {
    for spec in ["spd:balls:2", "spd:tetra:5"] {
        let (scene, bsp) = with_rope_trees(spec);
        let v = bsp.view(scene.geometry.view());
        let slack = Vec3::splat(1e-4 * Aabb::from(bsp.bounds).extent().length());
        let (mut hits, mut in_leaf) = (0, 0);
        for ray in common::mixed_rays(&scene, 5000, 7) {
            let traced = rope::closest(&v, &ray, None, &mut NoCounters).unwrap();
            let Some(hit) = traced.hit else { continue };
            hits += 1;
            // Only a ray through a cell edge or in a plane leaves the walk for the
            // stack traversal, which knows no terminating leaf.
            let Some(leaf) = traced.leaf else { continue };
            let cell = Aabb::from(bsp.leaf_boxes[leaf as usize]);
            let p = ray.at(hit.t);
            assert!(
                Aabb::new(cell.min - slack, cell.max + slack).contains(p),
                "{spec}: {ray:?} hits at {p}, outside its terminating leaf {leaf} ({cell:?})"
            );
            in_leaf += 1;
        }
        assert!(hits > 1000, "{spec}: only {hits} of the rays hit");
        assert!(in_leaf * 100 >= hits * 99, "{spec}: {in_leaf} of {hits} hits end in a known leaf");
    }
}

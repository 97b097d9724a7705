//! The rope walk of a packet (Popov, Günther et al. 2007, on the ropes of section
//! 3): each lane walks its own chain of cells, as the one-ray walk
//! ([`crate::trace::rope`]) does, and the lanes in the same leaf are tested
//! together. The packet's entry point is found once (Reshetov et al. 2005): the
//! descent from the root goes as far as every lane's entry point lies clearly on
//! one side of each plane, and each lane locates its own leaf from there.

use super::{Best, Lanes, Mask, lanes, mask, prims_any, prims_closest};
use crate::geom::Ray;
use crate::layout::MAX_DEPTH;
use crate::layout::{ROPE_INDIRECT, Rope};
use crate::trace::rope::{Entry, entry_from, entry_point, indirect_nodes, locate, step_limit};
use crate::trace::{NoCounters, TraceError, Traced, near_enough, stack};
use crate::view::BspView;

/// How a lane's walk ended.
#[derive(Clone, Copy)]
enum End {
    /// It is still walking.
    Walking,
    /// It missed the scene box.
    Missed,
    /// It ended in leaf `last`, having started in `entry`.
    Done { entry: u32, last: u32 },
    /// It meets cells on both sides of a plane: the stack traversal answers it.
    InPlane,
}

/// The state of a packet's walks, lane by lane (structure of arrays).
struct Walks<const N: usize> {
    leaf: [u32; N],
    first: [u32; N],
    /// Does lane `i` go up on axis `a` (`+0` included): its exit face there is
    /// the cell's maximum.
    up: [[bool; N]; 3],
    /// The rounding of a point of the ray at `t`: `err_o + err_d · |t|`.
    err_o: [[f32; N]; 3],
    err_d: [[f32; N]; 3],
    end: [End; N],
    walking: Mask,
}

impl<const N: usize> Walks<N> {
    /// Each lane's first leaf, `starts` as for the one-ray walk (empty, or one
    /// per ray).
    #[inline(always)]
    fn new(bsp: &BspView<'_>, rays: &[Ray], l: &Lanes<N>, starts: &[Option<u32>]) -> Walks<N> {
        let start = |i: usize| starts.get(i).copied().flatten();
        let from = common_node(bsp, rays);
        let mut w = Walks {
            leaf: [0; N],
            first: [0; N],
            up: [[false; N]; 3],
            err_o: [[0.0; N]; 3],
            err_d: [[0.0; N]; 3],
            end: [End::Walking; N],
            walking: 0,
        };
        for a in 0..3 {
            for i in 0..N {
                w.up[a][i] = l.d[a][i].is_sign_positive();
                w.err_o[a][i] = l.o[a][i].abs() * (4.0 * f32::EPSILON) + f32::MIN_POSITIVE;
                w.err_d[a][i] = l.d[a][i].abs() * (4.0 * f32::EPSILON);
            }
        }
        // A lane without a start leaf tries the one the lane before it entered.
        let mut beside = None;
        for (i, ray) in rays.iter().enumerate() {
            match entry_from(bsp, ray, start(i), beside, from, &mut NoCounters) {
                Entry::Missed => w.end[i] = End::Missed,
                Entry::InPlane => w.end[i] = End::InPlane,
                Entry::Leaf(leaf) => {
                    (w.leaf[i], w.first[i]) = (leaf, leaf);
                    w.walking |= 1 << i;
                    beside = Some(leaf);
                }
            }
        }
        w
    }

    /// Walks the lanes until each has ended, `v` testing a leaf for the lanes in
    /// it. The lanes in one leaf find their exits together, in vector lanes, by
    /// the operations of the one-ray walk's `Walker`, so that each takes the
    /// same steps.
    #[inline(always)]
    fn run(
        &mut self,
        bsp: &BspView<'_>,
        rays: &[Ray],
        l: &Lanes<N>,
        v: &mut impl Visit<N>,
    ) -> Result<(), TraceError> {
        let indirect = indirect_nodes(bsp)?;
        let limit = step_limit(bsp);
        let mut steps = 0;
        while self.walking != 0 {
            // Every step moves at least one lane on, and each lane takes at most
            // `limit` steps.
            steps += 1;
            if steps > limit * N {
                return Err(TraceError::StepLimit { limit });
            }
            let leaf = self.leaf[self.walking.trailing_zeros() as usize];
            let here = self.walking & mask::<N>(|i| self.leaf[i] == leaf);
            let ropes = bsp.ropes[leaf as usize];
            let cell = &bsp.leaf_boxes[leaf as usize];
            let (lo, hi) = (cell.min, cell.max);
            // The exit: the first axis of the smallest parameter; NaN never wins.
            let mut plane = [[0.0; N]; 3];
            let (mut t_exit, mut axis) = ([f32::INFINITY; N], [3usize; N]);
            for i in lanes(here) {
                for a in 0..3 {
                    plane[a][i] = if self.up[a][i] { hi[a] } else { lo[a] };
                    let t = (plane[a][i] - l.o[a][i]) * l.inv[a][i];
                    if t < t_exit[i] {
                        (t_exit[i], axis[i]) = (t, a);
                    }
                }
            }
            let before = mask::<N>(|i| t_exit[i] + t_exit[i].abs() * (8.0 * f32::EPSILON) < l.t_min[i]);
            let tested = here & !before;
            let done = v.visit(bsp, leaf, rays, l, tested, &t_exit) & tested;
            // The exit points, on the exit face's plane exactly; within rounding of
            // an edge of the face, a lane touches the cells across that edge too.
            let (mut exit, mut tol) = ([[0.0; N]; 3], [[0.0; N]; 3]);
            let mut near = [false; N];
            for i in lanes(here) {
                for a in 0..3 {
                    let on_face = axis[i] == a;
                    exit[a][i] = if on_face { plane[a][i] } else { l.o[a][i] + l.d[a][i] * t_exit[i] };
                    tol[a][i] = self.err_o[a][i] + self.err_d[a][i] * t_exit[i].abs();
                    let edge = (exit[a][i] - lo[a] <= tol[a][i]) | (hi[a] - exit[a][i] <= tol[a][i]);
                    near[i] |= edge & !on_face;
                }
            }
            for i in lanes(here) {
                let a = axis[i];
                let next = if done >> i & 1 == 1 || t_exit[i] >= l.t_max[i] || a == 3 {
                    Next::End
                } else if near[i] {
                    Next::InPlane
                } else {
                    match ropes[2 * a + self.up[a][i] as usize] {
                        Rope::NONE => Next::End,
                        rope if rope.0 & ROPE_INDIRECT == 0 => Next::Leaf(rope.0),
                        rope => {
                            let p = [exit[0][i], exit[1][i], exit[2][i]];
                            let tol = [tol[0][i], tol[1][i], tol[2][i]];
                            match locate(indirect, rope.0 & !ROPE_INDIRECT, p, tol, &mut NoCounters) {
                                Some(l) => Next::Leaf(l),
                                None => Next::InPlane,
                            }
                        }
                    }
                };
                match next {
                    Next::Leaf(l) => self.leaf[i] = l,
                    Next::End => self.stop(i, End::Done { entry: self.first[i], last: leaf }),
                    Next::InPlane => self.stop(i, End::InPlane),
                }
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn stop(&mut self, i: usize, end: End) {
        self.end[i] = end;
        self.walking &= !(1 << i);
    }
}

/// The step after a cell.
enum Next {
    Leaf(u32),
    End,
    InPlane,
}

/// What a walk does in a leaf: tests its primitives for the lanes of `m`, and
/// returns the lanes that are done there, each lane `i` leaving the cell at
/// `t_exit[i]`. A trait rather than a closure, so that it is compiled inline, for
/// the vector width of the walk.
trait Visit<const N: usize> {
    fn visit(
        &mut self,
        bsp: &BspView<'_>,
        leaf: u32,
        rays: &[Ray],
        l: &Lanes<N>,
        m: Mask,
        t_exit: &[f32; N],
    ) -> Mask;
}

/// The closest-hit search.
struct Closest<const N: usize> {
    best: Best<N>,
}

impl<const N: usize> Visit<N> for Closest<N> {
    #[inline(always)]
    fn visit(
        &mut self,
        bsp: &BspView<'_>,
        leaf: u32,
        rays: &[Ray],
        l: &Lanes<N>,
        m: Mask,
        t_exit: &[f32; N],
    ) -> Mask {
        let best = &mut self.best;
        prims_closest(&bsp.geometry, bsp.leaf_refs(leaf), rays, l, m, best);
        mask::<N>(|i| best.t[i] != f32::INFINITY && near_enough(best.t[i], t_exit[i]))
    }
}

/// The any-hit search.
struct Any {
    blocked: Mask,
}

impl<const N: usize> Visit<N> for Any {
    #[inline(always)]
    fn visit(
        &mut self,
        bsp: &BspView<'_>,
        leaf: u32,
        rays: &[Ray],
        l: &Lanes<N>,
        m: Mask,
        _: &[f32; N],
    ) -> Mask {
        let b = prims_any(&bsp.geometry, bsp.leaf_refs(leaf), rays, l, m);
        self.blocked |= b;
        b
    }
}

/// The deepest node on the path from the root whose cell holds every ray's entry
/// point clearly (farther than its rounding from each plane on the way): from it,
/// the point location of each finds the leaf that a location from the root finds.
#[inline(always)]
fn common_node(bsp: &BspView<'_>, rays: &[Ray]) -> u32 {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for ray in rays {
        let Some((t0, _)) = bsp.bounds.clip(ray) else { continue };
        let (p, tol) = entry_point(bsp, ray, t0);
        for a in 0..3 {
            lo[a] = lo[a].min(p[a] - tol[a]);
            hi[a] = hi[a].max(p[a] + tol[a]);
        }
    }
    let mut node = 0u32;
    for _ in 0..MAX_DEPTH {
        let n = bsp.nodes[node as usize];
        if n.is_leaf() {
            break;
        }
        let a = n.axis();
        // Strictly on one side, with a margin for the rounding of `p ± tol`.
        if hi[a] < n.split && hi[a] + hi[a].abs() * f32::EPSILON < n.split {
            node += 1;
        } else if lo[a] > n.split && lo[a] - lo[a].abs() * f32::EPSILON > n.split {
            node = n.index();
        } else {
            break;
        }
    }
    node
}

/// The closest hit of each ray (at most `N`), with its leaves as the one-ray walk
/// gives them, into `out`.
#[inline(always)]
pub(crate) fn closest<const N: usize>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [Traced],
) -> Result<(), TraceError> {
    let l = Lanes::<N>::new(rays);
    let mut search = Closest { best: Best::<N>::none() };
    let mut w = Walks::<N>::new(bsp, rays, &l, starts);
    w.run(bsp, rays, &l, &mut search)?;
    for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
        let hit = search.best.hit(i);
        *o = match w.end[i] {
            End::Done { entry, last } => Traced { hit, leaf: hit.and(Some(last)), entry: Some(entry) },
            End::InPlane => Traced::without_leaves(stack::closest(bsp, &rays[i], &mut NoCounters)),
            End::Missed | End::Walking => Traced::without_leaves(None),
        };
    }
    Ok(())
}

/// Whether each ray's interval is blocked (at most `N` rays), into `out`.
#[inline(always)]
pub(crate) fn occluded<const N: usize>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [bool],
) -> Result<(), TraceError> {
    let l = Lanes::<N>::new(rays);
    let mut any = Any { blocked: 0 };
    let mut w = Walks::<N>::new(bsp, rays, &l, starts);
    w.run(bsp, rays, &l, &mut any)?;
    for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
        *o = match w.end[i] {
            End::InPlane => stack::occluded(bsp, &rays[i], &mut NoCounters),
            _ => any.blocked >> i & 1 == 1,
        };
    }
    Ok(())
}

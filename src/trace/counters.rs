/// What a traversal counts. The zero-sized [`NoCounters`] compiles every call away,
/// so the timed path pays nothing; [`Stats`] counts for the <Λ,Δ> measure.
pub trait Counters {
    /// One traversal step: an interior node, rope-tree node or grid cell passed, or
    /// a rope followed.
    fn traversal_step(&mut self);
    /// A leaf or grid cell whose primitives are tested (an empty one too).
    fn leaf_visited(&mut self);
    /// One ray–primitive intersection test.
    fn intersection_test(&mut self);
    /// `n` intersection tests (the triangles of a leaf tested in SIMD lanes).
    #[inline(always)]
    fn intersection_tests(&mut self, n: usize) {
        for _ in 0..n {
            self.intersection_test();
        }
    }
    /// A test that a mailbox saved.
    fn mailbox_hit(&mut self);
    /// A ray the rope walk handed to the stack traversal (section 4's walk cannot
    /// follow a ray through a cell edge or in a splitting plane).
    fn stack_fallback(&mut self);
}

/// Counts nothing, at no cost.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoCounters;

impl Counters for NoCounters {
    #[inline(always)]
    fn traversal_step(&mut self) {}
    #[inline(always)]
    fn leaf_visited(&mut self) {}
    #[inline(always)]
    fn intersection_test(&mut self) {}
    #[inline(always)]
    fn mailbox_hit(&mut self) {}
    #[inline(always)]
    fn stack_fallback(&mut self) {}
}

/// Counts everything.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Traversal steps.
    pub traversal_steps: u64,
    /// Leaves visited.
    pub leaves_visited: u64,
    /// Intersection tests performed.
    pub intersection_tests: u64,
    /// Intersection tests saved by a mailbox.
    pub mailbox_hits: u64,
    /// Rays the rope walk handed to the stack traversal.
    pub stack_fallbacks: u64,
}

impl Counters for Stats {
    #[inline(always)]
    fn traversal_step(&mut self) {
        self.traversal_steps += 1;
    }
    #[inline(always)]
    fn leaf_visited(&mut self) {
        self.leaves_visited += 1;
    }
    #[inline(always)]
    fn intersection_test(&mut self) {
        self.intersection_tests += 1;
    }
    #[inline(always)]
    fn intersection_tests(&mut self, n: usize) {
        self.intersection_tests += n as u64;
    }
    #[inline(always)]
    fn mailbox_hit(&mut self) {
        self.mailbox_hits += 1;
    }
    #[inline(always)]
    fn stack_fallback(&mut self) {
        self.stack_fallbacks += 1;
    }
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.traversal_steps += o.traversal_steps;
        self.leaves_visited += o.leaves_visited;
        self.intersection_tests += o.intersection_tests;
        self.mailbox_hits += o.mailbox_hits;
        self.stack_fallbacks += o.stack_fallbacks;
    }
}

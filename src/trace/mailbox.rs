//! Mailboxes (Amanatides and Woo; section 6 of the paper: "all with mailboxes"):
//! each primitive is tested at most once per ray, however many cells it is
//! referenced in.
//!
//! A traversal keeps the best hit so far even beyond the current cell's exit, so a
//! mailbox needs to remember only which primitives were tested: a hit found in an
//! earlier cell is already the best hit (or beaten by one), never lost.
//!
//! Nothing is shared between threads: [`HashedMailbox`] lives on the stack of one
//! ray; [`StampMailbox`] (a ray number per primitive) is owned by one thread.
//! [`NoMailbox`] is zero-sized and compiles away.

use std::cell::RefCell;

/// Remembers the primitives tested for the current ray.
pub trait Mailbox {
    /// Does it remember anything? A traversal with a mailbox that does tests one
    /// primitive at a time, asking it of each; without one, it may test a leaf's
    /// triangles in SIMD lanes.
    const REMEMBERS: bool = true;
    /// A new ray: forget every primitive tested so far.
    fn begin(&mut self);
    /// Has `prim` been tested for this ray? Marks it tested.
    fn seen(&mut self, prim: u32) -> bool;
}

/// No mailbox: every reference is tested, at no cost.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoMailbox;

impl Mailbox for NoMailbox {
    const REMEMBERS: bool = false;
    #[inline(always)]
    fn begin(&mut self) {}
    #[inline(always)]
    fn seen(&mut self, _: u32) -> bool {
        false
    }
}

/// A small per-ray mailbox of `N` entries (a power of two), direct-mapped by
/// primitive index: a primitive whose slot another has taken since is tested again,
/// which costs a test but never a wrong answer.
#[derive(Clone, Copy, Debug)]
pub struct HashedMailbox<const N: usize> {
    ids: [u32; N],
}

impl<const N: usize> Default for HashedMailbox<N> {
    fn default() -> Self {
        const { assert!(N.is_power_of_two()) };
        HashedMailbox { ids: [u32::MAX; N] }
    }
}

impl<const N: usize> Mailbox for HashedMailbox<N> {
    #[inline(always)]
    fn begin(&mut self) {
        self.ids = [u32::MAX; N];
    }
    #[inline(always)]
    fn seen(&mut self, prim: u32) -> bool {
        let slot = &mut self.ids[prim as usize & (N - 1)];
        let hit = *slot == prim;
        *slot = prim;
        hit
    }
}

/// The entries of the per-ray mailbox that [`MailboxKind::Hashed`] uses.
pub const HASHED_ENTRIES: usize = 32;

/// A ray number per primitive (the classic mailbox): exact, but one `u32` per
/// primitive per thread.
#[derive(Clone, Debug, Default)]
pub struct StampMailbox {
    stamps: Vec<u32>,
    ray: u32,
}

impl StampMailbox {
    /// A mailbox for primitives `0 .. n`.
    pub fn new(n: usize) -> StampMailbox {
        StampMailbox { stamps: vec![0; n], ray: 0 }
    }

    /// Makes room for primitives `0 .. n`.
    pub fn reserve(&mut self, n: usize) {
        if self.stamps.len() < n {
            self.stamps.resize(n, 0);
        }
    }
}

impl Mailbox for StampMailbox {
    #[inline(always)]
    fn begin(&mut self) {
        self.ray = self.ray.wrapping_add(1);
        if self.ray == 0 {
            self.stamps.fill(0);
            self.ray = 1;
        }
    }
    #[inline(always)]
    fn seen(&mut self, prim: u32) -> bool {
        match self.stamps.get_mut(prim as usize) {
            Some(s) if *s == self.ray => true,
            Some(s) => {
                *s = self.ray;
                false
            }
            None => false,
        }
    }
}

/// Which mailbox an [`Accel`](crate::Accel) uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MailboxKind {
    /// [`HashedMailbox`] of [`HASHED_ENTRIES`] entries, on the ray's stack.
    Hashed,
    /// [`StampMailbox`], one per thread.
    Stamps,
}

impl MailboxKind {
    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            MailboxKind::Hashed => "hashed",
            MailboxKind::Stamps => "stamps",
        }
    }
}

thread_local! {
    /// The stamp mailbox of this thread.
    static STAMPS: RefCell<StampMailbox> = RefCell::default();
}

/// Runs `f` with this thread's [`StampMailbox`], made room in for primitives `0 .. n`.
pub(crate) fn with_stamps<R>(n: usize, f: impl FnOnce(&mut StampMailbox) -> R) -> R {
    STAMPS.with_borrow_mut(|mb| {
        mb.reserve(n);
        f(mb)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_remembers_within_a_ray_and_forgets_between() {
        fn run(mb: &mut impl Mailbox) {
            mb.begin();
            assert!(!mb.seen(5));
            assert!(mb.seen(5));
            assert!(!mb.seen(6));
            mb.begin();
            assert!(!mb.seen(5));
        }
        run(&mut HashedMailbox::<8>::default());
        run(&mut StampMailbox::new(10));
        // A collision evicts: tested again, never wrongly skipped.
        let mut h = HashedMailbox::<8>::default();
        h.begin();
        assert!(!h.seen(1));
        assert!(!h.seen(9));
        assert!(!h.seen(1));
        assert!(!NoMailbox.seen(1));
    }

    #[test]
    fn stamps_survive_wrapping() {
        let mut s = StampMailbox::new(4);
        s.ray = u32::MAX - 1;
        s.begin();
        assert!(!s.seen(2));
        s.begin();
        assert_eq!(s.ray, 1);
        assert!(!s.seen(2));
        assert!(s.seen(2));
        assert!(!s.seen(100), "out of range: no mailbox, tested");
    }
}

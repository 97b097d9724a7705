//! The global allocator: the system's, counting the heap bytes allocated and
//! freed while `bspc mem` measures a build, and their peak.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering::Relaxed};

/// The system allocator, counting while [`peak_of`] runs.
pub struct Counting;

/// Counting is on; off, an allocation costs one shared load more.
static ON: AtomicBool = AtomicBool::new(false);
/// Bytes allocated less bytes freed since counting began.
static IN_USE: AtomicIsize = AtomicIsize::new(0);
static PEAK: AtomicIsize = AtomicIsize::new(0);

fn grew(bytes: usize) {
    if ON.load(Relaxed) {
        let now = IN_USE.fetch_add(bytes as isize, Relaxed) + bytes as isize;
        if now > PEAK.load(Relaxed) {
            PEAK.fetch_max(now, Relaxed);
        }
    }
}

fn shrank(bytes: usize) {
    if ON.load(Relaxed) {
        IN_USE.fetch_sub(bytes as isize, Relaxed);
    }
}

// SAFETY: every call is passed to `System` unchanged; the counters only observe.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) };
        shrank(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p == ptr {
            // Grown or shrunk in place.
            if new_size >= layout.size() {
                grew(new_size - layout.size());
            } else {
                shrank(layout.size() - new_size);
            }
        } else if !p.is_null() {
            // Moved: both blocks were held while the bytes were copied.
            grew(new_size);
            shrank(layout.size());
        }
        p
    }
}

/// `f`'s result, and the most heap bytes it had in use at once (its result's
/// included): the peak of what was allocated less what was freed while it ran.
/// Other threads' work meanwhile counts too, and so do frees of blocks allocated
/// before (which can only lower the figure). `peak_of` calls do not nest.
pub fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    assert!(!ON.swap(true, Relaxed), "peak_of calls do not nest");
    IN_USE.store(0, Relaxed);
    PEAK.store(0, Relaxed);
    let out = f();
    ON.store(false, Relaxed);
    (out, PEAK.load(Relaxed).max(0) as usize)
}

#[cfg(test)]
mod tests {
    use super::peak_of;

    #[test]
    fn peak_counts_what_was_freed_and_what_is_kept() {
        let (kept, peak) = peak_of(|| {
            drop(std::hint::black_box(vec![1u8; 3 << 20]));
            vec![1u8; 1 << 20]
        });
        assert_eq!(kept.len(), 1 << 20);
        // The 3 MiB block, freed before the kept 1 MiB one was made; the other
        // test's thread may allocate or free a little meanwhile.
        assert!((3 << 20) - (256 << 10) < peak && peak < 4 << 20, "{peak}");
        let (_, none) = peak_of(|| 0);
        assert!(none < 1 << 20, "{none}");
    }
}

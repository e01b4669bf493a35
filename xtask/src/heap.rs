//! The global allocator of `cargo xtask`: the system allocator, counting live and peak heap
//! bytes only while counting is switched on.
//!
//! Counting costs two contended atomic operations per allocation, which on two threads showed
//! up as ~5 % of a pipeline profile; so `cargo xtask bench` times its runs with counting off and
//! measures the peak in a separate run.
//!
//! The only unsafe code in the workspace: a `GlobalAlloc` must be an unsafe impl.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering};

pub(crate) struct CountingHeap;

static COUNTING: AtomicBool = AtomicBool::new(false);
/// Bytes allocated minus bytes freed since counting began (negative when the measured code
/// frees memory allocated before).
static LIVE: AtomicIsize = AtomicIsize::new(0);
static PEAK: AtomicIsize = AtomicIsize::new(0);

impl CountingHeap {
    /// Runs `f` with counting on and returns its result with the peak of live heap bytes it
    /// allocated above what was live when it began.
    pub(crate) fn peak_of<T>(&self, f: impl FnOnce() -> T) -> (T, usize) {
        LIVE.store(0, Ordering::SeqCst);
        PEAK.store(0, Ordering::SeqCst);
        COUNTING.store(true, Ordering::SeqCst);
        let result = f();
        COUNTING.store(false, Ordering::SeqCst);
        (result, PEAK.load(Ordering::SeqCst).max(0) as usize)
    }
}

unsafe impl GlobalAlloc for CountingHeap {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator, whose contract is the caller's.
        let pointer = unsafe { System.alloc(layout) };
        if !pointer.is_null() && COUNTING.load(Ordering::Relaxed) {
            let size = layout.size() as isize;
            let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        pointer
    }

    unsafe fn realloc(&self, pointer: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `alloc`; the system allocator may grow the block in place (the
        // trait's default would always copy).
        let moved = unsafe { System.realloc(pointer, layout, new_size) };
        if !moved.is_null() && COUNTING.load(Ordering::Relaxed) {
            let growth = new_size as isize - layout.size() as isize;
            let live = LIVE.fetch_add(growth, Ordering::Relaxed) + growth;
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        moved
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        // SAFETY: as for `alloc`.
        unsafe { System.dealloc(pointer, layout) };
        if COUNTING.load(Ordering::Relaxed) {
            LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        }
    }
}

//! A counting global allocator: heap allocations made on the calling thread, for the
//! allocation test (`tests/sim_alloc.rs`) and the simulator benchmark (`examples/bench_sim`,
//! which includes this file by path). Per thread, so other threads' work is not counted.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to the system allocator with the caller's arguments
// unchanged; counting touches only a thread-local cell and never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract; it is passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, i.e. from `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: as for `dealloc`; `new_size` is the caller's, checked by its contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made on this thread so far (allocations and reallocations).
pub fn count() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// Heap allocations made on this thread by `f`, and its result.
#[allow(dead_code)] // (the benchmark reads `count` around its timed runs instead)
pub fn during<T>(f: impl FnOnce() -> T) -> (u64, T) {
    let before = count();
    let out = f();
    (count() - before, out)
}

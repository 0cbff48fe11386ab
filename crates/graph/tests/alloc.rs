//! A warmed-up cell-list search rebuilds without allocating (counted by a global
//! allocator; this file holds one test so nothing else allocates meanwhile).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use graph::{Method, NeighbourSearch, Periodic};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn warmed_up_rebuild_allocates_nothing() {
    let (n, cutoff) = (2000usize, 3.0);
    let side = (n as f64).sqrt();
    let periodic = Periodic::new(side).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let steps: Vec<(Vec<f64>, Vec<f64>)> = (0..6)
        .map(|_| {
            ((0..n).map(|_| rng.random::<f64>() * side).collect(), (0..n).map(|_| rng.random::<f64>() * side).collect())
        })
        .collect();
    let mut search = NeighbourSearch::new(periodic, cutoff, n, Method::Cells).unwrap();
    // Warm up on every configuration so the pair buffer reaches its peak size.
    for (xs, ys) in &steps {
        search.rebuild(xs, ys).unwrap();
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut total = 0;
    for (xs, ys) in &steps {
        total += search.rebuild(xs, ys).unwrap().len();
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(total > 0);
    assert_eq!(after - before, 0, "rebuilds allocated {} times", after - before);
}

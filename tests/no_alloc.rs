//! Writing a level into caller-provided buffers allocates nothing, so an engine can refill its vertex and index
//! buffers every frame or every streaming stage. A counting global allocator tallies this thread's allocations.

use gimcodec::analytic::Shape;
use gimcodec::reconstruct::MeshBuffers;
use gimcodec::Rate;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

mod common;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn writing_into_caller_buffers_does_not_allocate() {
    let surface = common::coded_surface(Shape::Sphere, 129, Rate::Bytes(3000));
    let levels: Vec<_> = (0..surface.level_count())
        .map(|k| surface.level(k).unwrap())
        .collect();
    let full = &levels[0];
    let mut positions = vec![0f32; 3 * full.vertex_count()];
    let mut texcoords = vec![0f32; 2 * full.vertex_count()];
    let mut indices = vec![0u32; full.index_count()];
    let mut buffers = MeshBuffers::default();
    full.fill(&mut buffers);

    let before = allocations();
    for _ in 0..3 {
        full.write_positions(&mut positions).unwrap();
        full.write_texcoords(256, &mut texcoords).unwrap();
        full.write_indices(&mut indices).unwrap();
        // Every coarser level fits in the buffers the full level needed.
        for level in &levels {
            level.fill(&mut buffers);
        }
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations while writing buffers"
    );
    // The counter does count: fresh buffers allocate.
    let _fresh = full.buffers();
    assert!(allocations() > before);
    assert_eq!(buffers.indices.len(), levels.last().unwrap().index_count());
    assert!(positions.iter().all(|v| v.is_finite()));
    assert!(indices.iter().all(|&i| (i as usize) < full.vertex_count()));
}

//! The process's allocator: the system's, with mimalloc for blocks aligned past 16 bytes, which
//! rapier's solver asks for every step and glibc serves slowly (a rapier run's loop gains some 8 %).
//!
//! A bevy project embedding the plugin can declare it the same way:
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: honker::allocator::Allocator = honker::allocator::Allocator;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};

use mimalloc::MiMalloc;

/// The allocator: [`System`] for blocks aligned to at most [`SYSTEM_ALIGN`], [`MiMalloc`] for the rest.
#[derive(Clone, Copy, Debug, Default)]
pub struct Allocator;

/// The alignment glibc's `malloc` gives every block on x86_64 and aarch64, bytes.
pub const SYSTEM_ALIGN: usize = 16;

// SAFETY: every block goes back to the allocator that made it: the choice is by the layout's
// alignment, which `dealloc` and `realloc` are given unchanged.
unsafe impl GlobalAlloc for Allocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.align() > SYSTEM_ALIGN {
            unsafe { MiMalloc.alloc(layout) }
        } else {
            unsafe { System.alloc(layout) }
        }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.align() > SYSTEM_ALIGN {
            unsafe { MiMalloc.alloc_zeroed(layout) }
        } else {
            unsafe { System.alloc_zeroed(layout) }
        }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if layout.align() > SYSTEM_ALIGN {
            unsafe { MiMalloc.dealloc(ptr, layout) }
        } else {
            unsafe { System.dealloc(ptr, layout) }
        }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if layout.align() > SYSTEM_ALIGN {
            unsafe { MiMalloc.realloc(ptr, layout, new_size) }
        } else {
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::alloc::{GlobalAlloc, Layout};

    use super::Allocator;

    /// Blocks of every alignment from 1 to 4 096 bytes come back aligned, keep their bytes
    /// through growing and shrinking, and go back to the allocator that made them (a block
    /// freed by the other allocator would abort the test process).
    #[test]
    fn the_allocator_keeps_alignment_and_contents_through_realloc() {
        let a = Allocator;
        let pattern = |k: usize| (k % 251) as u8;
        for shift in 0..=12 {
            let align = 1usize << shift;
            for size in [1usize, 7, 64, 100, 4096, 100_000] {
                let layout = Layout::from_size_align(size, align).unwrap();
                unsafe {
                    let mut p = a.alloc(layout);
                    assert!(!p.is_null(), "no block of {size} bytes aligned to {align}");
                    assert_eq!(p as usize % align, 0, "{size} bytes at {p:?}, align {align}");
                    for k in 0..size {
                        *p.add(k) = pattern(k);
                    }
                    for new_size in [size * 3, size.div_ceil(2)] {
                        let q = a.realloc(p, layout, new_size);
                        assert_eq!(q as usize % align, 0, "realloc to {new_size}, align {align}");
                        let kept = size.min(new_size);
                        let bad = (0..kept).find(|&k| *q.add(k) != pattern(k));
                        assert_eq!(bad, None, "a byte changed in realloc {size} -> {new_size}");
                        let grown = Layout::from_size_align(new_size, align).unwrap();
                        p = a.realloc(q, grown, size);
                        assert_eq!(p as usize % align, 0, "realloc back to {size}");
                        for k in kept..size {
                            *p.add(k) = pattern(k);
                        }
                    }
                    a.dealloc(p, layout);
                    let z = a.alloc_zeroed(layout);
                    assert_eq!(z as usize % align, 0, "alloc_zeroed, align {align}");
                    assert!((0..size).all(|k| *z.add(k) == 0), "alloc_zeroed: non-zero bytes");
                    a.dealloc(z, layout);
                }
            }
        }
    }
}

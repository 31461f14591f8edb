//! The global allocator: the system's, with large blocks backed by
//! transparent huge pages where the kernel leaves that to the program
//! (`/sys/kernel/mm/transparent_hugepage/enabled` set to `madvise`, a common
//! default). Converting a 77 MB VRML file touches some 400 MB of fresh
//! memory (the text, its numbers, the mesh, the GLB); in 4 KB pages the page
//! faults were a third of the conversion's time.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this large are advised: one huge page (2 MB), the least
/// that can hold one. 8 MB left the 2-8 MB arrays of a mid-sized mesh (its
/// points, face starts, normals) in small pages: grid 500's page faults
/// 8,200-8,900 -> 5,200-5,800 at 2 MB, the same peak RSS.
const LARGE: usize = 2 << 20;

pub struct HugePages;

#[global_allocator]
static ALLOCATOR: HugePages = HugePages;

// SAFETY: every call goes to `System` with the caller's pointer and layout
// unchanged, so `System`'s guarantees hold; `advise` only gives the kernel a
// hint about pages inside the block just returned, never reads, writes or
// frees memory.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded as `GlobalAlloc::alloc`'s contract requires.
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` and `layout` are the caller's, from this allocator,
        // which got them from `System`.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as `dealloc`; `new_size` is the caller's.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

/// Blocks of 1 MB or more are mapped on their own and unmapped when freed,
/// for the whole run. glibc's default moves that threshold up to the
/// largest block freed so far, so after the VRML text (18.8 MB for grid
/// 500) is freed every later array comes from the heap, whose top is not
/// given back: what a conversion freed stayed resident, and its peak RSS
/// was that of its allocation order, not of what it held (grid 500 42.1 ->
/// 38.4 MB with the threshold fixed, the same time).
pub fn return_freed_blocks() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter (taking glibc's arena
    // lock); it is called before any thread is started, and no memory is
    // read or written through a pointer.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 20);
    }
}

/// Asks for huge pages over the 2 MB-aligned part of a large block.
#[cfg(target_os = "linux")]
fn advise(p: *mut u8, len: usize) {
    const HUGE: usize = 2 << 20;
    if p.is_null() || len < LARGE {
        return;
    }
    let start = (p as usize).next_multiple_of(HUGE);
    let end = (p as usize + len) & !(HUGE - 1);
    if end > start {
        // SAFETY: [start, end) lies inside the block `System` just returned
        // (owned by the caller, mapped); MADV_HUGEPAGE changes how its pages
        // are backed, never their contents. A refusal (a kernel without
        // transparent huge pages) leaves small pages, so the result is
        // ignored.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_: *mut u8, _: usize) {}

//! Buffer helpers shared by the steps: room in a reused buffer, transparent huge pages
//! for the large ones, and cache prefetches.
//!
//! The workspace keeps its buffers from one graph to the next. On Linux those of
//! [`HUGE_PAGE_MIN_BYTES`] or more are allocated afresh when they have to grow and advised
//! to use 2 MiB transparent huge pages before they are touched: the sort, the gather, the
//! scatters, the passes and the reduction read and write them at random, and in 4 KiB
//! pages those of the largest graphs span far more pages than a TLB holds. Many kernels
//! grant huge pages only on such a request (`transparent_hugepage` set to `madvise`).

/// Buffers from this size on are advised to use transparent huge pages.
const HUGE_PAGE_MIN_BYTES: usize = 4 << 20;

/// Empties `v` and makes room for `len` items. A buffer that has to grow is allocated
/// afresh (its old items are not needed) and, if large, advised to use huge pages before
/// any of its pages is touched.
pub(super) fn make_room<T>(v: &mut Vec<T>, len: usize) -> &mut Vec<T> {
    v.clear();
    if v.capacity() < len {
        *v = Vec::with_capacity(len);
        advise_huge_pages(v);
    }
    v
}

/// Makes room for `extra` more items in `v`, advising the grown buffer as in [`make_room`].
pub(super) fn grow_advised<T>(v: &mut Vec<T>, extra: usize) {
    if v.capacity() - v.len() < extra {
        v.reserve(extra);
        advise_huge_pages(v);
    }
}

/// Asks the kernel to back the whole 2 MiB pages inside `v`'s buffer with transparent huge
/// pages, on Linux, for buffers of at least [`HUGE_PAGE_MIN_BYTES`] (elsewhere, or where
/// the kernel has them switched off, nothing changes).
fn advise_huge_pages<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = v.capacity() * std::mem::size_of::<T>();
        if bytes < HUGE_PAGE_MIN_BYTES {
            return;
        }
        let base = v.as_ptr().cast::<u8>();
        let skip = (base as usize).next_multiple_of(HUGE) - base as usize;
        let len = (bytes - skip.min(bytes)) / HUGE * HUGE;
        if len > 0 {
            // SAFETY: the range lies inside the buffer that `v` owns; MADV_HUGEPAGE only
            // sets the kernel's page-size policy for it and changes no byte and no mapping
            // the program can observe. The result is ignored: the advice is a hint.
            unsafe {
                libc::madvise(base.wrapping_add(skip).cast_mut().cast(), len, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// Asks the processor to start loading the cache line at `p` (a hint: nothing is read,
/// and no address can fault; no effect off x86-64).
#[inline(always)]
pub(super) fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and cannot fault, whatever the address; SSE is part
    // of the x86-64 baseline.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn make_room_empties_the_buffer_and_grows_it_for_any_size() {
        let mut v = vec![1u64, 2, 3];
        assert!(make_room(&mut v, 2).is_empty() && v.capacity() >= 3);
        // Large enough to be advised to use huge pages.
        let big = 2 * HUGE_PAGE_MIN_BYTES / 8;
        make_room(&mut v, big).resize(big, 7);
        assert!(v.capacity() >= big && v.iter().all(|&x| x == 7));
        grow_advised(&mut v, big);
        assert!(v.capacity() >= 2 * big && v.len() == big && v[big - 1] == 7);
        v.extend(std::iter::repeat_n(8, big));
        assert!(v[big - 1] == 7 && v[big] == 8 && v.len() == 2 * big);
    }
}

//! Deterministic data-parallel loops over per-vertex arrays.
//!
//! Each closure call writes only its own element and reads shared inputs, so the results are
//! bitwise identical for any number of threads. Without the `parallel` feature the loops are
//! sequential.

/// `f(i, &mut items[i])` for every i.
pub(crate) fn par_for_each<T: Send>(items: &mut [T], f: impl Fn(usize, &mut T) + Sync + Send) {
    par_for_each_min(items, 256, f);
}

/// [`par_for_each`] with tasks of at least `min_len` items: for cheap items, so that a task
/// outweighs the cost of handing it to another thread (about 5–10 µs to wake one up). Below
/// `2 · min_len` items the loop runs on the calling thread alone.
pub(crate) fn par_for_each_min<T: Send>(
    items: &mut [T],
    min_len: usize,
    f: impl Fn(usize, &mut T) + Sync + Send,
) {
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        items
            .par_iter_mut()
            .with_min_len(min_len)
            .enumerate()
            .for_each(|(i, t)| f(i, t));
    }
    #[cfg(not(feature = "parallel"))]
    {
        let _ = min_len;
        items.iter_mut().enumerate().for_each(|(i, t)| f(i, t));
    }
}

/// `f(i, &mut a[i], &mut b[i])` for every i; `a` and `b` have equal lengths.
pub(crate) fn par_for_each_pair<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut A, &mut B) + Sync + Send,
) {
    par_for_each_pair_min(a, b, 256, f);
}

/// [`par_for_each_pair`] with tasks of at least `min_len` items (`usize::MAX`: on the calling
/// thread alone).
pub(crate) fn par_for_each_pair_min<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    min_len: usize,
    f: impl Fn(usize, &mut A, &mut B) + Sync + Send,
) {
    debug_assert_eq!(a.len(), b.len());
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        a.par_iter_mut()
            .zip(b.par_iter_mut())
            .with_min_len(min_len)
            .enumerate()
            .for_each(|(i, (x, y))| f(i, x, y));
    }
    #[cfg(not(feature = "parallel"))]
    {
        let _ = min_len;
        a.iter_mut()
            .zip(b.iter_mut())
            .enumerate()
            .for_each(|(i, (x, y))| f(i, x, y));
    }
}

/// `(a(), b())`, in parallel on the pool (rayon's `join`) with the `parallel` feature.
pub(crate) fn join<A: FnOnce() + Send, B: FnOnce() + Send>(a: A, b: B) {
    #[cfg(feature = "parallel")]
    {
        rayon::join(a, b);
    }
    #[cfg(not(feature = "parallel"))]
    {
        a();
        b();
    }
}

/// Set by [`set_portable_lanes`].
static PORTABLE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Makes every later step of every simulation in this process take the portable lane path
/// (`on = true`) even where the CPU has AVX + FMA, or lets it detect the CPU again (`false`,
/// the default). The portable path uses only IEEE `+ − × ÷ √`, one rounding per operation, as
/// the wasm32 build does (which has no AVX path), so a native run with portable lanes gives
/// the browser's results bit for bit; the AVX path's fused multiply-adds round differently.
/// Process-wide: do not flip it while another thread steps a simulation whose bits matter.
pub fn set_portable_lanes(on: bool) {
    PORTABLE.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// True when the CPU runs AVX and FMA instructions, detected once at run time. The hot stencil
/// loops are compiled twice, for the baseline target and with AVX + FMA enabled. The AVX path
/// accumulates the jet sums and the force scatter with fused multiply-adds, so its results differ
/// from the portable path's in round-off (one rounding instead of two per term); on a given
/// machine the path is fixed, and every result is bitwise the same for any thread count.
/// [`set_portable_lanes`] turns the AVX path off for the whole process. (Its callers are
/// x86-64 only.)
#[inline]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !PORTABLE.load(std::sync::atomic::Ordering::Relaxed)
            && std::arch::is_x86_feature_detected!("avx")
            && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Threads of the pool the loops run in (1 without the `parallel` feature).
#[inline]
pub(crate) fn current_threads() -> usize {
    #[cfg(feature = "parallel")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "parallel"))]
    {
        1
    }
}

//! Huge declared counts fail before allocating: a counting global allocator measures the peak
//! heap growth while hostile headers are parsed. It is its own test binary (the allocator is
//! per binary) with a single `#[test]`, so no other test allocates concurrently.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::input::{self, LoadError};
use common::{bin_header, Bytes};

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to `System` unchanged; only counts bytes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let now = CURRENT.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
        PEAK.fetch_max(now, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        CURRENT.fetch_sub(layout.size(), Ordering::SeqCst);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Peak heap growth (bytes) while running `f`.
fn peak_growth<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = CURRENT.load(Ordering::SeqCst);
    PEAK.store(base, Ordering::SeqCst);
    let out = f();
    (out, PEAK.load(Ordering::SeqCst).saturating_sub(base))
}

const LIMIT: usize = 1 << 20;

#[test]
fn huge_declared_counts_fail_without_allocating() {
    // 2^40 vertices in a ~200-byte file: refused by the cap.
    let h40 = bin_header(false, 1 << 40, 1).into_bytes();
    let (r, peak) = peak_growth(|| input::ply::parse(&h40, Path::new("h40.ply")));
    assert!(matches!(r, Err(LoadError::CountTooLarge { .. })), "{r:?}");
    assert!(peak < LIMIT, "2^40 header: peak growth {peak} bytes");

    // Just under the cap (10^8 − 1 vertices would be 2.4 GB of positions): refused by the
    // bytes-remaining check before any reservation.
    let under = Bytes::new(&bin_header(true, 99_999_999, 99_999_999), true)
        .raw(&[0u8; 100])
        .done();
    let (r, peak) = peak_growth(|| input::ply::parse(&under, Path::new("u.ply")));
    assert!(
        matches!(
            r,
            Err(LoadError::CountExceedsData {
                declared: 99_999_999,
                ..
            })
        ),
        "{r:?}"
    );
    assert!(peak < LIMIT, "10^8 header: peak growth {peak} bytes");

    // The same in ASCII, and u64::MAX.
    let ascii = b"ply\nformat ascii 1.0\nelement vertex 99999999\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n".to_vec();
    let (r, peak) = peak_growth(|| input::ply::parse(&ascii, Path::new("a.ply")));
    assert!(
        matches!(r, Err(LoadError::CountExceedsData { .. })),
        "{r:?}"
    );
    assert!(peak < LIMIT, "ascii 10^8 header: peak growth {peak} bytes");
    let max = bin_header(false, u64::MAX, u64::MAX).into_bytes();
    let (r, peak) = peak_growth(|| input::ply::parse(&max, Path::new("m.ply")));
    assert!(matches!(r, Err(LoadError::CountTooLarge { .. })), "{r:?}");
    assert!(peak < LIMIT, "2^64-1 header: peak growth {peak} bytes");

    // Through the file path as well (metadata, read, parse).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h40.ply");
    std::fs::write(&path, &h40).unwrap();
    let (r, peak) = peak_growth(|| input::load_mesh(&path).map(|_| ()));
    assert!(matches!(r, Err(LoadError::CountTooLarge { .. })), "{r:?}");
    assert!(peak < LIMIT, "load_mesh 2^40: peak growth {peak} bytes");

    // A genuine mesh does allocate: the counter works.
    let n = 20_000u64;
    let mut b = Bytes::new(&bin_header(false, n, 1), false);
    for i in 0..n {
        b = b.f64(i as f64).f64(0.5).f64(1.0);
    }
    let ok = b.u8(3).i32(0).i32(1).i32(2).done();
    let (r, peak) = peak_growth(|| input::ply::parse(&ok, Path::new("ok.ply")));
    assert_eq!(r.unwrap().positions.len(), n as usize);
    assert!(
        peak >= 24 * n as usize,
        "genuine mesh: peak growth {peak} bytes"
    );
    println!(
        "peak growth for {n} genuine vertices: {peak} bytes ({} per vertex)",
        peak / n as usize
    );
}

//! Replays every seed and every kept crash through the fuzz targets, so a crash the fuzzer
//! found stays fixed under plain `cargo test` (no nightly, no libFuzzer).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// `.gitkeep` and the like.
fn is_hidden(p: &Path) -> bool {
    p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with('.'))
}

/// Every regular file (not hidden) in `fuzz/<kind>/<target>/`, sorted; none when the folder is missing.
fn inputs(kind: &str, target: &str) -> Vec<PathBuf> {
    let dir = fuzz_dir().join(kind).join(target);
    let mut files: Vec<PathBuf> = match fs::read_dir(&dir) {
        Ok(rd) => rd.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file() && !is_hidden(p)).collect(),
        Err(_) => Vec::new(),
    };
    files.sort();
    files
}

/// The largest single allocation an input may ask for, as `-rss_limit_mb=2048` lets libFuzzer's
/// malloc limit allow: larger ones are reported as out-of-memory crashes there, and here.
const MAX_ALLOC: usize = 2048 << 20;

/// The system allocator, noting the largest request since the last reset, so that inputs that
/// once asked for gigabytes fail here too (on a machine with memory to spare, or overcommit,
/// the allocation itself might succeed).
struct Watching;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every method forwards to the system allocator with the caller's arguments
// unchanged; recording the largest size touches only an atomic.
unsafe impl GlobalAlloc for Watching {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's `layout` contract is passed on to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: as in `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, that is from `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: as in `dealloc`, and `new_size` is the caller's, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Watching = Watching;

/// One replay at a time: [`LARGEST`] is shared by all threads.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

thread_local! {
    static PANICKED: Cell<bool> = const { Cell::new(false) };
}

/// Notes every panic on this thread, also those the library catches itself (the text crate
/// turns shaper panics into errors): libFuzzer aborts on those too, and in WebAssembly
/// (panic = abort) they would take the page down.
fn watch_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICKED.with(|p| p.set(true));
            default(info);
        }));
    });
}

/// Runs each file and names every one that panicked (all of them, not just the first).
fn replay(kind: &str) -> usize {
    watch_panics();
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut failed = Vec::new();
    let mut count = 0;
    for (target, run) in wakey_harness::TARGETS {
        for path in inputs(kind, target) {
            let bytes = fs::read(&path).unwrap();
            count += 1;
            PANICKED.with(|p| p.set(false));
            LARGEST.store(0, Ordering::Relaxed);
            let unwound = std::panic::catch_unwind(|| run(&bytes)).is_err();
            let largest = LARGEST.load(Ordering::Relaxed);
            if unwound || PANICKED.with(Cell::get) {
                failed.push(format!("{target}: {} panicked", path.display()));
            } else if largest > MAX_ALLOC {
                failed.push(format!("{target}: {} allocated {} MB at once", path.display(), largest >> 20));
            }
        }
    }
    assert!(failed.is_empty(), "{} {kind} inputs failed:\n{}", failed.len(), failed.join("\n"));
    count
}

#[test]
fn seeds_replay_without_panics() {
    let n = replay("seeds");
    // The seeds are committed: an empty corpus means the generator was not run.
    for (target, _) in wakey_harness::TARGETS {
        assert!(
            !inputs("seeds", target).is_empty(),
            "no seeds for {target}: run `cargo run -p wakey-harness --example make-seeds`"
        );
    }
    assert!(n >= 4 * 3, "only {n} seeds");
}

#[test]
fn regressions_replay_without_panics() {
    replay("regressions");
}

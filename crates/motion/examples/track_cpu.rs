//! Tracks the 24-frame 256×256 `jump` family (the bench's case) N times in one process, for
//! comparing builds in CPU time on a loaded machine (docs/motion.md, "Speed"):
//!
//! ```text
//! cargo build --release -p wakey-motion --example track_cpu
//! perf stat -e task-clock target/release/examples/track_cpu 10   # and with 0, the set-up alone
//! ```

use wakey_motion::{DecodedGif, Frame, KeypointSource, Tracker};

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|v| v.parse().ok()).unwrap_or(1);
    let s = wakey_synth::family("jump").expect("family");
    let gif = DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
    };
    for _ in 0..runs {
        std::hint::black_box(Tracker::default().keypoints(&gif).expect("track"));
    }
}

//! Tracking speed per 256×256 frame on one core (the synthetic "jump" family).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wakey_motion::{DecodedGif, Frame, KeypointSource, Tracker};

fn bench(c: &mut Criterion) {
    let s = wakey_synth::family("jump").expect("family");
    let gif = DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
    };
    let mut g = c.benchmark_group("track");
    g.sample_size(10);
    // One element = one frame, so criterion's throughput reads as frames per second.
    g.throughput(Throughput::Elements(gif.frames.len() as u64));
    g.bench_function("jump_256x256_10kp", |b| b.iter(|| Tracker::default().keypoints(&gif).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Per-stage and end-to-end cost for "UIST" driven by the puppy sticker (20 frames,
//! 256×256) from ../shared, or the bundled sample when that is absent.
//! Criterion reports time per iteration; divide by the frame count for ms a frame.

use criterion::{criterion_group, criterion_main, Criterion};
use wakey::motion::{decode_gif, DecodeLimits};
use wakey::pipeline::gif_delays;
use wakey::{export, generate, Budget, Format, Job, Motion, RunOptions, Settings, Source};

fn driving_gif() -> (Vec<u8>, &'static str) {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/driving/puppy-sticker.gif");
    match std::fs::read(&p) {
        Ok(b) => (b, "puppy-sticker"),
        Err(_) => (wakey::sample::gif().unwrap(), "sample-blob"),
    }
}

fn stages(c: &mut Criterion) {
    let (bytes, name) = driving_gif();
    let gif = decode_gif(&bytes, &DecodeLimits::default()).unwrap();
    let fonts = [wakey::text::bundled::sans()];
    let job = Job::new("UIST");
    let free = Budget::unlimited();
    let outline = job.shape(&fonts, &free).unwrap();
    let tracks = job.track(&gif, &free).unwrap().0;
    let delays = gif_delays(&gif);
    let settings = Settings { text: job.text.clone(), params: job.params.clone(), ..Settings::default() };
    let source = Source::Text { fonts: fonts.to_vec(), font: wakey::FontRef::bundled("inter", "Inter".into()) };
    let project =
        generate(&source, Motion::Keypoints(tracks.clone()), &settings, &gif, RunOptions::default()).unwrap().project;
    eprintln!(
        "bench input: {name}, {} frames, {} control points, canvas {:?}",
        gif.frames.len(),
        outline.len(),
        export::canvas_of(&project.animation, &project.style).map(|c| (c.width, c.height)).ok()
    );

    let mut g = c.benchmark_group(format!("pipeline/{name}-UIST-{}frames", gif.frames.len()));
    g.sample_size(10);
    g.bench_function("decode", |b| b.iter(|| decode_gif(&bytes, &DecodeLimits::default()).unwrap()));
    g.bench_function("track", |b| b.iter(|| job.track(&gif, &free).unwrap()));
    g.bench_function("shape", |b| b.iter(|| job.shape(&fonts, &free).unwrap()));
    g.bench_function("align+optimise", |b| {
        b.iter(|| job.deform(&outline, &tracks, &delays, None, &free, &mut |_, _, _| {}).unwrap());
    });
    g.bench_function("render", |b| {
        b.iter(|| export::render_frames(&project.animation, &project.style).unwrap());
    });
    g.bench_function("render+gif", |b| b.iter(|| export(&project, Format::Gif).unwrap()));
    g.bench_function("svg", |b| b.iter(|| export(&project, Format::Svg).unwrap()));
    g.bench_function("end-to-end-gif", |b| {
        b.iter(|| {
            let gif = decode_gif(&bytes, &DecodeLimits::default()).unwrap();
            let p = generate(&source, Motion::Tracker, &settings, &gif, RunOptions::default()).unwrap().project;
            export(&p, Format::Gif).unwrap()
        });
    });
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);

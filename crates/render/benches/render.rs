//! Render + GIF-encode cost per frame on a 512×256 canvas with a text-like outline.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use wakey_render::{encode_gif, render_all, render_frame, Background, Canvas, GifOptions, Style};

#[path = "../tests/common/mod.rs"]
mod common;

fn bench(c: &mut Criterion) {
    for (name, colors, bg) in [
        ("mono_white", false, Background::Color([255, 255, 255, 255])),
        ("colored_transparent", true, Background::Transparent),
    ] {
        let anim = common::wobble(common::text_outline(colors), 24);
        let canvas = Canvas::fixed(512, 256, &anim, 12.0);
        let style = Style { color: [20, 20, 30, 255], background: bg };
        let frames = render_all(&anim, &style, &canvas).unwrap();
        let opts = GifOptions::for_style(&style);
        c.bench_function(&format!("render_frame_512x256/{name}"), |b| {
            b.iter(|| render_frame(black_box(&anim), 3, &style, &canvas).unwrap());
        });
        // Per frame = this / 24.
        c.bench_function(&format!("encode_gif_24_frames/{name}"), |b| {
            b.iter(|| encode_gif(black_box(&frames), &anim.delays_ms, &opts).unwrap());
        });
        let one = &frames[..1];
        c.bench_function(&format!("encode_gif_1_full_frame/{name}"), |b| {
            b.iter(|| encode_gif(black_box(one), &[80], &opts).unwrap());
        });
        let no_opt = GifOptions { optimize: false, ..opts };
        c.bench_function(&format!("encode_gif_24_frames_unoptimized/{name}"), |b| {
            b.iter(|| encode_gif(black_box(&frames), &anim.delays_ms, &no_opt).unwrap());
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

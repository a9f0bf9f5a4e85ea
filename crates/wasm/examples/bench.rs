//! Native timings of the same calls the JS API makes, to compare with the WebAssembly
//! build in headless Chromium (`node tests/browser/bench-wasm.mjs GIF`; see docs/wasm.md).
//!
//! `cargo run --release -p wakey-wasm --example bench -- GIF [TEXT]`
//! (default GIF: ../shared/data/driving/puppy-sticker.gif, else the bundled sample).

use wakey_wasm::engine::{self, Options};

#[path = "common/mod.rs"]
mod common;
use common::median;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "../shared/data/driving/puppy-sticker.gif".into());
    let text = args.next().unwrap_or_else(|| "Wakey".into());
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    let opts = Options { text: Some(text.clone()), ..Default::default() };
    let gif = engine::decode(&bytes).expect("a GIF");
    let tracks = engine::track(&gif, &opts).expect("tracks");
    let project = engine::animate(&gif, &tracks, &opts, None, None).expect("animation");
    let n = gif.frames.len();
    let runs = 7;
    let decode = median(runs, &mut || drop(engine::decode(&bytes).unwrap()));
    let track = median(runs, &mut || drop(engine::track(&gif, &opts).unwrap()));
    let animate = median(runs, &mut || drop(engine::animate(&gif, &tracks, &opts, None, None).unwrap()));
    let render = median(runs, &mut || {
        for i in 0..n {
            drop(engine::render_frame(&project, i).unwrap());
        }
    });
    let gif_enc = median(runs, &mut || drop(engine::encode(&project, wakey::Format::Gif).unwrap()));
    let svg = median(runs, &mut || drop(engine::encode(&project, wakey::Format::Svg).unwrap()));
    let first = median(runs, &mut || {
        let g = engine::decode(&bytes).unwrap();
        let t = engine::track(&g, &opts).unwrap();
        let p = engine::animate(&g, &t, &opts, None, None).unwrap();
        drop(engine::render_frame(&p, 0).unwrap());
    });
    let all = median(runs, &mut || drop(engine::generate(&bytes, &opts, "gif", None).unwrap()));
    // One line of JSON, the same shape bench-wasm.mjs prints, so the two can be compared.
    println!(
        "{{\"gif\":{path:?},\"text\":{text:?},\"frames\":{n},\"decode\":{decode:.2},\"track\":{track:.2},\"animate\":{animate:.2},\"render\":{render:.2},\"encodeGif\":{gif_enc:.2},\"encodeSvg\":{svg:.2},\"firstFrame\":{first:.2},\"generateGif\":{all:.2}}}"
    );
}

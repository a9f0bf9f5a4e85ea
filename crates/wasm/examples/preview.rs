//! Native timings of `Preview::deform` (the web app's in-browser previews), to compare with
//! the WebAssembly build (`node tests/browser/bench-preview.mjs`; see docs/webapp.md).
//!
//! `cargo run --release -p wakey-wasm --example preview -- [GIF] [TEXT] [FONT]`
//! (default: ../shared/data/driving/mgif-train-00307.gif, 8 frames, "Hello\nrobot", akronim).

use wakey::{Budget, Job, Source};
use wakey_wasm::engine::{self, Options, Preview};

#[path = "common/mod.rs"]
mod common;
use common::median;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "../shared/data/driving/mgif-train-00307.gif".into());
    let text = args.next().unwrap_or_else(|| "Hello\nrobot".into());
    let font = args.next().unwrap_or_else(|| "akronim".into());
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    let gif = engine::decode(&bytes).expect("a GIF");
    let tracks = engine::track(&gif, &Options::default()).expect("tracks");
    let Source::Text { fonts, .. } = Source::bundled_text(&font).expect("a bundled font") else { unreachable!() };
    let outline = Job::new(&text).shape(&fonts, &Budget::unlimited()).expect("an outline");
    let points = outline.len();
    let pv = Preview::from_outline(gif.clone(), outline).expect("a preview");
    let kp = tracks.to_json();
    let n = gif.frames.len();
    let opts = |json: &str| Options::from_json(json).unwrap();
    let runs = 5;
    let full = median(runs, &mut || drop(pv.deform(&opts(r#"{"alpha":3}"#), &kp, None).unwrap()));
    let flat = median(runs, &mut || drop(pv.deform(&opts(r#"{"alpha":3,"smoothness":0}"#), &kp, None).unwrap()));
    let draft = median(runs, &mut || drop(pv.deform(&opts(r#"{"alpha":3}"#), &kp, Some(&[n / 2])).unwrap()));
    let unguarded =
        median(runs, &mut || drop(pv.deform(&opts(r#"{"alpha":3,"guard":false}"#), &kp, Some(&[n / 2])).unwrap()));
    println!(
        "{{\"gif\":{path:?},\"text\":{text:?},\"font\":{font:?},\"frames\":{n},\"points\":{points},\"full\":{full:.2},\"fullLambda0\":{flat:.2},\"draftOneFrame\":{draft:.2},\"draftOneFrameNoGuard\":{unguarded:.2}}}"
    );
}

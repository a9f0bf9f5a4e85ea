//! Where an MP4's key points part from its GIF's: the same animation as a GIF and as a video
//! (any format `decode_animation_with` reads through ffmpeg), tracked with the defaults, and
//! the mean and worst distance between their key points over every frame, split into the
//! stages that add to it (docs/motion.md, "The same character in every format"):
//!
//! 1. the frame-1 masks and the built-in placement on them;
//! 2. tracking each input's own placement without the silhouette fit (`track_points`);
//! 3. the built-in tracking, silhouette fit included (what `wakey keypoints` gives);
//! 4. tracking the GIF's placement in both (the decoders' effect on matching alone).
//!
//! ```text
//! wakey sample -o s.gif
//! ffmpeg -v error -i s.gif -c:v libx264 -pix_fmt yuv420p -crf 12 s.mp4
//! cargo build --workspace --release --example video_gap && target/release/examples/video_gap s.gif s.mp4
//! ```

use wakey_motion::{
    decode_animation_with, foreground_mask, initial_keypoints, DecodeLimits, FfmpegDecoder, KeypointSource,
    KeypointTracks, Tracker, TrackerParams,
};

fn gaps(a: &KeypointTracks, b: &KeypointTracks) -> (f64, f64) {
    let d: Vec<f64> =
        a.frames.iter().flatten().zip(b.frames.iter().flatten()).map(|(p, q)| (*p - *q).hypot()).collect();
    (d.iter().sum::<f64>() / d.len().max(1) as f64, d.iter().copied().fold(0.0, f64::max))
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let [_, gif, video] = &a[..] else {
        eprintln!("usage: video_gap GIF VIDEO");
        std::process::exit(2);
    };
    let l = DecodeLimits::default();
    let read = |p: &str| std::fs::read(p).unwrap_or_else(|e| panic!("{p}: {e}"));
    let g = decode_animation_with(&read(gif), &l, None).expect("the GIF");
    let v = decode_animation_with(&read(video), &l, Some(&FfmpegDecoder::default())).expect("the video");
    assert_eq!(g.frames.len(), v.frames.len(), "the same frames");
    let (mg, mv) = (foreground_mask(&g, 0, None).unwrap(), foreground_mask(&v, 0, None).unwrap());
    let differ = mg.data.iter().zip(&mv.data).filter(|(a, b)| a != b).count();
    println!("frame-1 masks: {} and {} px, {differ} px differ", mg.count(), mv.count());
    let p = TrackerParams::default();
    let (kg, kv) = (initial_keypoints(&g, &p).unwrap(), initial_keypoints(&v, &p).unwrap());
    let d: Vec<String> = kg.iter().zip(&kv).map(|(a, b)| format!("{:.1}", (*a - *b).hypot())).collect();
    println!("1. placement: key points {} px apart", d.join(", "));
    let t = Tracker::default();
    let (own_g, own_v) = (t.track_points(&g, &kg).unwrap().0, t.track_points(&v, &kv).unwrap().0);
    let (m, w) = gaps(&own_g, &own_v);
    println!("2. own placement, no silhouette fit: mean {m:.2} px, worst {w:.2} px");
    let (m, w) = gaps(&t.keypoints(&g).unwrap(), &t.keypoints(&v).unwrap());
    println!("3. built-in tracking with the fit (wakey keypoints): mean {m:.2} px, worst {w:.2} px");
    let (m, w) = gaps(&own_g, &t.track_points(&v, &kg).unwrap().0);
    println!("4. the GIF's placement in both, no fit: mean {m:.2} px, worst {w:.2} px");
}

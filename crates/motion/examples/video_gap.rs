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
//!
//! With `synth` instead of the two files, each synthetic family of `wakey-synth` is encoded
//! here as H.264 MP4 (CRF 12, yuv420p, as GIPHY serves it) and stages 3 and 2 are printed per
//! family, the key points matched by nearest position on frame 1 (as `tests/video.rs` does);
//! `gifs DIR` does the same for every GIF in DIR (the driving GIFs: `../shared/data/driving`).

use std::io::Write;
use std::process::{Command, Stdio};

use wakey_motion::{
    decode_animation_with, foreground_mask, initial_keypoints, DecodeLimits, DecodedGif, FfmpegDecoder, Frame,
    KeypointSource, KeypointTracks, Tracker, TrackerParams,
};

fn gaps(a: &KeypointTracks, b: &KeypointTracks) -> (f64, f64) {
    let d: Vec<f64> =
        a.frames.iter().flatten().zip(b.frames.iter().flatten()).map(|(p, q)| (*p - *q).hypot()).collect();
    (d.iter().sum::<f64>() / d.len().max(1) as f64, d.iter().copied().fold(0.0, f64::max))
}

/// [`gaps`] with `b`'s points matched to `a`'s by nearest position on frame 1.
fn matched_gaps(a: &KeypointTracks, b: &KeypointTracks) -> (f64, f64) {
    let order: Vec<usize> = a.frames[0]
        .iter()
        .map(|p| {
            (0..b.frames[0].len())
                .min_by(|&i, &j| (b.frames[0][i] - *p).hypot().total_cmp(&(b.frames[0][j] - *p).hypot()))
                .unwrap_or(0)
        })
        .collect();
    let b = KeypointTracks {
        frames: b.frames.iter().map(|f| order.iter().map(|&k| f[k]).collect()).collect(),
        ..b.clone()
    };
    gaps(a, &b)
}

/// The family's frames as H.264 MP4, decoded back through ffmpeg.
fn through_mp4(g: &DecodedGif) -> DecodedGif {
    let out = std::env::temp_dir().join(format!("wakey-video-gap-{}.mp4", std::process::id()));
    let mut child = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba"])
        .args(["-video_size", &format!("{}x{}", g.width, g.height), "-framerate", "25", "-i", "pipe:0"])
        .args(["-c:v", "libx264", "-crf", "12", "-pix_fmt", "yuv420p", "-f", "mp4"])
        .arg(&out)
        .stdin(Stdio::piped())
        .spawn()
        .expect("ffmpeg");
    let mut stdin = child.stdin.take().expect("stdin");
    for f in &g.frames {
        stdin.write_all(&f.rgba).expect("write");
    }
    drop(stdin);
    assert!(child.wait().expect("ffmpeg").success(), "ffmpeg failed");
    let bytes = std::fs::read(&out).expect("the MP4");
    let _ = std::fs::remove_file(&out);
    decode_animation_with(&bytes, &DecodeLimits::default(), Some(&FfmpegDecoder::default())).expect("the MP4")
}

/// Stage 3 (and 2) per animation, each encoded here as MP4.
fn table(items: Vec<(String, DecodedGif)>) {
    println!("| input | built-in key points (with the fit): mean px | worst px | no fit: mean px | worst px |");
    println!("|---|---:|---:|---:|---:|");
    let t = Tracker::default();
    let p = TrackerParams::default();
    let mut sum = (0.0, 0.0);
    let k = items.len() as f64;
    for (name, g) in items {
        let v = through_mp4(&g);
        let (m, w) = matched_gaps(&t.keypoints(&g).expect("track"), &t.keypoints(&v).expect("track"));
        let (kg, kv) = (initial_keypoints(&g, &p).expect("place"), initial_keypoints(&v, &p).expect("place"));
        let (own_g, own_v) = (t.track_points(&g, &kg).expect("track").0, t.track_points(&v, &kv).expect("track").0);
        let (m2, w2) = matched_gaps(&own_g, &own_v);
        println!("| {name} | {m:.2} | {w:.2} | {m2:.2} | {w2:.2} |");
        sum = (sum.0 + m, sum.1 + m2);
    }
    println!("| **mean** | {:.2} | | {:.2} | |", sum.0 / k, sum.1 / k);
}

fn synth() -> Vec<(String, DecodedGif)> {
    let sample = ("sample", wakey_synth::sample_blob());
    wakey_synth::FAMILIES
        .iter()
        .map(|name| (*name, wakey_synth::family(name).expect("family")))
        .chain([sample])
        .map(|(name, s)| {
            let g = DecodedGif {
                width: s.width,
                height: s.height,
                frames: s.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
            };
            (name.to_string(), g)
        })
        .collect()
}

/// Every GIF in `dir`, by name.
fn gifs(dir: &str) -> Vec<(String, DecodedGif)> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "gif"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let g = decode_animation_with(&std::fs::read(&p).expect("read"), &DecodeLimits::default(), None)
                .expect("the GIF");
            (p.file_stem().expect("name").to_string_lossy().into_owned(), g)
        })
        .collect()
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    match &a[1..] {
        [m] if m == "synth" => return table(synth()),
        [m, dir] if m == "gifs" => return table(gifs(dir)),
        _ => {}
    }
    let [_, gif, video] = &a[..] else {
        eprintln!("usage: video_gap GIF VIDEO | video_gap synth | video_gap gifs DIR");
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

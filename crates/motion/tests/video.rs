//! Video input: the pure half always; the ffmpeg half with `--features ffmpeg` (videos made
//! here by ffmpeg; when ffmpeg is missing those tests say so loudly and pass).

use wakey_motion::video::{frames_from_raw, parse_probe, VideoInfo};
use wakey_motion::{DecodeLimits, Format, MotionError};

fn info(w: u32, h: u32, pts: &[f64]) -> VideoInfo {
    VideoInfo { width: w, height: h, codec: "vp9".into(), alpha: true, pts_ms: pts.to_vec(), frame_ms: Some(40.0) }
}

#[test]
fn probe_output_is_read() {
    let json = r#"{"packets":[{"pts_time":"0.000000"},{"pts_time":"0.080000"},{"pts_time":"0.040000"}],
        "streams":[{"codec_name":"vp9","width":512,"height":480,"avg_frame_rate":"25/1","tags":{"alpha_mode":"1"}}]}"#;
    let i = parse_probe(json, Format::WebM).unwrap();
    assert_eq!((i.width, i.height, i.codec.as_str(), i.alpha), (512, 480, "vp9", true));
    assert_eq!(i.pts_ms, [0.0, 80.0, 40.0]);
    assert_eq!(i.frame_ms, Some(40.0));
    assert!(matches!(parse_probe("{}", Format::Mp4), Err(MotionError::CorruptInput { format: Format::Mp4, .. })));
    assert!(matches!(parse_probe("not json", Format::Mp4), Err(MotionError::CorruptInput { .. })));
    let no_size = r#"{"streams":[{"codec_name":"h264"}]}"#;
    assert!(matches!(parse_probe(no_size, Format::Mp4), Err(MotionError::CorruptInput { .. })));
}

#[test]
fn raw_frames_get_delays_from_sorted_packet_times() {
    let raw = vec![7u8; 2 * 2 * 4 * 3];
    // B-frames: packets come in decode order.
    let g = frames_from_raw(&raw, &info(2, 2, &[0.0, 100.0, 30.0]), Format::Mp4, &DecodeLimits::default()).unwrap();
    assert_eq!(g.frames.iter().map(|f| f.delay_ms).collect::<Vec<_>>(), [30, 70, 70]);
    // A frame count that does not match the packets: the frame rate.
    let g = frames_from_raw(&raw, &info(2, 2, &[0.0]), Format::Mp4, &DecodeLimits::default()).unwrap();
    assert_eq!(g.frames.iter().map(|f| f.delay_ms).collect::<Vec<_>>(), [40, 40, 40]);
    // Partial frames, no frames and limits are errors.
    let l = DecodeLimits::default();
    assert!(matches!(
        frames_from_raw(&raw[..10], &info(2, 2, &[0.0]), Format::Mp4, &l),
        Err(MotionError::CorruptInput { .. })
    ));
    assert_eq!(frames_from_raw(&[], &info(2, 2, &[0.0]), Format::WebM, &l), Err(MotionError::NoFramesIn(Format::WebM)));
    let tight = DecodeLimits { max_frames: 2, ..l };
    assert!(matches!(
        frames_from_raw(&raw, &info(2, 2, &[]), Format::Mp4, &tight),
        Err(MotionError::LimitExceeded { .. })
    ));
    assert!(matches!(frames_from_raw(&raw, &info(0, 2, &[]), Format::Mp4, &l), Err(MotionError::CorruptInput { .. })));
}

#[cfg(feature = "ffmpeg")]
mod ffmpeg {
    use std::io::Write;
    use std::process::{Command, Stdio};
    use std::sync::atomic::{AtomicU32, Ordering};

    use wakey_motion::{
        decode_animation_with, DecodeLimits, DecodedGif, FfmpegDecoder, Format, Frame, KeypointSource, KeypointTracks,
        MotionError, Tracker, VideoDecoder,
    };

    fn have_ffmpeg() -> bool {
        let ok = Command::new("ffmpeg").arg("-version").output().is_ok_and(|o| o.status.success())
            && Command::new("ffprobe").arg("-version").output().is_ok_and(|o| o.status.success());
        if !ok {
            eprintln!("SKIPPED: ffmpeg/ffprobe not found, the video round trips did not run");
        }
        ok
    }

    /// Encodes RGBA frames with ffmpeg (`args` pick the codec) and returns the file's bytes.
    fn encode(g: &DecodedGif, fps: u32, args: &[&str], ext: &str) -> Vec<u8> {
        static N: AtomicU32 = AtomicU32::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let out = std::env::temp_dir().join(format!("wakey-motion-test-{}-{n}.{ext}", std::process::id()));
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba"])
            .args(["-video_size", &format!("{}x{}", g.width, g.height), "-framerate", &fps.to_string()])
            .args(["-i", "pipe:0"])
            .args(args)
            .arg(&out)
            .stdin(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        for f in &g.frames {
            stdin.write_all(&f.rgba).unwrap();
        }
        drop(stdin);
        assert!(child.wait().unwrap().success());
        let bytes = std::fs::read(&out).unwrap();
        let _ = std::fs::remove_file(&out);
        bytes
    }

    fn synth(name: &str) -> DecodedGif {
        let s = wakey_synth::family(name).unwrap();
        DecodedGif {
            width: s.width,
            height: s.height,
            frames: s.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
        }
    }

    fn mean_abs(a: &[u8], b: &[u8]) -> f64 {
        a.iter().zip(b).map(|(x, y)| f64::from(x.abs_diff(*y))).sum::<f64>() / a.len() as f64
    }

    /// The key points of `b` matched to those of `a` by nearest position on frame 1 (the
    /// built-in placement may number a symmetric character's points differently), then the
    /// worst and the mean distance over all frames.
    fn matched_error(a: &KeypointTracks, b: &KeypointTracks) -> (f64, f64) {
        let order: Vec<usize> = a.frames[0]
            .iter()
            .map(|p| {
                (0..b.frames[0].len())
                    .min_by(|&i, &j| (b.frames[0][i] - *p).hypot().total_cmp(&(b.frames[0][j] - *p).hypot()))
                    .unwrap()
            })
            .collect();
        let d: Vec<f64> = a
            .frames
            .iter()
            .zip(&b.frames)
            .flat_map(|(fa, fb)| fa.iter().zip(&order).map(|(p, &k)| (*p - fb[k]).hypot()).collect::<Vec<_>>())
            .collect();
        (d.iter().copied().fold(0.0, f64::max), d.iter().sum::<f64>() / d.len() as f64)
    }

    /// H.264 in yuv420p (as GIPHY serves it) blurs colour at edges, so key points move a
    /// little: measured 2026-12-16 at CRF 12 on the 7 families, the mean distance was 0.11 to
    /// 2.1 px tracking the same frame-1 points and 0.96 to 4.1 px with the built-in placement
    /// (worst single points 1.4 to 21 px; docs/motion.md). The guards sit above the two
    /// families checked here.
    #[test]
    fn mp4_round_trip_keeps_key_points_close() {
        if !have_ffmpeg() {
            return;
        }
        for (fam, given_max, default_max) in [("translate", 0.3, 1.5), ("limbs", 0.8, 2.5)] {
            let g = synth(fam);
            let mp4 = encode(&g, 25, &["-c:v", "libx264", "-crf", "12", "-pix_fmt", "yuv420p", "-f", "mp4"], "mp4");
            assert_eq!(Format::detect(&mp4), Some(Format::Mp4));
            let d = decode_animation_with(&mp4, &DecodeLimits::default(), Some(&FfmpegDecoder::default())).unwrap();
            assert_eq!((d.width, d.height, d.frames.len()), (g.width, g.height, g.frames.len()));
            assert!(d.frames.iter().all(|f| f.delay_ms == 40));
            let err = mean_abs(&d.frames[3].rgba, &g.frames[3].rgba);
            assert!(err < 4.0, "mean pixel error {err}");
            let (a, b) = (Tracker::default().keypoints(&g).unwrap(), Tracker::default().keypoints(&d).unwrap());
            let (ga, _) = Tracker::default().track_points(&g, &a.frames[0]).unwrap();
            let (gb, _) = Tracker::default().track_points(&d, &a.frames[0]).unwrap();
            let (given, default) = (matched_error(&ga, &gb).1, matched_error(&a, &b).1);
            assert!(given <= given_max, "{fam}: given points move {given} px on average");
            assert!(default <= default_max, "{fam}: built-in key points move {default} px on average");
        }
    }

    /// Issue #19's bar, "MP4 within 2 px" on average for what `wakey keypoints` gives (the
    /// built-in key points with the silhouette fit), on every synthetic family and on the
    /// bundled sample's own source frames. Measured 2026-12-23 (`examples/video_gap.rs synth`,
    /// docs/motion.md): 0.75 (bend) to 1.70 px (jump), the sample 1.38 px (3.05 px before the
    /// limb-end search also tried its core turned by 1.5 rad).
    #[test]
    fn mp4_key_points_within_2_px_of_the_source_frames() {
        if !have_ffmpeg() {
            return;
        }
        let sample = wakey_synth::sample_blob();
        let sample = DecodedGif {
            width: sample.width,
            height: sample.height,
            frames: sample.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
        };
        let inputs = wakey_synth::FAMILIES.iter().map(|fam| (*fam, synth(fam))).chain([("sample", sample)]);
        for (fam, g) in inputs {
            let mp4 = encode(&g, 25, &["-c:v", "libx264", "-crf", "12", "-pix_fmt", "yuv420p", "-f", "mp4"], "mp4");
            let d = decode_animation_with(&mp4, &DecodeLimits::default(), Some(&FfmpegDecoder::default())).unwrap();
            let (a, b) = (Tracker::default().keypoints(&g).unwrap(), Tracker::default().keypoints(&d).unwrap());
            assert_eq!(b.frames.len(), a.frames.len(), "{fam}: every frame of the video");
            let (worst, mean) = matched_error(&a, &b);
            println!("{fam}: MP4 key points {mean:.2} px from the source's on average (worst {worst:.1} px)");
            assert!(mean <= 2.0, "{fam}: MP4 key points {mean} px from the source's on average (bar 2 px)");
        }
    }

    #[test]
    fn webm_vp9_keeps_its_alpha() {
        if !have_ffmpeg() {
            return;
        }
        // A transparent canvas with an opaque square moving right.
        let (w, h) = (64u32, 48u32);
        let frames = (0..6)
            .map(|i| {
                let mut rgba = vec![0u8; (w * h * 4) as usize];
                for y in 10..30 {
                    for x in 5 + 4 * i..25 + 4 * i {
                        rgba[((y * w + x) * 4) as usize..][..4].copy_from_slice(&[220, 40, 40, 255]);
                    }
                }
                Frame { rgba, delay_ms: 100 }
            })
            .collect();
        let g = DecodedGif { width: w, height: h, frames };
        let webm = encode(
            &g,
            10,
            &[
                "-c:v",
                "libvpx-vp9",
                "-pix_fmt",
                "yuva420p",
                "-b:v",
                "0",
                "-crf",
                "20",
                "-auto-alt-ref",
                "0",
                "-f",
                "webm",
            ],
            "webm",
        );
        assert_eq!(Format::detect(&webm), Some(Format::WebM));
        let d = FfmpegDecoder::default().decode_video(&webm, Format::WebM, &DecodeLimits::default()).unwrap();
        assert_eq!(d.frames.len(), 6);
        assert!(d.frames.iter().all(|f| f.delay_ms == 100));
        let a = |f: usize, x: u32, y: u32| d.pixel(f, x, y).unwrap()[3];
        assert!(a(0, 1, 1) < 20 && a(0, 15, 20) > 235, "alpha {} {}", a(0, 1, 1), a(0, 15, 20));
        assert!(a(5, 10, 20) < 20 && a(5, 35, 20) > 235);
    }

    #[test]
    fn bad_videos_give_typed_errors() {
        if !have_ffmpeg() {
            return;
        }
        let dec = FfmpegDecoder::default();
        let l = DecodeLimits::default();
        let g = synth("translate");
        let mp4 = encode(&g, 25, &["-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4"], "mp4");
        // Cut short: the index (moov) is at the end, so nothing decodes.
        for cut in [12, mp4.len() / 2, mp4.len() - 100] {
            match dec.decode_video(&mp4[..cut], Format::Mp4, &l) {
                Err(MotionError::CorruptInput { format: Format::Mp4, .. } | MotionError::NoFramesIn(_)) => {}
                Ok(d) => assert!(!d.frames.is_empty()),
                Err(e) => panic!("cut at {cut}: {e:?}"),
            }
        }
        // Limits are checked from the probe, before decoding.
        let tight = DecodeLimits { max_frames: 3, ..l };
        assert!(matches!(
            dec.decode_video(&mp4, Format::Mp4, &tight),
            Err(MotionError::LimitExceeded { limit: "frame count", .. })
        ));
        let narrow = DecodeLimits { max_width: 100, ..l };
        assert!(matches!(
            dec.decode_video(&mp4, Format::Mp4, &narrow),
            Err(MotionError::LimitExceeded { limit: "width", .. })
        ));
        // Garbage after the magic bytes.
        let mut junk = b"\x1a\x45\xdf\xa3".to_vec();
        junk.extend([0x55u8; 2000]);
        assert!(matches!(
            dec.decode_video(&junk, Format::WebM, &l),
            Err(MotionError::CorruptInput { .. } | MotionError::NoFramesIn(_))
        ));
        // A missing program says how to install it.
        let none = FfmpegDecoder { ffmpeg: "/nonexistent/ffmpeg".into(), ffprobe: "/nonexistent/ffprobe".into() };
        let e = none.decode_video(&mp4, Format::Mp4, &l).unwrap_err().to_string();
        assert!(e.contains("apt install ffmpeg"), "{e}");
    }
}

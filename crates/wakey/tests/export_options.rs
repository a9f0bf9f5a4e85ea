//! Export options (timing, composition, GIF palettes and dithering, lossy WebP, video) on a
//! real project made from the bundled sample, each output decoded back by an independent
//! decoder: the gif crate, png (APNG), image-webp, flate2 and serde_json (`.tgs`), and
//! ffprobe/ffmpeg for MP4 and WebM.

use std::io::Cursor;
use std::process::Command;
use std::sync::OnceLock;

use wakey::export::{export_with, Composition, ExportOptions, Format};
use wakey::ffmpeg::Ffmpeg;
use wakey::motion::{decode_gif, DecodeLimits, DecodedGif};
use wakey::render::timing::Timing;
use wakey::render::{Dither, PaletteMode, Side};
use wakey::{generate, Motion, Project, RunOptions, Settings, Source, StyleSettings};

/// "Hi" driven by the bundled sample (24 frames of 80 ms), on white or transparent.
fn project(transparent: bool) -> &'static (Project, DecodedGif) {
    static P: [OnceLock<(Project, DecodedGif)>; 2] = [OnceLock::new(), OnceLock::new()];
    P[transparent as usize].get_or_init(|| {
        let bytes = wakey::sample::gif().unwrap();
        let gif = decode_gif(&bytes, &DecodeLimits::default()).unwrap();
        let mut settings = Settings::default();
        settings.text.text = "Hi".into();
        settings.text.size = 64.0;
        settings.style = StyleSettings {
            color: "#2b59c3".into(),
            background: if transparent { "transparent".into() } else { "#ffffff".into() },
            margin: 8.0,
        };
        let source = Source::bundled_text("inter").unwrap();
        let p = generate(&source, Motion::Tracker, &settings, &gif, RunOptions::default()).unwrap().project;
        (p, gif)
    })
}

/// Frame count, loop count (None = no loop block), delays in ms, and whether frames carry a
/// local palette, read with the gif crate.
fn read_gif(bytes: &[u8]) -> (usize, Option<gif::Repeat>, Vec<u32>, bool, bool, (u16, u16)) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(Cursor::new(bytes)).unwrap();
    let global = d.global_palette().is_some();
    let size = (d.width(), d.height());
    let (mut n, mut delays, mut local) = (0, vec![], false);
    while let Some(f) = d.read_next_frame().unwrap() {
        n += 1;
        delays.push(f.delay as u32 * 10);
        local |= f.palette.is_some();
    }
    // The decoder reports the NETSCAPE count once read; Finite(0) means no block was found.
    let repeat = match d.repeat() {
        gif::Repeat::Finite(0) => None,
        r => Some(r),
    };
    (n, repeat, delays, global, local, size)
}

#[test]
fn timing_options_reach_gif_apng_and_webp() {
    let (p, _) = project(false);
    let n = p.animation.frame_count();
    assert_eq!(n, 24);
    let timing = Timing { trim: Some((2, 10)), ping_pong: true, speed: 2.0, loops: 3, ..Default::default() };
    let o = ExportOptions { timing: timing.clone(), ..Default::default() };
    // 8 frames forward, 6 back, at 40 ms.
    let (frames, repeat, delays, ..) = read_gif(&export_with(p, Format::Gif, &o).unwrap());
    assert_eq!(frames, 14);
    assert_eq!(repeat, Some(gif::Repeat::Finite(2)), "played 3 times = 2 repeats");
    assert!(delays.iter().all(|&d| d == 40), "{delays:?}");
    let once = ExportOptions { timing: Timing { loops: 1, ..Default::default() }, ..Default::default() };
    assert_eq!(read_gif(&export_with(p, Format::Gif, &once).unwrap()).1, None, "no loop block: once");

    let apng = export_with(p, Format::Apng, &o).unwrap();
    let dec = png::Decoder::new(Cursor::new(&apng)).read_info().unwrap();
    let actl = dec.info().animation_control().copied().unwrap();
    assert_eq!((actl.num_frames, actl.num_plays), (14, 3));

    let fps = ExportOptions { timing: Timing { fps: Some(25.0), ..Default::default() }, ..Default::default() };
    let webp = export_with(p, Format::Webp, &fps).unwrap();
    let mut d = image_webp::WebPDecoder::new(Cursor::new(&webp)).unwrap();
    // 24 × 80 ms = 1920 ms at 25 fps = 48 frames of 40 ms.
    assert_eq!(d.num_frames(), 48);
    let mut buf = vec![0; d.output_buffer_size().unwrap()];
    let total: u32 = (0..48).map(|_| d.read_frame(&mut buf).unwrap()).sum();
    assert_eq!(total, 1920);
    let webp = export_with(p, Format::Webp, &o).unwrap();
    let d = image_webp::WebPDecoder::new(Cursor::new(&webp)).unwrap();
    assert_eq!(d.loop_count(), image_webp::LoopCount::Times(3.try_into().unwrap()));

    let svg = String::from_utf8(export_with(p, Format::Svg, &o).unwrap()).unwrap();
    assert!(svg.contains("repeatCount=\"3\" fill=\"freeze\"") && !svg.contains("indefinite"));
    let css = String::from_utf8(export_with(p, Format::SvgCss, &o).unwrap()).unwrap();
    assert!(css.contains(" 3 forwards}") && !css.contains("infinite}"));
    let lottie: serde_json::Value = serde_json::from_slice(&export_with(p, Format::Lottie, &o).unwrap()).unwrap();
    // 14 frames of 40 ms at 25 fps: 14 Lottie frames.
    assert_eq!((lottie["fr"].as_f64(), lottie["op"].as_f64()), (Some(25.0), Some(14.0)));
}

#[test]
fn options_that_do_not_fit_the_format_are_refused() {
    let (p, gif) = project(false);
    let frames = wakey::gif_frames(gif);
    let compose = ExportOptions {
        compose: Some(Composition { side: Side::Left, frames: &frames, gap: 8 }),
        ..Default::default()
    };
    assert!(export_with(p, Format::Svg, &compose).unwrap_err().to_string().contains("raster"));
    let q = ExportOptions { webp_quality: Some(80.0), ..Default::default() };
    assert!(export_with(p, Format::Gif, &q).is_err());
    let t = ExportOptions { timing: Timing { speed: 2.0, ..Default::default() }, ..Default::default() };
    assert!(export_with(p, Format::Json, &t).is_err());
    let bad = ExportOptions { timing: Timing { trim: Some((30, 40)), ..Default::default() }, ..Default::default() };
    assert!(export_with(p, Format::Gif, &bad).unwrap_err().to_string().contains("0..24"));
    let e = export_with(p, Format::Mp4, &ExportOptions::default()).unwrap_err().to_string();
    assert!(e.contains("ffmpeg"), "{e}");
    let missing = Ffmpeg { program: "/nonexistent/wakey-ffmpeg".into(), crf: None };
    let o = ExportOptions { video: Some(&missing), ..Default::default() };
    let e = export_with(p, Format::Webm, &o).unwrap_err().to_string();
    assert!(e.contains("apt install ffmpeg"), "{e}");
}

#[test]
fn composition_puts_the_gif_frames_in_step_beside_the_text() {
    let (p, gif) = project(false);
    let frames = wakey::gif_frames(gif);
    let plain = wakey::export::render_frames(&p.animation, &p.style).unwrap();
    let (tw, th) = (plain[0].width, plain[0].height);
    let o = ExportOptions {
        compose: Some(Composition { side: Side::Left, frames: &frames, gap: 8 }),
        ..Default::default()
    };
    let apng = export_with(p, Format::Apng, &o).unwrap();
    let mut dec = png::Decoder::new(Cursor::new(&apng)).read_info().unwrap();
    let (w, h) = (dec.info().width, dec.info().height);
    let gw = (gif.width * th + gif.height / 2) / gif.height;
    assert_eq!((w, h), (gw + 8 + tw, th));
    // Frame 0 is whole: the text part equals the plain render, the GIF part the GIF frame.
    let mut buf = vec![0; dec.output_buffer_size().unwrap()];
    dec.next_frame(&mut buf).unwrap();
    let px = |x: u32, y: u32| &buf[((y * w + x) * 4) as usize..((y * w + x) * 4 + 4) as usize];
    let mut diff = 0u64;
    for y in 0..th {
        for x in 0..tw {
            let a = px(gw + 8 + x, y);
            let b = plain[0].pixel(x, y);
            diff += (0..4).map(|k| (a[k] as i32 - b[k] as i32).unsigned_abs() as u64).sum::<u64>();
        }
    }
    assert!(diff as f64 / ((tw * th * 4) as f64) < 0.5, "the text differs from the plain render");
    let scaled = wakey::render::resize(&frames[0], gw, th);
    assert_eq!(px(gw / 2, th / 2), scaled.pixel(gw / 2, th / 2));

    // Behind: same size as the text alone, the GIF visible where the text is not.
    let b = ExportOptions {
        compose: Some(Composition { side: Side::Behind, frames: &frames, gap: 0 }),
        ..Default::default()
    };
    let zip = export_with(p, Format::Frames, &b).unwrap();
    let json = read_zip_entry(&zip, "frames.json");
    let meta: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!((meta["width"].as_u64(), meta["height"].as_u64()), (Some(tw as u64), Some(th as u64)));
    assert_eq!(meta["frames"].as_array().unwrap().len(), 24);
}

/// A stored or deflated entry of a zip, read with the zip crate's reader.
fn read_zip_entry(zip: &[u8], name: &str) -> Vec<u8> {
    use std::io::Read;
    let mut z = zip::ZipArchive::new(Cursor::new(zip)).unwrap();
    let mut f = z.by_name(name).unwrap();
    let mut out = Vec::new();
    f.read_to_end(&mut out).unwrap();
    out
}

#[test]
fn gif_palettes_dithering_and_matte() {
    let (p, gif) = project(false);
    let frames = wakey::gif_frames(gif);
    // Composition brings in the character's gradients: more colours than a palette holds.
    let compose = Some(Composition { side: Side::Right, frames: &frames, gap: 4 });
    let per_frame = export_with(p, Format::Gif, &ExportOptions { compose, ..Default::default() }).unwrap();
    let global = ExportOptions { compose, gif_palette: PaletteMode::Global, ..Default::default() };
    let g = export_with(p, Format::Gif, &global).unwrap();
    let (n, _, _, has_global, has_local, _) = read_gif(&g);
    assert_eq!(n, 24);
    assert!(has_global && !has_local, "one global palette, none per frame");
    let (_, _, _, _, local, _) = read_gif(&per_frame);
    assert!(local);
    // Every mode decodes to frames close to the truth (the composed RGBA frames).
    let truth = {
        let zip = export_with(p, Format::Frames, &ExportOptions { compose, ..Default::default() }).unwrap();
        let png = read_zip_entry(&zip, "frame-0005.png");
        let mut d = png::Decoder::new(Cursor::new(png)).read_info().unwrap();
        let mut buf = vec![0; d.output_buffer_size().unwrap()];
        d.next_frame(&mut buf).unwrap();
        buf
    };
    for dither in [Dither::None, Dither::Ordered, Dither::FloydSteinberg] {
        for palette in [PaletteMode::PerFrame, PaletteMode::Global] {
            let o = ExportOptions { compose, gif_palette: palette, dither, ..Default::default() };
            let bytes = export_with(p, Format::Gif, &o).unwrap();
            let back = decode_gif(&bytes, &DecodeLimits::default()).unwrap();
            let f = &back.frames[5].rgba;
            let mad = f.iter().zip(&truth).map(|(a, b)| (*a as i32 - *b as i32).unsigned_abs() as f64).sum::<f64>()
                / f.len() as f64;
            assert!(mad < 4.0, "{dither:?} {palette:?}: mean difference {mad}");
        }
    }
    // Matte: on a transparent background, anti-aliased edge pixels blend towards the matte.
    let (t, _) = project(true);
    let dark = ExportOptions { matte: Some([0, 0, 0, 255]), ..Default::default() };
    let light = ExportOptions { matte: Some([255, 255, 255, 255]), ..Default::default() };
    let lum = |o: &ExportOptions<'_>| {
        let back = decode_gif(&export_with(t, Format::Gif, o).unwrap(), &DecodeLimits::default()).unwrap();
        let f = &back.frames[0].rgba;
        assert!(f.chunks(4).any(|p| p[3] == 0), "the background stays transparent");
        f.chunks(4).filter(|p| p[3] == 255).map(|p| p[0] as u64 + p[1] as u64 + p[2] as u64).sum::<u64>()
    };
    assert!(lum(&dark) < lum(&light), "edges on a dark matte are darker");
}

#[test]
fn lossy_webp_is_smaller_close_and_keeps_alpha() {
    let (p, _) = project(true);
    let lossless = export_with(p, Format::Webp, &ExportOptions::default()).unwrap();
    let o = ExportOptions { webp_quality: Some(75.0), ..Default::default() };
    let lossy = match export_with(p, Format::Webp, &o) {
        Ok(b) => b,
        Err(e) => {
            // Built without the lossy-webp feature: the error says so.
            assert!(e.to_string().contains("lossy-webp"), "{e}");
            return;
        }
    };
    assert!(lossy.len() < lossless.len(), "{} vs {}", lossy.len(), lossless.len());
    let decode = |b: &[u8]| {
        let mut d = image_webp::WebPDecoder::new(Cursor::new(b.to_vec())).unwrap();
        assert!(d.is_animated() && d.has_alpha());
        assert_eq!(d.num_frames(), 24);
        let mut buf = vec![0; d.output_buffer_size().unwrap()];
        let mut frames = vec![];
        for _ in 0..24 {
            assert_eq!(d.read_frame(&mut buf).unwrap(), 80);
            frames.push(buf.clone());
        }
        (d.dimensions(), frames)
    };
    let (dims_a, a) = decode(&lossless);
    let (dims_b, b) = decode(&lossy);
    assert_eq!(dims_a, dims_b);
    for (fa, fb) in a.iter().zip(&b) {
        // Alpha is lossless; colour is compared where the text is opaque.
        let alpha_off = fa.chunks(4).zip(fb.chunks(4)).filter(|(x, y)| x[3] != y[3]).count();
        assert!(alpha_off * 100 < fa.len() / 4, "alpha changed on {alpha_off} pixels");
        let (mut sum, mut cnt) = (0.0, 0.0);
        for (x, y) in fa.chunks(4).zip(fb.chunks(4)).filter(|(x, _)| x[3] == 255) {
            sum += (0..3).map(|k| (x[k] as f64 - y[k] as f64).abs()).sum::<f64>() / 3.0;
            cnt += 1.0;
        }
        assert!(sum / cnt < 12.0, "lossy colour error {}", sum / cnt);
    }
    assert!(export_with(p, Format::Webp, &ExportOptions { webp_quality: Some(101.0), ..Default::default() }).is_err());
}

fn have(tool: &str) -> bool {
    let ok = Command::new(tool).arg("-version").output().is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("skipped: {tool} is not installed (scripts/setup.sh installs ffmpeg)");
    }
    ok
}

/// ffprobe's view of the first video stream: key=value pairs.
fn probe(bytes: &[u8], ext: &str) -> std::collections::HashMap<String, String> {
    let path = std::env::temp_dir().join(format!("wakey-probe-{}-{ext}.{ext}", std::process::id()));
    std::fs::write(&path, bytes).unwrap();
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,pix_fmt,nb_read_frames,r_frame_rate:stream_tags=alpha_mode:format=duration",
        ])
        .args(["-of", "default=noprint_wrappers=1"])
        .arg(&path)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.trim_start_matches("TAG:").to_string(), v.to_string()))
        .collect()
}

#[test]
fn mp4_and_webm_decode_with_the_right_frames_size_and_alpha() {
    if !have("ffmpeg") || !have("ffprobe") {
        return;
    }
    let ff = Ffmpeg::default();
    let (p, gif) = project(true);
    let plain = wakey::export::render_frames(&p.animation, &p.style).unwrap();
    let (w, h) = (plain[0].width, plain[0].height);
    let o = ExportOptions { video: Some(&ff), ..Default::default() };
    let mp4 = probe(&export_with(p, Format::Mp4, &o).unwrap(), "mp4");
    assert_eq!(mp4["codec_name"], "h264");
    assert_eq!(mp4["pix_fmt"], "yuv420p");
    assert_eq!((mp4["width"].parse::<u32>().unwrap(), mp4["height"].parse::<u32>().unwrap()), (w + w % 2, h + h % 2));
    // 80 ms frames: 12.5 fps, one video frame each.
    assert_eq!(mp4["r_frame_rate"], "25/2");
    assert_eq!(mp4["nb_read_frames"], "24");
    assert!((mp4["duration"].parse::<f64>().unwrap() - 1.92).abs() < 0.01, "{mp4:?}");

    // Timing and loops in video: ping-pong doubles minus two, 2 loops, 20 ms and 60 ms frames.
    let t = Timing { ping_pong: true, loops: 2, ..Default::default() };
    let o2 = ExportOptions { video: Some(&ff), timing: t, ..Default::default() };
    let webm_bytes = export_with(p, Format::Webm, &o2).unwrap();
    let webm = probe(&webm_bytes, "webm");
    assert_eq!(webm["codec_name"], "vp9");
    assert_eq!(webm["alpha_mode"], "1", "VP9 alpha is stored");
    assert_eq!(webm["nb_read_frames"], (2 * (24 + 22)).to_string());
    assert!((webm["duration"].parse::<f64>().unwrap() - 2.0 * 46.0 * 0.08).abs() < 0.02, "{webm:?}");

    // The alpha decodes: a corner (background) is transparent and the text is opaque.
    let path = std::env::temp_dir().join(format!("wakey-alpha-{}.webm", std::process::id()));
    std::fs::write(&path, &webm_bytes).unwrap();
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-c:v", "libvpx-vp9", "-i"])
        .arg(&path)
        .args(["-frames:v", "1", "-f", "rawvideo", "-pix_fmt", "rgba", "pipe:1"])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&path);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ew = w + w % 2;
    let rgba = out.stdout;
    assert_eq!(rgba.len() as u32, ew * (h + h % 2) * 4);
    assert_eq!(rgba[3], 0, "the corner is transparent");
    let opaque_truth = plain[0].data.chunks(4).filter(|p| p[3] == 255).count();
    let opaque = rgba.chunks(4).filter(|p| p[3] > 250).count();
    let ratio = opaque as f64 / opaque_truth as f64;
    assert!((0.9..1.1).contains(&ratio), "opaque pixels {opaque} vs {opaque_truth}");

    // Composition in a video.
    let frames = wakey::gif_frames(gif);
    let o3 = ExportOptions {
        video: Some(&ff),
        compose: Some(Composition { side: Side::Top, frames: &frames, gap: 0 }),
        ..Default::default()
    };
    let c = probe(&export_with(p, Format::Mp4, &o3).unwrap(), "mp4");
    assert_eq!(c["width"].parse::<u32>().unwrap(), w + w % 2);
    assert!(c["height"].parse::<u32>().unwrap() > h + w / 2);
}

/// Gunzips a `.tgs` with flate2.
fn gunzip(bytes: &[u8]) -> String {
    use std::io::Read;
    let mut json = String::new();
    flate2::read::GzDecoder::new(bytes).read_to_string(&mut json).unwrap();
    json
}

#[test]
fn tgs_is_gzipped_lottie_on_a_transparent_512_canvas() {
    // The project has a white background: the Lottie export draws it as a solid layer, the
    // .tgs leaves it out (Telegram refuses solids).
    let (p, _) = project(false);
    let bytes = export_with(p, Format::Tgs, &ExportOptions::default()).unwrap();
    assert_eq!(&bytes[..2], [0x1f, 0x8b], "gzip magic");
    let json = gunzip(&bytes);
    let doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!((doc["tgs"].as_u64(), doc["w"].as_u64(), doc["h"].as_u64()), (Some(1), Some(512), Some(512)));
    assert_eq!(doc["fr"].as_f64(), Some(60.0));
    let layers = doc["layers"].as_array().unwrap();
    assert!(layers.iter().all(|l| l["ty"] == 4), "shape layers only");
    // 24 frames of 80 ms at 60 fps.
    assert_eq!(doc["op"].as_f64().unwrap() - doc["ip"].as_f64().unwrap(), 24.0 * 80.0 * 60.0 / 1000.0);
    // Every "ty" is the first key of its object (rlottie reads it first).
    assert!(json.matches("\"ty\":").count() > layers.len());
    assert_eq!(json.matches("\"ty\":").count(), json.matches("{\"ty\":").count());
    let lottie = export_with(p, Format::Lottie, &ExportOptions::default()).unwrap();
    let lottie: serde_json::Value = serde_json::from_slice(&lottie).unwrap();
    assert!(lottie["layers"].as_array().unwrap().iter().any(|l| l["ty"] == 1), "the Lottie keeps its background");
    assert_eq!(Format::from_path(std::path::Path::new("x.tgs")).unwrap(), Format::Tgs);
}

#[test]
fn interpolate_moves_svg_and_lottie_between_frames() {
    let (p, _) = project(true);
    let held = ExportOptions::default();
    let smooth = ExportOptions { interpolate: true, ..Default::default() };
    let svg = |o| String::from_utf8(export_with(p, Format::Svg, o).unwrap()).unwrap();
    let (a, b) = (svg(&held), svg(&smooth));
    assert!(a.contains("calcMode=\"discrete\"") && !a.contains("calcMode=\"linear\""));
    assert!(b.contains("calcMode=\"linear\"") && !b.contains("calcMode=\"discrete\""));
    let css = String::from_utf8(export_with(p, Format::SvgCss, &smooth).unwrap()).unwrap();
    assert!(css.contains("linear"), "CSS keyframes are linear");
    let lottie =
        |o| -> serde_json::Value { serde_json::from_slice(&export_with(p, Format::Lottie, o).unwrap()).unwrap() };
    let (a, b) = (lottie(&held), lottie(&smooth));
    let (ka, kb) = (moving_paths(&a), moving_paths(&b));
    assert!(!ka.is_empty() && ka.len() == kb.len(), "{} and {} moving paths", ka.len(), kb.len());
    for (ka, kb) in ka.iter().zip(&kb) {
        assert!(ka.iter().all(|k| k["h"] == 1), "held: hold keyframes");
        assert!(kb.iter().all(|k| k["h"] != 1), "interpolated: no hold keyframes");
        assert_eq!(kb.len(), ka.len() + 1, "one more keyframe closes the loop");
        assert_eq!(kb.last().unwrap()["s"], kb[0]["s"], "the loop ends on the first frame's shape");
    }
    assert_eq!(b["fr"].as_f64(), Some(60.0));
    let tgs: serde_json::Value = serde_json::from_str(&gunzip(&export_with(p, Format::Tgs, &smooth).unwrap())).unwrap();
    assert!(moving_paths(&tgs).iter().flatten().all(|k| k["h"] != 1));
}

/// The keyframes of every animated path (`sh` with `ks.a` 1) in a Lottie document, in groups too.
fn moving_paths(doc: &serde_json::Value) -> Vec<Vec<serde_json::Value>> {
    fn walk(items: &[serde_json::Value], out: &mut Vec<Vec<serde_json::Value>>) {
        for it in items {
            if it["ty"] == "sh" && it["ks"]["a"] == 1 {
                out.push(it["ks"]["k"].as_array().unwrap().clone());
            }
            if let Some(inner) = it["it"].as_array() {
                walk(inner, out);
            }
        }
    }
    let mut out = Vec::new();
    for l in doc["layers"].as_array().unwrap() {
        walk(l["shapes"].as_array().map_or(&[][..], |v| v), &mut out);
    }
    out
}

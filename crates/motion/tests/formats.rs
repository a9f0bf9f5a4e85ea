//! Driving inputs beyond GIF: APNG and animated WebP made here, decoded back with full
//! compositing; corrupt and hostile files give typed errors, never panics; and the same
//! frames as GIF, APNG and WebP give the same key points.

use png::{BlendOp, DisposeOp};
use wakey_motion::{
    decode_animation, decode_gif, DecodeLimits, DecodedGif, Format, Frame, KeypointSource, MotionError, Tracker,
};

const RED: [u8; 4] = [255, 0, 0, 255];
const BLUE: [u8; 4] = [0, 0, 255, 255];
const CLEAR: [u8; 4] = [0, 0, 0, 0];

/// One APNG frame: its rectangle, RGBA pixels, delay (ms) and ops.
struct PngFrame {
    x: u32,
    y: u32,
    w: u32,
    h: u32,
    rgba: Vec<u8>,
    delay_ms: u16,
    blend: BlendOp,
    dispose: DisposeOp,
}

fn solid(w: u32, h: u32, c: [u8; 4]) -> Vec<u8> {
    c.repeat((w * h) as usize)
}

fn pf(x: u32, y: u32, w: u32, h: u32, c: [u8; 4], blend: BlendOp, dispose: DisposeOp) -> PngFrame {
    PngFrame { x, y, w, h, rgba: solid(w, h, c), delay_ms: 50, blend, dispose }
}

/// Encodes an APNG with the `png` crate; `default_image` adds a still image before the
/// animation that is not part of it.
fn apng(w: u32, h: u32, frames: &[PngFrame], default_image: Option<[u8; 4]>) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_animated(frames.len() as u32, 0).unwrap();
        if default_image.is_some() {
            enc.set_sep_def_img(true).unwrap();
        }
        let mut wr = enc.write_header().unwrap();
        if let Some(c) = default_image {
            wr.write_image_data(&solid(w, h, c)).unwrap();
        }
        for f in frames {
            wr.set_frame_dimension(f.w, f.h).unwrap();
            wr.set_frame_position(f.x, f.y).unwrap();
            wr.set_frame_delay(f.delay_ms, 1000).unwrap();
            wr.set_blend_op(f.blend).unwrap();
            wr.set_dispose_op(f.dispose).unwrap();
            wr.write_image_data(&f.rgba).unwrap();
        }
        wr.finish().unwrap();
    }
    out
}

fn px(g: &DecodedGif, f: usize, x: u32, y: u32) -> [u8; 4] {
    g.pixel(f, x, y).unwrap()
}

fn limits() -> DecodeLimits {
    DecodeLimits::default()
}

#[test]
fn formats_are_told_by_magic_bytes() {
    assert_eq!(Format::detect(b"GIF89a...."), Some(Format::Gif));
    assert_eq!(Format::detect(b"\x89PNG\r\n\x1a\n...."), Some(Format::Png));
    assert_eq!(Format::detect(b"RIFF\0\0\0\0WEBPVP8L"), Some(Format::WebP));
    assert_eq!(Format::detect(b"\0\0\0\x20ftypisom"), Some(Format::Mp4));
    assert_eq!(Format::detect(&[0x1A, 0x45, 0xDF, 0xA3, 0x9F]), Some(Format::WebM));
    assert_eq!(Format::detect(b"RIFF\0\0\0\0WAVE"), None);
    assert_eq!(Format::detect(b""), None);
    // The name does not matter: the bytes do.
    assert!(matches!(decode_animation(b"hello", &limits()), Err(MotionError::UnknownFormat(_))));
    assert!(
        matches!(decode_animation(&[0xFF, 0xD8, 0xFF, 0xE0], &limits()), Err(MotionError::UnknownFormat(m)) if m.contains("JPEG"))
    );
    assert_eq!(
        decode_animation(b"\0\0\0\x20ftypisom\0\0\0\0", &limits()),
        Err(MotionError::NeedsVideoDecoder(Format::Mp4))
    );
}

#[test]
fn apng_blend_and_dispose_ops_composite_as_specified() {
    let half = [0, 0, 255, 128];
    let frames = [
        pf(0, 0, 4, 4, RED, BlendOp::Source, DisposeOp::None),
        // Half-transparent blue OVER red, then cleared to transparent.
        pf(1, 1, 2, 2, half, BlendOp::Over, DisposeOp::Background),
        // Opaque blue in the corner, then undone.
        pf(0, 0, 1, 1, BLUE, BlendOp::Source, DisposeOp::Previous),
        // SOURCE copies transparency in; OVER of a transparent pixel changes nothing.
        pf(3, 3, 1, 1, CLEAR, BlendOp::Source, DisposeOp::None),
        pf(0, 3, 1, 1, CLEAR, BlendOp::Over, DisposeOp::None),
    ];
    let g = decode_animation(&apng(4, 4, &frames, None), &limits()).unwrap();
    assert_eq!((g.width, g.height, g.frames.len()), (4, 4, 5));
    assert!(g.frames.iter().all(|f| f.delay_ms == 50));
    assert_eq!(px(&g, 0, 2, 2), RED);
    // (255, 0, 0) under (0, 0, 255) at alpha 128/255.
    let mixed = px(&g, 1, 1, 1);
    assert_eq!(mixed[3], 255);
    assert!((i32::from(mixed[0]) - 127).abs() <= 1 && (i32::from(mixed[2]) - 128).abs() <= 1, "{mixed:?}");
    assert_eq!(px(&g, 1, 0, 0), RED);
    // Frame 2: frame 1's region was disposed to the background.
    assert_eq!(px(&g, 2, 1, 1), CLEAR);
    assert_eq!(px(&g, 2, 0, 0), BLUE);
    assert_eq!(px(&g, 2, 3, 0), RED);
    // Frame 3: frame 2 was disposed to the previous canvas (red corner back).
    assert_eq!(px(&g, 3, 0, 0), RED);
    assert_eq!(px(&g, 3, 3, 3), CLEAR);
    assert_eq!(px(&g, 4, 0, 3), RED);
    assert_eq!(px(&g, 4, 3, 3), CLEAR);
}

#[test]
fn apng_default_image_outside_the_animation_is_skipped() {
    let frames = [pf(0, 0, 3, 2, RED, BlendOp::Source, DisposeOp::None)];
    let g = decode_animation(&apng(3, 2, &frames, Some(BLUE)), &limits()).unwrap();
    assert_eq!(g.frames.len(), 1);
    assert_eq!(px(&g, 0, 1, 1), RED);
}

#[test]
fn still_png_of_any_colour_type_is_one_frame() {
    // A 2×2 grey + alpha PNG and a 16-bit RGB PNG.
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, 2, 2);
        enc.set_color(png::ColorType::GrayscaleAlpha);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(&[10, 255, 20, 0, 30, 128, 40, 255]).unwrap();
    }
    let g = decode_animation(&out, &limits()).unwrap();
    assert_eq!(g.frames.len(), 1);
    assert_eq!(px(&g, 0, 0, 0), [10, 10, 10, 255]);
    assert_eq!(px(&g, 0, 1, 0), [20, 20, 20, 0]);
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, 1, 1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(&[0xAB, 0x00, 0x12, 0x34, 0xFF, 0xFF]).unwrap();
    }
    assert_eq!(px(&decode_animation(&out, &limits()).unwrap(), 0, 0, 0), [0xAB, 0x12, 0xFF, 255]);
}

#[test]
fn apng_delays_follow_the_fraction_and_tiny_ones_become_100ms() {
    let mut frames = vec![pf(0, 0, 2, 2, RED, BlendOp::Source, DisposeOp::None)];
    frames.push(PngFrame { delay_ms: 0, ..pf(0, 0, 2, 2, BLUE, BlendOp::Source, DisposeOp::None) });
    frames.push(PngFrame { delay_ms: 250, ..pf(0, 0, 2, 2, RED, BlendOp::Source, DisposeOp::None) });
    let g = decode_animation(&apng(2, 2, &frames, None), &limits()).unwrap();
    assert_eq!(g.frames.iter().map(|f| f.delay_ms).collect::<Vec<_>>(), [50, 100, 250]);
}

/// The VP8L payload of a lossless still WebP from `image-webp`'s encoder.
fn vp8l(w: u32, h: u32, rgba: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    image_webp::WebPEncoder::new(&mut out).encode(rgba, w, h, image_webp::ColorType::Rgba8).unwrap();
    assert_eq!(&out[12..16], b"VP8L");
    let len = u32::from_le_bytes([out[16], out[17], out[18], out[19]]) as usize;
    out[20..20 + len].to_vec()
}

fn chunk(tag: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut c = tag.to_vec();
    c.extend((data.len() as u32).to_le_bytes());
    c.extend(data);
    if data.len() % 2 == 1 {
        c.push(0);
    }
    c
}

fn u24(v: u32) -> [u8; 3] {
    [v as u8, (v >> 8) as u8, (v >> 16) as u8]
}

/// One ANMF frame: offset (even), size, colour, duration (ms), blend, dispose to background.
struct WebpFrame {
    x: u32,
    y: u32,
    w: u32,
    h: u32,
    c: [u8; 4],
    ms: u32,
    blend: bool,
    dispose: bool,
}

fn wf(x: u32, y: u32, w: u32, h: u32, c: [u8; 4], blend: bool, dispose: bool) -> WebpFrame {
    WebpFrame { x, y, w, h, c, ms: 70, blend, dispose }
}

/// An animated WebP container (VP8X, ANIM, ANMF with VP8L frames), as the format specifies.
fn animated_webp(w: u32, h: u32, frames: &[WebpFrame]) -> Vec<u8> {
    let mut vp8x = vec![0x10 | 0x02, 0, 0, 0];
    vp8x.extend(u24(w - 1));
    vp8x.extend(u24(h - 1));
    let mut body = b"WEBP".to_vec();
    body.extend(chunk(b"VP8X", &vp8x));
    // A white background hint, which players ignore: the canvas starts transparent.
    body.extend(chunk(b"ANIM", &[255, 255, 255, 255, 0, 0]));
    for f in frames {
        let mut a = Vec::new();
        a.extend(u24(f.x / 2));
        a.extend(u24(f.y / 2));
        a.extend(u24(f.w - 1));
        a.extend(u24(f.h - 1));
        a.extend(u24(f.ms));
        a.push(if f.blend { 0 } else { 2 } | u8::from(f.dispose));
        a.extend(chunk(b"VP8L", &vp8l(f.w, f.h, &solid(f.w, f.h, f.c))));
        body.extend(chunk(b"ANMF", &a));
    }
    let mut out = b"RIFF".to_vec();
    out.extend((body.len() as u32).to_le_bytes());
    out.extend(body);
    out
}

#[test]
fn animated_webp_blends_disposes_and_keeps_delays() {
    let half = [0, 0, 255, 128];
    let frames = [
        wf(0, 0, 6, 4, RED, false, false),
        wf(2, 2, 2, 2, half, true, true),
        wf(0, 0, 2, 2, BLUE, false, false),
        WebpFrame { ms: 5, ..wf(4, 0, 2, 2, CLEAR, false, false) },
    ];
    let g = decode_animation(&animated_webp(6, 4, &frames), &limits()).unwrap();
    assert_eq!((g.width, g.height, g.frames.len()), (6, 4, 4));
    assert_eq!(g.frames.iter().map(|f| f.delay_ms).collect::<Vec<_>>(), [70, 70, 70, 100]);
    assert_eq!(px(&g, 0, 5, 3), RED);
    let mixed = px(&g, 1, 2, 2);
    assert!((i32::from(mixed[0]) - 127).abs() <= 1 && (i32::from(mixed[2]) - 128).abs() <= 1, "{mixed:?}");
    // Frame 1 was disposed to (transparent) background before frame 2 was drawn.
    assert_eq!(px(&g, 2, 2, 2), CLEAR);
    assert_eq!(px(&g, 2, 0, 0), BLUE);
    assert_eq!(px(&g, 2, 5, 3), RED);
    // No blending: the transparent frame replaces what was there.
    assert_eq!(px(&g, 3, 4, 0), CLEAR);
    assert_eq!(px(&g, 3, 0, 0), BLUE);
}

#[test]
fn still_webp_is_one_frame() {
    let rgba: Vec<u8> = (0..12).flat_map(|i| [i * 20, 100, 255 - i * 20, 255]).collect();
    let mut out = Vec::new();
    image_webp::WebPEncoder::new(&mut out).encode(&rgba, 4, 3, image_webp::ColorType::Rgba8).unwrap();
    let g = decode_animation(&out, &limits()).unwrap();
    assert_eq!((g.width, g.height, g.frames.len()), (4, 3, 1));
    assert_eq!(g.frames[0].rgba, rgba);
}

/// Every prefix and some damaged copies give an error or a decode, never a panic; the
/// errors of a cut file are typed as corrupt input.
fn never_panics(bytes: &[u8], format: Format) {
    for cut in (0..bytes.len()).step_by(1.max(bytes.len() / 300)) {
        match decode_animation(&bytes[..cut], &limits()) {
            Ok(g) => assert!(g.frames.iter().all(|f| f.rgba.len() == (g.width * g.height * 4) as usize)),
            Err(MotionError::CorruptInput { format: f, .. }) => assert_eq!(f, format),
            Err(MotionError::UnknownFormat(_) | MotionError::NoFramesIn(_) | MotionError::LimitExceeded { .. }) => {}
            Err(e) => panic!("cut at {cut}: unexpected {e:?}"),
        }
    }
    let mut s = 0x1234_5678u32;
    for _ in 0..300 {
        let mut b = bytes.to_vec();
        for _ in 0..4 {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            let i = 8 + s as usize % (b.len() - 8);
            b[i] = (s >> 24) as u8;
        }
        let _ = decode_animation(&b, &limits());
    }
}

#[test]
fn truncated_and_damaged_files_never_panic() {
    let frames = [
        pf(0, 0, 16, 16, RED, BlendOp::Source, DisposeOp::None),
        pf(2, 2, 8, 8, BLUE, BlendOp::Over, DisposeOp::Previous),
    ];
    let a = apng(16, 16, &frames, None);
    never_panics(&a, Format::Png);
    let w = animated_webp(16, 16, &[wf(0, 0, 16, 16, RED, false, false), wf(2, 2, 8, 8, BLUE, true, true)]);
    never_panics(&w, Format::WebP);
    // A cut file says so.
    let e = decode_animation(&a[..a.len() - 30], &limits()).unwrap_err();
    assert!(e.to_string().contains("PNG is corrupt or truncated"), "{e}");
    let e = decode_animation(&w[..w.len() - 30], &limits()).unwrap_err();
    assert!(e.to_string().contains("WebP is corrupt or truncated"), "{e}");
}

/// Rewrites a PNG chunk's data and fixes its CRC.
fn patch_chunk(png: &mut [u8], tag: &[u8; 4], data_offset: usize, bytes: &[u8]) {
    let mut i = 8;
    while i + 8 <= png.len() {
        let len = u32::from_be_bytes([png[i], png[i + 1], png[i + 2], png[i + 3]]) as usize;
        if &png[i + 4..i + 8] == tag {
            png[i + 8 + data_offset..i + 8 + data_offset + bytes.len()].copy_from_slice(bytes);
            let crc = crc32(&png[i + 4..i + 8 + len]);
            png[i + 8 + len..i + 12 + len].copy_from_slice(&crc.to_be_bytes());
            return;
        }
        i += 12 + len;
    }
    panic!("no {tag:?} chunk");
}

fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

#[test]
fn hostile_pngs_are_refused_with_clear_errors() {
    let frames =
        [pf(0, 0, 8, 8, RED, BlendOp::Source, DisposeOp::None), pf(0, 0, 8, 8, BLUE, BlendOp::Source, DisposeOp::None)];
    let good = apng(8, 8, &frames, None);
    // Huge dimensions in the header: refused before any allocation.
    let mut huge = good.clone();
    patch_chunk(&mut huge, b"IHDR", 0, &[0, 1, 0, 0, 0, 1, 0, 0]);
    assert!(matches!(
        decode_animation(&huge, &limits()),
        Err(MotionError::LimitExceeded { limit: "width", value: 65536, .. })
    ));
    // Zero frames in acTL, which the APNG specification forbids: the `png` crate then drops
    // the animation and the file is read as the still image its IDAT holds (as browsers show
    // a broken APNG), or it is an error; never an empty animation.
    let mut zero = good.clone();
    patch_chunk(&mut zero, b"acTL", 0, &[0, 0, 0, 0]);
    match decode_animation(&zero, &limits()) {
        Ok(g) => assert_eq!((g.frames.len(), px(&g, 0, 3, 3)), (1, RED)),
        Err(e) => {
            assert!(matches!(e, MotionError::CorruptInput { .. } | MotionError::NoFramesIn(Format::Png)), "{e:?}");
        }
    }
    // A million frames promised: the frame limit, before decoding them.
    let mut many = good.clone();
    patch_chunk(&mut many, b"acTL", 0, &1_000_000u32.to_be_bytes());
    assert!(matches!(decode_animation(&many, &limits()), Err(MotionError::LimitExceeded { limit: "frame count", .. })));
    // A frame larger than the canvas (fcTL width 9 of 8).
    let mut wide = good.clone();
    patch_chunk(&mut wide, b"fcTL", 4, &9u32.to_be_bytes());
    assert!(matches!(decode_animation(&wide, &limits()), Err(MotionError::CorruptInput { format: Format::Png, .. })));
    // Bad chunk order: IHDR not first.
    let mut order = good[..8].to_vec();
    let ihdr_len = 25;
    order.extend(&good[8 + ihdr_len..8 + ihdr_len + 20]);
    order.extend(&good[8..]);
    assert!(matches!(decode_animation(&order, &limits()), Err(MotionError::CorruptInput { format: Format::Png, .. })));
    // The frame and pixel limits of the GIF decoder hold here too.
    let tight = DecodeLimits { max_frames: 1, ..limits() };
    assert!(matches!(decode_animation(&good, &tight), Err(MotionError::LimitExceeded { limit: "frame count", .. })));
    let tight = DecodeLimits { max_total_pixels: 100, ..limits() };
    assert!(matches!(decode_animation(&good, &tight), Err(MotionError::LimitExceeded { limit: "total pixels", .. })));
}

#[test]
fn hostile_webps_are_refused_with_clear_errors() {
    let good = animated_webp(8, 8, &[wf(0, 0, 8, 8, RED, false, false), wf(0, 0, 8, 8, BLUE, false, false)]);
    // A 16-million-pixel-wide canvas in VP8X (offset 12 + 8 header + 4 flags).
    let mut huge = good.clone();
    huge[24..27].copy_from_slice(&u24(0xFF_FFFF));
    assert!(matches!(decode_animation(&huge, &limits()), Err(MotionError::LimitExceeded { limit: "width", .. })));
    // A frame that sticks out of the canvas.
    let out = animated_webp(8, 8, &[wf(4, 4, 8, 8, RED, false, false)]);
    assert!(matches!(decode_animation(&out, &limits()), Err(MotionError::CorruptInput { format: Format::WebP, .. })));
    // Animation flag set, no frames.
    let mut empty = b"RIFF".to_vec();
    let mut vp8x = vec![0x02, 0, 0, 0];
    vp8x.extend(u24(7));
    vp8x.extend(u24(7));
    let mut body = b"WEBP".to_vec();
    body.extend(chunk(b"VP8X", &vp8x));
    body.extend(chunk(b"ANIM", &[0, 0, 0, 0, 0, 0]));
    empty.extend((body.len() as u32).to_le_bytes());
    empty.extend(body);
    assert!(decode_animation(&empty, &limits()).is_err());
    let tight = DecodeLimits { max_frames: 1, ..limits() };
    assert!(matches!(decode_animation(&good, &tight), Err(MotionError::LimitExceeded { limit: "frame count", .. })));
}

fn synth_gif(name: &str) -> DecodedGif {
    let s = wakey_synth::family(name).unwrap();
    DecodedGif {
        width: s.width,
        height: s.height,
        frames: s.frames.into_iter().map(|f| Frame { rgba: f.rgba, delay_ms: f.delay_ms }).collect(),
    }
}

/// The same frames as APNG, animated WebP and GIF give the same animation and key points.
#[test]
fn the_same_character_in_every_format_gives_the_same_key_points() {
    let gif = synth_gif("limbs");
    let (w, h) = (gif.width, gif.height);
    let frames: Vec<PngFrame> = gif
        .frames
        .iter()
        .map(|f| PngFrame {
            x: 0,
            y: 0,
            w,
            h,
            rgba: f.rgba.clone(),
            delay_ms: f.delay_ms as u16,
            blend: BlendOp::Source,
            dispose: DisposeOp::None,
        })
        .collect();
    let from_png = decode_animation(&apng(w, h, &frames, None), &limits()).unwrap();
    assert_eq!(from_png, gif, "APNG is lossless");
    let mut body = b"WEBP".to_vec();
    let mut vp8x = vec![0x12, 0, 0, 0];
    vp8x.extend(u24(w - 1));
    vp8x.extend(u24(h - 1));
    body.extend(chunk(b"VP8X", &vp8x));
    body.extend(chunk(b"ANIM", &[0, 0, 0, 0, 0, 0]));
    for f in &gif.frames {
        let mut a = Vec::new();
        a.extend(u24(0));
        a.extend(u24(0));
        a.extend(u24(w - 1));
        a.extend(u24(h - 1));
        a.extend(u24(f.delay_ms));
        a.push(2);
        a.extend(chunk(b"VP8L", &vp8l(w, h, &f.rgba)));
        body.extend(chunk(b"ANMF", &a));
    }
    let mut webp = b"RIFF".to_vec();
    webp.extend((body.len() as u32).to_le_bytes());
    webp.extend(body);
    let from_webp = decode_animation(&webp, &limits()).unwrap();
    assert_eq!(from_webp, gif, "lossless WebP is lossless");
    let tracks = Tracker::default().keypoints(&gif).unwrap();
    assert_eq!(Tracker::default().keypoints(&from_webp).unwrap(), tracks);
    // GIF quantises colours (the synthetic characters have few), so it is compared by key
    // points, to within a pixel.
    let gif_bytes = encode_gif(&gif);
    let from_gif = decode_animation(&gif_bytes, &limits()).unwrap();
    assert_eq!(from_gif, decode_gif(&gif_bytes, &limits()).unwrap());
    let t_gif = Tracker::default().keypoints(&from_gif).unwrap();
    let worst = t_gif
        .frames
        .iter()
        .flatten()
        .zip(tracks.frames.iter().flatten())
        .map(|(a, b)| (*a - *b).hypot())
        .fold(0.0, f64::max);
    assert!(worst <= 1.0, "GIF key points differ by {worst} px");
}

fn encode_gif(g: &DecodedGif) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, g.width as u16, g.height as u16, &[]).unwrap();
        for f in &g.frames {
            let mut rgba = f.rgba.clone();
            let mut fr = gif::Frame::from_rgba_speed(g.width as u16, g.height as u16, &mut rgba, 10);
            fr.delay = (f.delay_ms / 10) as u16;
            enc.write_frame(&fr).unwrap();
        }
    }
    out
}

/// Files from other encoders (ffmpeg's APNG muxer and libwebp's animation encoder, kept as
/// fuzz seeds): both hold the same lossless frames, so they must decode to the same pixels.
#[test]
fn apng_and_webp_from_other_encoders_decode_alike() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/animation_decode");
    let read = |name: &str| decode_animation(&std::fs::read(dir.join(name)).unwrap(), &limits()).unwrap();
    let (a, w) = (read("testsrc-16x12-3f.apng"), read("testsrc-16x12-3f.webp"));
    assert_eq!((a.width, a.height, a.frames.len()), (16, 12, 3));
    assert_eq!(a.frames.iter().map(|f| f.delay_ms).collect::<Vec<_>>(), [200, 200, 200]);
    assert_eq!(w.frames.iter().map(|f| f.delay_ms).collect::<Vec<_>>(), [200, 200, 200]);
    assert_eq!(a, w);
    assert_ne!(a.frames[0], a.frames[1], "the test pattern moves");
}

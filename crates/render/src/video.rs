//! Video output (MP4/H.264, WebM/VP9 with alpha), the pure half: frames are prepared here
//! (constant frame rate, even size, alpha flattened for H.264) and handed to a
//! [`VideoEncoder`], which the caller implements with a real encoder (the `wakey` facade runs
//! an `ffmpeg` subprocess). Nothing here does I/O.

use crate::{check_frames, RenderError, Rgba};

/// The highest frame rate an exact per-frame timing may need; above it, frames are resampled.
pub const MAX_VIDEO_FPS: u32 = 60;
/// The most video frames one encode may send (frame duplication included).
pub const MAX_VIDEO_FRAMES: usize = 100_000;

/// The video codecs Wakey writes, each in its container.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoCodec {
    /// H.264 in MP4, yuv420p: no alpha, so frames are flattened on the matte.
    H264,
    /// VP9 in WebM, yuva420p: keeps alpha.
    Vp9,
}

impl VideoCodec {
    /// Whether the codec keeps transparency (VP9 only).
    pub fn has_alpha(self) -> bool {
        self == VideoCodec::Vp9
    }
}

/// What a [`VideoEncoder`] gets: distinct frames, all `width`×`height` RGBA (both even), and the
/// order to send them in at a constant `fps_num / fps_den` frames a second.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoInput {
    /// The codec to encode with.
    pub codec: VideoCodec,
    /// Frame width, in pixels (even).
    pub width: u32,
    /// Frame height, in pixels (even).
    pub height: u32,
    /// Frame rate numerator: the rate is `fps_num / fps_den` frames a second.
    pub fps_num: u32,
    /// Frame rate denominator (at least 1).
    pub fps_den: u32,
    /// The distinct frames, each sent as often as `order` says.
    pub frames: Vec<Rgba>,
    /// `order[k]` is the frame shown as video frame k.
    pub order: Vec<usize>,
}

impl VideoInput {
    /// Duration in ms.
    pub fn duration_ms(&self) -> f64 {
        self.order.len() as f64 * 1000.0 * self.fps_den as f64 / self.fps_num as f64
    }
}

/// Something that turns prepared frames into a video file's bytes.
pub trait VideoEncoder {
    /// Encodes the frames in `order` at the input's constant rate, giving the file's bytes.
    fn encode(&self, input: &VideoInput) -> Result<Vec<u8>, RenderError>;

    /// [`encode`](Self::encode) at a constant-quality factor (CRF: lower is better and
    /// larger), which sticker presets search to meet a byte budget. An encoder without such a
    /// setting may ignore it (the default does), and the search then only changes the rate.
    fn encode_at_crf(&self, input: &VideoInput, crf: u8) -> Result<Vec<u8>, RenderError> {
        let _ = crf;
        self.encode(input)
    }
}

/// A constant-rate timeline for frames with these delays (ms, 0 plays as 100): the rate as a
/// fraction and, for each video frame, which source frame it shows.
///
/// When every delay is a multiple of their greatest common divisor g and 1000/g ≤ 60 fps, the
/// timing is exact: frame i is repeated `delay_i / g` times. Otherwise the animation is sampled
/// at 60 fps at tick centres, which keeps the total duration to within one tick.
pub fn constant_rate(delays_ms: &[u32]) -> Result<(u32, u32, Vec<usize>), RenderError> {
    if delays_ms.is_empty() {
        return Err(RenderError::NoFrames);
    }
    let delays: Vec<u64> = delays_ms.iter().map(|&d| if d == 0 { 100 } else { d as u64 }).collect();
    let g = delays.iter().fold(0u64, |a, &d| gcd(a, d));
    let total: u64 = delays.iter().sum();
    let (num, den, count) = if g * MAX_VIDEO_FPS as u64 >= 1000 {
        // rate = 1000 / g fps, as the fraction 1000/g reduced.
        let c = gcd(1000, g);
        ((1000 / c) as u32, (g / c) as u32, (total / g) as usize)
    } else {
        (MAX_VIDEO_FPS, 1, ((total as f64 * MAX_VIDEO_FPS as f64 / 1000.0).round() as usize).max(1))
    };
    if count > MAX_VIDEO_FRAMES {
        return Err(RenderError::Video(format!(
            "the video would have {count} frames; the limit is {MAX_VIDEO_FRAMES} (shorten the delays or use --fps)"
        )));
    }
    let tick = 1000.0 * den as f64 / num as f64;
    let mut order = Vec::with_capacity(count);
    let (mut i, mut end) = (0usize, delays[0]);
    for k in 0..count {
        let t = (k as f64 + 0.5) * tick;
        while (end as f64) <= t && i + 1 < delays.len() {
            i += 1;
            end += delays[i];
        }
        order.push(i);
    }
    Ok((num, den, order))
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Prepares frames for `codec`: a constant-rate order from the delays, repeated `loops` times
/// (0 and 1 both play once: a video file cannot loop by itself), the size padded to even
/// numbers (4:2:0 chroma needs it), and for H.264 alpha flattened onto `matte`.
pub fn prepare_video(
    frames: &[Rgba],
    delays_ms: &[u32],
    codec: VideoCodec,
    matte: [u8; 3],
    loops: u32,
) -> Result<VideoInput, RenderError> {
    let (w, h) = check_frames(frames, delays_ms)?;
    let (fps_num, fps_den, once) = constant_rate(delays_ms)?;
    let repeat = loops.max(1) as usize;
    if once.len().saturating_mul(repeat) > MAX_VIDEO_FRAMES {
        return Err(RenderError::Video(format!(
            "{repeat} loops of {} frames exceed the limit of {MAX_VIDEO_FRAMES} video frames",
            once.len()
        )));
    }
    let order: Vec<usize> = (0..repeat).flat_map(|_| once.iter().copied()).collect();
    let (ew, eh) = (w + w % 2, h + h % 2);
    let frames = frames
        .iter()
        .map(|f| {
            let mut out = Rgba::new(ew, eh);
            let edge = |x: u32, y: u32| f.pixel(x.min(w - 1), y.min(h - 1));
            for y in 0..eh {
                for x in 0..ew {
                    // The padding repeats the edge, so no seam of another colour appears.
                    let p = edge(x, y);
                    let p = if codec.has_alpha() { p } else { flatten(p, matte) };
                    let o = ((y * ew + x) * 4) as usize;
                    out.data[o..o + 4].copy_from_slice(&p);
                }
            }
            out
        })
        .collect();
    Ok(VideoInput { codec, width: ew, height: eh, fps_num, fps_den, frames, order })
}

fn flatten(p: [u8; 4], m: [u8; 3]) -> [u8; 4] {
    let a = p[3] as u32;
    let c = |k: usize| ((p[k] as u32 * a + m[k] as u32 * (255 - a) + 127) / 255) as u8;
    [c(0), c(1), c(2), 255]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_rates_repeat_frames() {
        let (n, d, order) = constant_rate(&[80, 160, 80]).unwrap();
        assert_eq!((n, d), (25, 2), "gcd 80 ms = 12.5 fps");
        assert_eq!(order, [0, 1, 1, 2]);
        let (n, d, order) = constant_rate(&[100, 0, 300]).unwrap();
        assert_eq!((n, d), (10, 1));
        assert_eq!(order, [0, 1, 2, 2, 2]);
        let (n, d, order) = constant_rate(&[2000]).unwrap();
        assert_eq!((n, d, order.len()), (1, 2, 1), "one frame every 2 s");
        let (n, d, order) = constant_rate(&[50, 20]).unwrap();
        assert_eq!((n, d), (60, 1), "gcd 10 ms would be 100 fps: resampled");
        assert_eq!(order, [0, 0, 0, 1]);
    }

    #[test]
    fn awkward_delays_resample_at_60() {
        let (n, d, order) = constant_rate(&[33, 34, 33]).unwrap();
        assert_eq!((n, d), (60, 1));
        assert_eq!(order, [0, 0, 1, 1, 2, 2]);
        assert!(constant_rate(&[]).is_err());
        assert!(constant_rate(&[16_000_000, 1]).is_err(), "too many frames");
    }

    #[test]
    fn frames_are_padded_and_flattened() {
        let f = Rgba { width: 3, height: 1, data: vec![255, 0, 0, 255, 0, 0, 255, 0, 0, 255, 0, 128] };
        let v = prepare_video(std::slice::from_ref(&f), &[100], VideoCodec::H264, [255, 255, 255], 3).unwrap();
        assert_eq!((v.width, v.height), (4, 2));
        assert_eq!(v.order, [0, 0, 0]);
        let p = v.frames[0].pixel(1, 0);
        assert_eq!(p, [255, 255, 255, 255], "transparent on white");
        assert_eq!(v.frames[0].pixel(2, 0), [127, 255, 127, 255]);
        assert_eq!(v.frames[0].pixel(3, 1), v.frames[0].pixel(2, 0), "edge repeated");
        let v = prepare_video(&[f], &[100], VideoCodec::Vp9, [0; 3], 0).unwrap();
        assert_eq!(v.frames[0].pixel(1, 0)[3], 0, "VP9 keeps alpha");
        assert_eq!(v.duration_ms(), 100.0);
    }
}

//! The pure half of video input: what a prober says about a video stream, and raw RGBA
//! frames turned into a [`DecodedGif`] with display times. Running a decoder program is
//! elsewhere (the `ffmpeg` feature's `FfmpegDecoder`), so this part is tested without one.

use serde_json::Value;

use super::{check_canvas, check_frames, DecodeLimits, DecodedGif, Format, Frame};
use crate::MotionError;

/// The facts about a video's first video stream that decoding needs.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoInfo {
    /// Frame width, in pixels.
    pub width: u32,
    /// Frame height, in pixels.
    pub height: u32,
    /// Codec name as ffprobe gives it (`vp9`, `h264`, ...).
    pub codec: String,
    /// Whether a WebM stream says it carries alpha (`alpha_mode` 1): VP9 alpha is decoded
    /// only by libvpx.
    pub alpha: bool,
    /// Presentation times of the stream's packets in ms, in file order.
    pub pts_ms: Vec<f64>,
    /// Duration of one frame from the average frame rate, ms (when the stream gives one).
    pub frame_ms: Option<f64>,
}

/// Reads `ffprobe -of json` output with `stream=width,height,codec_name,avg_frame_rate`,
/// `stream_tags=alpha_mode` and `packet=pts_time` entries.
pub fn parse_probe(json: &str, format: Format) -> Result<VideoInfo, MotionError> {
    let corrupt = |d: &str| MotionError::CorruptInput { format, detail: d.into() };
    let v: Value = serde_json::from_str(json).map_err(|_| corrupt("the prober's answer is not JSON"))?;
    let stream = v["streams"].get(0).ok_or_else(|| corrupt("it holds no video stream"))?;
    let dim = |k: &str| stream[k].as_u64().and_then(|d| u32::try_from(d).ok());
    let (width, height) = match (dim("width"), dim("height")) {
        (Some(w), Some(h)) => (w, h),
        _ => return Err(corrupt("its video stream has no size")),
    };
    let codec = stream["codec_name"].as_str().unwrap_or("").to_string();
    let alpha = stream["tags"]["alpha_mode"].as_str().or_else(|| stream["tags"]["ALPHA_MODE"].as_str()) == Some("1");
    let frame_ms = stream["avg_frame_rate"].as_str().and_then(rate_ms);
    let pts_ms: Vec<f64> = v["packets"]
        .as_array()
        .map(|ps| {
            ps.iter()
                .filter_map(|p| p["pts_time"].as_str()?.parse::<f64>().ok())
                .filter(|t| t.is_finite())
                .map(|t| t * 1000.0)
                .collect()
        })
        .unwrap_or_default();
    Ok(VideoInfo { width, height, codec, alpha, pts_ms, frame_ms })
}

/// `num/den` frames a second as ms a frame.
fn rate_ms(rate: &str) -> Option<f64> {
    let (n, d) = rate.split_once('/')?;
    let (n, d): (f64, f64) = (n.parse().ok()?, d.parse().ok()?);
    (n > 0.0 && d > 0.0).then(|| 1000.0 * d / n).filter(|ms| ms.is_finite())
}

/// Checks the probed size and frame count against `limits` before anything is decoded.
pub fn check_info(info: &VideoInfo, format: Format, limits: &DecodeLimits) -> Result<(), MotionError> {
    let screen = check_canvas(format, info.width, info.height, limits)?;
    if info.pts_ms.is_empty() {
        return Err(MotionError::NoFramesIn(format));
    }
    check_frames(info.pts_ms.len() as u64, screen, limits)
}

/// Splits raw RGBA frames (`width × height × 4` bytes each, in display order) into a
/// [`DecodedGif`]. Display times come from the sorted packet times when there is one per
/// frame (the last frame lasts as long as the one before it), otherwise from the frame rate
/// (25 fps when unknown).
pub fn frames_from_raw(
    raw: &[u8],
    info: &VideoInfo,
    format: Format,
    limits: &DecodeLimits,
) -> Result<DecodedGif, MotionError> {
    let screen = check_canvas(format, info.width, info.height, limits)?;
    let size = screen as usize * 4;
    if !raw.len().is_multiple_of(size) {
        return Err(MotionError::CorruptInput { format, detail: "the decoder gave a partial frame".into() });
    }
    let n = raw.len() / size;
    if n == 0 {
        return Err(MotionError::NoFramesIn(format));
    }
    check_frames(n as u64, screen, limits)?;
    let mut pts = info.pts_ms.clone();
    pts.sort_by(f64::total_cmp);
    let uniform = info.frame_ms.unwrap_or(40.0);
    let delays: Vec<u32> = if pts.len() == n && n > 1 {
        let mut d: Vec<f64> = pts.windows(2).map(|w| w[1] - w[0]).collect();
        d.push(*d.last().unwrap_or(&uniform));
        d.into_iter().map(|ms| if ms > 0.0 { ms } else { uniform }).map(to_ms).collect()
    } else {
        vec![to_ms(uniform); n]
    };
    let frames = raw.chunks_exact(size).zip(delays).map(|(f, delay_ms)| Frame { rgba: f.to_vec(), delay_ms }).collect();
    Ok(DecodedGif { width: info.width, height: info.height, frames })
}

fn to_ms(ms: f64) -> u32 {
    ms.round().clamp(1.0, f64::from(u32::MAX)) as u32
}

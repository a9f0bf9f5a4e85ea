//! MP4 and WebM through an `ffmpeg` subprocess: the [`VideoEncoder`] the CLI and the server
//! use. Frames arrive prepared by `wakey_render::prepare_video` (constant rate, even size);
//! this module only pipes them as raw RGBA into ffmpeg and reads the file back.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};

use wakey_render::preset::{Container, Measured};
use wakey_render::{RenderError, VideoCodec, VideoEncoder, VideoInput};

/// What to say when ffmpeg cannot be started.
pub const INSTALL_HINT: &str = "MP4 and WebM need ffmpeg, which was not found: install it with \
     `apt install ffmpeg` (Debian/Ubuntu), `brew install ffmpeg` (macOS) or from ffmpeg.org, \
     or set WAKEY_FFMPEG to its path";

/// Runs the `ffmpeg` program (or `$WAKEY_FFMPEG`).
#[derive(Debug, Clone)]
pub struct Ffmpeg {
    /// The ffmpeg program to run (`ffmpeg` on the PATH, or `$WAKEY_FFMPEG`).
    pub program: PathBuf,
    /// Constant-quality factor: H.264 CRF (0–51, default 18, visually lossless) and VP9 CRF
    /// (0–63, default 30).
    pub crf: Option<u8>,
}

impl Ffmpeg {
    /// Whether the program runs here (`ffmpeg -version` succeeds): what a server asks before
    /// it offers MP4 and WebM.
    pub fn available(&self) -> bool {
        Command::new(&self.program)
            .arg("-version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    }
}

impl Default for Ffmpeg {
    fn default() -> Self {
        Ffmpeg {
            program: std::env::var_os("WAKEY_FFMPEG").map(PathBuf::from).unwrap_or_else(|| "ffmpeg".into()),
            crf: None,
        }
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

impl Ffmpeg {
    /// The arguments for one encode (input on stdin, output to `out`).
    pub fn args(&self, v: &VideoInput, out: &str) -> Vec<String> {
        let mut a: Vec<String> = ["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba"]
            .map(String::from)
            .to_vec();
        a.extend([
            "-video_size".into(),
            format!("{}x{}", v.width, v.height),
            "-framerate".into(),
            format!("{}/{}", v.fps_num, v.fps_den),
            "-i".into(),
            "pipe:0".into(),
            "-an".into(),
        ]);
        // sRGB pixels to limited-range BT.709 YUV, tagged so players convert back correctly.
        let tags = ["-colorspace", "bt709", "-color_primaries", "bt709", "-color_trc", "bt709"];
        match v.codec {
            VideoCodec::H264 => {
                let crf = self.crf.unwrap_or(18).min(51).to_string();
                a.extend(["-vf", "scale=out_color_matrix=bt709:out_range=tv,format=yuv420p"].map(String::from));
                a.extend(["-c:v", "libx264", "-preset", "medium", "-tune", "animation", "-crf"].map(String::from));
                a.push(crf);
                a.extend(tags.map(String::from));
                a.extend(["-movflags", "+faststart", "-f", "mp4"].map(String::from));
            }
            VideoCodec::Vp9 => {
                let crf = self.crf.unwrap_or(30).min(63).to_string();
                a.extend(["-vf", "scale=out_color_matrix=bt709:out_range=tv,format=yuva420p"].map(String::from));
                a.extend(["-c:v", "libvpx-vp9", "-b:v", "0", "-crf"].map(String::from));
                a.push(crf);
                // Alt-ref frames and alpha do not mix in libvpx; row-mt uses every core.
                a.extend(
                    ["-auto-alt-ref", "0", "-deadline", "good", "-cpu-used", "4", "-row-mt", "1"].map(String::from),
                );
                a.extend(tags.map(String::from));
                a.extend(["-f", "webm"].map(String::from));
            }
        }
        a.push(out.into());
        a
    }
}

impl VideoEncoder for Ffmpeg {
    fn encode_at_crf(&self, v: &VideoInput, crf: u8) -> Result<Vec<u8>, RenderError> {
        Ffmpeg { crf: Some(crf), ..self.clone() }.encode(v)
    }

    fn encode(&self, v: &VideoInput) -> Result<Vec<u8>, RenderError> {
        let ext = if v.codec == VideoCodec::H264 { "mp4" } else { "webm" };
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let out = std::env::temp_dir().join(format!("wakey-{}-{n}.{ext}", std::process::id()));
        let result = self.run(v, &out);
        let bytes = result.and_then(|()| {
            std::fs::read(&out).map_err(|e| RenderError::Video(format!("cannot read ffmpeg's output: {e}")))
        });
        let _ = std::fs::remove_file(&out);
        bytes
    }
}

impl Ffmpeg {
    fn run(&self, v: &VideoInput, out: &std::path::Path) -> Result<(), RenderError> {
        let mut child = Command::new(&self.program)
            .args(self.args(v, &out.to_string_lossy()))
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => RenderError::Video(INSTALL_HINT.into()),
                _ => RenderError::Video(format!("cannot start {}: {e}", self.program.display())),
            })?;
        let mut stdin = child.stdin.take().expect("stdin is piped");
        // Write from a second thread while this one drains stderr, so neither pipe can fill
        // up and block the other side.
        let written = std::thread::scope(|s| {
            let writer = s.spawn(move || -> std::io::Result<()> {
                for &k in &v.order {
                    stdin.write_all(&v.frames[k].data)?;
                }
                Ok(())
            });
            let output = child.wait_with_output();
            (writer.join(), output)
        });
        let (write, output) = written;
        let output = output.map_err(|e| RenderError::Video(format!("ffmpeg did not finish: {e}")))?;
        if !output.status.success() {
            let err = String::from_utf8_lossy(&output.stderr);
            let tail: Vec<&str> = err.lines().rev().take(6).collect();
            let tail: Vec<&str> = tail.into_iter().rev().collect();
            return Err(RenderError::Video(format!("ffmpeg failed ({}): {}", output.status, tail.join(" | "))));
        }
        match write {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(RenderError::Video(format!("ffmpeg stopped reading the frames: {e}"))),
            Err(_) => Err(RenderError::Video("the frame writer panicked".into())),
        }
    }
}

/// What to say when ffprobe cannot be started.
pub const PROBE_HINT: &str = "checking a video sticker needs ffprobe (it comes with ffmpeg), which was \
     not found: install ffmpeg, or set WAKEY_FFPROBE to ffprobe's path";

/// Reads a video file back with `ffprobe` (or `$WAKEY_FFPROBE`): size, codec, rate, frame
/// count, duration and whether it has audio, for checking it against a sticker preset's rules.
pub fn probe(bytes: &[u8], container: Container) -> Result<Measured, RenderError> {
    let program: PathBuf = std::env::var_os("WAKEY_FFPROBE").map(PathBuf::from).unwrap_or_else(|| "ffprobe".into());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("wakey-probe-{}-{n}.{}", std::process::id(), container.name()));
    std::fs::write(&path, bytes).map_err(|e| RenderError::Video(format!("cannot write a file to probe: {e}")))?;
    let out = Command::new(&program)
        .args(["-v", "error", "-count_frames", "-show_entries"])
        .arg("stream=codec_type,codec_name,width,height,r_frame_rate,nb_read_frames:format=duration")
        .args(["-of", "json"])
        .arg(&path)
        .stdin(Stdio::null())
        .output();
    let _ = std::fs::remove_file(&path);
    let out = out.map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => RenderError::Video(PROBE_HINT.into()),
        _ => RenderError::Video(format!("cannot start {}: {e}", program.display())),
    })?;
    if !out.status.success() {
        return Err(RenderError::Video(format!(
            "ffprobe cannot read the {}: {}",
            container.name(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    parse_probe(&out.stdout, container, bytes.len() as u64)
}

/// [`probe`]'s reading of ffprobe's JSON.
fn parse_probe(json: &[u8], container: Container, bytes: u64) -> Result<Measured, RenderError> {
    let bad = |m: &str| RenderError::Video(format!("ffprobe's answer has {m}"));
    let doc: serde_json::Value = serde_json::from_slice(json).map_err(|_| bad("no JSON"))?;
    let streams = doc["streams"].as_array().ok_or_else(|| bad("no streams"))?;
    let video = streams.iter().find(|s| s["codec_type"] == "video").ok_or_else(|| bad("no video stream"))?;
    let rate = video["r_frame_rate"].as_str().ok_or_else(|| bad("no frame rate"))?;
    let fps = match rate.split_once('/') {
        Some((a, b)) => a.parse::<f64>().ok().zip(b.parse::<f64>().ok()).map(|(a, b)| a / b),
        None => rate.parse().ok(),
    }
    .filter(|f| f.is_finite() && *f > 0.0)
    .ok_or_else(|| bad("an unreadable frame rate"))?;
    let num = |v: &serde_json::Value| v.as_str().and_then(|s| s.parse::<f64>().ok()).or_else(|| v.as_f64());
    let frames = num(&video["nb_read_frames"]).ok_or_else(|| bad("no frame count"))? as usize;
    let duration = num(&doc["format"]["duration"]).map(|d| d * 1000.0).unwrap_or(frames as f64 * 1000.0 / fps);
    Ok(Measured {
        container,
        width: video["width"].as_u64().ok_or_else(|| bad("no width"))? as u32,
        height: video["height"].as_u64().ok_or_else(|| bad("no height"))? as u32,
        frames,
        duration_ms: duration,
        max_fps: fps,
        min_frame_ms: 1000.0 / fps,
        bytes,
        has_audio: streams.iter().any(|s| s["codec_type"] == "audio"),
        codec: video["codec_name"].as_str().map(str::to_string),
        lottie_fr: None,
        has_solid: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wakey_render::Rgba;

    fn input(codec: VideoCodec) -> VideoInput {
        VideoInput {
            codec,
            width: 4,
            height: 2,
            fps_num: 25,
            fps_den: 2,
            frames: vec![Rgba::new(4, 2)],
            order: vec![0, 0],
        }
    }

    #[test]
    fn args_name_codec_size_and_rate() {
        let f = Ffmpeg { program: "ffmpeg".into(), crf: None };
        let a = f.args(&input(VideoCodec::H264), "o.mp4").join(" ");
        assert!(a.contains("-video_size 4x2 -framerate 25/2 -i pipe:0"), "{a}");
        assert!(a.contains("libx264") && a.contains("format=yuv420p") && a.ends_with("o.mp4"), "{a}");
        let a = f.args(&input(VideoCodec::Vp9), "o.webm").join(" ");
        assert!(a.contains("libvpx-vp9") && a.contains("yuva420p") && a.contains("-crf 30"), "{a}");
    }

    #[test]
    fn probe_answers_are_read() {
        let json = br#"{"streams":[{"codec_name":"vp9","codec_type":"video","width":512,"height":512,
            "r_frame_rate":"25/1","nb_read_frames":"75"},{"codec_type":"audio"}],"format":{"duration":"3.000000"}}"#;
        let m = parse_probe(json, Container::Webm, 1000).unwrap();
        assert_eq!((m.width, m.height, m.frames, m.codec.as_deref()), (512, 512, 75, Some("vp9")));
        assert!((m.max_fps - 25.0).abs() < 1e-9 && (m.duration_ms - 3000.0).abs() < 1e-6 && m.has_audio);
        assert!(parse_probe(b"{}", Container::Webm, 0).is_err());
        assert!(parse_probe(b"nonsense", Container::Webm, 0).is_err());
    }

    #[test]
    fn a_missing_ffmpeg_says_how_to_install_it() {
        let f = Ffmpeg { program: "/nonexistent/ffmpeg-wakey".into(), crf: None };
        let e = f.encode(&input(VideoCodec::H264)).unwrap_err().to_string();
        assert!(e.contains("apt install ffmpeg"), "{e}");
    }
}

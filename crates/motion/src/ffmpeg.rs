//! [`FfmpegDecoder`]: a [`VideoDecoder`] that runs `ffprobe` and `ffmpeg` (feature
//! `ffmpeg`). The only code in this crate that starts programs or touches files: the video is
//! written to a temporary file (MP4's index may sit at its end, so a pipe will not do),
//! probed, checked against the limits, and decoded to raw RGBA on a pipe, read up to the
//! limits' size at most. The pure half is [`crate::decode::video`].

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::decode::video::{check_info, frames_from_raw, parse_probe};
use crate::{DecodeLimits, DecodedGif, Format, MotionError, VideoDecoder};

/// What to say when ffmpeg cannot be started.
pub const INSTALL_HINT: &str = "MP4, MOV and WebM input needs ffmpeg and ffprobe, which were not found: \
     install them with `apt install ffmpeg` (Debian/Ubuntu), `brew install ffmpeg` (macOS) or from \
     ffmpeg.org, or set WAKEY_FFMPEG to ffmpeg's path (ffprobe is looked for next to it)";

/// Runs `ffprobe` and `ffmpeg` (or `$WAKEY_FFMPEG` and the `ffprobe` beside it).
#[derive(Debug, Clone)]
pub struct FfmpegDecoder {
    /// The `ffmpeg` program that decodes the frames.
    pub ffmpeg: PathBuf,
    /// The `ffprobe` program that reads the stream's size, codec and timing.
    pub ffprobe: PathBuf,
}

impl Default for FfmpegDecoder {
    fn default() -> Self {
        match std::env::var_os("WAKEY_FFMPEG").map(PathBuf::from) {
            Some(ffmpeg) => {
                let ffprobe = ffmpeg.with_file_name("ffprobe");
                FfmpegDecoder { ffmpeg, ffprobe }
            }
            None => FfmpegDecoder { ffmpeg: "ffmpeg".into(), ffprobe: "ffprobe".into() },
        }
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file however decoding ends.
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

impl FfmpegDecoder {
    /// The `ffprobe` arguments: the first video stream's size, codec, rate and alpha tag, and
    /// every packet's time (packets are read, not decoded: cheap even for a long file).
    pub fn probe_args(input: &str) -> Vec<String> {
        [
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=width,height,codec_name,avg_frame_rate:stream_tags=alpha_mode:packet=pts_time",
            "-of",
            "json",
            input,
        ]
        .map(String::from)
        .to_vec()
    }

    /// The `ffmpeg` arguments: at most `max_frames` frames of the first video stream, one
    /// output frame per decoded frame, as raw RGBA on stdout. VP9 with alpha is decoded by
    /// libvpx, the decoder that reads the alpha plane; rotation tags are not applied, so the
    /// frames keep the probed size.
    pub fn decode_args(input: &str, vp9_alpha: bool, max_frames: u64) -> Vec<String> {
        let mut a: Vec<String> = ["-hide_banner", "-loglevel", "error", "-nostdin"].map(String::from).to_vec();
        if vp9_alpha {
            a.extend(["-c:v", "libvpx-vp9"].map(String::from));
        }
        a.extend(
            ["-noautorotate", "-i", input, "-map", "0:v:0", "-an", "-sn", "-vsync", "passthrough"].map(String::from),
        );
        a.extend(["-frames:v".to_string(), max_frames.to_string()]);
        a.extend(["-f", "rawvideo", "-pix_fmt", "rgba", "pipe:1"].map(String::from));
        a
    }

    fn start(program: &Path, args: &[String]) -> Result<std::process::Child, MotionError> {
        Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => MotionError::VideoDecoder(INSTALL_HINT.into()),
                _ => MotionError::VideoDecoder(format!("cannot start {}: {e}", program.display())),
            })
    }

    /// Runs a program, reading at most `cap` bytes of its stdout (more is an error) while
    /// stderr is drained on a second thread.
    fn run(program: &Path, args: &[String], cap: u64, format: Format) -> Result<Vec<u8>, MotionError> {
        let mut child = Self::start(program, args)?;
        let mut stdout = child.stdout.take().ok_or_else(|| MotionError::VideoDecoder("no stdout pipe".into()))?;
        let mut stderr = child.stderr.take().ok_or_else(|| MotionError::VideoDecoder("no stderr pipe".into()))?;
        let (out, err) = std::thread::scope(|s| {
            let errs = s.spawn(move || {
                let mut e = Vec::new();
                let _ = (&mut stderr).take(1 << 16).read_to_end(&mut e);
                e
            });
            let mut out = Vec::new();
            let read = (&mut stdout).take(cap.saturating_add(1)).read_to_end(&mut out);
            (read.map(|_| out), errs.join().unwrap_or_default())
        });
        let too_much = out.as_ref().is_ok_and(|o| o.len() as u64 > cap);
        if too_much {
            let _ = child.kill();
        }
        let status = child
            .wait()
            .map_err(|e| MotionError::VideoDecoder(format!("{} did not finish: {e}", program.display())))?;
        let out =
            out.map_err(|e| MotionError::VideoDecoder(format!("cannot read {}'s output: {e}", program.display())))?;
        if too_much {
            return Err(MotionError::CorruptInput {
                format,
                detail: "the decoder gave more than the probe promised".into(),
            });
        }
        if !status.success() {
            let err = String::from_utf8_lossy(&err);
            let tail: Vec<&str> = err.lines().rev().take(4).collect::<Vec<_>>().into_iter().rev().collect();
            return Err(MotionError::CorruptInput {
                format,
                detail: format!("{} failed ({status}): {}", program.display(), tail.join(" | ")),
            });
        }
        Ok(out)
    }
}

impl VideoDecoder for FfmpegDecoder {
    fn decode_video(&self, bytes: &[u8], format: Format, limits: &DecodeLimits) -> Result<DecodedGif, MotionError> {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let ext = if format == Format::WebM { "webm" } else { "mp4" };
        let tmp = TempFile(std::env::temp_dir().join(format!("wakey-in-{}-{n}.{ext}", std::process::id())));
        std::fs::write(&tmp.0, bytes)
            .map_err(|e| MotionError::VideoDecoder(format!("cannot write a temporary file for ffmpeg: {e}")))?;
        let input = tmp.0.to_string_lossy().into_owned();
        let probe = Self::run(&self.ffprobe, &Self::probe_args(&input), 256 << 20, format)?;
        let info = parse_probe(&String::from_utf8_lossy(&probe), format)?;
        check_info(&info, format, limits)?;
        let count = info.pts_ms.len() as u64;
        let cap = u64::from(info.width) * u64::from(info.height) * 4 * count;
        let vp9_alpha = info.alpha && info.codec == "vp9";
        let raw = Self::run(&self.ffmpeg, &Self::decode_args(&input, vp9_alpha, count), cap, format)?;
        frames_from_raw(&raw, &info, format, limits)
    }
}

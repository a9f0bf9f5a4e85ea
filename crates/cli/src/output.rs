//! Writing the result for `animate` and `render`: the output format from the file name, a
//! preset and `--format`, the facade's one export call ([`wakey::export_output`]) with the
//! schema's output settings (`--speed`, `--compose`, `--preset`, ...: the `Output` group of
//! `wakey::PARAMS`, whose flags `args` generates), and the lines printed about a sticker.

use std::path::Path;

use anyhow::Result;
use serde_json::json;
use wakey::export::{preset_format, Exported, Sticker};
use wakey::motion::DecodedGif;
use wakey::{Format, OutputSettings, ParamError, Project};

use crate::inputs::{format_for, is_std};
use crate::limits::Usage;

/// `wakey animate --help` examples.
pub const ANIMATE_EXAMPLES: &str = "\
Examples:
  wakey animate --gif dog.gif --text Hello -o hello.gif
  wakey animate --gif dog.gif --text Hello --alpha 0 --e 3 -o raw.svg
  wakey animate --gif dog.gif --text Hi --background transparent --color '#0a84ff' -o hi.gif
  wakey animate --gif puppy.gif --text UIST --keypoints-file puppy.fomm.json -o uist.gif
  wakey animate --gif dog.gif --text Hi -o hi.mp4                      # H.264 (needs ffmpeg)
  wakey animate --gif dog.gif --text Hi --background transparent -o hi.webm   # VP9 with alpha
  wakey animate --gif dog.gif --text Hi --quality 80 -o hi.webp        # lossy WebP
  wakey animate --gif dog.gif --text Hi --compose left -o vlog.gif     # the GIF beside the text
  wakey animate --gif dog.gif --text Hi --speed 1.5 --ping-pong --loop 3 -o hi.gif
  wakey animate --gif dog.gif --text Hi --trim 4..16 --fps 30 -o hi.apng
  wakey animate --gif dog.gif --text Hi --gif-palette global --dither ordered -o hi.gif
  wakey animate --gif dog.gif --text Hi --background transparent --matte '#202124' -o dark.gif
  wakey animate --gif dog.gif --text Hi --format webm -o hi.video    # --format beats the extension
  wakey animate --gif dog.gif --text Hi --interpolate -o smooth.svg  # vector paths move between frames
  wakey animate --gif dog.gif --text Hi -o hi.tgs                    # Telegram sticker (gzipped Lottie)
  wakey animate --gif dog.gif --text Hi --preset telegram -o hi.tgs  # ... within Telegram's limits
  wakey animate --gif dog.gif --text Hi --preset whatsapp -o hi.webp # also telegram-video, discord";

/// `wakey render --help` examples.
pub const RENDER_EXAMPLES: &str = "\
Examples:
  wakey render hello.json -o hello.gif
  wakey render hello.json -o hello.svg --color navy
  wakey render hello.json -o hello.mp4 --speed 0.5
  wakey render hello.json --gif dog.gif --compose behind -o behind.webm
  wakey render hello.json --loop 1 --format svg-css -o once.svg
  wakey render hello.json --interpolate -o smooth.lottie.json
  wakey render hello.json --preset discord -o hello.apng";

/// A schema error as the command line says it: the flag, the value and what it takes.
fn usage(e: ParamError) -> Usage {
    let flag = wakey::settings::param(&e.name).map_or_else(|| e.name.clone(), crate::args::flag_of);
    Usage(format!("invalid value {} for {flag}: expected {}", e.value, e.expected))
}

fn usage_of(e: wakey::Error) -> anyhow::Error {
    match e {
        wakey::Error::Param(p) => usage(p).into(),
        e => e.into(),
    }
}

/// The output format: the preset's (refusing a `--format` or a known extension that
/// differs), else `--format`, else the extension.
pub fn format(out: &OutputSettings, path: &Path, explicit: Option<&str>) -> Result<Format> {
    let Some(preset) = out.preset else { return format_for(path, explicit) };
    let given = match explicit {
        Some(_) => Some(format_for(path, explicit)?),
        None if is_std(path) => None,
        None => Format::from_path(path).ok(),
    };
    let want = preset_format(preset);
    match given {
        Some(f) if f != want => Err(Usage(format!(
            "--preset {preset} writes {} (.{}), not {}: name the output x.{} and leave out --format",
            want.name(),
            want.extension(),
            f.name(),
            want.extension()
        ))
        .into()),
        _ => Ok(want),
    }
}

/// Checks what can be checked before the long work starts.
pub fn validate(out: &OutputSettings, format: Format) -> Result<()> {
    out.check_for(format).map_err(usage_of)
}

/// Exports with the output settings, composing with `gif` when asked, or as a sticker with
/// `--preset`.
pub fn export_file(
    project: &Project,
    format: Format,
    out: &OutputSettings,
    gif: Option<&DecodedGif>,
) -> Result<Exported> {
    if out.compose.is_some() && gif.is_none() {
        return Err(Usage("--compose needs the driving GIF: give it with --gif".into()).into());
    }
    wakey::export_output(project, format, out, gif).map_err(usage_of)
}

/// A line for stderr about the sticker: what it is and the settings the search chose.
pub fn sticker_note(exported: &Exported) -> Option<String> {
    let st = exported.sticker.as_ref()?;
    let m = &st.measured;
    // A .tgs always plays at 60 fps; the search picks the rate of its keyframes.
    let rate = if st.format == Format::Tgs { "keyframes at " } else { "" };
    let chose = match (st.fps, st.quality) {
        (None, None) => format!("{rate}the source's frame rate"),
        (Some(f), None) => format!("{rate}{f} fps"),
        (None, Some(q)) => format!("{rate}the source's frame rate, {}", quality_name(st, q)),
        (Some(f), Some(q)) => format!("{rate}{f} fps, {}", quality_name(st, q)),
    };
    Some(format!(
        "{} sticker: {}×{}, {} frames at {} fps, {:.2} s, {} bytes of {} allowed ({chose}); it passes every \
         rule of the preset",
        st.preset,
        m.width,
        m.height,
        m.frames,
        (m.max_fps * 100.0).round() / 100.0,
        m.duration_ms / 1000.0,
        m.bytes,
        st.preset.rules().max_bytes
    ))
}

/// The sticker for `--json`.
pub fn sticker_json(exported: &Exported) -> Option<serde_json::Value> {
    let st = exported.sticker.as_ref()?;
    let m = &st.measured;
    Some(json!({
        "name": st.preset.name(),
        "fps": st.fps,
        "quality": st.quality,
        "width": m.width,
        "height": m.height,
        "frames": m.frames,
        "duration_ms": m.duration_ms,
        "bytes": m.bytes,
        "max_bytes": st.preset.rules().max_bytes,
    }))
}

fn quality_name(st: &Sticker, q: f32) -> String {
    match st.format {
        Format::Tgs => format!("{q} coordinate decimals"),
        Format::Webm => format!("VP9 CRF {q}"),
        _ => format!("quality {q}"),
    }
}

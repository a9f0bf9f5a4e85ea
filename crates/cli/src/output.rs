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

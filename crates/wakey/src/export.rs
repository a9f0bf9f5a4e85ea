//! Output formats, chosen by file extension: the same code serves the CLI and the server.

use std::path::Path;

use wakey_core::Animation;
use wakey_render::preset::{self, Container, Measured, Preset};
use wakey_render::timing::{self, Step, Timing};
use wakey_render::{
    Background, Canvas, Dither, GifOptions, PaletteMode, RenderError, Rgba, Side, Style, VectorOptions, VideoCodec,
    VideoEncoder,
};

use crate::color::parse_color;
use crate::error::Error;
use crate::project::{Project, StyleSettings};
use crate::settings::{OutputSettings, ParamError};
use wakey_motion::DecodedGif;

/// An output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Animated GIF, as the paper had.
    Gif,
    /// Animated SVG (SMIL), one file that plays in a browser.
    Svg,
    /// The project file, which can be reopened.
    Json,
    /// A PNG contact sheet of every frame.
    Png,
    /// Animated PNG: lossless, with alpha.
    Apng,
    /// Animated SVG driven by CSS animations (no SMIL); extension `.svg`, so only by name.
    SvgCss,
    /// Lottie JSON (`.lottie.json`): glyphs as animated shape layers.
    Lottie,
    /// Animated WebP: lossless, with alpha.
    Webp,
    /// A zip of every frame as PNG, with `frames.json` giving the delays.
    Frames,
    /// A zip of a sprite sheet PNG and its JSON atlas (Aseprite/TexturePacker layout).
    Sprites,
    /// dotLottie (`.lottie`): the Lottie JSON zipped with a manifest.
    DotLottie,
    /// H.264 video in MP4 (no alpha), through a [`VideoEncoder`] such as [`crate::ffmpeg::Ffmpeg`].
    Mp4,
    /// VP9 video with alpha in WebM, through a [`VideoEncoder`].
    Webm,
    /// Telegram animated sticker (`.tgs`): the Lottie JSON gzipped, on a 512×512 transparent
    /// canvas (the style's margin kept) at 60 fps. [`export_preset`] with
    /// [`Preset::Telegram`] also meets Telegram's length and byte limits.
    Tgs,
}

impl Format {
    /// Every format [`export`] makes on its own, without a video encoder.
    pub const ALL: [Format; 12] = [
        Format::Gif,
        Format::Svg,
        Format::Json,
        Format::Png,
        Format::Apng,
        Format::SvgCss,
        Format::Lottie,
        Format::Webp,
        Format::Frames,
        Format::Sprites,
        Format::DotLottie,
        Format::Tgs,
    ];

    /// Formats that need an external video encoder (see [`ExportOptions::video`]); not in
    /// [`Format::ALL`], which lists what [`export`] makes on its own.
    pub const VIDEO: [Format; 2] = [Format::Mp4, Format::Webm];

    /// Every format: [`Format::ALL`] then [`Format::VIDEO`].
    pub fn every() -> impl Iterator<Item = Format> {
        Format::ALL.into_iter().chain(Format::VIDEO)
    }

    /// Whether the format is made of rendered frames (so composition and raster options apply).
    pub fn is_raster(self) -> bool {
        !matches!(self, Format::Svg | Format::SvgCss | Format::Lottie | Format::DotLottie | Format::Tgs | Format::Json)
    }

    /// The name `--format` takes.
    pub fn name(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Svg => "svg",
            Format::Json => "json",
            Format::Png => "png",
            Format::Apng => "apng",
            Format::SvgCss => "svg-css",
            Format::Lottie => "lottie",
            Format::Webp => "webp",
            Format::Frames => "frames",
            Format::Sprites => "sprites",
            Format::DotLottie => "dotlottie",
            Format::Mp4 => "mp4",
            Format::Webm => "webm",
            Format::Tgs => "tgs",
        }
    }

    /// The file extension, without the dot (may contain one, as in `lottie.json`).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Svg => "svg",
            Format::Json => "json",
            Format::Png => "png",
            Format::Apng => "apng",
            Format::SvgCss => "svg",
            Format::Lottie => "lottie.json",
            Format::Webp => "webp",
            Format::Frames => "zip",
            Format::Sprites => "sprites.zip",
            Format::DotLottie => "lottie",
            Format::Mp4 => "mp4",
            Format::Webm => "webm",
            Format::Tgs => "tgs",
        }
    }

    /// The format's media type, for HTTP responses and downloads.
    pub fn mime(self) -> &'static str {
        match self {
            Format::Gif => "image/gif",
            Format::Svg | Format::SvgCss => "image/svg+xml",
            Format::Json => "application/json",
            // Registered with IANA in 2025 by the Lottie Animation Community.
            Format::Lottie => "video/lottie+json",
            Format::Png => "image/png",
            Format::Apng => "image/apng",
            Format::Webp => "image/webp",
            Format::Frames | Format::Sprites | Format::DotLottie => "application/zip",
            Format::Mp4 => "video/mp4",
            Format::Webm => "video/webm",
            // What Telegram's own servers send .tgs files as.
            Format::Tgs => "application/x-tgsticker",
        }
    }

    fn names() -> String {
        Format::every().map(Format::name).collect::<Vec<_>>().join(", ")
    }

    /// The format a name or file extension (".gif", "lottie.json", "SVG-CSS") stands for.
    pub fn from_name(name: &str) -> Result<Format, Error> {
        let n = name.trim().trim_start_matches('.').to_ascii_lowercase();
        Format::every()
            .find(|f| f.name() == n)
            .ok_or_else(|| Error::Invalid(format!("unknown output format '{name}': use one of {}", Format::names())))
    }

    /// The format a file name implies. Multi-part extensions (`.lottie.json`) are matched on
    /// the whole name first, so that they win over their last part; where several formats
    /// share an extension, the first in [`Format::ALL`] is the default.
    pub fn from_path(path: &Path) -> Result<Format, Error> {
        let file = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_ascii_lowercase();
        let mut by_ext: Vec<Format> = Format::every().collect();
        // Longest extension first.
        by_ext.sort_by_key(|f| std::cmp::Reverse(f.extension().len()));
        by_ext
            .into_iter()
            .find(|f| file.len() > f.extension().len() + 1 && file.ends_with(&format!(".{}", f.extension())))
            .ok_or_else(|| {
                let exts: Vec<String> = Format::every().map(|f| format!(".{}", f.extension())).collect();
                Error::Invalid(format!(
                    "cannot pick the format from the name '{}': end it in one of {}, or give --format",
                    path.display(),
                    exts.join(", ")
                ))
            })
    }
}

/// The title written into vector outputs (`<title>`, Lottie's `nm`): the text, or for an SVG
/// shape its file name without the extension, or "Wakey animation" when there is neither.
fn title_of(project: &Project) -> String {
    if !project.text.text.trim().is_empty() {
        return project.text.text.clone();
    }
    if let Some(name) = project.font.source.strip_prefix("svg:") {
        let stem = name.rsplit_once('.').map_or(name, |(stem, _)| stem).trim();
        if !stem.is_empty() {
            return stem.to_string();
        }
    }
    "Wakey animation".to_string()
}

/// Parsed drawing style.
pub fn style_of(s: &StyleSettings) -> Result<Style, Error> {
    let color = parse_color(&s.color)?;
    let bg = parse_color(&s.background)?;
    Ok(Style { color, background: if bg[3] == 0 { Background::Transparent } else { Background::Color(bg) } })
}

/// The canvas every frame shares.
pub fn canvas_of(anim: &Animation, s: &StyleSettings) -> Result<Canvas, Error> {
    Ok(Canvas::fit(anim, margin_of(s)?, 1.0))
}

fn margin_of(s: &StyleSettings) -> Result<f64, Error> {
    if !(s.margin.is_finite() && (0.0..=2000.0).contains(&s.margin)) {
        return Err(Error::Invalid(format!("margin must be from 0 to 2000 px, got {}", s.margin)));
    }
    Ok(s.margin)
}

/// The side of a `.tgs` canvas: Telegram's 512 px.
pub const TGS_SIDE: u32 = 512;

/// Every frame as pixels.
pub fn render_frames(anim: &Animation, s: &StyleSettings) -> Result<Vec<Rgba>, Error> {
    let style = style_of(s)?;
    let canvas = canvas_of(anim, s)?;
    Ok(wakey_render::render_all(anim, &style, &canvas)?)
}

/// Encodes a project in a format, with the default [`ExportOptions`] (the project's own
/// timing, looping forever; no video encoder, so MP4 and WebM need [`export_with`]).
pub fn export(project: &Project, format: Format) -> Result<Vec<u8>, Error> {
    export_with(project, format, &ExportOptions::default())
}

/// What an export can change beyond the project: timing, GIF quantisation, lossy WebP,
/// composition with the driving GIF, and the encoder for MP4/WebM.
#[derive(Clone, Default)]
pub struct ExportOptions<'a> {
    /// Trim, ping-pong, speed, fps and loop count; every format honours them (Lottie has no
    /// loop count of its own: players loop by their setting).
    pub timing: Timing,
    /// GIF: one palette per frame (default) or one global palette.
    pub gif_palette: PaletteMode,
    /// GIF: dithering where a palette has fewer colours than the frame.
    pub dither: Dither,
    /// GIF: the colour anti-aliased edges are blended onto where the GIF is transparent
    /// (default: the background colour, or white when the background is transparent).
    /// MP4 flattens transparency onto it too.
    pub matte: Option<[u8; 4]>,
    /// WebP: lossy at this quality (0–100) instead of lossless.
    pub webp_quality: Option<f32>,
    /// Put the driving GIF's frames beside or behind the text (raster formats).
    pub compose: Option<Composition<'a>>,
    /// The encoder for [`Format::Mp4`] and [`Format::Webm`], e.g. [`crate::ffmpeg::Ffmpeg`].
    pub video: Option<&'a dyn VideoEncoder>,
    /// SVG, CSS SVG, Lottie, dotLottie and `.tgs`: move each path smoothly from frame to frame
    /// at the display's rate instead of holding each frame (see [`VectorOptions`]).
    pub interpolate: bool,
}

/// The driving GIF's frames to compose with the text, one per animation frame (cycled when
/// there are fewer). The animation has one frame per GIF frame, so they stay in step.
#[derive(Debug, Clone, Copy)]
pub struct Composition<'a> {
    /// Where the GIF goes: beside the text, above or below it, or behind it.
    pub side: Side,
    /// The GIF's frames, each decoded with compositing into a whole image.
    pub frames: &'a [Rgba],
    /// Pixels between the GIF and the text when they are side by side.
    pub gap: u32,
}

pub use crate::settings::COMPOSE_GAP;

/// The matte of a style: its background colour, or white when transparent.
fn default_matte(style: &Style) -> [u8; 4] {
    match style.background {
        Background::Color([r, g, b, _]) => [r, g, b, 255],
        Background::Transparent => [255, 255, 255, 255],
    }
}

/// Every frame as pixels, retimed and composed as the options say.
fn raster_frames(
    anim: &Animation,
    s: &StyleSettings,
    steps: &[Step],
    o: &ExportOptions<'_>,
) -> Result<Vec<Rgba>, Error> {
    let Some(c) = &o.compose else {
        return render_frames(anim, s);
    };
    let style = style_of(s)?;
    let canvas = canvas_of(anim, s)?;
    // The text on transparency, so the GIF shows through it when behind.
    let clear = Style { background: Background::Transparent, ..style };
    let text = wakey_render::render_all(anim, &clear, &canvas)?;
    let gif = timing::pick(c.frames, steps)?;
    let bg = match style.background {
        Background::Color(c) => c,
        Background::Transparent => [0, 0, 0, 0],
    };
    Ok(wakey_render::compose_all(&text, &gif, c.side, c.gap, bg)?)
}

/// Encodes a project in a format with [`ExportOptions`].
pub fn export_with(project: &Project, format: Format, o: &ExportOptions<'_>) -> Result<Vec<u8>, Error> {
    let s = &project.style;
    let steps = o.timing.schedule(&project.animation.delays_ms)?;
    let retimed;
    let anim = if o.timing.changes_frames() {
        retimed = timing::retime_animation(&project.animation, &steps)?;
        &retimed
    } else {
        &project.animation
    };
    let loops = o.timing.loops;
    if o.compose.is_some() && !format.is_raster() {
        return Err(Error::Invalid(format!(
            "composition with the GIF needs a raster format (gif, apng, webp, mp4, webm, frames, sprites, png), not {}",
            format.name()
        )));
    }
    if o.webp_quality.is_some() && format != Format::Webp {
        return Err(Error::Invalid(format!("--quality is for lossy WebP, not {}", format.name())));
    }
    if format == Format::Json && (o.timing.changes_frames() || loops != 0) {
        return Err(Error::Invalid(
            "a project keeps the GIF's timing; apply timing options when rendering it (wakey render)".into(),
        ));
    }
    let style = style_of(s)?;
    let matte = o.matte.unwrap_or_else(|| default_matte(&style));
    let vector = VectorOptions::DEFAULT.interpolate(o.interpolate);
    let frames = || raster_frames(anim, s, &steps, o);
    let d = &anim.delays_ms;
    Ok(match format {
        Format::Json => project.to_json().into_bytes(),
        Format::Svg => timing::svg_with_loops(
            wakey_render::encode_svg_with(anim, &style, &canvas_of(anim, s)?, &title_of(project), &vector)?,
            loops,
        )
        .into_bytes(),
        Format::SvgCss => timing::svg_with_loops(
            wakey_render::encode_svg_css_with(anim, &style, &canvas_of(anim, s)?, &title_of(project), &vector)?,
            loops,
        )
        .into_bytes(),
        Format::Lottie => {
            wakey_render::encode_lottie_with(anim, &style, &canvas_of(anim, s)?, &title_of(project), &vector)?
                .into_bytes()
        }
        Format::DotLottie => {
            wakey_render::encode_dotlottie_with(anim, &style, &canvas_of(anim, s)?, &title_of(project), &vector)?
        }
        Format::Tgs => {
            let canvas = Canvas::fixed(TGS_SIDE, TGS_SIDE, anim, margin_of(s)?);
            let clear = Style { background: Background::Transparent, ..style };
            let v = vector.lottie_fps(Some(60));
            wakey_render::encode_tgs(anim, &clear, &canvas, &title_of(project), &v)?
        }
        Format::Gif => {
            let opts =
                GifOptions { matte, palette: o.gif_palette, dither: o.dither, loops, ..GifOptions::for_style(&style) };
            wakey_render::encode_gif(&frames()?, d, &opts)?
        }
        Format::Png => {
            let frames = frames()?;
            let columns = (frames.len() as f64).sqrt().ceil().max(1.0) as u32;
            wakey_render::contact_sheet(&frames, columns)?
        }
        Format::Apng => wakey_render::encode_apng_loops(&frames()?, d, loops)?,
        Format::Webp => match o.webp_quality {
            None => wakey_render::encode_webp_loops(&frames()?, d, loops)?,
            Some(q) => crate::webp_lossy::encode(&frames()?, d, q, loops)?,
        },
        Format::Frames => wakey_render::encode_png_zip_loops(&frames()?, d, loops)?,
        Format::Sprites => wakey_render::encode_sprites_zip(&frames()?, d, 0)?,
        Format::Mp4 | Format::Webm => {
            let Some(enc) = o.video else {
                return Err(Error::Invalid(format!(
                    "{} output needs a video encoder (ffmpeg); this build was given none",
                    format.name()
                )));
            };
            let codec = if format == Format::Mp4 { VideoCodec::H264 } else { VideoCodec::Vp9 };
            let input = wakey_render::prepare_video(&frames()?, d, codec, [matte[0], matte[1], matte[2]], loops)?;
            enc.encode(&input)?
        }
    })
}

/// An export by [`export_output`]: the file's bytes and, for a preset, what the sticker is
/// (its own `bytes` left empty).
#[derive(Debug, Clone)]
pub struct Exported {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// With [`OutputSettings::preset`]: the sticker's preset, the settings the search chose
    /// and the file as read back.
    pub sticker: Option<Sticker>,
}

/// The one export call of every front end: a project in `format` with the schema's output
/// settings ([`OutputSettings`], the `Output` group of [`crate::PARAMS`]), composed with the
/// driving GIF's frames when `compose` asks for it, MP4 and WebM through ffmpeg
/// ([`crate::ffmpeg::Ffmpeg`] with `crf`), and as a checked sticker when `preset` is set
/// (whose format must be `format`; see [`OutputSettings::format`]).
///
/// ```
/// use wakey::{export_output, Format, OutputSettings};
/// # let gif = wakey::Limits::default().decode_gif(&wakey::sample::gif()?)?;
/// # let mut settings = wakey::Settings::default();
/// # settings.text.text = "Hi".into();
/// # let g = wakey::generate(&wakey::Source::bundled_text("inter")?, wakey::Motion::Tracker, &settings, &gif, Default::default())?;
/// let out = OutputSettings { loops: 2, speed: 2.0, ..OutputSettings::default() };
/// let file = export_output(&g.project, Format::Gif, &out, None)?;
/// let played = wakey::Limits::default().decode_gif(&file.bytes)?;
/// assert_eq!(played.frames.len(), g.project.animation.frames.len());
/// assert!(played.frames[0].delay_ms < g.project.animation.delays_ms[0], "twice as fast");
/// # Ok::<(), wakey::Error>(())
/// ```
pub fn export_output(
    project: &Project,
    format: Format,
    out: &OutputSettings,
    gif: Option<&DecodedGif>,
) -> Result<Exported, Error> {
    out.check_for(format)?;
    let gif_frames: Vec<Rgba> = match (out.compose, gif) {
        (Some(_), Some(g)) => crate::pipeline::gif_frames(g),
        (Some(_), None) => {
            return Err(Error::Invalid("composing with the GIF needs the driving GIF: give it too".into()))
        }
        _ => Vec::new(),
    };
    let ffmpeg = crate::ffmpeg::Ffmpeg { crf: out.crf, ..Default::default() };
    let matte = match &out.matte {
        Some(m) => Some(parse_color(m).map_err(|_| out_error("matte", m, "a CSS colour such as #ff8800 or tomato"))?),
        None => None,
    };
    let opts = ExportOptions {
        timing: out.timing()?,
        gif_palette: out.gif_palette,
        dither: out.dither,
        matte,
        webp_quality: out.quality.map(|q| q as f32),
        compose: out.compose.map(|side| Composition { side, frames: &gif_frames, gap: out.compose_gap }),
        video: Some(&ffmpeg),
        interpolate: out.interpolate,
    };
    if let Some(preset) = out.preset {
        let mut sticker = export_preset(project, preset, &opts)?;
        let bytes = std::mem::take(&mut sticker.bytes);
        return Ok(Exported { bytes, sticker: Some(sticker) });
    }
    Ok(Exported { bytes: export_with(project, format, &opts)?, sticker: None })
}

fn out_error(name: &str, value: impl std::fmt::Display, expected: impl Into<String>) -> ParamError {
    ParamError { name: name.into(), value: value.to_string(), expected: expected.into() }
}

impl OutputSettings {
    /// The format to write: the preset's when there is one (refusing a `requested` format
    /// that differs), else `requested`.
    pub fn format(&self, requested: Format) -> Result<Format, ParamError> {
        match self.preset {
            Some(p) if preset_format(p) != requested => Err(out_error(
                "preset",
                p.name(),
                format!(
                    "no preset for a {} file: the {p} preset writes {} (.{})",
                    requested.name(),
                    preset_format(p).name(),
                    preset_format(p).extension()
                ),
            )),
            Some(p) => Ok(preset_format(p)),
            None => Ok(requested),
        }
    }

    /// Checks the settings against the format they will write: each option that only some
    /// formats have, and what a preset decides itself. Errors name the parameter.
    pub fn check_for(&self, format: Format) -> Result<(), Error> {
        self.timing()?;
        if let Some(p) = self.preset {
            let given = [
                ("compose", self.compose.map(|c| format!("{c:?}").to_lowercase())),
                ("quality", self.quality.map(|q| q.to_string())),
                ("crf", self.crf.map(|c| c.to_string())),
            ];
            if let Some((name, Some(value))) = given.into_iter().find(|g| g.1.is_some()) {
                return Err(out_error(name, value, format!("none with the {p} preset, which decides it itself")).into());
            }
            self.format(format)?;
        }
        let vector = matches!(format, Format::Svg | Format::SvgCss | Format::Lottie | Format::DotLottie | Format::Tgs);
        if self.interpolate && !vector {
            return Err(out_error(
                "interpolate",
                true,
                format!(
                    "false for {}: it is for the vector outputs (svg, svg-css, lottie, dotlottie, tgs)",
                    format.name()
                ),
            )
            .into());
        }
        if let Some(side) = self.compose {
            if !format.is_raster() {
                return Err(out_error(
                    "compose",
                    serde_json::to_value(side).unwrap_or_default().as_str().unwrap_or("?"),
                    format!("none for {}: composing needs a raster output (gif, apng, webp, mp4, webm, frames, sprites, png)", format.name()),
                )
                .into());
            }
        }
        if let Some(q) = self.quality {
            if format != Format::Webp {
                return Err(out_error(
                    "quality",
                    q,
                    format!("none for {}: it is for lossy WebP (.webp)", format.name()),
                )
                .into());
            }
        }
        if let Some(c) = self.crf {
            if !matches!(format, Format::Mp4 | Format::Webm) {
                return Err(out_error("crf", c, format!("none for {}: it is for MP4 and WebM", format.name())).into());
            }
        }
        Ok(())
    }
}

/// A sticker made by [`export_preset`]: its bytes, what it is, the settings the search chose,
/// and the file as read back (every rule of the preset passed on it).
#[derive(Debug, Clone)]
pub struct Sticker {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// The preset it was made for.
    pub preset: Preset,
    /// The output format ([`Format::extension`] names the file).
    pub format: Format,
    /// The frame rate the animation was resampled to; `None` when it kept its own.
    pub fps: Option<f64>,
    /// The quality setting chosen: coordinate decimals (`.tgs`), VP9 CRF (WebM), lossy WebP
    /// quality; `None` for lossless output.
    pub quality: Option<f32>,
    /// The file as read back from its bytes, which passed every rule of the preset.
    pub measured: Measured,
}

/// The output format of a preset.
pub fn preset_format(preset: Preset) -> Format {
    match preset.rules().container {
        Container::Tgs => Format::Tgs,
        Container::Webm => Format::Webm,
        Container::Webp => Format::Webp,
        Container::Apng => Format::Apng,
        Container::Gif => Format::Gif,
    }
}

/// Encodes a project as a sticker for a platform ([`Preset`]): on the preset's square canvas
/// with its padding, on transparency, cut to its length (sped up by at most 1.5× when that is
/// enough, trimmed otherwise), then trying frame rates and quality settings (best first, both
/// lowered together) until the file meets every rule, as read back from its bytes (WebM with
/// ffprobe). `o` gives the timing (applied before the preset's), `interpolate` (`.tgs`) and
/// the video encoder (needed for [`Preset::TelegramVideo`]). When nothing fits the byte budget,
/// the error ([`RenderError::OverBudget`]) says by how much the smallest try was over.
pub fn export_preset(project: &Project, preset: Preset, o: &ExportOptions<'_>) -> Result<Sticker, Error> {
    let rules = preset.rules();
    let plan = preset.plan();
    if o.compose.is_some() {
        return Err(Error::Invalid(format!("the {preset} preset draws the text alone: drop the composition")));
    }
    if o.webp_quality.is_some() {
        return Err(Error::Invalid(format!("the {preset} preset picks the quality itself: drop --quality")));
    }
    let video = match rules.container {
        Container::Webm => Some(o.video.ok_or_else(|| {
            Error::Invalid(format!("the {preset} preset needs a video encoder (ffmpeg); this build was given none"))
        })?),
        _ => None,
    };
    let steps = o.timing.schedule(&project.animation.delays_ms)?;
    let base = fit_length(timing::retime_animation(&project.animation, &steps)?, rules.max_duration_ms);
    let s = &project.style;
    let style = Style { background: Background::Transparent, ..style_of(s)? };
    let canvas = Canvas::fixed(plan.side, plan.side, &base, plan.padding);
    let title = &title_of(project);

    // The source's own rate, and the highest the rules allow.
    let shortest = base.delays_ms.iter().copied().map(|d| if d == 0 { 100 } else { d }).min().unwrap_or(100);
    let source_fps = 1000.0 / shortest as f64;
    let mut cap = rules.max_fps.unwrap_or(f64::INFINITY);
    if let Some(min) = rules.min_frame_ms {
        cap = cap.min(1000.0 / min as f64);
    }
    let mut rates: Vec<Option<f64>> = Vec::new();
    if source_fps <= cap + 1e-9 && rules.container != Container::Webm {
        rates.push(None);
    }
    // Resampled rates below the source's (the source's own is `None`); WebM, which always
    // resamples to a whole-millisecond frame length, may keep the source's rate too.
    let webm = rules.container == Container::Webm;
    rates.extend(
        plan.fps
            .iter()
            .filter(|&&f| (f < source_fps - 1e-9 || (webm && f <= source_fps + 1e-9)) && f <= cap)
            .map(|&f| Some(f)),
    );
    if rates.is_empty() || (rules.container == Container::Webm && !rates.iter().any(Option::is_some)) {
        rates = plan.fps.iter().filter(|&&f| f <= cap).map(|&f| Some(f)).collect();
        rates.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        rates.truncate(1);
    }
    let qualities: Vec<Option<f32>> = match rules.container {
        Container::Tgs | Container::Webm => plan.quality.iter().map(|&q| Some(q)).collect(),
        Container::Webp if cfg!(feature = "lossy-webp") => {
            std::iter::once(None).chain(plan.quality.iter().map(|&q| Some(q))).collect()
        }
        _ => vec![None],
    };
    // Rate and quality lowered together: (i, j) in order of i + j, rate first on ties.
    let mut tries: Vec<(usize, usize)> =
        (0..rates.len()).flat_map(|i| (0..qualities.len()).map(move |j| (i, j))).collect();
    tries.sort_by_key(|&(i, j)| (i + j, j));

    let mut cache: Vec<Option<(Animation, Option<Vec<Rgba>>)>> = vec![None; rates.len()];
    let mut smallest: Option<(u64, Vec<String>)> = None;
    let mut tried = Vec::new();
    for (i, j) in tries {
        let (rate, quality) = (rates[i], qualities[j]);
        if cache[i].is_none() {
            let anim = at_rate(&base, rate, rules.container, rules.max_duration_ms)?;
            let frames = match rules.container {
                Container::Tgs => None,
                _ => Some(wakey_render::render_all(&anim, &style, &canvas)?),
            };
            cache[i] = Some((anim, frames));
        }
        let Some((anim, frames)) = &cache[i] else { unreachable!("filled above") };
        let d = &anim.delays_ms;
        let raster = || frames.as_deref().ok_or(RenderError::NoFrames);
        let bytes = match rules.container {
            Container::Tgs => {
                let decimals = quality.unwrap_or(3.0) as u8;
                let v = VectorOptions::DEFAULT.interpolate(o.interpolate).lottie_fps(Some(60)).decimals(decimals);
                wakey_render::encode_tgs(anim, &style, &canvas, title, &v)?
            }
            Container::Webp => match quality {
                None => wakey_render::encode_webp_loops(raster()?, d, 0)?,
                Some(q) => crate::webp_lossy::encode(raster()?, d, q, 0)?,
            },
            Container::Apng => wakey_render::encode_apng_loops(raster()?, d, 0)?,
            Container::Gif => {
                let opts =
                    GifOptions { palette: o.gif_palette, dither: o.dither, loops: 0, ..GifOptions::for_style(&style) };
                wakey_render::encode_gif(raster()?, d, &opts)?
            }
            Container::Webm => {
                let input = wakey_render::prepare_video(raster()?, d, VideoCodec::Vp9, [0, 0, 0], 1)?;
                let enc = video.ok_or(RenderError::NoFrames)?;
                enc.encode_at_crf(&input, quality.unwrap_or(30.0) as u8)?
            }
        };
        let measured = match rules.container {
            Container::Webm => crate::ffmpeg::probe(&bytes, Container::Webm)?,
            c => preset::measure(c, &bytes)?,
        };
        let broken = rules.violations(&measured);
        let at = rate.map_or_else(|| "the source's rate".to_string(), |f| format!("{f} fps"));
        let label = match quality {
            None => at,
            Some(q) => match rules.container {
                Container::Tgs => format!("{at} with {q} decimal{}", if q == 1.0 { "" } else { "s" }),
                Container::Webm => format!("{at} at CRF {q}"),
                _ => format!("{at} at quality {q}"),
            },
        };
        tried.push(label);
        if broken.is_empty() {
            return Ok(Sticker { bytes, preset, format: preset_format(preset), fps: rate, quality, measured });
        }
        if smallest.as_ref().is_none_or(|(b, _)| measured.bytes < *b) {
            smallest = Some((measured.bytes, broken));
        }
    }
    let (bytes, broken) = smallest.ok_or_else(|| Error::Invalid("the preset tried nothing".into()))?;
    let size_only = broken.iter().all(|b| b.contains("bytes, more than"));
    if size_only {
        return Err(preset::over_budget(preset, bytes, tried.join(", ")).into());
    }
    Err(Error::Invalid(format!("the {preset} sticker breaks its platform's rules: {}", broken.join("; "))))
}

/// The animation cut to `max_ms`: sped up when at most 1.5× too long (a loop stays whole),
/// else trimmed to the frames that fit (the last one shortened to fill the length).
fn fit_length(mut anim: Animation, max_ms: Option<u32>) -> Animation {
    let Some(max) = max_ms else { return anim };
    let play = |d: u32| u64::from(if d == 0 { 100 } else { d });
    let total: u64 = anim.delays_ms.iter().map(|&d| play(d)).sum();
    let max = max as u64;
    if total <= max {
        return anim;
    }
    if total * 2 <= max * 3 {
        // Cumulative flooring: the new total is at most `max`.
        let mut t = 0u64;
        let mut prev = 0u64;
        for d in &mut anim.delays_ms {
            t += play(*d);
            let end = t * max / total;
            *d = (end - prev).max(1) as u32;
            prev = end.max(prev + 1);
        }
        return anim;
    }
    let mut t = 0u64;
    let mut keep = 0;
    for &d in &anim.delays_ms {
        if t + play(d) > max {
            break;
        }
        t += play(d);
        keep += 1;
    }
    if keep == 0 {
        keep = 1;
        anim.delays_ms[0] = max as u32;
    }
    anim.frames.truncate(keep);
    anim.delays_ms.truncate(keep);
    anim
}

/// The animation resampled to `fps` (none: as it is). WebM gets every frame the same whole
/// number of milliseconds, so its stream has exactly that rate, and no more frames than fit.
fn at_rate(anim: &Animation, fps: Option<f64>, c: Container, max_ms: Option<u32>) -> Result<Animation, Error> {
    let Some(fps) = fps else { return Ok(anim.clone()) };
    let t = Timing { fps: Some(fps), ..Timing::default() };
    let mut a = timing::retime_animation(anim, &t.schedule(&anim.delays_ms)?)?;
    if c == Container::Webm {
        let period = (1000.0 / fps).round().max(1.0) as u32;
        let fit = max_ms.map_or(usize::MAX, |m| (m / period).max(1) as usize);
        a.frames.truncate(fit);
        a.delays_ms = vec![period; a.frames.len()];
    }
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_paths_pick_formats() {
        for f in Format::ALL {
            assert_eq!(Format::from_name(f.name()).unwrap(), f);
        }
        assert_eq!(Format::from_name(" .APNG").unwrap(), Format::Apng);
        assert!(Format::from_name("bmp").unwrap_err().to_string().contains("apng"));
        let p = |s: &str| Format::from_path(Path::new(s));
        assert_eq!(p("out/Hi.PNG").unwrap(), Format::Png);
        assert_eq!(p("hi.apng").unwrap(), Format::Apng);
        assert_eq!(p("hi.webp").unwrap(), Format::Webp);
        assert_eq!(p("hi.zip").unwrap(), Format::Frames);
        assert_eq!(p("hi.sprites.zip").unwrap(), Format::Sprites);
        assert_eq!(p("hi.svg").unwrap(), Format::Svg, "SMIL stays the .svg default");
        assert_eq!(Format::from_name("SVG-CSS").unwrap(), Format::SvgCss);
        assert_eq!(p("a.b/hi.json").unwrap(), Format::Json);
        assert_eq!(p("a.b/Hi.Lottie.JSON").unwrap(), Format::Lottie);
        assert_eq!(p("hi.lottie").unwrap(), Format::DotLottie);
        assert_eq!(p("lottie.json").unwrap(), Format::Json, "a bare 'lottie' stem is a project");
        assert!(p(".lottie.json").is_ok());
        assert!(p("hi").is_err());
        assert!(p(".gif").is_err());
        assert!(p("hi.bmp").is_err());
    }

    #[test]
    fn vector_outputs_are_titled_by_text_or_svg_name() {
        let path = std::env::temp_dir().join(format!("wakey-title-{}.gif", std::process::id()));
        std::fs::write(&path, crate::sample::gif().unwrap()).unwrap();
        let mut p = project_of(&path, "Hi");
        std::fs::remove_file(&path).unwrap();
        assert_eq!(title_of(&p), "Hi");
        p.text.text = " \n".into();
        p.font = crate::FontRef::svg("cat shape.svg");
        assert_eq!(title_of(&p), "cat shape");
        p.font = crate::FontRef::svg(".svg");
        assert_eq!(title_of(&p), "Wakey animation");
        let svg = export_output(&p, Format::Svg, &OutputSettings::default(), None).unwrap().bytes;
        let svg = String::from_utf8(svg).unwrap();
        assert!(svg.contains("<title>Wakey animation</title>"), "{}", &svg[..300.min(svg.len())]);
    }

    fn project_of(gif_path: &Path, text: &str) -> Project {
        let gif = crate::Limits::default().decode_gif(&std::fs::read(gif_path).unwrap()).unwrap();
        let mut settings = crate::Settings::default();
        settings.text.text = text.into();
        settings.style.color = "#2b59c3".into();
        let source = crate::Source::bundled_text("inter").unwrap();
        crate::generate(&source, crate::Motion::Tracker, &settings, &gif, Default::default()).unwrap().project
    }

    /// Held-out driving GIFs (used nowhere else in the tests or to tune anything): 4.7 s (cut
    /// to 3 s for Telegram by trimming), 1.9 s and 0.7 s long.
    const STICKER_GIFS: [&str; 3] = ["mgif-train-00512", "mgif-train-00907", "mgif-train-00968"];

    fn shared_gif(name: &str) -> Option<std::path::PathBuf> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../../shared/data/driving/{name}.gif"));
        if p.exists() {
            Some(p)
        } else {
            eprintln!("SKIPPED LOUDLY: {} is missing (shared data not laid out)", p.display());
            None
        }
    }

    /// Reads a sticker back with ffprobe (a decoder that is not ours): size, codec, rate,
    /// frame count and duration.
    fn ffprobe(bytes: &[u8], ext: &str) -> serde_json::Value {
        let path = std::env::temp_dir().join(format!("wakey-sticker-test-{}-{ext}.{ext}", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let out = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-show_streams", "-show_format", "-of", "json"])
            .arg(&path)
            .output()
            .expect("ffprobe runs (scripts/setup.sh installs ffmpeg)");
        let _ = std::fs::remove_file(&path);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    }

    /// Every preset on three held-out GIFs: the output passes its platform's rules as read back
    /// by the preset's own check and, independently, by ffprobe (WebM, APNG) or by checking
    /// the gzip and JSON by hand (.tgs) and image-webp (WebP). The outputs stay in
    /// target/stickers/ to look at, and tests/players reads them again with Pillow.
    #[test]
    fn presets_meet_their_platforms_rules() {
        let Some(paths) = STICKER_GIFS.iter().map(|n| shared_gif(n)).collect::<Option<Vec<_>>>() else { return };
        let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/stickers");
        std::fs::create_dir_all(&out).unwrap();
        let ff = crate::ffmpeg::Ffmpeg::default();
        let mut manifest = Vec::new();
        for (path, name) in paths.iter().zip(STICKER_GIFS) {
            let project = project_of(path, "Wakey");
            for p in Preset::ALL {
                let o = ExportOptions { video: Some(&ff), ..Default::default() };
                let st = export_preset(&project, p, &o).unwrap_or_else(|e| panic!("{p} on {name}: {e}"));
                let rules = p.rules();
                let m = &st.measured;
                eprintln!(
                    "{name} {p}: {} bytes, {}x{}, {} frames, {:.0} ms, {:.1} fps max (fps {:?}, quality {:?})",
                    st.bytes.len(),
                    m.width,
                    m.height,
                    m.frames,
                    m.duration_ms,
                    m.max_fps,
                    st.fps,
                    st.quality
                );
                assert!(st.bytes.len() as u64 <= rules.max_bytes);
                let file = format!("{name}-{p}.{}", st.format.extension());
                std::fs::write(out.join(&file), &st.bytes).unwrap();
                manifest.push(serde_json::json!({"file": file, "preset": p.name()}));
                match p {
                    Preset::Telegram => {
                        assert_eq!(&st.bytes[..2], [0x1f, 0x8b]);
                        let m = preset::measure(Container::Tgs, &st.bytes).unwrap();
                        assert_eq!((m.width, m.height, m.lottie_fr), (512, 512, Some(60.0)));
                        assert!(m.duration_ms <= 3000.0 && !m.has_solid);
                    }
                    Preset::TelegramVideo => {
                        let j = ffprobe(&st.bytes, "webm");
                        let streams = j["streams"].as_array().unwrap();
                        assert_eq!(streams.len(), 1, "one video stream, no audio");
                        let v = &streams[0];
                        assert_eq!(v["codec_name"], "vp9");
                        assert_eq!(j["format"]["format_name"], "matroska,webm");
                        let (w, h) = (v["width"].as_u64().unwrap(), v["height"].as_u64().unwrap());
                        assert!(w.max(h) == 512 && w.min(h) <= 512, "{w}x{h}");
                        let rate: Vec<f64> =
                            v["r_frame_rate"].as_str().unwrap().split('/').map(|x| x.parse().unwrap()).collect();
                        assert!(rate[0] / rate[1] <= 30.0, "{rate:?}");
                        let dur: f64 = j["format"]["duration"].as_str().unwrap().parse().unwrap();
                        assert!(dur <= 3.0 + 1e-3, "{dur} s");
                    }
                    Preset::WhatsApp => {
                        let mut d = image_webp::WebPDecoder::new(std::io::Cursor::new(&st.bytes[..])).unwrap();
                        assert_eq!(d.dimensions(), (512, 512));
                        assert!(d.is_animated() && d.has_alpha());
                        let mut buf = vec![0; d.output_buffer_size().unwrap()];
                        let mut total = 0;
                        for _ in 0..d.num_frames() {
                            let delay = d.read_frame(&mut buf).unwrap();
                            assert!(delay >= 8);
                            total += delay;
                        }
                        assert!(total <= 10_000);
                    }
                    Preset::Discord => {
                        let j = ffprobe(&st.bytes, "apng");
                        let v = &j["streams"][0];
                        assert_eq!(
                            (v["codec_name"].as_str(), v["width"].as_u64(), v["height"].as_u64()),
                            (Some("apng"), Some(320), Some(320))
                        );
                        assert!(v["nb_read_frames"].as_str().unwrap().parse::<usize>().unwrap() > 1);
                    }
                    _ => unreachable!("every preset is checked"),
                }
            }
        }
        std::fs::write(out.join("stickers.json"), serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
    }

    #[test]
    fn a_budget_that_cannot_be_met_says_by_how_much() {
        let Some(path) = shared_gif("mgif-train-00512") else { return };
        // Four lines of text on the longest held-out GIF cannot fit 64 KB of Lottie at any
        // setting (one line on the 1.9 s mgif-train-00907 fits: 34 KB).
        let line = "The quick brown fox jumps over the lazy dog again and again";
        let project = project_of(&path, &[line; 4].join("\n"));
        match export_preset(&project, Preset::Telegram, &ExportOptions::default()) {
            Err(e @ Error::Render(RenderError::OverBudget { .. })) => {
                let Error::Render(RenderError::OverBudget { smallest, budget, over, .. }) = &e else { unreachable!() };
                assert_eq!(*budget, 64_000);
                assert_eq!(*over, smallest - budget);
                let msg = e.to_string();
                assert!(msg.contains(&format!("{over} bytes over")) && msg.contains("64000"), "{msg}");
            }
            other => panic!("expected an over-budget error, got {:?}", other.map(|s| s.bytes.len())),
        }
    }

    #[test]
    fn presets_refuse_what_they_cannot_honour() {
        let Some(path) = shared_gif("mgif-train-00968") else { return };
        let project = project_of(&path, "Hi");
        let e = export_preset(&project, Preset::TelegramVideo, &ExportOptions::default()).unwrap_err().to_string();
        assert!(e.contains("video encoder"), "{e}");
        let o = ExportOptions { webp_quality: Some(50.0), ..Default::default() };
        assert!(export_preset(&project, Preset::WhatsApp, &o).is_err());
    }

    #[test]
    fn lengths_are_cut_to_the_rules() {
        let a =
            Animation { outline: Default::default(), frames: vec![vec![]; 4], delays_ms: vec![1000, 1000, 1000, 1000] };
        let sped = fit_length(a.clone(), Some(3000));
        assert_eq!(sped.delays_ms, [750, 750, 750, 750], "4 s is at most 1.5x too long: sped up");
        let long = Animation { delays_ms: vec![1000; 5], frames: vec![vec![]; 5], ..a.clone() };
        let cut = fit_length(long, Some(3000));
        assert_eq!(cut.delays_ms, [1000; 3], "5 s is trimmed");
        assert_eq!(fit_length(a.clone(), None).delays_ms, a.delays_ms);
        let one = Animation { delays_ms: vec![5000], frames: vec![vec![]], ..a };
        assert_eq!(fit_length(one, Some(3000)).delays_ms, [3000]);
    }

    /// Size and encoding time of every format for one project (docs/formats.md). Make the demo
    /// project with `wakey sample -o s.gif && wakey animate --gif s.gif --text Wakey --size 120
    /// --color '#2b59c3' --margin 24 -o demo.json`, then
    /// `WAKEY_PROJECT=demo.json cargo test --release -p wakey-pipeline --lib measure_formats -- --ignored --nocapture`.
    #[test]
    #[ignore = "measurement; prints a table"]
    fn measure_formats() {
        let Ok(path) = std::env::var("WAKEY_PROJECT") else {
            eprintln!("set WAKEY_PROJECT to a project file");
            return;
        };
        let text = std::fs::read_to_string(path).expect("readable project");
        let project = Project::from_json(&text).expect("a project");
        let median = |f: &mut dyn FnMut()| {
            let mut ts: Vec<f64> = (0..11)
                .map(|_| {
                    let t = std::time::Instant::now();
                    f();
                    t.elapsed().as_secs_f64() * 1000.0
                })
                .collect();
            ts.sort_by(f64::total_cmp);
            ts[5]
        };
        let (a, st) = (&project.animation, &project.style);
        let frames = render_frames(a, st).unwrap();
        let render = median(&mut || {
            render_frames(a, st).unwrap();
        });
        let style = style_of(st).unwrap();
        let c = canvas_of(a, st).unwrap();
        // The encoder alone: raster formats from frames rendered beforehand.
        let encode = |f: Format| -> Vec<u8> {
            let d = &a.delays_ms;
            match f {
                Format::Gif => wakey_render::encode_gif(&frames, d, &GifOptions::for_style(&style)).unwrap(),
                Format::Png => wakey_render::contact_sheet(&frames, 5).unwrap(),
                Format::Apng => wakey_render::encode_apng(&frames, d).unwrap(),
                Format::Webp => wakey_render::encode_webp(&frames, d).unwrap(),
                Format::Frames => wakey_render::encode_png_zip(&frames, d).unwrap(),
                Format::Sprites => wakey_render::encode_sprites_zip(&frames, d, 0).unwrap(),
                _ => export(&project, f).unwrap(),
            }
        };
        println!("{} frames, {}x{} px; rendering all frames: {render:.1} ms", a.frames.len(), c.width, c.height);
        println!("| format | name | size (KB) | encode (ms) | export incl. rendering (ms) |");
        println!("|---|---|---:|---:|---:|");
        for f in Format::ALL {
            let len = export(&project, f).unwrap().len();
            let e = median(&mut || {
                encode(f);
            });
            let t = median(&mut || {
                export(&project, f).unwrap();
            });
            println!("| .{} | {} | {:.1} | {e:.1} | {t:.1} |", f.extension(), f.name(), len as f64 / 1024.0);
        }
        // Options that need export_with: video through ffmpeg (5 runs: each spawns ffmpeg),
        // lossy WebP, and GIF with a global palette and dithering.
        let ff = crate::ffmpeg::Ffmpeg::default();
        let runs: Vec<(&str, Format, ExportOptions<'_>)> = vec![
            ("mp4 (H.264, ffmpeg)", Format::Mp4, ExportOptions { video: Some(&ff), ..Default::default() }),
            ("webm (VP9, ffmpeg)", Format::Webm, ExportOptions { video: Some(&ff), ..Default::default() }),
            ("webp --quality 80", Format::Webp, ExportOptions { webp_quality: Some(80.0), ..Default::default() }),
            (
                "gif --gif-palette global",
                Format::Gif,
                ExportOptions { gif_palette: PaletteMode::Global, ..Default::default() },
            ),
            (
                "gif --dither floyd-steinberg",
                Format::Gif,
                ExportOptions { dither: Dither::FloydSteinberg, ..Default::default() },
            ),
        ];
        for (name, f, o) in runs {
            let Ok(bytes) = export_with(&project, f, &o) else {
                println!("| {name} | (failed: {}) |", export_with(&project, f, &o).unwrap_err());
                continue;
            };
            let t = median(&mut || {
                export_with(&project, f, &o).unwrap();
            });
            println!("| {name} | {:.1} | | {t:.1} |", bytes.len() as f64 / 1024.0);
        }
    }

    #[test]
    fn output_settings_name_what_a_format_lacks() {
        use wakey_render::preset::Preset;
        use wakey_render::Side;

        let q = OutputSettings { quality: Some(80.0), ..OutputSettings::default() };
        let e = q.check_for(Format::Gif).unwrap_err();
        assert!(matches!(&e, Error::Param(p) if p.name == "quality"), "{e}");
        assert!(q.check_for(Format::Webp).is_ok());
        let i = OutputSettings { interpolate: true, ..OutputSettings::default() };
        assert!(matches!(i.check_for(Format::Apng), Err(Error::Param(p)) if p.name == "interpolate"));
        let c = OutputSettings { compose: Some(Side::Left), ..OutputSettings::default() };
        assert!(matches!(c.check_for(Format::Svg), Err(Error::Param(p)) if p.name == "compose"));
        let p = OutputSettings { preset: Some(Preset::Telegram), ..OutputSettings::default() };
        assert_eq!(p.format(Format::Tgs).unwrap(), Format::Tgs);
        assert_eq!(p.format(Format::Gif).unwrap_err().name, "preset");
        let pq = OutputSettings { preset: Some(Preset::WhatsApp), quality: Some(50.0), ..OutputSettings::default() };
        assert!(matches!(pq.check_for(Format::Webp), Err(Error::Param(p)) if p.name == "quality"));
    }
}

//! The pipeline behind the JS API, in plain Rust so that it is tested natively.
//! Everything here goes through the `wakey` facade; nothing of the pipeline is redone.

use serde_json::{Map, Value};
use wakey::core::KeypointTracks;
use wakey::motion::DecodedGif;
use wakey::settings::{param, Group};
use wakey::text::{bundled, Font};
use wakey::{
    export, export_output, generate as run, Budget, FontRef, Format, Limits, Motion, Project, RunOptions, Settings,
    Source, StyleSettings,
};

/// Errors reach JS as `Error` objects with this message.
pub type Result<T> = std::result::Result<T, String>;

fn msg(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The options object of the JS API (`WakeyOptions` in the `.d.ts`): `text`, `font`, and
/// any parameter of the schema (`wakey::settings::PARAMS`) by its camelCase name
/// (`maxGlyphLean`; the snake_case name works too). Every field is optional; a missing
/// one keeps the default. Unknown fields are refused so that a typo ("colour") is an error
/// rather than silently ignored.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// The text; `\n` breaks lines.
    pub text: Option<String>,
    /// A bundled font: "inter" (default), "akronim" or "noto-sans".
    pub font: Option<String>,
    /// The parameters given, by name.
    pub params: Map<String, Value>,
}

impl Options {
    /// Parses the JSON form of the options object; `""`, `null` and `undefined` mean defaults.
    pub fn from_json(json: &str) -> Result<Options> {
        let json = json.trim();
        if json.is_empty() || json == "null" || json == "undefined" {
            return Ok(Options::default());
        }
        let v: Value = serde_json::from_str(json).map_err(|e| format!("invalid options: {e}"))?;
        let Value::Object(mut m) = v else { return Err("invalid options: not an object".into()) };
        let text = match m.remove("text") {
            None | Some(Value::Null) => None,
            Some(Value::String(s)) => Some(s),
            Some(v) => return Err(format!("invalid options: text must be a string, got {v}")),
        };
        let font = match m.remove("font") {
            None | Some(Value::Null) => None,
            Some(Value::String(s)) => Some(s),
            Some(v) => return Err(format!("invalid options: font must be a string, got {v}")),
        };
        // Checked now, so that a typo or a bad value fails at once.
        Settings::default().update(&Value::Object(m.clone())).map_err(|e| format!("invalid options: {e}"))?;
        // `undefined` fields arrive as absent; `null` keeps the default except where null
        // is a value (looping: auto, gifBackground: none).
        Ok(Options { text, font, params: m })
    }

    /// The settings these options describe, validated.
    pub fn settings(&self) -> Result<Settings> {
        let mut s = Settings::default();
        s.update(&Value::Object(self.params.clone())).map_err(msg)?;
        s.text.text = self.text.clone().unwrap_or_default();
        s.validate().map_err(msg)?;
        Ok(s)
    }

    /// The drawing style: `base` with the style options (`color`, `background`, `margin`)
    /// given here; other options are ignored.
    pub fn style(&self, base: &StyleSettings) -> Result<StyleSettings> {
        let mut s = Settings { style: base.clone(), ..Settings::default() };
        for (k, v) in &self.params {
            if param(k).is_some_and(|p| p.group == Group::Style) {
                s.set(k, v.clone()).map_err(msg)?;
            }
        }
        s.validate().map_err(msg)?;
        Ok(s.style)
    }

    /// The source: the text in a bundled font by name, or in `font_data`, with the bundled
    /// fallbacks.
    pub fn source(&self, font_data: Option<&[u8]>) -> Result<Source> {
        match font_data {
            Some(bytes) => {
                let font = Font::from_bytes(bytes.to_vec(), 0).map_err(|e| format!("cannot use the font file: {e}"))?;
                let reference = FontRef { family: font.family_name(), source: "file".into() };
                Ok(Source::Text { fonts: bundled::with_fallback(font), font: reference })
            }
            None => Source::bundled_text(self.font.as_deref().unwrap_or(bundled::NAMES[0])).map_err(msg),
        }
    }
}

/// Decodes GIF bytes within the default [`wakey::Limits`], as the CLI does (a bomb is an
/// error, not an out-of-memory abort).
pub fn decode(bytes: &[u8]) -> Result<DecodedGif> {
    Limits::default().decode_gif(bytes).map_err(|e| format!("cannot use the GIF: {e}"))
}

/// Tracks key points with the built-in tracker (`keypoints`, `keypointRim`, `gifBackground`).
pub fn track(gif: &DecodedGif, opts: &Options) -> Result<KeypointTracks> {
    let s = opts.settings()?;
    wakey::track(gif, &s.params, &Budget::new(Limits::default(), None)).map(|t| t.0).map_err(msg)
}

/// Key points from JSON (the CLI's key point file), checked against and scaled to the GIF.
pub fn tracks_from_json(json: &str, gif: &DecodedGif) -> Result<KeypointTracks> {
    let file = serde_json::from_str(json).map_err(|e| format!("not valid key point JSON: {e}"))?;
    wakey::pipeline::keypoints_for(file, gif).map_err(msg)
}

/// Shapes, aligns and optimises: the animation as a project, ready to render or encode.
pub fn animate(
    gif: &DecodedGif,
    tracks: &KeypointTracks,
    opts: &Options,
    font_data: Option<&[u8]>,
    gif_name: Option<String>,
) -> Result<Project> {
    let settings = opts.settings()?;
    let source = opts.source(font_data)?;
    let run_opts = RunOptions { gif_name, ..RunOptions::default() };
    Ok(run(&source, Motion::Keypoints(tracks.clone()), &settings, gif, run_opts).map_err(msg)?.project)
}

/// The format a name stands for: a `--format` name or a file extension. Video formats
/// need an ffmpeg process, which a browser does not have.
pub fn format(name: &str) -> Result<Format> {
    let f = format_any(name)?;
    if Format::VIDEO.contains(&f) {
        return Err(format!("{} needs ffmpeg, which the browser build does not have: use gif, webp or apng", f.name()));
    }
    Ok(f)
}

fn format_any(name: &str) -> Result<Format> {
    Format::from_name(name)
        .or_else(|_| {
            let n = name.trim().trim_start_matches('.').to_ascii_lowercase();
            Format::ALL.into_iter().find(|f| f.extension() == n).ok_or(())
        })
        .map_err(|_| format!("unknown output format '{name}': use one of {}", Format::ALL.map(Format::name).join(", ")))
}

/// Encodes a project.
pub fn encode(project: &Project, format: Format) -> Result<Vec<u8>> {
    export(project, format).map_err(msg)
}

/// Encodes a project with the output options of `opts` (`speed`, `loop`, `preset`, ...: the
/// schema's output group; other options are ignored), through the facade's one export call;
/// `gif` for `compose`.
pub fn encode_with(project: &Project, format: Format, opts: &Options, gif: Option<&DecodedGif>) -> Result<Vec<u8>> {
    let out = opts.settings()?.output;
    let format = out.format(format).map_err(msg)?;
    Ok(export_output(project, format, &out, gif).map_err(msg)?.bytes)
}

/// One frame as straight RGBA on the canvas every frame shares: `(width, height, pixels)`.
pub fn render_frame(project: &Project, frame: usize) -> Result<(u32, u32, Vec<u8>)> {
    let anim = &project.animation;
    if frame >= anim.frames.len() {
        return Err(format!("frame {frame} does not exist: the animation has {} frames", anim.frames.len()));
    }
    let style = wakey::export::style_of(&project.style).map_err(msg)?;
    let canvas = wakey::export::canvas_of(anim, &project.style).map_err(msg)?;
    let img = wakey::render::render_frame(anim, frame, &style, &canvas).map_err(msg)?;
    Ok((img.width, img.height, img.data))
}

/// The size of the canvas every frame shares.
pub fn canvas_size(project: &Project) -> (u32, u32) {
    wakey::export::canvas_of(&project.animation, &project.style).map(|c| (c.width, c.height)).unwrap_or((0, 0))
}

/// GIF bytes in, encoded animation out: the whole pipeline in one call.
pub fn generate(gif_bytes: &[u8], opts: &Options, format_name: &str, font_data: Option<&[u8]>) -> Result<Vec<u8>> {
    let format = format(format_name)?;
    // Fail on bad options before the long work.
    let settings = opts.settings()?;
    let source = opts.source(font_data)?;
    let gif = decode(gif_bytes)?;
    let project = run(&source, Motion::Tracker, &settings, &gif, RunOptions::default()).map_err(msg)?.project;
    let format = settings.output.format(format).map_err(msg)?;
    Ok(export_output(&project, format, &settings.output, Some(&gif)).map_err(msg)?.bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wakey::core::MotionMode;
    use wakey::Align;

    fn sample_gif() -> Vec<u8> {
        let s = wakey_synth::sample_blob();
        let frames: Vec<_> = s
            .frames
            .iter()
            .map(|f| wakey::render::Rgba { width: s.width, height: s.height, data: f.rgba.clone() })
            .collect();
        let delays: Vec<u32> = s.frames.iter().map(|f| f.delay_ms).collect();
        wakey::render::encode_gif(&frames, &delays, &Default::default()).unwrap()
    }

    fn opts(json: &str) -> Options {
        Options::from_json(json).unwrap()
    }

    #[test]
    fn options_parse_and_refuse_typos() {
        assert_eq!(Options::from_json("").unwrap(), Options::default());
        assert_eq!(Options::from_json("null").unwrap(), Options::default());
        let o = opts(
            r#"{"text":"Hi","letterSpacing":2,"align":"left","mode":"absolute","coupleGlyphs":true,"maxGlyphLean":12}"#,
        );
        let s = o.settings().unwrap();
        assert_eq!(s.text.letter_spacing, 2.0);
        assert_eq!(s.text.align, Align::Left);
        assert_eq!(s.params.deform.mode, MotionMode::Absolute);
        assert!(s.params.deform.couple_glyphs);
        assert_eq!(s.params.deform.max_glyph_lean, 12.0);
        let e = Options::from_json(r#"{"colour":"red"}"#).unwrap_err();
        assert!(e.contains("colour"), "{e}");
        let e = Options::from_json(r#"{"text":"Hi","size":0}"#).unwrap_err();
        assert!(e.contains("size"), "{e}");
        assert!(Options::from_json(r#"{"color":"nope"}"#).unwrap_err().contains("nope"));
        assert!(opts(r#"{"font":"comic"}"#).source(None).unwrap_err().contains("akronim"));
        assert!(opts("{}").source(Some(b"not a font")).is_err());
    }

    #[test]
    fn formats_by_name_or_extension() {
        assert_eq!(format("gif").unwrap(), Format::Gif);
        assert_eq!(format("lottie.json").unwrap(), Format::Lottie);
        assert_eq!(format(".SVG").unwrap(), Format::Svg);
        assert!(format("bmp").unwrap_err().contains("svg-css"));
        assert!(format("mp4").unwrap_err().contains("ffmpeg"));
    }

    #[test]
    fn pipeline_end_to_end() {
        let bytes = sample_gif();
        let gif = decode(&bytes).unwrap();
        let o = opts(r#"{"text":"Hi","font":"akronim","color":"tomato","keypoints":6}"#);
        let tracks = track(&gif, &o).unwrap();
        assert_eq!(tracks.count(), 6);
        assert_eq!(tracks.frame_count(), gif.frames.len());
        let round = tracks_from_json(&tracks.to_json(), &gif).unwrap();
        assert_eq!(round.frame_count(), tracks.frame_count());
        let p = animate(&gif, &tracks, &o, None, None).unwrap();
        assert_eq!(p.animation.frames.len(), gif.frames.len());
        assert_eq!(p.font.source, "bundled:akronim");
        let (w, h, px) = render_frame(&p, 1).unwrap();
        assert_eq!((w, h), canvas_size(&p));
        assert_eq!(px.len(), (w * h * 4) as usize);
        // Tomato text on white: some pixel is strongly red.
        assert!(px.chunks(4).any(|c| c[0] > 200 && c[1] < 140 && c[2] < 120));
        assert!(render_frame(&p, 999).is_err());
        let out = encode(&p, Format::Gif).unwrap();
        assert_eq!(decode(&out).unwrap().frames.len(), gif.frames.len());
        let svg = String::from_utf8(encode(&p, Format::Svg).unwrap()).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
        let direct = generate(&bytes, &o, "gif", None).unwrap();
        assert_eq!(decode(&direct).unwrap().frames.len(), gif.frames.len());
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert!(decode(b"GIF89a garbage").is_err());
        assert!(decode(&[]).is_err());
        let gif = decode(&sample_gif()).unwrap();
        assert!(tracks_from_json("{", &gif).is_err());
        assert!(generate(&sample_gif(), &opts(r#"{"text":"   "}"#), "gif", None).unwrap_err().contains("empty"));
        assert!(generate(&sample_gif(), &opts(r#"{"text":"x"}"#), "bmp", None).is_err());
    }
}

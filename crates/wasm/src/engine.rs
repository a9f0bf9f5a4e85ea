//! The pipeline behind the JS API, in plain Rust so that it is tested natively.
//! Everything here goes through the `wakey` facade; nothing of the pipeline is redone.

use serde::Deserialize;
use wakey::core::{KeypointTracks, Mode};
use wakey::motion::{DecodedGif, FileKeypoints, KeypointSource};
use wakey::pipeline::{gif_delays, TextAlign};
use wakey::text::{bundled, Font};
use wakey::{export, FontRef, Format, GifRef, Job, Project, StyleSettings};

/// Errors reach JS as `Error` objects with this message.
pub type Result<T> = std::result::Result<T, String>;

fn msg(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The options object of the JS API (`WakeyOptions` in the `.d.ts`). Every field is
/// optional; a missing one keeps the CLI's default. Unknown fields are refused so that a
/// typo ("colour") is an error rather than silently ignored.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct Options {
    pub text: Option<String>,
    /// A bundled font: "inter" (default), "akronim" or "noto-sans".
    pub font: Option<String>,
    pub size: Option<f64>,
    pub align: Option<TextAlign>,
    pub letter_spacing: Option<f64>,
    pub line_height: Option<f64>,
    pub color: Option<String>,
    pub background: Option<String>,
    pub margin: Option<f64>,
    pub keypoints: Option<usize>,
    pub gif_background: Option<String>,
    pub alpha: Option<f64>,
    pub e: Option<f64>,
    pub neighbors: Option<usize>,
    pub mode: Option<Mode>,
    pub amplitude: Option<f64>,
    pub smoothness: Option<f64>,
    pub looping: Option<bool>,
    pub couple_glyphs: Option<bool>,
    pub densify: Option<f64>,
}

impl Options {
    /// Parses the JSON form of the options object; `""`, `null` and `undefined` mean defaults.
    pub fn from_json(json: &str) -> Result<Options> {
        let json = json.trim();
        if json.is_empty() || json == "null" || json == "undefined" {
            return Ok(Options::default());
        }
        serde_json::from_str(json).map_err(|e| format!("invalid options: {e}"))
    }

    /// The job these options describe, validated.
    pub fn job(&self) -> Result<Job> {
        let mut job = Job::new(self.text.as_deref().unwrap_or(""));
        let t = &mut job.text;
        set(&mut t.size, self.size);
        set(&mut t.align, self.align);
        set(&mut t.letter_spacing, self.letter_spacing);
        set(&mut t.line_height, self.line_height);
        let p = &mut job.params;
        set(&mut p.keypoints, self.keypoints);
        if let Some(bg) = &self.gif_background {
            let c = wakey::color::parse_color(bg).map_err(msg)?;
            p.gif_background = Some([c[0], c[1], c[2]]);
        }
        let d = &mut p.deform;
        set(&mut d.alpha, self.alpha);
        set(&mut d.e, self.e);
        set(&mut d.neighbors, self.neighbors);
        set(&mut d.mode, self.mode);
        set(&mut d.amplitude, self.amplitude);
        set(&mut d.smoothness, self.smoothness);
        set(&mut d.couple_glyphs, self.couple_glyphs);
        set(&mut d.densify, self.densify);
        if self.looping.is_some() {
            d.looping = self.looping;
        }
        job.validate().map_err(msg)?;
        Ok(job)
    }

    /// The drawing style, validated; `base` supplies what the options leave out.
    pub fn style(&self, base: &StyleSettings) -> Result<StyleSettings> {
        let s = StyleSettings {
            color: self.color.clone().unwrap_or_else(|| base.color.clone()),
            background: self.background.clone().unwrap_or_else(|| base.background.clone()),
            margin: self.margin.unwrap_or(base.margin),
        };
        wakey::export::style_of(&s).map_err(msg)?;
        if !(s.margin.is_finite() && (0.0..=2000.0).contains(&s.margin)) {
            return Err(format!("margin must be from 0 to 2000 px, got {}", s.margin));
        }
        Ok(s)
    }

    /// The primary font (a bundled one by name, or `font_data`) with the bundled fallback.
    pub fn fonts(&self, font_data: Option<&[u8]>) -> Result<(Vec<Font>, FontRef)> {
        let (font, source) = match font_data {
            Some(bytes) => (
                Font::from_bytes(bytes.to_vec(), 0).map_err(|e| format!("cannot use the font file: {e}"))?,
                "file".to_string(),
            ),
            None => {
                let name = self.font.as_deref().unwrap_or(bundled::NAMES[0]);
                let font = bundled::by_name(name).ok_or_else(|| {
                    format!("unknown font '{name}': the bundled fonts are {}", bundled::NAMES.join(", "))
                })?;
                (font, format!("bundled:{}", name.trim().to_ascii_lowercase()))
            }
        };
        let family = font.family_name();
        Ok((bundled::with_fallback(font), FontRef { family, source }))
    }
}

fn set<T>(slot: &mut T, v: Option<T>) {
    if let Some(v) = v {
        *slot = v;
    }
}

/// Decodes GIF bytes within the default [`wakey::Limits`], as the CLI does (a bomb is an
/// error, not an out-of-memory abort).
pub fn decode(bytes: &[u8]) -> Result<DecodedGif> {
    wakey::Limits::default().decode_gif(bytes).map_err(|e| format!("cannot use the GIF: {e}"))
}

/// Tracks key points with the built-in tracker (`keypoints`, `gifBackground` matter).
pub fn track(gif: &DecodedGif, opts: &Options) -> Result<KeypointTracks> {
    // Only the motion options count here; the text may still be empty.
    let mut o = opts.clone();
    o.text = Some("x".into());
    o.job()?.track(gif).map_err(msg)
}

/// Key points from JSON (the CLI's key point file), checked against and scaled to the GIF.
pub fn tracks_from_json(json: &str, gif: &DecodedGif) -> Result<KeypointTracks> {
    let t = KeypointTracks::from_json(json, Some((gif.width, gif.height))).map_err(msg)?;
    FileKeypoints(t).keypoints(gif).map_err(msg)
}

/// Shapes, aligns and optimises: the animation as a project, ready to render or encode.
pub fn animate(
    gif: &DecodedGif,
    tracks: &KeypointTracks,
    opts: &Options,
    font_data: Option<&[u8]>,
    gif_name: Option<String>,
) -> Result<Project> {
    let job = opts.job()?;
    let style = opts.style(&StyleSettings::default())?;
    let (fonts, font_ref) = opts.fonts(font_data)?;
    let tracks = FileKeypoints(tracks.clone()).keypoints(gif).map_err(msg)?;
    let outline = job.shape(&fonts).map_err(msg)?;
    let r = job.run_with_tracks(&outline, &tracks, &gif_delays(gif), None, &mut |_, _, _| {}).map_err(msg)?;
    Ok(Project::new(
        job.text.clone(),
        font_ref,
        job.params.clone(),
        style,
        GifRef { name: gif_name, width: gif.width, height: gif.height, frames: gif.frames.len() },
        &r.tracks,
        r.animation,
    ))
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
    opts.job()?;
    opts.style(&StyleSettings::default())?;
    let gif = decode(gif_bytes)?;
    let tracks = track(&gif, opts)?;
    let project = animate(&gif, &tracks, opts, font_data, None)?;
    encode(&project, format)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let o = opts(r#"{"text":"Hi","letterSpacing":2,"align":"left","mode":"absolute","coupleGlyphs":true}"#);
        assert_eq!(o.letter_spacing, Some(2.0));
        let job = o.job().unwrap();
        assert_eq!(job.text.align, TextAlign::Left);
        assert_eq!(job.params.deform.mode, Mode::Absolute);
        assert!(job.params.deform.couple_glyphs);
        let e = Options::from_json(r#"{"colour":"red"}"#).unwrap_err();
        assert!(e.contains("colour"), "{e}");
        assert!(opts(r#"{"text":"Hi","size":0}"#).job().unwrap_err().contains("size"));
        assert!(opts(r#"{"color":"nope"}"#).style(&Default::default()).unwrap_err().contains("nope"));
        assert!(opts(r#"{"font":"comic"}"#).fonts(None).unwrap_err().contains("akronim"));
        assert!(opts("{}").fonts(Some(b"not a font")).is_err());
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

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

/// Decodes a driving animation (GIF, APNG or animated WebP, told apart by its first bytes)
/// within the default [`wakey::Limits`], as the CLI does (a bomb is an error, not an
/// out-of-memory abort). A video is refused: the browser build has no video decoder.
pub fn decode(bytes: &[u8]) -> Result<DecodedGif> {
    Limits::default().decode_animation_with(bytes, None).map_err(|e| format!("cannot use the animation: {e}"))
}

/// An animation from frames the caller decoded (the extension's videos, which the browser
/// decodes): `delays_ms.len()` frames of `width × height` straight RGBA, one after another in
/// `rgba`, within the default [`wakey::Limits`].
pub fn from_frames(width: u32, height: u32, rgba: &[u8], delays_ms: &[u32]) -> Result<DecodedGif> {
    let n = delays_ms.len();
    if width == 0 || height == 0 || n == 0 {
        return Err(format!("cannot use the animation: it has {width}×{height} pixels and {n} frames"));
    }
    let size = width as usize * height as usize * 4;
    if size.checked_mul(n) != Some(rgba.len()) {
        return Err(format!(
            "cannot use the animation: {n} frames of {width}×{height} RGBA are {} bytes, not {}",
            size.saturating_mul(n),
            rgba.len()
        ));
    }
    let frames = rgba
        .chunks_exact(size)
        .zip(delays_ms)
        .map(|(f, &d)| wakey::motion::Frame { rgba: f.to_vec(), delay_ms: d.max(10) })
        .collect();
    let gif = DecodedGif { width, height, frames };
    Limits::default().check_gif(&gif).map_err(|e| format!("cannot use the animation: {e}"))?;
    Ok(gif)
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
    let style = export::style_of(&project.style).map_err(msg)?;
    let canvas = export::canvas_of(anim, &project.style).map_err(msg)?;
    let img = wakey::render::render_frame(anim, frame, &style, &canvas).map_err(msg)?;
    Ok((img.width, img.height, img.data))
}

/// The size of the canvas every frame shares.
pub fn canvas_size(project: &Project) -> (u32, u32) {
    export::canvas_of(&project.animation, &project.style).map(|c| (c.width, c.height)).unwrap_or((0, 0))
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

/// What [`Preview::deform`] returns: the control points of the frames asked for, in the
/// shape of `POST /api/preview`'s `frames` (flat `[x0, y0, x1, y1, …]` per frame).
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewFrames {
    /// The frame index of each entry of `points`.
    pub frames: Vec<usize>,
    /// Per frame asked for, its control points as `[x0, y0, x1, y1, …]`.
    pub points: Vec<Vec<f64>>,
    /// Control points per frame (the outline's, after any densification).
    pub point_count: usize,
    /// The box around the rest outline and every frame computed: `[x0, y0, x1, y1]`.
    pub bounds: [f64; 4],
    /// The contours of the deformed outline (densification changes them) as `/api/preview`
    /// gives them: `(part, verbs as "MLQCZ" letters, first point, point count)`.
    pub contours: Vec<(u32, String, u32, u32)>,
}

/// The deformation stage alone, for previews in the browser: built once from what the server
/// sent (the GIF and the rest outline, before densification), it deforms the outline again
/// for new parameters or corrected key points without shaping or tracking.
///
/// It runs [`wakey::generate`] with [`wakey::Source::Outline`] and the key points at hand, as
/// the server's `/api/preview` does, so the frames are the server's for the same settings.
#[derive(Debug, Clone)]
pub struct Preview {
    gif: DecodedGif,
    outline: std::sync::Arc<wakey::core::Outline>,
}

impl Preview {
    /// A preview engine for a GIF and the rest outline (the JSON of a `wakey::core::Outline`,
    /// `engine.outline` of `POST /api/preview?engine=1`).
    pub fn new(gif: DecodedGif, outline_json: &str) -> Result<Preview> {
        let outline: wakey::core::Outline =
            serde_json::from_str(outline_json).map_err(|e| format!("not a valid outline: {e}"))?;
        Preview::from_outline(gif, outline)
    }

    /// A preview engine for a GIF and an outline at hand.
    pub fn from_outline(gif: DecodedGif, outline: wakey::core::Outline) -> Result<Preview> {
        outline.validate().map_err(|e| format!("not a valid outline: {e}"))?;
        if outline.is_empty() {
            return Err("the outline has no points".into());
        }
        Limits::default().check_gif(&gif).map_err(msg)?;
        Ok(Preview { gif, outline: std::sync::Arc::new(outline) })
    }

    /// Frames of the GIF.
    pub fn frame_count(&self) -> usize {
        self.gif.frames.len()
    }

    /// Control points of the rest outline (before densification).
    pub fn point_count(&self) -> usize {
        self.outline.len()
    }

    /// Deforms the outline by the key points (the key point JSON, as `tracks_from_json`
    /// reads it) with the parameters of `opts` (its deformation and guard parameters count;
    /// text, font and style do not, the outline being given).
    ///
    /// `only`: `None` computes every frame (the full preview). `Some(frames)` computes just
    /// those (a draft, e.g. the frame on screen while a slider is dragged): they are solved
    /// one by one (λ = 0), against the first frame's key points as the full run does, so
    /// each equals the full preview's frame at λ = 0.
    pub fn deform(&self, opts: &Options, keypoints_json: &str, only: Option<&[usize]>) -> Result<PreviewFrames> {
        let mut settings = opts.settings()?;
        let tracks = tracks_from_json(keypoints_json, &self.gif)?;
        let n = self.gif.frames.len();
        let reference = FontRef { family: String::new(), source: "preview".into() };
        let source = Source::Outline { outline: self.outline.clone(), reference };
        let (gif, tracks, frames) = match only {
            None => (std::borrow::Cow::Borrowed(&self.gif), tracks, (0..n).collect::<Vec<_>>()),
            Some(want) => {
                if want.is_empty() {
                    return Err("no frames asked for".into());
                }
                if let Some(&f) = want.iter().find(|&&f| f >= n) {
                    return Err(format!("frame {f} does not exist: the GIF has {n} frames"));
                }
                let mut frames = want.to_vec();
                frames.sort_unstable();
                frames.dedup();
                // The first frame stays first: relative motion is measured from it. Solved
                // frame by frame, the others do not depend on each other.
                let mut keep = frames.clone();
                if keep[0] != 0 {
                    keep.insert(0, 0);
                }
                settings.params.deform.solve.smoothness = None;
                let sub = DecodedGif {
                    width: self.gif.width,
                    height: self.gif.height,
                    frames: keep.iter().map(|&f| self.gif.frames[f].clone()).collect(),
                };
                let mut t = tracks.clone();
                t.frames = keep.iter().map(|&f| tracks.frames[f].clone()).collect();
                if let Some(c) = &tracks.confidence {
                    t.confidence = Some(keep.iter().map(|&f| c[f].clone()).collect());
                }
                (std::borrow::Cow::Owned(sub), t, frames)
            }
        };
        let g = run(&source, Motion::Keypoints(tracks), &settings, &gif, RunOptions::default()).map_err(msg)?;
        let anim = &g.project.animation;
        // With a subset, the animation holds the first frame too when it was not asked for.
        let skip = anim.frames.len() - frames.len();
        let points: Vec<Vec<f64>> =
            anim.frames[skip..].iter().map(|f| f.iter().flat_map(|p| [p.x, p.y]).collect()).collect();
        let b = anim.bounds();
        let contours = anim
            .outline
            .contours
            .iter()
            .map(|c| (c.part, c.verbs.iter().map(|v| v.letter()).collect(), c.first_point, c.point_count))
            .collect();
        Ok(PreviewFrames {
            frames,
            points,
            point_count: anim.outline.len(),
            bounds: [b.x0, b.y0, b.x1, b.y1],
            contours,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wakey::core::MotionMode;
    use wakey::Align;

    fn sample_gif() -> Vec<u8> {
        wakey::sample::gif().unwrap()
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
        assert_eq!(s.params.deform.solve.mode, MotionMode::Absolute);
        assert!(s.params.deform.solve.couple_glyphs);
        assert_eq!(s.params.deform.guards.unwrap().max_glyph_lean, Some(12.0));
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
    fn apng_and_webp_drive_like_the_gif_and_a_video_is_refused() {
        let gif = decode(&sample_gif()).unwrap();
        let (frames, delays) = (wakey::gif_frames(&gif), wakey::gif_delays(&gif));
        for bytes in [
            wakey::render::encode_apng(&frames, &delays).unwrap(),
            wakey::render::encode_webp(&frames, &delays).unwrap(),
        ] {
            let a = decode(&bytes).unwrap();
            assert_eq!((a.width, a.height, a.frames.len()), (gif.width, gif.height, gif.frames.len()));
            assert!(a.frames.iter().zip(&gif.frames).all(|(p, q)| p.rgba == q.rgba && p.delay_ms == q.delay_ms));
            assert!(decode(&bytes[..bytes.len() / 2]).is_err());
        }
        // An MP4's first box: recognised, and refused with the reason.
        let mp4 = [&[0, 0, 0, 24][..], b"ftypisom", &[0; 12]].concat();
        let e = decode(&mp4).unwrap_err();
        assert!(e.starts_with("cannot use the animation") && e.contains("MP4"), "{e}");
    }

    #[test]
    fn frames_decoded_elsewhere_make_an_animation_within_the_limits() {
        let gif = decode(&sample_gif()).unwrap();
        let rgba: Vec<u8> = gif.frames.iter().flat_map(|f| f.rgba.iter().copied()).collect();
        let delays: Vec<u32> = gif.frames.iter().map(|f| f.delay_ms).collect();
        assert_eq!(from_frames(gif.width, gif.height, &rgba, &delays).unwrap(), gif);
        assert!(from_frames(gif.width, gif.height, &rgba[1..], &delays).unwrap_err().contains("bytes"));
        assert!(from_frames(0, gif.height, &[], &delays).is_err());
        assert!(from_frames(gif.width, gif.height, &[], &[]).is_err());
        // Over the frame limit (2,000 by default) of one-pixel frames.
        let e = from_frames(1, 1, &vec![0; 4 * 2001], &[40; 2001]).unwrap_err();
        assert!(e.contains("frames"), "{e}");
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

    /// The sample GIF, its tracks, and "Hi" shaped in Akronim: what a server would send.
    fn preview_inputs() -> (DecodedGif, KeypointTracks, wakey::core::Outline) {
        let gif = decode(&sample_gif()).unwrap();
        let tracks = track(&gif, &opts(r#"{"keypoints":6}"#)).unwrap();
        let job = wakey::Job::new("Hi");
        let Source::Text { fonts, .. } = Source::bundled_text("akronim").unwrap() else { unreachable!() };
        let outline = job.shape(&fonts, &Budget::unlimited()).unwrap();
        (gif, tracks, outline)
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn preview_matches_the_whole_pipeline() {
        let (gif, tracks, outline) = preview_inputs();
        let kp = tracks.to_json();
        let pv = Preview::new(gif.clone(), &serde_json::to_string(&outline).unwrap()).unwrap();
        assert_eq!(pv.frame_count(), gif.frames.len());
        assert_eq!(pv.point_count(), outline.len());
        let o = opts(r#"{"text":"Hi","font":"akronim","alpha":5,"maxGlyphLean":12}"#);
        let full = pv.deform(&o, &kp, None).unwrap();
        assert_eq!(full.frames, (0..gif.frames.len()).collect::<Vec<_>>());
        // The same as shaping, aligning and optimising in one call (the server's path).
        let tracks_in = tracks_from_json(&kp, &gif).unwrap();
        let p = animate(&gif, &tracks_in, &o, None, None).unwrap();
        assert_eq!(full.points.len(), p.animation.frames.len());
        for (a, b) in full.points.iter().zip(&p.animation.frames) {
            let b: Vec<f64> = b.iter().flat_map(|q| [q.x, q.y]).collect();
            assert!(max_diff(a, &b) < 1e-9);
        }
        let bb = p.animation.bounds();
        assert_eq!(full.bounds, [bb.x0, bb.y0, bb.x1, bb.y1]);
        // α counts: a stiffer text moves its points differently.
        let soft = pv.deform(&opts(r#"{"alpha":0,"maxGlyphLean":12}"#), &kp, None).unwrap();
        let moved = soft.points.iter().zip(&full.points).map(|(a, b)| max_diff(a, b)).fold(0.0, f64::max);
        assert!(moved > 0.5, "α changed nothing ({moved})");
        // Densification adds points, to the deformed outline only.
        let dense = pv.deform(&opts(r#"{"densify":0.02}"#), &kp, None).unwrap();
        assert!(dense.point_count > outline.len());
        assert_eq!(dense.contours.len(), outline.contours.len());
        assert_eq!(dense.contours.iter().map(|c| c.3 as usize).sum::<usize>(), dense.point_count);
        assert_eq!(full.contours.iter().map(|c| c.3 as usize).sum::<usize>(), outline.len());
        assert_eq!(full.contours[0].1.chars().next(), Some('M'));
        assert_eq!(dense.points[0].len(), 2 * dense.point_count);
    }

    #[test]
    fn a_draft_frame_is_the_full_preview_frame_at_zero_smoothness() {
        let (gif, tracks, outline) = preview_inputs();
        let kp = tracks.to_json();
        let pv = Preview::from_outline(gif, outline).unwrap();
        let full0 = pv.deform(&opts(r#"{"alpha":3,"smoothness":0}"#), &kp, None).unwrap();
        for want in [vec![0], vec![7], vec![11, 3, 3]] {
            // The smoothness given is ignored: drafts are solved frame by frame.
            let d = pv.deform(&opts(r#"{"alpha":3,"smoothness":0.5}"#), &kp, Some(&want)).unwrap();
            let mut sorted = want.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(d.frames, sorted);
            for (f, pts) in d.frames.iter().zip(&d.points) {
                assert!(max_diff(pts, &full0.points[*f]) < 1e-9, "frame {f}");
            }
        }
        // With smoothness the full preview differs from the draft somewhere.
        let smooth = pv.deform(&opts(r#"{"alpha":3,"smoothness":0.5}"#), &kp, None).unwrap();
        assert!(smooth.points.iter().zip(&full0.points).any(|(a, b)| max_diff(a, b) > 1e-3));
    }

    #[test]
    fn preview_refuses_bad_input() {
        let (gif, tracks, outline) = preview_inputs();
        assert!(Preview::new(gif.clone(), "{").unwrap_err().contains("outline"));
        assert!(Preview::from_outline(gif.clone(), wakey::core::Outline::default()).unwrap_err().contains("no points"));
        let mut broken = outline.clone();
        broken.contours[0].point_count += 1;
        assert!(Preview::from_outline(gif.clone(), broken).is_err());
        let pv = Preview::from_outline(gif.clone(), outline).unwrap();
        let kp = tracks.to_json();
        let n = gif.frames.len();
        assert!(pv.deform(&Options::default(), &kp, Some(&[n])).unwrap_err().contains("does not exist"));
        assert!(pv.deform(&Options::default(), &kp, Some(&[])).is_err());
        assert!(pv.deform(&Options::default(), "[1]", None).is_err());
        let mut short = tracks.clone();
        short.frames.truncate(2);
        assert!(pv.deform(&Options::default(), &short.to_json(), None).is_err());
        assert!(Options::from_json(r#"{"alpha":-1}"#).is_err());
    }
}

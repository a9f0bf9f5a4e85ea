use std::str::FromStr;

use rustybuzz::{Feature, UnicodeBuffer};
use ttf_parser::{GlyphId, OutlineBuilder};
use wakey_core::{Contour, Outline, Part, Point, Rect, Verb};

use crate::{Font, TextError};

/// Longest text [`layout`] accepts, in characters (Unicode scalar values).
pub const MAX_CHARS: usize = 2_000;

/// Largest font size [`layout`] accepts, in px per em.
pub const MAX_SIZE: f64 = 10_000.0;

/// Horizontal alignment of each line within the layout box; `"left"`, `"center"` or
/// `"right"` in project files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Align {
    /// Lines start at the left edge.
    #[default]
    Left,
    /// Lines are centred.
    Center,
    /// Lines end at the right edge.
    Right,
}

/// How text is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutOptions {
    /// Font size in px per em.
    pub size: f64,
    /// Distance between baselines, as a multiple of `size`.
    pub line_height: f64,
    /// Alignment of each line within the widest line.
    pub align: Align,
    /// Extra px between clusters (not after a line's last one). Negative tightens.
    /// Non-zero spacing turns optional ligatures off, as CSS does.
    pub letter_spacing: f64,
}

impl Default for LayoutOptions {
    fn default() -> Self {
        LayoutOptions { size: 96.0, line_height: 1.2, align: Align::Left, letter_spacing: 0.0 }
    }
}

impl LayoutOptions {
    fn validate(&self) -> Result<(), TextError> {
        let bad = |m: String| Err(TextError::InvalidOptions(m));
        if !(self.size.is_finite() && self.size > 0.0 && self.size <= MAX_SIZE) {
            return bad(format!("size must be above 0 and at most {MAX_SIZE} px, not {}", self.size));
        }
        if !(self.line_height.is_finite() && (0.0..=100.0).contains(&self.line_height)) {
            return bad(format!("line height must be between 0 and 100, not {}", self.line_height));
        }
        if !(self.letter_spacing.is_finite() && self.letter_spacing.abs() <= MAX_SIZE) {
            return bad(format!(
                "letter spacing must be finite and at most {MAX_SIZE} px, not {}",
                self.letter_spacing
            ));
        }
        Ok(())
    }
}

/// Shapes and lays out `text`, returning every glyph's control points.
///
/// - `fonts`: the primary font first, then fallbacks. Each character is set in the first
///   font that has it (whitespace and combining marks stay in the font of the run they
///   follow when it has them), and each run of one font is shaped on its own.
/// - Lines split on `\n`. `\t` becomes a space, `\r` and other control characters are
///   dropped, and whitespace no font has becomes a plain space.
/// - Glyphs without an outline (spaces) take room but add no [`Part`].
/// - Runs are placed left to right in logical order: right-to-left scripts are shaped
///   right to left within a run, but there is no bidirectional reordering across runs.
///
/// Errors: [`TextError::Empty`] for empty or whitespace-only text, [`TextError::TooLong`]
/// above [`MAX_CHARS`], [`TextError::MissingGlyph`] when no font has a character.
pub fn layout(text: &str, fonts: &[Font], opts: &LayoutOptions) -> Result<Outline, TextError> {
    layout_with_max(text, fonts, opts, Some(MAX_CHARS))
}

/// [`layout`] with another bound on the text's length in characters; `None` turns it
/// off (the caller bounds the work another way, e.g. with a time limit).
pub fn layout_with_max(
    text: &str,
    fonts: &[Font],
    opts: &LayoutOptions,
    max_chars: Option<usize>,
) -> Result<Outline, TextError> {
    // The parsers and shaper can panic on corrupt tables (overflow checks); that must not
    // take the caller down where unwinding exists.
    guard(|| layout_unguarded(text, fonts, opts, max_chars))
}

/// Runs `f`, turning a panic into [`TextError::InvalidFont`].
pub(crate) fn guard<T>(f: impl FnOnce() -> Result<T, TextError>) -> Result<T, TextError> {
    #[cfg(panic = "unwind")]
    {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|_| {
            Err(TextError::InvalidFont("the font data is corrupt: reading or shaping it failed".into()))
        })
    }
    #[cfg(not(panic = "unwind"))]
    f()
}

fn layout_unguarded(
    text: &str,
    fonts: &[Font],
    opts: &LayoutOptions,
    max_chars: Option<usize>,
) -> Result<Outline, TextError> {
    if fonts.is_empty() {
        return Err(TextError::NoFonts);
    }
    opts.validate()?;
    let len = text.chars().count();
    if let Some(max) = max_chars.filter(|&m| len > m) {
        return Err(TextError::TooLong { len, max });
    }
    let lines = clean(text);
    if lines.iter().flatten().all(|c| c.ch.is_whitespace()) {
        return Err(TextError::Empty);
    }
    let faces: Vec<_> = fonts.iter().map(|f| rustybuzz::Face::from_face(f.face())).collect();
    let scales: Vec<f64> = faces.iter().map(|f| opts.size / f64::from(f.units_per_em())).collect();
    let features: Vec<Feature> = if opts.letter_spacing != 0.0 {
        ["-liga", "-clig", "-dlig"].iter().filter_map(|f| Feature::from_str(f).ok()).collect()
    } else {
        Vec::new()
    };

    let mut shaped = Vec::with_capacity(lines.len());
    let mut used = vec![false; fonts.len()];
    for line in &lines {
        let runs = assign_fonts(line, &faces, fonts)?;
        let mut glyphs = Vec::new();
        for run in &runs {
            used[run.font] = true;
            shape_run(run, &faces[run.font], scales[run.font], &features, &mut glyphs)?;
        }
        shaped.push(place(glyphs, opts.letter_spacing));
    }

    // Vertical metrics of the fonts in use, so fallback glyphs fit the box too.
    let (mut ascent, mut descent) = (0.0f64, 0.0f64);
    for (i, face) in faces.iter().enumerate().filter(|(i, _)| used[*i]) {
        ascent = ascent.max(f64::from(face.ascender()) * scales[i]);
        descent = descent.max(-f64::from(face.descender()) * scales[i]);
    }
    let pitch = opts.line_height * opts.size;
    let width = shaped.iter().map(|l| l.width).fold(0.0, f64::max);
    let last_baseline = ascent + pitch * (shaped.len() - 1) as f64;

    let mut out = Outline { layout_box: Rect::new(0.0, 0.0, width, last_baseline + descent), ..Outline::default() };
    for (line_no, line) in shaped.iter().enumerate() {
        let x0 = match opts.align {
            Align::Left => 0.0,
            Align::Center => (width - line.width) / 2.0,
            Align::Right => width - line.width,
        };
        let baseline = ascent + pitch * line_no as f64;
        for g in &line.glyphs {
            let part = out.parts.len() as u32;
            let mut pen = Pen {
                out: &mut out,
                part,
                origin: Point::new(x0 + g.x, baseline - g.y),
                scale: scales[g.font],
                contour: None,
                added: false,
            };
            faces[g.font].outline_glyph(GlyphId(g.glyph), &mut pen);
            pen.finish();
            if pen.added {
                out.parts.push(Part {
                    text: g.text.clone(),
                    cluster: g.cluster,
                    line: line_no as u32,
                    glyph_id: Some(g.glyph),
                    ..Part::default()
                });
            }
        }
    }
    if out.parts.is_empty() {
        let visible = lines.iter().flatten().find(|c| !c.ch.is_whitespace() && !is_default_ignorable(c.ch));
        if let Some(c) = visible {
            // The font maps the characters but draws nothing: damaged outline data, or
            // outlines this parser cannot read (e.g. CFF2 without a variation store).
            let names: Vec<String> = fonts.iter().map(Font::family_name).collect();
            return Err(TextError::InvalidFont(format!(
                "the font has no outline for {:?} (U+{:04X}) or any other character of the text; its outline data is damaged or in a form this build cannot read (fonts tried: {})",
                c.ch,
                c.ch as u32,
                names.join(", ")
            )));
        }
        // Only invisible characters, e.g. zero-width spaces.
        return Err(TextError::Empty);
    }
    debug_assert!(out.validate().is_ok());
    Ok(out)
}

/// A kept character and its byte offset in the input text.
#[derive(Debug, Clone, Copy)]
struct Char {
    ch: char,
    offset: u32,
}

/// Splits on `\n` and applies the control-character rules of [`layout`].
fn clean(text: &str) -> Vec<Vec<Char>> {
    let mut lines = vec![Vec::new()];
    for (offset, ch) in text.char_indices() {
        let offset = offset as u32;
        match ch {
            '\n' => lines.push(Vec::new()),
            '\t' => lines.last_mut().unwrap().push(Char { ch: ' ', offset }),
            c if c.is_control() => {}
            c => lines.last_mut().unwrap().push(Char { ch: c, offset }),
        }
    }
    lines
}

/// Characters of one line set in one font.
struct Run {
    font: usize,
    chars: Vec<Char>,
}

fn assign_fonts(line: &[Char], faces: &[rustybuzz::Face<'_>], fonts: &[Font]) -> Result<Vec<Run>, TextError> {
    let has = |f: usize, c: char| faces[f].glyph_index(c).is_some_and(|g| g.0 != 0);
    let mut runs: Vec<Run> = Vec::new();
    for &Char { mut ch, offset } in line {
        let current = runs.last().map(|r| r.font);
        let sticky = is_mark(ch) || ch.is_whitespace();
        let font = if is_default_ignorable(ch) {
            // The shaper hides these; they must not split a run.
            current.unwrap_or(0)
        } else if let Some(f) = current.filter(|&f| sticky && has(f, ch)) {
            f
        } else if let Some(f) = (0..faces.len()).find(|&f| has(f, ch)) {
            f
        } else if ch.is_whitespace() {
            ch = ' ';
            match current.filter(|&f| has(f, ' ')).or_else(|| (0..faces.len()).find(|&f| has(f, ' '))) {
                Some(f) => f,
                None => continue,
            }
        } else {
            return Err(missing(ch, fonts));
        };
        match runs.last_mut() {
            Some(run) if run.font == font => run.chars.push(Char { ch, offset }),
            _ => runs.push(Run { font, chars: vec![Char { ch, offset }] }),
        }
    }
    Ok(runs)
}

/// The error for a character no font has, naming each font tried once (a font list often holds
/// the primary font again as a fallback), primary first.
fn missing(ch: char, fonts: &[Font]) -> TextError {
    let mut names: Vec<String> = Vec::with_capacity(fonts.len());
    for name in fonts.iter().map(Font::full_name) {
        if !names.contains(&name) {
            names.push(name);
        }
    }
    TextError::MissingGlyph { ch, fonts: names }
}

/// A shaped glyph before line placement, in px relative to its line's pen.
struct Glyph {
    font: usize,
    glyph: u16,
    /// Byte offset of the cluster in the input text.
    cluster: u32,
    text: String,
    advance: f64,
    /// Offset from the pen, y up.
    dx: f64,
    dy: f64,
    /// Position after [`place`], y up.
    x: f64,
    y: f64,
}

fn shape_run(
    run: &Run,
    face: &rustybuzz::Face<'_>,
    scale: f64,
    features: &[Feature],
    out: &mut Vec<Glyph>,
) -> Result<(), TextError> {
    let text: String = run.chars.iter().map(|c| c.ch).collect();
    // Input offset of each char, by its byte offset in `text`.
    let starts: Vec<(u32, u32)> = text.char_indices().zip(&run.chars).map(|((i, _), c)| (i as u32, c.offset)).collect();
    let mut buffer = UnicodeBuffer::new();
    buffer.push_str(&text);
    buffer.guess_segment_properties();
    let shaped = rustybuzz::shape(face, features, buffer);

    let mut clusters: Vec<u32> = shaped.glyph_infos().iter().map(|i| i.cluster).collect();
    clusters.sort_unstable();
    clusters.dedup();
    let cluster_text = |c: u32| {
        let end = clusters.iter().find(|&&n| n > c).map_or(text.len(), |&n| n as usize);
        text.get(c as usize..end).unwrap_or_default().to_string()
    };
    for (info, pos) in shaped.glyph_infos().iter().zip(shaped.glyph_positions()) {
        let glyph_text = cluster_text(info.cluster);
        let glyph = u16::try_from(info.glyph_id).unwrap_or(0);
        if glyph == 0 {
            // The font maps every char, so the shaper composed or decomposed into a gap.
            let ch = glyph_text.chars().find(|&c| !is_default_ignorable(c)).unwrap_or('\u{FFFD}');
            return Err(TextError::MissingGlyph { ch, fonts: vec![face_name(face)] });
        }
        let cluster = starts
            .binary_search_by_key(&info.cluster, |s| s.0)
            .map_or_else(|i| starts[i.saturating_sub(1)].1, |i| starts[i].1);
        out.push(Glyph {
            font: run.font,
            glyph,
            cluster,
            text: glyph_text,
            advance: f64::from(pos.x_advance) * scale,
            dx: f64::from(pos.x_offset) * scale,
            dy: f64::from(pos.y_offset) * scale,
            x: 0.0,
            y: 0.0,
        });
    }
    Ok(())
}

fn face_name(face: &rustybuzz::Face<'_>) -> String {
    face.names()
        .into_iter()
        .find(|n| n.name_id == ttf_parser::name_id::FULL_NAME)
        .and_then(|n| n.to_string())
        .unwrap_or_else(|| "the font".into())
}

struct Line {
    glyphs: Vec<Glyph>,
    width: f64,
}

/// Runs the pen along a line, adding letter spacing between clusters.
fn place(mut glyphs: Vec<Glyph>, letter_spacing: f64) -> Line {
    let mut pen = 0.0;
    let mut prev: Option<u32> = None;
    for g in &mut glyphs {
        if prev.is_some_and(|p| p != g.cluster) {
            pen += letter_spacing;
        }
        prev = Some(g.cluster);
        g.x = pen + g.dx;
        g.y = g.dy;
        pen += g.advance;
    }
    Line { glyphs, width: pen }
}

/// Collects one glyph's contours into the outline, font units to px, y flipped.
struct Pen<'a> {
    out: &'a mut Outline,
    part: u32,
    origin: Point,
    scale: f64,
    contour: Option<Contour>,
    added: bool,
}

impl Pen<'_> {
    fn map(&self, x: f32, y: f32) -> Point {
        Point::new(self.origin.x + f64::from(x) * self.scale, self.origin.y - f64::from(y) * self.scale)
    }

    fn push(&mut self, verb: Verb, pts: &[(f32, f32)]) {
        if self.contour.is_none() && verb != Verb::Move {
            // A segment without a move: start the contour at its first point.
            self.push(Verb::Move, &pts[..1]);
        }
        let pts: Vec<Point> = pts.iter().map(|&(x, y)| self.map(x, y)).collect();
        let c = self.contour.as_mut().expect("contour started above");
        c.verbs.push(verb);
        c.point_count += pts.len() as u32;
        self.out.points.extend(pts);
    }

    /// Ends the open contour; drops it if it has no segment.
    fn finish(&mut self) {
        let Some(c) = self.contour.take() else { return };
        if c.verbs.iter().any(|v| !matches!(v, Verb::Move | Verb::Close)) {
            self.out.contours.push(c);
            self.added = true;
        } else {
            self.out.points.truncate(c.first_point as usize);
        }
    }
}

impl OutlineBuilder for Pen<'_> {
    fn move_to(&mut self, x: f32, y: f32) {
        self.finish();
        self.contour = Some(Contour {
            part: self.part,
            verbs: Vec::new(),
            first_point: self.out.points.len() as u32,
            point_count: 0,
        });
        self.push(Verb::Move, &[(x, y)]);
    }

    fn line_to(&mut self, x: f32, y: f32) {
        self.push(Verb::Line, &[(x, y)]);
    }

    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        self.push(Verb::Quad, &[(x1, y1), (x, y)]);
    }

    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        self.push(Verb::Cubic, &[(x1, y1), (x2, y2), (x, y)]);
    }

    fn close(&mut self) {
        let Some(c) = self.contour.as_mut() else {
            return;
        };
        // A final line back to the start repeats the first point; `Close` draws it anyway.
        let (first, last) = (c.first_point as usize, self.out.points.len() - 1);
        if c.verbs.len() > 1 && c.verbs.last() == Some(&Verb::Line) && self.out.points[first] == self.out.points[last] {
            c.verbs.pop();
            c.point_count -= 1;
            self.out.points.pop();
        }
        c.verbs.push(Verb::Close);
        self.finish();
    }
}

/// Combining marks of the common blocks: they belong with the char before them.
fn is_mark(c: char) -> bool {
    matches!(c as u32, 0x0300..=0x036F | 0x1AB0..=0x1AFF | 0x1DC0..=0x1DFF | 0x20D0..=0x20FF | 0xFE20..=0xFE2F)
}

/// Format characters the shaper hides (joiners, variation selectors, bidi marks).
fn is_default_ignorable(c: char) -> bool {
    matches!(
        c as u32,
        0x00AD | 0x034F | 0x061C | 0x115F..=0x1160 | 0x17B4..=0x17B5 | 0x180B..=0x180F
            | 0x200B..=0x200F | 0x202A..=0x202E | 0x2060..=0x206F | 0x3164 | 0xFE00..=0xFE0F
            | 0xFEFF | 0xFFA0 | 0x1BCA0..=0x1BCA3 | 0x1D173..=0x1D17A | 0xE0000..=0xE0FFF
    )
}

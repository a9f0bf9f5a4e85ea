//! Word clouds that move with a GIF (the paper's "emordle").
//!
//! 1. Weights: [`count_words`] counts a plain text (case-folded, English stop words dropped,
//!    top N), [`parse_weights_csv`] reads `word,weight` lines.
//! 2. Layout: [`build_cloud`] sets each word at a size between `min_size` and `max_size` by
//!    its weight, then places the words, heaviest first, on an Archimedean spiral stretched to
//!    the frame's aspect ratio, testing each candidate's ink box against the words already
//!    placed. The spiral's phase and the colours come from a seeded generator, so a seed
//!    gives one layout. Words that find no room inside the frame are returned as unplaced.
//! 3. Motion: [`animate_anchors`] moves each word rigidly by the GIF's motion field at its
//!    anchor (its ink box centre): key point displacements blended by inverse-distance
//!    weights, as the alignment step does for control points. Deforming the glyphs as well is
//!    the ordinary pipeline run on [`Cloud::outline`].

use std::collections::HashMap;

use kurbo::{Point, Rect, Vec2};
use serde::{Deserialize, Serialize};
use wakey_core::align::{text_keypoints, Aligner, LayoutMap, MotionMode};
use wakey_core::{Animation, KeypointTracks, Outline};
use wakey_text::{Font, LayoutOptions};

use crate::ShapeError;

/// Most words a cloud takes; more cannot be read anyway and cost quadratic placement time.
pub const MAX_WORDS: usize = 500;
/// Longest word, in characters.
pub const MAX_WORD_CHARS: usize = 64;

/// A word and its weight (a count or any positive number).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WordWeight {
    /// The word as it is set.
    pub word: String,
    /// Its weight; [`build_cloud`] needs it finite and above 0.
    pub weight: f64,
}

/// Common English words that carry no topic; [`count_words`] leaves them out.
pub const STOP_WORDS: &[&str] = &[
    "a", "about", "after", "again", "all", "also", "am", "an", "and", "any", "are", "as", "at", "be", "because",
    "been", "before", "being", "but", "by", "can", "could", "did", "do", "does", "doing", "for", "from", "had", "has",
    "have", "having", "he", "her", "here", "hers", "him", "his", "how", "i", "if", "in", "into", "is", "it", "its",
    "just", "me", "more", "most", "my", "no", "nor", "not", "now", "of", "off", "on", "once", "only", "or", "other",
    "our", "ours", "out", "over", "own", "s", "same", "she", "should", "so", "some", "such", "t", "than", "that",
    "the", "their", "theirs", "them", "then", "there", "these", "they", "this", "those", "through", "to", "too",
    "under", "until", "up", "us", "very", "was", "we", "were", "what", "when", "where", "which", "while", "who",
    "whom", "why", "will", "with", "would", "you", "your", "yours",
];

/// Word counts of a plain text: words are runs of letters, digits, `'` and `-` (trimmed of
/// the last two at the ends), case-folded; stop words and one-character words are dropped.
/// The `top` most frequent come back, most frequent first, ties alphabetical.
pub fn count_words(text: &str, top: usize) -> Vec<WordWeight> {
    let stop: std::collections::HashSet<&str> = STOP_WORDS.iter().copied().collect();
    let mut counts: HashMap<String, u64> = HashMap::new();
    for raw in text.split(|c: char| !(c.is_alphanumeric() || c == '\'' || c == '-' || c == '’')) {
        let w = raw.trim_matches(|c: char| c == '\'' || c == '-' || c == '’').to_lowercase();
        // "dog's" counts as "dog".
        let w = w.strip_suffix("'s").or_else(|| w.strip_suffix("’s")).unwrap_or(&w).to_string();
        if w.chars().count() < 2 || w.chars().count() > MAX_WORD_CHARS || stop.contains(w.as_str()) {
            continue;
        }
        if w.chars().all(|c| c.is_numeric()) {
            continue;
        }
        *counts.entry(w).or_default() += 1;
    }
    let mut v: Vec<(String, u64)> = counts.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    v.truncate(top.min(MAX_WORDS));
    v.into_iter().map(|(word, n)| WordWeight { word, weight: n as f64 }).collect()
}

/// Reads `word,weight` lines (also `;` or tab separated). Blank lines and `#` comments are
/// skipped, as is a first line whose weight is not a number (a header). A word may be
/// double-quoted to hold the separator. Repeated words add up.
pub fn parse_weights_csv(text: &str) -> Result<Vec<WordWeight>, ShapeError> {
    let mut out: Vec<WordWeight> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (word, rest) = if let Some(stripped) = line.strip_prefix('"') {
            let end = stripped
                .find('"')
                .ok_or_else(|| ShapeError::Words(format!("line {}: the quote around the word is not closed", n + 1)))?;
            let rest = stripped[end + 1..].trim_start();
            (stripped[..end].to_string(), rest.strip_prefix([',', ';', '\t']).unwrap_or(rest))
        } else {
            match line.find([',', ';', '\t']) {
                Some(i) => (line[..i].trim().to_string(), &line[i + 1..]),
                None => return Err(ShapeError::Words(format!("line {}: expected word,weight, got '{line}'", n + 1))),
            }
        };
        let weight: f64 = match rest.trim().parse() {
            Ok(w) => w,
            Err(_) if out.is_empty() && index.is_empty() => continue,
            Err(_) => {
                return Err(ShapeError::Words(format!("line {}: the weight '{}' is not a number", n + 1, rest.trim())))
            }
        };
        if !(weight.is_finite() && weight > 0.0) {
            return Err(ShapeError::Words(format!("line {}: the weight must be above 0, got {weight}", n + 1)));
        }
        let word = word.trim().to_string();
        if word.is_empty() {
            return Err(ShapeError::Words(format!("line {}: the word is empty", n + 1)));
        }
        if word.chars().count() > MAX_WORD_CHARS {
            return Err(ShapeError::Words(format!("line {}: words are at most {MAX_WORD_CHARS} characters", n + 1)));
        }
        match index.get(&word) {
            Some(&i) => out[i].weight += weight,
            None => {
                index.insert(word.clone(), out.len());
                out.push(WordWeight { word, weight });
            }
        }
        if out.len() > MAX_WORDS {
            return Err(ShapeError::Words(format!("more than {MAX_WORDS} words")));
        }
    }
    if out.is_empty() {
        return Err(ShapeError::Words("no word,weight lines found".into()));
    }
    Ok(out)
}

/// Built-in palettes: (name, colours). The first is the default.
pub const PALETTES: &[(&str, &[[u8; 3]])] = &[
    ("vivid", &[[0xe6, 0x39, 0x46], [0x1d, 0x35, 0x57], [0x45, 0x7b, 0x9d], [0xf4, 0xa2, 0x61], [0x2a, 0x9d, 0x8f]]),
    ("ocean", &[[0x03, 0x04, 0x5e], [0x02, 0x3e, 0x8a], [0x00, 0x77, 0xb6], [0x00, 0x96, 0xc7], [0x48, 0xca, 0xe4]]),
    ("sunset", &[[0x7b, 0x2c, 0xbf], [0xc7, 0x7d, 0xff], [0xf7, 0x25, 0x85], [0xff, 0x7b, 0x00], [0xff, 0xb7, 0x03]]),
    ("forest", &[[0x1b, 0x43, 0x32], [0x2d, 0x6a, 0x4f], [0x40, 0x91, 0x6c], [0x74, 0xc6, 0x9d], [0x95, 0x73, 0x2c]]),
    ("mono", &[[0x11, 0x11, 0x11], [0x44, 0x44, 0x44], [0x77, 0x77, 0x77]]),
];

/// The colours of a built-in palette, by name (case-insensitive).
pub fn palette(name: &str) -> Option<Vec<[u8; 4]>> {
    PALETTES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name.trim()))
        .map(|(_, cs)| cs.iter().map(|c| [c[0], c[1], c[2], 255]).collect())
}

/// How weights become font sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scaling {
    /// Size grows with the square root of the weight, so areas grow about linearly.
    #[default]
    Sqrt,
    /// Size grows linearly with the weight.
    Linear,
}

/// Layout settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CloudParams {
    /// Font size of the lightest word, in px per em (4 to 1000).
    pub min_size: f64,
    /// Font size of the heaviest word, in px per em (`min_size` to 1000).
    pub max_size: f64,
    /// How weights between the lightest and the heaviest map to sizes.
    pub scaling: Scaling,
    /// Width / height of the frame the words fill.
    pub aspect: f64,
    /// Empty space kept around every word's ink box, in px, plus 4 % of the word's size
    /// (big words side by side would otherwise read as one).
    pub padding: f64,
    /// Share of the frame the words' boxes are expected to cover; the frame is sized from it.
    pub density: f64,
    /// Seed of the spiral's phase and the colour choice: one seed, one layout.
    pub seed: u64,
    /// When words do not fit, the frame grows by 10 % (keeping its shape) and the layout
    /// starts again, at most this many times; what still does not fit is reported.
    pub grow_steps: u32,
    /// Colours, given to the words at random (seeded); empty means the renderer's colour.
    pub colors: Vec<[u8; 4]>,
}

impl Default for CloudParams {
    fn default() -> Self {
        CloudParams {
            min_size: 18.0,
            max_size: 96.0,
            scaling: Scaling::Sqrt,
            aspect: 16.0 / 9.0,
            padding: 3.0,
            density: 0.5,
            seed: 1,
            grow_steps: 6,
            colors: palette("vivid").unwrap_or_default(),
        }
    }
}

impl CloudParams {
    /// Checks every setting's range, naming the first one out of range.
    pub fn validate(&self) -> Result<(), ShapeError> {
        let bad = |m: String| Err(ShapeError::Words(m));
        if !(self.min_size.is_finite() && self.min_size >= 4.0 && self.max_size.is_finite() && self.max_size <= 1000.0)
        {
            return bad(format!("font sizes must be from 4 to 1000 px, got {} and {}", self.min_size, self.max_size));
        }
        if self.min_size > self.max_size {
            return bad(format!("the smallest size {} is above the largest {}", self.min_size, self.max_size));
        }
        if !(self.aspect.is_finite() && (0.1..=10.0).contains(&self.aspect)) {
            return bad(format!("the aspect ratio must be from 0.1 to 10, got {}", self.aspect));
        }
        if !(self.padding.is_finite() && (0.0..=100.0).contains(&self.padding)) {
            return bad(format!("padding must be from 0 to 100 px, got {}", self.padding));
        }
        if !(self.density.is_finite() && (0.05..=1.0).contains(&self.density)) {
            return bad(format!("density must be from 0.05 to 1, got {}", self.density));
        }
        if self.grow_steps > 20 {
            return bad(format!("grow steps must be at most 20, got {}", self.grow_steps));
        }
        Ok(())
    }
}

/// Parses an aspect ratio written `16:9`, `16/9` or `1.78`.
pub fn parse_aspect(s: &str) -> Result<f64, ShapeError> {
    let s = s.trim();
    let v = match s.split_once([':', '/', 'x']) {
        Some((a, b)) => match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
            (Ok(a), Ok(b)) if b != 0.0 => a / b,
            _ => f64::NAN,
        },
        None => s.parse().unwrap_or(f64::NAN),
    };
    if v.is_finite() && (0.1..=10.0).contains(&v) {
        Ok(v)
    } else {
        Err(ShapeError::Words(format!("the aspect ratio '{s}' is not like 16:9 or 1.5 (0.1 to 10)")))
    }
}

/// A word in the cloud.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacedWord {
    /// The word as set.
    pub word: String,
    /// Its input weight.
    pub weight: f64,
    /// Its font size, in px per em (see [`size_for`]).
    pub size: f64,
    /// Its RGBA colour, or `None` for the renderer's colour (empty [`CloudParams::colors`]).
    pub color: Option<[u8; 4]>,
    /// Its ink box (control polygon box, so it holds the curves) in the cloud.
    pub ink: Rect,
    /// Its parts (glyphs) are `parts.0..parts.1` of [`Cloud::outline`].
    pub parts: (u32, u32),
}

/// A laid-out cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// Every placed word's glyphs; `layout_box` is the frame.
    pub outline: Outline,
    /// Placed words, heaviest first.
    pub words: Vec<PlacedWord>,
    /// Words that found no room, heaviest first.
    pub unplaced: Vec<String>,
    /// The frame the words were placed in (origin at the top left).
    pub frame: Rect,
}

impl Cloud {
    /// Index into [`Cloud::words`] of each part of the outline.
    pub fn word_of_part(&self) -> Vec<u32> {
        let mut out = vec![0; self.outline.parts.len()];
        for (i, w) in self.words.iter().enumerate() {
            out[w.parts.0 as usize..w.parts.1 as usize].fill(i as u32);
        }
        out
    }
}

/// A small seeded generator (SplitMix64): the layout must not depend on a platform RNG.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Places boxes of the given sizes (width, height), in order, inside a `frame_w`×`frame_h`
/// frame without overlaps: each walks an Archimedean spiral out from near the centre until
/// its box, grown by `padding` on every side, touches no placed box. Returns each box's top
/// left corner, or `None` when the spiral leaves the frame first.
pub fn place_boxes(sizes: &[(f64, f64)], frame_w: f64, frame_h: f64, padding: f64, seed: u64) -> Vec<Option<Point>> {
    place_boxes_within(sizes, frame_w, frame_h, padding, seed, SPIRAL_STEPS)
}

/// [`place_boxes`] with a spiral table of at most `table` steps.
fn place_boxes_within(
    sizes: &[(f64, f64)],
    frame_w: f64,
    frame_h: f64,
    padding: f64,
    seed: u64,
    table: usize,
) -> Vec<Option<Point>> {
    let mut rng = Rng(seed ^ 0x5eed_c10d);
    let mut placed: Vec<Rect> = Vec::with_capacity(sizes.len());
    let aspect = frame_w / frame_h.max(1e-9);
    let centre = Point::new(frame_w / 2.0, frame_h / 2.0);
    let max_r = frame_w.hypot(frame_h) / 2.0;
    // Spiral pitch: fine enough to find gaps the smallest word fits.
    let min_h = sizes.iter().map(|s| s.1).fold(f64::INFINITY, f64::min).max(1.0);
    let step = (min_h / 4.0).max(0.5);
    let mut last_hit = 0usize;
    let spiral = Spiral::new(step, aspect, max_r, table);
    sizes
        .iter()
        .map(|&(w, h)| {
            let (pw, ph) = (w + 2.0 * padding, h + 2.0 * padding);
            if pw > frame_w || ph > frame_h || !(w.is_finite() && h.is_finite()) {
                return None;
            }
            let phase = rng.unit() * std::f64::consts::TAU;
            let dir = if rng.unit() < 0.5 { 1.0 } else { -1.0 };
            // The candidate's step on the spiral while within its table, then its angle.
            let mut at = Some(0usize);
            let mut theta = 0.0f64;
            loop {
                if let Some(k) = at {
                    theta = spiral.theta[k];
                }
                let r = spiral.b * theta;
                if r > max_r {
                    return None;
                }
                let a = phase + dir * theta;
                // Stretch the spiral to the frame's shape so it fills it evenly.
                let c = centre + Vec2::new(r * a.cos() * aspect.sqrt(), r * a.sin() / aspect.sqrt());
                let cand = Rect::new(c.x - pw / 2.0, c.y - ph / 2.0, c.x + pw / 2.0, c.y + ph / 2.0);
                // How far the centre may move with the box still on the one that blocks it.
                let mut depth = 0.0;
                if cand.x0 >= 0.0 && cand.y0 >= 0.0 && cand.x1 <= frame_w && cand.y1 <= frame_h {
                    // The box that blocked the last candidate most likely blocks this one.
                    let blocker = if placed.get(last_hit).is_some_and(|p| overlaps(p, &cand)) {
                        Some(last_hit)
                    } else {
                        placed.iter().position(|p| overlaps(p, &cand)).inspect(|&i| last_hit = i)
                    };
                    let Some(i) = blocker else {
                        placed.push(cand);
                        return Some(Point::new(cand.x0 + padding, cand.y0 + padding));
                    };
                    depth = depth_within(&placed[i], c, pw, ph);
                }
                // On to the next candidate the blocking box may not block: past every one
                // the centre reaches by moving less than `depth`.
                at = match at {
                    Some(k) if k + 1 < spiral.theta.len() => Some(spiral.skip(k, depth)),
                    _ => {
                        theta = spiral.walk(theta, depth);
                        None
                    }
                };
            }
        })
        .collect()
}

/// The spiral every box of [`place_boxes`] walks, r = b θ (one turn moves out by `step`),
/// stretched to the frame's aspect: its angles step by step, as walking it gives them, and
/// how far a centre can move along it, from the start to each step. The same for every
/// box, so it is made once; a box skips along it instead of walking each step.
struct Spiral {
    b: f64,
    step: f64,
    max_r: f64,
    /// The most the stretched spiral moves a centre per unit of arc on the round spiral.
    stretch: f64,
    /// θ at each step: from 0 to the first step past `max_r`, or the table's size.
    theta: Vec<f64>,
    /// Per step: a bound on the distance a centre moves from the start to it (the sum of
    /// the bounds [`Spiral::advance`] gives for the steps up to it).
    reach: Vec<f64>,
    /// What the rounding of `reach` can hide in the difference of two of its values.
    slack: f64,
}

impl Spiral {
    fn new(step: f64, aspect: f64, max_r: f64, table: usize) -> Self {
        let b = step / std::f64::consts::TAU;
        let stretch = aspect.sqrt().max(1.0 / aspect.sqrt());
        let mut s = Spiral { b, step, max_r, stretch, theta: vec![0.0], reach: vec![0.0], slack: 0.0 };
        let (mut theta, mut reach) = (0.0f64, 0.0f64);
        while b * theta <= max_r && s.theta.len() < table.max(2) {
            let (next, moved) = s.advance(theta);
            (theta, reach) = (next, reach + moved);
            s.theta.push(theta);
            s.reach.push(reach);
        }
        // Each sum is within len·ε/2 of its terms' (all positive), so a difference of two
        // is within len·ε times the largest; twice that is kept clear of.
        s.slack = 2.0 * f64::EPSILON * s.reach.len() as f64 * reach;
        s
    }

    /// One step on from θ: about `step` along the arc (at least a small angle near the
    /// centre); and a bound on how far a centre moves in it.
    fn advance(&self, theta: f64) -> (f64, f64) {
        let b = self.b;
        let dt = (self.step / (b * theta).max(self.step)).min(0.5);
        let theta = theta + dt;
        let r = b * theta;
        (theta, self.stretch * (b * b + r * r).sqrt() * dt * (1.0 + 1e-9))
    }

    /// The first step after step `k` that a centre may reach by moving `depth` or more
    /// from step k's, or the last step: the candidates in between are certainly blocked
    /// by what blocks step k's. Stopping short only tests more candidates.
    fn skip(&self, k: usize, depth: f64) -> usize {
        let goal = depth - SKIP_MARGIN - self.slack;
        let from = self.reach[k];
        let last = self.theta.len() - 1;
        (k + 1..last).find(|&j| self.reach[j] - from >= goal).unwrap_or(last)
    }

    /// Past the table: steps on from θ one at a time, as [`Spiral::skip`] skips.
    fn walk(&self, mut theta: f64, depth: f64) -> f64 {
        let mut moved = 0.0;
        loop {
            let (next, step) = self.advance(theta);
            theta = next;
            moved += step;
            if moved >= depth - SKIP_MARGIN || self.b * theta > self.max_r {
                return theta;
            }
        }
    }
}

/// Steps of the spiral [`place_boxes`] keeps in its table (32 MB); a box that walks further
/// steps on one at a time. A frame 100 times the smallest word's height across needs about
/// 50 000.
const SPIRAL_STEPS: usize = 1 << 21;

/// Rounding kept clear of when skipping candidates ([`place_boxes`]), in frame units: the
/// candidates' coordinates are within about 1e-12 of exact on frames of thousands of units.
const SKIP_MARGIN: f64 = 1e-6;

/// How far the centre `c` of a `pw` × `ph` box overlapping `placed` can move in any
/// direction with the boxes still overlapping ([`overlaps`]): its depth inside the region
/// of centres that overlap.
fn depth_within(placed: &Rect, c: Point, pw: f64, ph: f64) -> f64 {
    let x = (c.x - (placed.x0 - pw / 2.0)).min(placed.x1 + pw / 2.0 - c.x);
    let y = (c.y - (placed.y0 - ph / 2.0)).min(placed.y1 + ph / 2.0 - c.y);
    x.min(y)
}

fn overlaps(a: &Rect, b: &Rect) -> bool {
    a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1
}

/// Font size of a word of weight `w` on a cloud whose weights run from `lo` to `hi`.
pub fn size_for(w: f64, lo: f64, hi: f64, params: &CloudParams) -> f64 {
    let t = if hi > lo { ((w - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 1.0 };
    let t = match params.scaling {
        Scaling::Sqrt => t.sqrt(),
        Scaling::Linear => t,
    };
    params.min_size + (params.max_size - params.min_size) * t
}

/// Sets and places the words (up to [`MAX_WORDS`]), heaviest first.
pub fn build_cloud(words: &[WordWeight], fonts: &[Font], params: &CloudParams) -> Result<Cloud, ShapeError> {
    params.validate()?;
    if words.is_empty() {
        return Err(ShapeError::Words("no words to lay out".into()));
    }
    if words.len() > MAX_WORDS {
        return Err(ShapeError::Words(format!("{} words; a cloud takes at most {MAX_WORDS}", words.len())));
    }
    if let Some(w) = words.iter().find(|w| !(w.weight.is_finite() && w.weight > 0.0)) {
        return Err(ShapeError::Words(format!("the weight of '{}' must be above 0, got {}", w.word, w.weight)));
    }
    let mut order: Vec<usize> = (0..words.len()).collect();
    // Stable: equal weights keep the input order.
    order.sort_by(|&a, &b| words[b].weight.total_cmp(&words[a].weight));
    let lo = words.iter().map(|w| w.weight).fold(f64::INFINITY, f64::min);
    let hi = words.iter().map(|w| w.weight).fold(f64::NEG_INFINITY, f64::max);

    // Shape each word at its size, ink box at the origin.
    let mut shaped: Vec<(usize, f64, Outline, Rect)> = Vec::with_capacity(order.len());
    let mut unplaced = Vec::new();
    for &i in &order {
        let size = size_for(words[i].weight, lo, hi, params);
        let opts = LayoutOptions { size, ..LayoutOptions::default() };
        match wakey_text::layout(words[i].word.trim(), fonts, &opts) {
            Ok(o) => {
                let ink = Outline::bounds_of(&o.points);
                shaped.push((i, size, o, ink));
            }
            // Whitespace-only words draw nothing; other errors (a missing glyph) are the user's to fix.
            Err(wakey_text::TextError::Empty) => unplaced.push(words[i].word.clone()),
            Err(e) => return Err(e.into()),
        }
    }
    if shaped.is_empty() {
        return Err(ShapeError::Words("none of the words has anything to draw".into()));
    }
    let pad = params.padding;
    let room = |s: &(usize, f64, Outline, Rect)| 2.0 * (pad + 0.04 * s.1);
    let area: f64 = shaped.iter().map(|s| (s.3.width() + room(s)) * (s.3.height() + room(s))).sum();
    let area = area / params.density;
    let mut fw = (area * params.aspect).sqrt();
    let mut fh = fw / params.aspect;
    // The heaviest word must fit at least.
    let widest = shaped.iter().map(|s| s.3.width() + room(s)).fold(0.0, f64::max);
    let tallest = shaped.iter().map(|s| s.3.height() + room(s)).fold(0.0, f64::max);
    let grow = (widest / fw).max(tallest / fh).max(1.0);
    fw *= grow;
    fh *= grow;

    // Size-relative room is added to each box here; `pad` is kept by the placement.
    let extra: Vec<f64> = shaped.iter().map(|s| 0.04 * s.1).collect();
    let sizes: Vec<(f64, f64)> =
        shaped.iter().zip(&extra).map(|(s, e)| (s.3.width() + 2.0 * e, s.3.height() + 2.0 * e)).collect();
    let mut spots = place_boxes(&sizes, fw, fh, pad, params.seed);
    for _ in 0..params.grow_steps {
        if spots.iter().all(Option::is_some) {
            break;
        }
        fw *= 1.1;
        fh *= 1.1;
        spots = place_boxes(&sizes, fw, fh, pad, params.seed);
    }
    let mut rng = Rng(params.seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ 0xc0105);
    let mut outline = Outline { layout_box: Rect::new(0.0, 0.0, fw, fh), ..Outline::default() };
    let mut placed = Vec::new();
    for (((i, size, mut o, ink), spot), e) in shaped.into_iter().zip(spots).zip(extra) {
        let Some(at) = spot.map(|p| p + Vec2::new(e, e)) else {
            unplaced.push(words[i].word.clone());
            continue;
        };
        let color = if params.colors.is_empty() {
            None
        } else {
            Some(params.colors[rng.next() as usize % params.colors.len()])
        };
        o.translate(at - ink.origin());
        let first_part = outline.parts.len() as u32;
        let first_point = outline.points.len() as u32;
        for mut part in o.parts {
            part.fill = color;
            outline.parts.push(part);
        }
        for mut c in o.contours {
            c.part += first_part;
            c.first_point += first_point;
            outline.contours.push(c);
        }
        outline.points.extend_from_slice(&o.points);
        placed.push(PlacedWord {
            word: words[i].word.clone(),
            weight: words[i].weight,
            size,
            color,
            ink: Rect::from_origin_size(at, ink.size()),
            parts: (first_part, outline.parts.len() as u32),
        });
    }
    outline.validate()?;
    Ok(Cloud { outline, words: placed, unplaced, frame: Rect::new(0.0, 0.0, fw, fh) })
}

/// The rigid word motion: every word translates by the GIF's motion field at its anchor.
///
/// The character's box on frame 1 is stretched onto the cloud's ink box (as the pipeline
/// does for text); displacements are scaled uniformly into cloud units (relative mode) and
/// by `amplitude`; `e` is the inverse-distance exponent. Frame 1 is the layout itself.
pub fn animate_anchors(
    cloud: &Cloud,
    tracks: &KeypointTracks,
    delays_ms: &[u32],
    amplitude: f64,
    e: f64,
) -> Result<Animation, ShapeError> {
    tracks.validate()?;
    if delays_ms.len() != tracks.frame_count() {
        return Err(ShapeError::Words(format!(
            "the key points have {} frames but the GIF has {}",
            tracks.frame_count(),
            delays_ms.len()
        )));
    }
    if cloud.words.is_empty() {
        return Err(ShapeError::Words("the cloud has no placed words".into()));
    }
    let anchors: Vec<Point> = cloud.words.iter().map(|w| w.ink.center()).collect();
    let ink = cloud.words.iter().map(|w| w.ink).reduce(|a, b| a.union(b)).unwrap_or(cloud.frame);
    let map = LayoutMap::fit(tracks.reference_box(), ink);
    let tk = text_keypoints(tracks, &map, MotionMode::Relative, amplitude, None)?;
    let aligner = Aligner::new(&anchors, &tk.anchors, e)?;
    let point_word: Vec<u32> = {
        let wp = cloud.word_of_part();
        cloud.outline.point_parts().into_iter().map(|p| wp[p as usize]).collect()
    };
    let mut frames = Vec::with_capacity(tk.frames.len());
    for kps in &tk.frames {
        let moved = aligner.apply(&anchors, kps)?;
        let disp: Vec<Vec2> = moved.iter().zip(&anchors).map(|(m, a)| *m - *a).collect();
        frames.push(cloud.outline.points.iter().zip(&point_word).map(|(p, &w)| *p + disp[w as usize]).collect());
    }
    Ok(Animation { outline: cloud.outline.clone(), frames, delays_ms: delays_ms.to_vec() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_folds_case_and_drops_stop_words() {
        let w = count_words("The dog and the Dog's ball. A DOG! ball, cat; the end 42", 3);
        assert_eq!(w[0], WordWeight { word: "dog".into(), weight: 3.0 });
        assert_eq!(w[1], WordWeight { word: "ball".into(), weight: 2.0 });
        // Ties alphabetical: "cat" before "end"; numbers and stop words gone.
        assert_eq!(w[2].word, "cat");
        assert_eq!(w.len(), 3);
    }

    #[test]
    fn csv_with_header_quotes_and_repeats() {
        let w = parse_weights_csv("word,weight\n# comment\nwakey,10\n\"a, b\",2.5\nwakey;5\n\ncat\t1\n").unwrap();
        assert_eq!(w.len(), 3);
        assert_eq!(w[0], WordWeight { word: "wakey".into(), weight: 15.0 });
        assert_eq!(w[1].word, "a, b");
        assert!(parse_weights_csv("a,1\nb,zero\n").unwrap_err().to_string().contains("line 2"));
        assert!(parse_weights_csv("a,-1\n").is_err());
        assert!(parse_weights_csv("only words\n").is_err());
        assert!(parse_weights_csv("").is_err());
    }

    #[test]
    fn aspect_parses() {
        assert!((parse_aspect("16:9").unwrap() - 16.0 / 9.0).abs() < 1e-12);
        assert_eq!(parse_aspect("2").unwrap(), 2.0);
        assert_eq!(parse_aspect("4/2").unwrap(), 2.0);
        assert!(parse_aspect("1:0").is_err());
        assert!(parse_aspect("wide").is_err());
        assert!(parse_aspect("100:1").is_err());
    }

    #[test]
    fn sizes_follow_weights() {
        let p = CloudParams { min_size: 10.0, max_size: 50.0, ..Default::default() };
        assert_eq!(size_for(1.0, 1.0, 5.0, &p), 10.0);
        assert_eq!(size_for(5.0, 1.0, 5.0, &p), 50.0);
        assert!((size_for(2.0, 1.0, 5.0, &p) - 30.0).abs() < 1e-9);
        let lin = CloudParams { scaling: Scaling::Linear, ..p };
        assert!((size_for(2.0, 1.0, 5.0, &lin) - 20.0).abs() < 1e-9);
    }

    /// The placement as it was before it skipped candidates: every candidate on the spiral
    /// tested in turn.
    fn place_boxes_one_by_one(
        sizes: &[(f64, f64)],
        frame_w: f64,
        frame_h: f64,
        padding: f64,
        seed: u64,
    ) -> Vec<Option<Point>> {
        let mut rng = Rng(seed ^ 0x5eed_c10d);
        let mut placed: Vec<Rect> = Vec::new();
        let aspect = frame_w / frame_h.max(1e-9);
        let centre = Point::new(frame_w / 2.0, frame_h / 2.0);
        let max_r = frame_w.hypot(frame_h) / 2.0;
        let min_h = sizes.iter().map(|s| s.1).fold(f64::INFINITY, f64::min).max(1.0);
        let step = (min_h / 4.0).max(0.5);
        let b = step / std::f64::consts::TAU;
        let mut out = Vec::new();
        for &(w, h) in sizes {
            let (pw, ph) = (w + 2.0 * padding, h + 2.0 * padding);
            if pw > frame_w || ph > frame_h || !(w.is_finite() && h.is_finite()) {
                out.push(None);
                continue;
            }
            let phase = rng.unit() * std::f64::consts::TAU;
            let dir = if rng.unit() < 0.5 { 1.0 } else { -1.0 };
            let mut theta = 0.0f64;
            out.push(loop {
                let r = b * theta;
                if r > max_r {
                    break None;
                }
                let a = phase + dir * theta;
                let c = centre + Vec2::new(r * a.cos() * aspect.sqrt(), r * a.sin() / aspect.sqrt());
                let cand = Rect::new(c.x - pw / 2.0, c.y - ph / 2.0, c.x + pw / 2.0, c.y + ph / 2.0);
                let inside = cand.x0 >= 0.0 && cand.y0 >= 0.0 && cand.x1 <= frame_w && cand.y1 <= frame_h;
                if inside && !placed.iter().any(|p| overlaps(p, &cand)) {
                    placed.push(cand);
                    break Some(Point::new(cand.x0 + padding, cand.y0 + padding));
                }
                theta += (step / r.max(step)).min(0.5);
            });
        }
        out
    }

    /// Skipping the candidates a blocking box certainly blocks gives every box the place that
    /// testing each candidate gives, to the bit: frames wide, tall and square, few and many
    /// boxes, some that do not fit.
    #[test]
    fn skipping_candidates_places_every_box_as_testing_each_does() {
        let mut rng = Rng(11);
        for (frame_w, frame_h, count, padding) in
            [(600.0, 340.0, 120, 2.0), (300.0, 900.0, 60, 0.0), (500.0, 500.0, 100, 3.5)]
        {
            let sizes: Vec<(f64, f64)> =
                (0..count).map(|_| (6.0 + rng.unit() * 120.0, 5.0 + rng.unit() * 40.0)).collect();
            for seed in [1, 2] {
                let slow = place_boxes_one_by_one(&sizes, frame_w, frame_h, padding, seed);
                let bits = |v: &[Option<Point>]| -> Vec<Option<(u64, u64)>> {
                    v.iter().map(|p| p.map(|p| (p.x.to_bits(), p.y.to_bits()))).collect()
                };
                // The whole spiral in its table, and a table that most boxes walk past.
                for table in [SPIRAL_STEPS, 40] {
                    let fast = place_boxes_within(&sizes, frame_w, frame_h, padding, seed, table);
                    assert_eq!(
                        bits(&fast),
                        bits(&slow),
                        "{frame_w}×{frame_h}, {count} boxes, seed {seed}, table {table}"
                    );
                }
                assert!(slow.iter().any(Option::is_some));
            }
        }
    }

    #[test]
    fn boxes_never_overlap_and_stay_inside() {
        let mut rng = Rng(7);
        let sizes: Vec<(f64, f64)> = (0..120).map(|_| (10.0 + rng.unit() * 90.0, 8.0 + rng.unit() * 30.0)).collect();
        let spots = place_boxes(&sizes, 600.0, 340.0, 2.0, 3);
        let boxes: Vec<Rect> =
            spots.iter().zip(&sizes).filter_map(|(s, &(w, h))| s.map(|p| Rect::from_origin_size(p, (w, h)))).collect();
        assert!(boxes.len() > 40, "only {} of 120 placed", boxes.len());
        assert!(boxes.len() < 120, "a frame this small cannot hold all of them");
        for (i, a) in boxes.iter().enumerate() {
            assert!(a.x0 >= 0.0 && a.y0 >= 0.0 && a.x1 <= 600.0 && a.y1 <= 340.0);
            for b in &boxes[i + 1..] {
                // Padding 2 on each side keeps them 4 apart.
                assert!(!overlaps(&a.inflate(1.99, 1.99), &b.inflate(1.99, 1.99)), "{a:?} {b:?}");
            }
        }
    }
}

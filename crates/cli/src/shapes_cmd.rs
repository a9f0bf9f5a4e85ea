//! `wakey wordcloud` and the SVG input of `wakey animate --svg`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use wakey::core::{KeypointTracks, Outline};
use wakey::motion::KeypointSource;
use wakey::pipeline::gif_delays;
use wakey::shapes::wordcloud::{self, CloudParams, Scaling};
use wakey::shapes::{svg_outline, SvgOptions};
use wakey::{export, Budget, Format, GifRef, Job, Progress, Project, StyleSettings, TextSettings};

use crate::commands::Ui;
use crate::fonts;
use crate::io::{read_input, write_atomic};

pub const WORDCLOUD_EXAMPLES: &str = "\
Examples:
  wakey sample -o blob.gif
  wakey wordcloud --words speech.txt --gif blob.gif -o cloud.gif            # the 60 most frequent words
  wakey wordcloud --words weights.csv --gif blob.gif --aspect 1:1 --palette ocean -o cloud.svg
  wakey wordcloud --words weights.csv --gif blob.gif --deform-glyphs --seed 7 -o cloud.lottie
A .csv file holds word,weight lines; any other file is counted as plain text.";

#[derive(Debug, Args)]
pub struct WordcloudArgs {
    /// The words: a .csv of `word,weight` lines, or any text whose words are counted.
    #[arg(long, short)]
    words: PathBuf,
    /// The driving GIF.
    #[arg(long, short)]
    gif: PathBuf,
    /// Output file; the extension picks the format, as for `wakey animate`.
    #[arg(long, short)]
    output: PathBuf,
    /// Override the format the extension implies (gif, svg, svg-css, json, png, apng, webp, lottie, ...).
    #[arg(long)]
    format: Option<String>,
    /// Read the words file as `word,weight` CSV (yes) or count its words (no); auto goes by extension.
    #[arg(long, value_enum, default_value_t = CsvArg::Auto)]
    csv: CsvArg,
    /// How many of the most frequent words a counted text gives.
    #[arg(long, default_value_t = 60)]
    top: usize,
    /// A font file for the words.
    #[arg(long, conflicts_with = "font_family")]
    font: Option<PathBuf>,
    /// A bundled font (inter, akronim, noto-sans) or an installed family.
    #[arg(long)]
    font_family: Option<String>,
    /// Font size of the lightest word, in pixels.
    #[arg(long, default_value_t = 18.0)]
    min_size: f64,
    /// Font size of the heaviest word, in pixels.
    #[arg(long, default_value_t = 96.0)]
    max_size: f64,
    /// How weights become sizes.
    #[arg(long, value_enum, default_value_t = ScalingArg::Sqrt)]
    scaling: ScalingArg,
    /// Shape of the frame the words fill: 16:9, 1:1, 2.5, ...
    #[arg(long, default_value = "16:9")]
    aspect: String,
    /// Pixels kept free around each word.
    #[arg(long, default_value_t = 3.0)]
    padding: f64,
    /// Share of the frame the words cover (smaller = a roomier frame).
    #[arg(long, default_value_t = 0.5)]
    density: f64,
    /// Seed of the layout and colour choice; the same seed gives the same cloud.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// A built-in palette (vivid, ocean, sunset, forest, mono) or comma-separated CSS colours.
    #[arg(long, default_value = "vivid")]
    palette: String,
    /// Background colour, or `transparent`.
    #[arg(long, default_value = "white")]
    background: String,
    /// Margin around the cloud in pixels.
    #[arg(long, default_value_t = 16.0)]
    margin: f64,
    /// Also deform each word's glyphs as the text pipeline does (else words move rigidly).
    #[arg(long)]
    deform_glyphs: bool,
    /// Scales the motion (1 = as much as the character moves).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    amplitude: f64,
    /// Locality exponent of the key point weights (e): larger makes words follow the nearest body part.
    #[arg(long, default_value_t = 2.0)]
    e: f64,
    /// Shape preservation against motion (α), with --deform-glyphs.
    #[arg(long, default_value_t = 2.0)]
    alpha: f64,
    /// Number of motion key points the tracker places.
    #[arg(long, default_value_t = 10)]
    keypoints: usize,
    /// Key points from a JSON file instead of the tracker.
    #[arg(long)]
    keypoints_file: Option<PathBuf>,
    #[command(flatten)]
    limits: crate::limits::LimitArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum CsvArg {
    Auto,
    Yes,
    No,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ScalingArg {
    Sqrt,
    Linear,
}

/// Reads and converts an SVG for `wakey animate --svg`, printing what was simplified.
pub fn load_svg(ui: &Ui, path: &Path) -> Result<(Outline, wakey::FontRef)> {
    let bytes = read_input(path, "SVG")?;
    let shape = svg_outline(&bytes, &SvgOptions::default())
        .with_context(|| format!("cannot use the SVG '{}'", path.display()))?;
    for w in &shape.warnings {
        ui.note(&format!("note: {w}"));
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    ui.note(&format!("{}: {} paths, {} control points", name, shape.outline.parts.len(), shape.outline.points.len()));
    Ok((shape.outline, wakey::FontRef { family: String::new(), source: format!("svg:{name}") }))
}

fn colors(spec: &str) -> Result<Vec<[u8; 4]>> {
    if let Some(p) = wordcloud::palette(spec) {
        return Ok(p);
    }
    let names: Vec<&str> = wordcloud::PALETTES.iter().map(|p| p.0).collect();
    spec.split(',')
        .map(|c| {
            wakey::color::parse_color(c.trim()).with_context(|| {
                format!("'{spec}' is neither a palette ({}) nor a list of CSS colours", names.join(", "))
            })
        })
        .collect()
}

pub fn wordcloud(ui: &Ui, a: WordcloudArgs) -> Result<()> {
    let format = match &a.format {
        Some(f) => Format::from_name(f)?,
        None => Format::from_path(&a.output)?,
    };
    let text = String::from_utf8(read_input(&a.words, "words file")?)
        .with_context(|| format!("the words file '{}' is not UTF-8 text", a.words.display()))?;
    let is_csv = match a.csv {
        CsvArg::Yes => true,
        CsvArg::No => false,
        CsvArg::Auto => a.words.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")),
    };
    let words = if is_csv {
        wordcloud::parse_weights_csv(&text).with_context(|| format!("cannot read '{}'", a.words.display()))?
    } else {
        if !(1..=wordcloud::MAX_WORDS).contains(&a.top) {
            bail!("--top must be from 1 to {}, got {}", wordcloud::MAX_WORDS, a.top);
        }
        let w = wordcloud::count_words(&text, a.top);
        if w.is_empty() {
            bail!("'{}' has no words to count (stop words and numbers are left out)", a.words.display());
        }
        w
    };
    let params = CloudParams {
        min_size: a.min_size,
        max_size: a.max_size,
        scaling: match a.scaling {
            ScalingArg::Sqrt => Scaling::Sqrt,
            ScalingArg::Linear => Scaling::Linear,
        },
        aspect: wordcloud::parse_aspect(&a.aspect)?,
        padding: a.padding,
        density: a.density,
        seed: a.seed,
        colors: colors(&a.palette)?,
        ..CloudParams::default()
    };
    let style = StyleSettings { color: "#1d1d1f".into(), background: a.background.clone(), margin: a.margin };
    wakey::export::style_of(&style)?;
    let mut job = Job::default();
    job.params.keypoints = a.keypoints;
    job.params.deform.alpha = a.alpha;
    job.params.deform.e = a.e;
    job.params.deform.amplitude = a.amplitude;
    job.validate()?;

    let limits = a.limits.limits()?;
    let clock = crate::limits::start_clock();
    let budget = Budget::new(limits, Some(&clock));
    let gif = crate::commands::load_gif(&a.gif, &limits)?;
    let (fonts, font_ref) = fonts::resolve(a.font.as_deref(), a.font_family.as_deref())?;

    let s = ui.spinner("layout");
    let cloud = wordcloud::build_cloud(&words, &fonts, &params)?;
    s.finish_and_clear();
    if !cloud.unplaced.is_empty() {
        ui.note(&format!(
            "{} of {} words did not fit (try a lower --density or --max-size): {}",
            cloud.unplaced.len(),
            words.len(),
            cloud.unplaced.join(", ")
        ));
    }

    let tracks: KeypointTracks = match &a.keypoints_file {
        Some(p) => wakey::motion::FileKeypoints(crate::commands::read_keypoints(p, &gif)?).keypoints(&gif)?,
        None => {
            let s = ui.spinner("tracking");
            let t = job.track_within(&gif, &budget)?;
            s.finish_and_clear();
            t
        }
    };
    let delays = gif_delays(&gif);
    let animation = if a.deform_glyphs {
        let bar = ui.bar(tracks.frame_count() as u64, "deforming");
        let r =
            job.run_with_tracks_within(&cloud.outline, &tracks, &delays, None, &budget, &mut |stage, done, _| {
                if stage == Progress::Deforming {
                    bar.set_position(done as u64)
                }
            })?;
        bar.finish_and_clear();
        r.animation
    } else {
        wordcloud::animate_anchors(&cloud, &tracks, &delays, a.amplitude, a.e)?
    };
    let placed: Vec<&str> = cloud.words.iter().map(|w| w.word.as_str()).collect();
    let project = Project::new(
        TextSettings { text: placed.join(" "), ..Default::default() },
        font_ref,
        job.params.clone(),
        style,
        GifRef {
            name: a.gif.file_name().map(|n| n.to_string_lossy().into_owned()),
            width: gif.width,
            height: gif.height,
            frames: gif.frames.len(),
        },
        &tracks,
        animation,
    );
    budget.check_time_during("encoding")?;
    let s = ui.spinner("encoding");
    let bytes = export(&project, format)?;
    s.finish_and_clear();
    budget.check_time_during("writing the output")?;
    let path = write_atomic(&a.output, &bytes)?;
    println!("{}", path.display());
    ui.note(&format!(
        "{} words placed, {} frames, {} KB",
        cloud.words.len(),
        project.animation.frame_count(),
        bytes.len().div_ceil(1024)
    ));
    Ok(())
}

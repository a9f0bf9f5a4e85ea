//! The subcommands.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use wakey::color::{parse_color, to_hex};
use wakey::core::{KeypointTracks, Mode};
use wakey::motion::{decode_gif, DecodeLimits, DecodedGif, KeypointSource};
use wakey::pipeline::{gif_delays, TextAlign};
use wakey::{export, Budget, Format, GifRef, Job, Limits, Progress, Project, StyleSettings};

use crate::fonts;
use crate::io::{read_input, write_atomic};

const EXAMPLES: &str = concat!(
    "\
Examples:
  wakey demo                                    # \"Wakey\" on the bundled sample, GIF + SVG
  wakey animate --gif dog.gif --text Hello -o hello.gif
  wakey animate --gif dog.gif --text $'Good\\nmorning' --font-family akronim --color tomato -o gm.svg
  wakey animate --gif dog.gif --text UIST --keypoints-file kp.json --alpha 4 -o uist.json
  wakey keypoints --gif dog.gif -o kp.json --overlay kp.gif
  wakey render uist.json -o uist.png            # a saved project as a contact sheet
  wakey fonts                                   # the bundled fonts

",
    exit_codes!()
);

/// Animate text by mimicking a character in a GIF (kinetic typography).
///
/// Wakey tracks motion key points on the driving GIF, moves the text's glyph control
/// points with them, and keeps the glyphs legible with a Laplacian shape term.
#[derive(Debug, Parser)]
#[command(name = "wakey", version, after_help = EXAMPLES, arg_required_else_help = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Print no progress bars or notes.
    #[arg(long, short, global = true)]
    quiet: bool,
}

impl Cli {
    /// Whether the command writes to a pipe (all but the server, which talks to sockets).
    pub fn is_filter(&self) -> bool {
        !matches!(self.command, Command::Serve(_))
    }
}

// Parsed once per run; boxing the big argument structs would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
enum Command {
    /// Animate "Wakey" on the bundled sample GIF with the bundled font; no arguments needed.
    #[command(after_help = "Examples:\n  wakey demo\n  wakey demo --text Hi --out-dir /tmp")]
    Demo(DemoArgs),
    /// Animate text with a driving GIF.
    #[command(after_help = crate::output::ANIMATE_EXAMPLES)]
    Animate(AnimateArgs),
    /// Track motion key points on a GIF and write them as JSON.
    #[command(
        after_help = "Examples:\n  wakey keypoints --gif dog.gif -o kp.json\n  wakey keypoints --gif dog.gif -o kp.json --overlay kp.gif --keypoints 16\n  wakey keypoints --gif dog.gif -o kp.json --detector fomm --weights kp.safetensors   # build with --features fomm"
    )]
    Keypoints(KeypointsArgs),
    /// Re-render a saved project (.json) in another format.
    #[command(after_help = crate::output::RENDER_EXAMPLES)]
    Render(RenderArgs),
    /// List the bundled fonts.
    Fonts,
    /// Start the authoring web app on 127.0.0.1 (prints its URL first).
    #[command(after_help = crate::serve::EXAMPLES)]
    Serve(crate::serve::ServeArgs),
    /// A word cloud whose words move with a GIF's character (the paper's "emordle").
    #[command(after_help = crate::shapes_cmd::WORDCLOUD_EXAMPLES)]
    Wordcloud(crate::shapes_cmd::WordcloudArgs),
    /// Run many `animate` jobs from a CSV file in parallel (resumable).
    #[command(after_help = crate::batch::EXAMPLES)]
    Batch(crate::batch::BatchArgs),
    /// Measure an animation's quality: OCR legibility, shape and motion fidelity, jerk, validity.
    #[command(after_help = crate::eval::EVAL_EXAMPLES)]
    Eval(crate::eval::EvalArgs),
    /// Write the bundled sample driving GIF (drawn by code).
    #[command(after_help = "Examples:\n  wakey sample -o blob.gif")]
    Sample {
        /// Where to write the GIF.
        #[arg(short, long, default_value = "wakey-sample.gif")]
        output: PathBuf,
    },
}

#[derive(Debug, Args)]
struct DemoArgs {
    /// The text to animate.
    #[arg(long, default_value = "Wakey")]
    text: String,
    /// Folder for the outputs.
    #[arg(long, default_value = ".")]
    out_dir: PathBuf,
}

#[derive(Debug, Args)]
struct TextArgs {
    /// The text to animate; `\n` starts a new line.
    #[arg(long, short, required_unless_present = "svg", default_value = "")]
    text: String,
    /// A font file: TTF, OTF, TTC, WOFF or WOFF2; `fonts.ttc#1` picks face 1 of a collection.
    #[arg(long, conflicts_with = "font_family")]
    font: Option<PathBuf>,
    /// A bundled font (inter, akronim, noto-sans) or an installed family.
    #[arg(long)]
    font_family: Option<String>,
    /// Font size in pixels.
    #[arg(long, default_value_t = 96.0)]
    size: f64,
    /// Alignment of the lines.
    #[arg(long, value_enum, default_value_t = AlignArg::Center)]
    align: AlignArg,
    /// Extra pixels between characters.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    letter_spacing: f64,
    /// Line height as a multiple of the size.
    #[arg(long, default_value_t = 1.2)]
    line_height: f64,
}

#[derive(Debug, Args)]
struct StyleArgs {
    /// Text colour (CSS: #ff8800, tomato, rgb(…)).
    #[arg(long, default_value = "#1d1d1f")]
    color: String,
    /// Background colour, or `transparent`.
    #[arg(long, default_value = "white")]
    background: String,
    /// Margin around the text in pixels.
    #[arg(long, default_value_t = 16.0)]
    margin: f64,
}

#[derive(Debug, Args)]
struct MotionArgs {
    /// Number of motion key points (N) the tracker places.
    #[arg(long, default_value_t = 10)]
    keypoints: usize,
    /// Key points from a JSON file instead of the tracker (e.g. FOMM's).
    #[arg(long)]
    keypoints_file: Option<PathBuf>,
    /// The GIF's background colour, when the automatic guess is wrong.
    #[arg(long)]
    gif_background: Option<String>,
    /// Move the tracker's key points this share of the way out from their part's centre to
    /// the character's rim (0 to 1): further out, the text follows limbs and ears more
    /// closely, at some cost in legibility.
    #[arg(long, default_value_t = wakey::motion::DEFAULT_RIM)]
    keypoint_rim: f64,
    #[command(flatten)]
    detector: crate::detector::DetectorArgs,
}

#[derive(Debug, Args)]
struct DeformArgs {
    /// Shape preservation against motion (α); 0 turns the optimisation off.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    alpha: f64,
    /// Locality exponent of the key point weights (e).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    e: f64,
    /// Laplacian neighbours per control point (K).
    #[arg(long, default_value_t = 3)]
    neighbors: usize,
    /// Relative: motion from frame 1 on; absolute: the GIF's key points directly.
    #[arg(long, value_enum, default_value_t = ModeArg::Relative)]
    mode: ModeArg,
    /// Scales the motion (1 = as much as the character moves).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    amplitude: f64,
    /// Longest outline segment, in line heights, before it is split (exactly) into
    /// more control points; 0 = off (the paper).
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_DENSIFY)]
    densify: f64,
    /// Let glyphs pull on each other: K nearest over the whole text (the paper),
    /// instead of contour neighbours plus K nearest within each glyph.
    #[arg(long)]
    couple_glyphs: bool,
    /// Temporal smoothness λ (all frames solved together); 0 = frame by frame (the paper).
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_SMOOTHNESS)]
    smoothness: f64,
    /// Whether the GIF loops, for smoothing across the wrap; auto decides from the key points.
    #[arg(long, value_enum, default_value_t = LoopingArg::Auto)]
    looping: LoopingArg,
    /// Turn off the geometry guard, which stiffens (then rigidifies) glyphs on frames
    /// where their contours cross, flip, collapse or lose a counter.
    #[arg(long)]
    no_guard: bool,
    /// Legibility guard: the most a glyph may differ from a moved, turned and scaled copy
    /// of itself on any frame (similarity residual); 0 = off. Needs the geometry guard.
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_MAX_DISTORTION)]
    max_distortion: f64,
    /// Legibility guard: the most a glyph may grow or shrink against the word's median
    /// glyph on any frame (a ratio ≥ 1); 0 = off. Needs the geometry guard.
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_MAX_GLYPH_SCALE)]
    max_glyph_scale: f64,
    /// Legibility guard: the most a glyph may leave the line its word forms on a frame,
    /// along it (spacing) or across it (baseline), in line heights; 0 = off.
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_MAX_GLYPH_OFFSET)]
    max_glyph_offset: f64,
    /// Legibility guard: the most a glyph may turn against its word's line, in degrees;
    /// 0 = off.
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_MAX_GLYPH_TURN)]
    max_glyph_turn: f64,
    /// Spacing guard: the clearance neighbouring glyphs keep on every frame, in line
    /// heights (or their rest clearance if smaller); a motion that presses two together
    /// opens the line between them. 0 = off. Needs the geometry guard.
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_MIN_GLYPH_GAP)]
    min_glyph_gap: f64,
    /// Lean guard: the most a glyph's upright may lean from the normal of its word's line
    /// (turned or sheared), in degrees; 0 = off. Needs the geometry guard.
    #[arg(long, default_value_t = wakey::core::deform::DEFAULT_MAX_GLYPH_LEAN)]
    max_glyph_lean: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LoopingArg {
    Auto,
    Yes,
    No,
}

#[derive(Debug, Args)]
struct AnimateArgs {
    /// The driving GIF.
    #[arg(long, short)]
    gif: PathBuf,
    #[command(flatten)]
    text: TextArgs,
    /// Animate the paths of this SVG instead of text, keeping fills and strokes (see
    /// docs/wordcloud.md); `--densify 0.05` lets long straight edges bend.
    #[arg(long, conflicts_with = "text")]
    svg: Option<PathBuf>,
    #[command(flatten)]
    style: StyleArgs,
    #[command(flatten)]
    motion: MotionArgs,
    #[command(flatten)]
    deform: DeformArgs,
    /// Output file; the extension picks the format: .gif, .svg (SMIL), .json (project), .png (contact
    /// sheet), .apng, .webp, .lottie.json, .lottie (dotLottie), .zip (PNG frames), .sprites.zip
    /// (sprite sheet + atlas).
    #[arg(long, short)]
    output: PathBuf,
    /// Override the format the extension implies: gif, svg, svg-css (CSS-animated SVG), json, png, apng,
    /// webp, lottie, dotlottie, frames, sprites.
    #[arg(long)]
    format: Option<String>,
    #[command(flatten)]
    out: crate::output::OutputArgs,
    #[command(flatten)]
    limits: crate::limits::LimitArgs,
}

#[derive(Debug, Args)]
struct KeypointsArgs {
    /// The GIF to track.
    #[arg(long, short)]
    gif: PathBuf,
    /// Where to write the key point JSON.
    #[arg(long, short)]
    output: PathBuf,
    /// Also write the GIF with the key points drawn on it, one colour per trajectory.
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Number of key points.
    #[arg(long, default_value_t = 10)]
    keypoints: usize,
    /// The GIF's background colour, when the automatic guess is wrong.
    #[arg(long)]
    gif_background: Option<String>,
    /// Move the key points this share of the way out from their part's centre to the
    /// character's rim (0 to 1).
    #[arg(long, default_value_t = wakey::motion::DEFAULT_RIM)]
    keypoint_rim: f64,
    #[command(flatten)]
    detector: crate::detector::DetectorArgs,
    #[command(flatten)]
    limits: crate::limits::LimitArgs,
}

#[derive(Debug, Args)]
struct RenderArgs {
    /// A project file written by `wakey animate -o x.json`.
    project: PathBuf,
    /// Output file; the extension picks the format.
    #[arg(long, short)]
    output: PathBuf,
    /// Override the format the extension implies: gif, svg, svg-css (CSS-animated SVG), json, png, apng,
    /// webp, lottie, dotlottie, frames, sprites.
    #[arg(long)]
    format: Option<String>,
    /// New text colour.
    #[arg(long)]
    color: Option<String>,
    /// New background colour, or `transparent`.
    #[arg(long)]
    background: Option<String>,
    /// The driving GIF, for --compose.
    #[arg(long, short)]
    gif: Option<PathBuf>,
    #[command(flatten)]
    out: crate::output::OutputArgs,
    #[command(flatten)]
    limits: crate::limits::LimitArgs,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum AlignArg {
    Left,
    Center,
    Right,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ModeArg {
    Relative,
    Absolute,
}

pub fn run(cli: Cli) -> Result<()> {
    let ui = Ui { quiet: cli.quiet };
    match cli.command {
        Command::Demo(a) => demo(&ui, a),
        Command::Animate(a) => animate(&ui, a),
        Command::Keypoints(a) => keypoints(&ui, a),
        Command::Render(a) => render(&ui, a),
        Command::Fonts => {
            for name in wakey::text::bundled::NAMES {
                let f = wakey::text::bundled::by_name(name).expect("bundled font loads");
                println!("{name:<10} {}", f.family_name());
            }
            Ok(())
        }
        Command::Serve(a) => crate::serve::serve(a),
        Command::Wordcloud(a) => crate::shapes_cmd::wordcloud(&ui, a),
        Command::Batch(a) => crate::batch::batch(&ui, a),
        Command::Eval(a) => crate::eval::eval(&ui, a),
        Command::Sample { output } => {
            let path = write_atomic(&output, &sample_gif_bytes()?)?;
            ui.note(&format!("wrote {}", path.display()));
            Ok(())
        }
    }
}

pub(crate) struct Ui {
    quiet: bool,
}

/// One `animate` from its command line, quietly (`wakey batch` runs rows this way).
pub(crate) fn animate_argv(argv: &[std::ffi::OsString]) -> Result<()> {
    match Cli::try_parse_from(argv)?.command {
        Command::Animate(a) => animate(&Ui { quiet: true }, a),
        _ => bail!("not an animate command"),
    }
}

impl Ui {
    pub(crate) fn quiet(&self) -> bool {
        self.quiet
    }

    pub(crate) fn note(&self, s: &str) {
        if !self.quiet {
            eprintln!("{s}");
        }
    }

    pub(crate) fn bar(&self, len: u64, msg: &'static str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(len);
        bar.set_style(
            ProgressStyle::with_template("{msg:>10} [{bar:30}] {pos}/{len} {elapsed}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_message(msg);
        bar
    }

    pub(crate) fn spinner(&self, msg: &'static str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let s = ProgressBar::new_spinner();
        s.set_message(msg);
        s.enable_steady_tick(Duration::from_millis(100));
        s
    }
}

/// The bundled sample: a blob character drawn by code, encoded as a GIF.
fn sample_gif_bytes() -> Result<Vec<u8>> {
    let sample = wakey_synth::sample_blob();
    let frames: Vec<wakey::render::Rgba> = sample
        .frames
        .iter()
        .map(|f| wakey::render::Rgba { width: sample.width, height: sample.height, data: f.rgba.clone() })
        .collect();
    let delays: Vec<u32> = sample.frames.iter().map(|f| f.delay_ms).collect();
    Ok(wakey::render::encode_gif(&frames, &delays, &Default::default())?)
}

pub(crate) fn load_gif(path: &Path, limits: &Limits) -> Result<DecodedGif> {
    let bytes = read_input(path, "GIF")?;
    limits.decode_gif(&bytes).with_context(|| format!("cannot use the GIF '{}'", path.display()))
}

/// Reads a key point JSON file for `gif`, naming the file and, for the `NaN` that
/// Python's `json.dump` writes, the reason.
pub(crate) fn read_keypoints(path: &Path, gif: &DecodedGif) -> Result<KeypointTracks> {
    let text = String::from_utf8(read_input(path, "key point file")?)
        .with_context(|| format!("the key point file '{}' is not UTF-8 text", path.display()))?;
    let tracks = KeypointTracks::from_json(&text, Some((gif.width, gif.height))).with_context(|| {
        let bare = ["NaN", "Infinity"].into_iter().find(|w| text.contains(w));
        match bare {
            Some(w) => format!(
                "cannot use the key point file '{}': it holds {w}, which is not a number in JSON (key points must be finite)",
                path.display()
            ),
            None => format!("cannot use the key point file '{}'", path.display()),
        }
    })?;
    // Fitted to the GIF here (frame count, size) so that a mismatch names the file.
    wakey::motion::FileKeypoints(tracks)
        .keypoints(gif)
        .with_context(|| format!("cannot use the key point file '{}' with this GIF", path.display()))
}

fn parse_rgb(s: &str) -> Result<[u8; 3]> {
    let c = parse_color(s)?;
    Ok([c[0], c[1], c[2]])
}

fn demo(ui: &Ui, a: DemoArgs) -> Result<()> {
    let gif = decode_gif(&sample_gif_bytes()?, &DecodeLimits::default())?;
    let (fonts, font_ref) = fonts::resolve(None, None)?;
    let mut job = Job::new(&a.text);
    job.text.size = 120.0;
    let style = StyleSettings { color: "#2b59c3".into(), background: "#ffffff".into(), margin: 24.0 };
    let budget = Budget::new(Limits::default(), None);
    let project = generate(ui, &job, &gif, &fonts, font_ref, style, None, Some("sample-blob.gif".into()), &budget)?;
    if !a.out_dir.is_dir() {
        bail!("the output folder '{}' does not exist", a.out_dir.display());
    }
    let mut written = Vec::new();
    for format in [Format::Gif, Format::Svg] {
        let path = a.out_dir.join(format!("wakey-demo.{}", format.extension()));
        written.push(write_atomic(&path, &export(&project, format)?)?);
    }
    for p in &written {
        println!("{}", p.display());
    }
    ui.note(&format!(
        "{} frames of \"{}\" driven by the bundled sample character; open the GIF or SVG to watch.",
        project.animation.frame_count(),
        a.text
    ));
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn generate(
    ui: &Ui,
    job: &Job,
    gif: &DecodedGif,
    fonts: &[wakey::text::Font],
    font_ref: wakey::FontRef,
    style: StyleSettings,
    keypoints: Option<KeypointTracks>,
    gif_name: Option<String>,
    budget: &Budget,
) -> Result<Project> {
    let outline = shape(job, fonts, &font_ref, budget)?;
    generate_from(ui, job, &outline, gif, font_ref, style, keypoints, gif_name, budget)
}

/// Shapes the job's text, naming the font in the error.
fn shape(
    job: &Job,
    fonts: &[wakey::text::Font],
    font_ref: &wakey::FontRef,
    budget: &Budget,
) -> Result<wakey::core::Outline> {
    job.shape_within(fonts, budget).map_err(|e| {
        if matches!(e, wakey::Error::Limit(_)) {
            return anyhow::Error::new(e);
        }
        let source = font_ref.source.split_once(':').map_or(font_ref.source.as_str(), |(_, s)| s);
        anyhow::Error::new(e).context(format!("cannot set the text in the font '{source}'"))
    })
}

/// [`generate`] for an outline at hand (an SVG's).
#[allow(clippy::too_many_arguments)]
pub(crate) fn generate_from(
    ui: &Ui,
    job: &Job,
    outline: &wakey::core::Outline,
    gif: &DecodedGif,
    font_ref: wakey::FontRef,
    style: StyleSettings,
    keypoints: Option<KeypointTracks>,
    gif_name: Option<String>,
    budget: &Budget,
) -> Result<Project> {
    budget.limits.check_gif(gif)?;
    let tracks = match keypoints {
        Some(t) => wakey::motion::FileKeypoints(t).keypoints(gif)?,
        None => {
            let s = ui.spinner("tracking");
            let t = job.track_within(gif, budget)?;
            s.finish_and_clear();
            t
        }
    };
    let bar = ui.bar(tracks.frame_count() as u64, "deforming");
    let delays = gif_delays(gif);
    let result = job.run_with_tracks_within(outline, &tracks, &delays, None, budget, &mut |stage, done, _| {
        if stage == Progress::Deforming {
            bar.set_position(done as u64)
        }
    })?;
    bar.finish_and_clear();
    Ok(Project::new(
        job.text.clone(),
        font_ref,
        job.params.clone(),
        style,
        GifRef { name: gif_name, width: gif.width, height: gif.height, frames: gif.frames.len() },
        &result.tracks,
        result.animation,
    ))
}

fn format_for(path: &Path, explicit: Option<&str>) -> Result<Format> {
    Ok(match explicit {
        Some(f) => Format::from_name(f)?,
        None => Format::from_path(path)?,
    })
}

fn animate(ui: &Ui, a: AnimateArgs) -> Result<()> {
    let format = format_for(&a.output, a.format.as_deref())?;
    a.out.validate(format)?;
    let limits = a.limits.limits()?;
    let clock = crate::limits::start_clock();
    let budget = Budget::new(limits, Some(&clock));
    let gif = load_gif(&a.gif, &limits)?;
    let (fonts, font_ref) = fonts::resolve(a.text.font.as_deref(), a.text.font_family.as_deref())?;
    let mut job = Job::new(&a.text.text.replace("\\n", "\n"));
    job.text.size = a.text.size;
    job.text.align = match a.text.align {
        AlignArg::Left => TextAlign::Left,
        AlignArg::Center => TextAlign::Center,
        AlignArg::Right => TextAlign::Right,
    };
    job.text.letter_spacing = a.text.letter_spacing;
    job.text.line_height = a.text.line_height;
    job.params.keypoints = a.motion.keypoints;
    job.params.gif_background = a.motion.gif_background.as_deref().map(parse_rgb).transpose()?;
    job.params.keypoint_rim = a.motion.keypoint_rim;
    job.params.deform.alpha = a.deform.alpha;
    job.params.deform.e = a.deform.e;
    job.params.deform.neighbors = a.deform.neighbors;
    job.params.deform.amplitude = a.deform.amplitude;
    job.params.deform.densify = a.deform.densify;
    job.params.deform.couple_glyphs = a.deform.couple_glyphs;
    job.params.deform.smoothness = a.deform.smoothness;
    job.params.deform.guard = !a.deform.no_guard;
    job.params.deform.max_distortion = a.deform.max_distortion;
    job.params.deform.max_glyph_scale = a.deform.max_glyph_scale;
    job.params.deform.max_glyph_offset = a.deform.max_glyph_offset;
    job.params.deform.max_glyph_turn = a.deform.max_glyph_turn;
    job.params.deform.min_glyph_gap = a.deform.min_glyph_gap;
    job.params.deform.max_glyph_lean = a.deform.max_glyph_lean;
    job.params.deform.looping = match a.deform.looping {
        LoopingArg::Auto => None,
        LoopingArg::Yes => Some(true),
        LoopingArg::No => Some(false),
    };
    job.params.deform.mode = match a.deform.mode {
        ModeArg::Relative => Mode::Relative,
        ModeArg::Absolute => Mode::Absolute,
    };
    // Fail on a bad colour before the long work starts.
    let style = StyleSettings { color: a.style.color, background: a.style.background, margin: a.style.margin };
    wakey::export::style_of(&style)?;
    let keypoints = a.motion.keypoints_file.as_deref().map(|p| read_keypoints(p, &gif)).transpose()?;
    let gif_name = a.gif.file_name().map(|n| n.to_string_lossy().into_owned());
    let fomm = a.motion.detector.fomm()?;
    if fomm.is_some() && keypoints.is_some() {
        return Err(crate::limits::Usage(
            "--keypoints-file and --detector fomm are two sources of key points; give one".into(),
        )
        .into());
    }
    let project = match &a.svg {
        Some(svg) => {
            let (outline, svg_ref) = crate::shapes_cmd::load_svg(ui, svg)?;
            match &fomm {
                Some(f) => f.project(&job, &outline, &gif, svg_ref, style, gif_name)?,
                None => generate_from(ui, &job, &outline, &gif, svg_ref, style, keypoints, gif_name, &budget)?,
            }
        }
        None => match &fomm {
            Some(f) => f.project(&job, &shape(&job, &fonts, &font_ref, &budget)?, &gif, font_ref, style, gif_name)?,
            None => generate(ui, &job, &gif, &fonts, font_ref, style, keypoints, gif_name, &budget)?,
        },
    };
    budget.check_time_during("encoding")?;
    let s = ui.spinner("encoding");
    let bytes = crate::output::export_file(&project, format, &a.out, Some(&gif))?;
    s.finish_and_clear();
    budget.check_time_during("writing the output")?;
    let path = write_atomic(&a.output, &bytes)?;
    println!("{}", path.display());
    ui.note(&format!("{} frames, {} KB", project.animation.frame_count(), bytes.len().div_ceil(1024)));
    Ok(())
}

fn keypoints(ui: &Ui, a: KeypointsArgs) -> Result<()> {
    let limits = a.limits.limits()?;
    let clock = crate::limits::start_clock();
    let budget = Budget::new(limits, Some(&clock));
    let gif = load_gif(&a.gif, &limits)?;
    let mut job = Job::default();
    job.params.keypoints = a.keypoints;
    job.params.gif_background = a.gif_background.as_deref().map(parse_rgb).transpose()?;
    job.params.keypoint_rim = a.keypoint_rim;
    job.validate()?;
    let fomm = a.detector.fomm()?;
    let s = ui.spinner("tracking");
    let (tracks, json) = match &fomm {
        Some(f) => f.tracks_json(&gif)?,
        None => {
            let t = job.track_within(&gif, &budget)?;
            let json = t.to_json();
            (t, json)
        }
    };
    s.finish_and_clear();
    // Draw the overlay first, so that a failure leaves neither file behind.
    let overlay = match &a.overlay {
        Some(path) => Some((path, keypoint_overlay(ui, &gif, &tracks)?)),
        None => None,
    };
    budget.check_time_during("writing the output")?;
    let path = write_atomic(&a.output, json.as_bytes())?;
    println!("{}", path.display());
    if let Some((path, bytes)) = overlay {
        println!("{}", write_atomic(path, &bytes)?.display());
    }
    ui.note(&format!("{} key points on {} frames", tracks.count(), tracks.frame_count()));
    Ok(())
}

/// The GIF with the key points drawn on it, one colour per trajectory.
fn keypoint_overlay(ui: &Ui, gif: &DecodedGif, tracks: &KeypointTracks) -> Result<Vec<u8>> {
    let bar = ui.bar(gif.frames.len() as u64, "drawing");
    let frames: Vec<wakey::render::Rgba> = gif
        .frames
        .iter()
        .enumerate()
        .map(|(f, fr)| {
            bar.inc(1);
            let img = wakey::render::Rgba { width: gif.width, height: gif.height, data: fr.rgba.clone() };
            let conf = tracks.confidence.as_ref().map(|c| c[f].as_slice());
            wakey::render::draw_keypoints(&img, &tracks.frames[f], conf, 5.0)
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    Ok(wakey::render::encode_gif(&frames, &gif_delays(gif), &Default::default())?)
}

fn render(ui: &Ui, a: RenderArgs) -> Result<()> {
    let format = format_for(&a.output, a.format.as_deref())?;
    let text = String::from_utf8(read_input(&a.project, "project")?)
        .with_context(|| format!("the project '{}' is not UTF-8 text", a.project.display()))?;
    let mut project = Project::from_json(&text).with_context(|| format!("cannot open '{}'", a.project.display()))?;
    if let Some(c) = a.color {
        project.style.color = to_hex(parse_color(&c)?);
    }
    if let Some(b) = a.background {
        project.style.background = to_hex(parse_color(&b)?);
    }
    let limits = a.limits.limits()?;
    let clock = crate::limits::start_clock();
    let budget = Budget::new(limits, Some(&clock));
    let gif = a.gif.as_deref().map(|g| load_gif(g, &limits)).transpose()?;
    let bytes = crate::output::export_file(&project, format, &a.out, gif.as_ref())?;
    budget.check_time_during("writing the output")?;
    let path = write_atomic(&a.output, &bytes)?;
    println!("{}", path.display());
    ui.note(&format!("{} frames, {} KB", project.animation.frame_count(), bytes.len().div_ceil(1024)));
    Ok(())
}

//! Every flag of every command: the clap definitions, in one place. The flags of the
//! pipeline's parameters are generated from the schema (`wakey::settings::PARAMS`) by
//! [`ParamArgs`].

use std::marker::PhantomData;
use std::path::PathBuf;

use clap::{Arg, ArgAction, ArgMatches, Args, FromArgMatches, Parser, Subcommand, ValueEnum};
use serde_json::Value;
use wakey::settings::{Group, Kind, Param, PARAMS};
use wakey::Settings;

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
#[command(name = "wakey", version, long_version = crate::long_version(), after_help = EXAMPLES, arg_required_else_help = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Print no progress bars or notes.
    #[arg(long, short, global = true)]
    pub quiet: bool,
}

impl Cli {
    /// Whether the command writes to a pipe (all but the server, which talks to sockets).
    pub fn is_filter(&self) -> bool {
        !matches!(self.command, Command::Serve(_))
    }
}

// Parsed once per run; boxing the big argument structs would buy nothing.
#[allow(clippy::large_enum_variant, reason = "parsed once per run; boxing buys nothing")]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Animate "Wakey" on the bundled sample GIF with the bundled font; no arguments needed.
    #[command(after_help = "Examples:\n  wakey demo\n  wakey demo --text Hi --out-dir /tmp")]
    Demo(DemoArgs),
    /// Animate text with a driving GIF.
    #[command(after_help = ANIMATE_EXAMPLES)]
    Animate(AnimateArgs),
    /// Track motion key points on a GIF and write them as JSON.
    #[command(
        after_help = "Examples:\n  wakey keypoints --gif dog.gif -o kp.json\n  wakey keypoints --gif dog.gif -o kp.json --overlay kp.gif --keypoints 16\n  wakey keypoints --gif dog.gif -o kp.json --detector fomm --weights kp.safetensors   # build with --features fomm"
    )]
    Keypoints(KeypointsArgs),
    /// Re-render a saved project (.json) in another format.
    #[command(after_help = RENDER_EXAMPLES)]
    Render(RenderArgs),
    /// List the bundled fonts, with their licences.
    #[command(
        after_help = "Examples:\n  wakey fonts\n  wakey fonts --licenses > FONT-LICENSES.txt\n  wakey fonts --json"
    )]
    Fonts {
        /// Print them as JSON.
        #[arg(long)]
        json: bool,
        /// Print the full licence text (SIL Open Font License 1.1) of every bundled font.
        #[arg(long)]
        licenses: bool,
    },
    /// List every output format: its name, extension and what it keeps.
    Formats {
        /// Print them as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Print a shell completion script: `wakey completions bash > /etc/bash_completion.d/wakey`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff): `wakey man > wakey.1`.
    Man,
    /// Start the authoring web app on 127.0.0.1 (prints its URL first).
    #[command(after_help = SERVE_EXAMPLES)]
    Serve(ServeArgs),
    /// A word cloud whose words move with a GIF's character (the paper's "emordle").
    #[command(after_help = WORDCLOUD_EXAMPLES)]
    Wordcloud(WordcloudArgs),
    /// Run many `animate` jobs from a CSV file in parallel (resumable).
    #[command(after_help = BATCH_EXAMPLES)]
    Batch(BatchArgs),
    /// Measure an animation's quality: OCR legibility, shape and motion fidelity, jerk, validity.
    #[command(after_help = EVAL_EXAMPLES)]
    Eval(EvalArgs),
    /// Write the bundled sample driving GIF (drawn by code).
    #[command(after_help = "Examples:\n  wakey sample -o blob.gif")]
    Sample {
        /// Where to write the GIF.
        #[arg(short, long, default_value = "wakey-sample.gif")]
        output: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// The text to animate.
    #[arg(long, default_value = "Wakey")]
    pub text: String,
    /// Folder for the outputs.
    #[arg(long, default_value = ".")]
    pub out_dir: PathBuf,
}

#[derive(Debug, Args)]
pub struct TextArgs {
    /// The text to animate; `\n` starts a new line.
    #[arg(long, short, required_unless_present = "svg", default_value = "")]
    pub text: String,
    /// A font file: TTF, OTF, TTC, WOFF or WOFF2; `fonts.ttc#1` picks face 1 of a collection.
    #[arg(long, conflicts_with = "font_family")]
    pub font: Option<PathBuf>,
    /// A bundled font (inter, akronim, noto-sans) or an installed family.
    #[arg(long)]
    pub font_family: Option<String>,
}

#[derive(Debug, Args)]
pub struct MotionArgs {
    /// Key points from a JSON file instead of the tracker (e.g. FOMM's); `-` reads stdin.
    #[arg(long)]
    pub keypoints_file: Option<PathBuf>,
    #[command(flatten)]
    pub detector: crate::detector::DetectorArgs,
}

#[derive(Debug, Args)]
pub struct AnimateArgs {
    /// The driving animation: GIF, APNG, animated WebP, or MP4, MOV, WebM (through ffmpeg),
    /// told apart by their contents; `-` reads standard input.
    #[arg(long, short)]
    pub gif: PathBuf,
    #[command(flatten)]
    pub text: TextArgs,
    /// Animate the paths of this SVG instead of text, keeping fills and strokes (see
    /// docs/wordcloud.md); `--densify 0.05` lets long straight edges bend.
    #[arg(long, conflicts_with = "text")]
    pub svg: Option<PathBuf>,
    #[command(flatten)]
    pub motion: MotionArgs,
    #[command(flatten)]
    pub params: ParamArgs<AllParams>,
    /// Output file; the extension picks the format (`wakey formats` lists them all): .gif,
    /// .svg (SMIL), .json (project), .png (contact sheet), .apng, .webp, .mp4, .webm,
    /// .lottie.json, .lottie (dotLottie), .tgs (Telegram sticker), .zip (PNG frames),
    /// .sprites.zip (sprite sheet + atlas); `-` writes to standard output (with --format).
    #[arg(long, short)]
    pub output: PathBuf,
    /// Override the format the extension implies: gif, svg, svg-css (CSS-animated SVG), json,
    /// png, apng, webp, mp4, webm, lottie, dotlottie, tgs, frames, sprites.
    #[arg(long)]
    pub format: Option<String>,
    /// Print a JSON summary (output, format, frames, bytes) on stdout instead of the path.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub limits: crate::limits::LimitArgs,
}

#[derive(Debug, Args)]
pub struct KeypointsArgs {
    /// The animation to track: GIF, APNG, animated WebP, or video through ffmpeg.
    #[arg(long, short)]
    pub gif: PathBuf,
    /// Where to write the key point JSON; `-` writes to standard output.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Also write the GIF with the key points drawn on it, one colour per trajectory.
    #[arg(long)]
    pub overlay: Option<PathBuf>,
    #[command(flatten)]
    pub params: ParamArgs<TrackerParams>,
    /// Print a JSON summary (output, key points, frames) on stdout instead of the path.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub detector: crate::detector::DetectorArgs,
    #[command(flatten)]
    pub limits: crate::limits::LimitArgs,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A project file written by `wakey animate -o x.json`; `-` reads standard input.
    pub project: PathBuf,
    /// Output file; the extension picks the format (`wakey formats`); `-` writes to
    /// standard output (with --format).
    #[arg(long, short)]
    pub output: PathBuf,
    /// Override the format the extension implies: gif, svg, svg-css (CSS-animated SVG), json,
    /// png, apng, webp, mp4, webm, lottie, dotlottie, tgs, frames, sprites.
    #[arg(long)]
    pub format: Option<String>,
    /// The driving GIF, for --compose.
    #[arg(long, short)]
    pub gif: Option<PathBuf>,
    /// The style to draw it in instead of the project's (only the flags given), and how to
    /// write it.
    #[command(flatten)]
    pub params: ParamArgs<RenderParams>,
    #[command(flatten)]
    pub limits: crate::limits::LimitArgs,
}

#[derive(Debug, Args)]
pub struct WordcloudArgs {
    /// The words: a .csv of `word,weight` lines, or any text whose words are counted.
    #[arg(long, short)]
    pub words: PathBuf,
    /// The driving animation: GIF, APNG, animated WebP, or video through ffmpeg.
    #[arg(long, short)]
    pub gif: PathBuf,
    /// Output file; the extension picks the format, as for `wakey animate`.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Override the format the extension implies (gif, svg, svg-css, json, png, apng, webp, lottie, ...).
    #[arg(long)]
    pub format: Option<String>,
    /// Read the words file as `word,weight` CSV (yes) or count its words (no); auto goes by extension.
    #[arg(long, value_enum, default_value_t = CsvArg::Auto)]
    pub csv: CsvArg,
    /// How many of the most frequent words a counted text gives.
    #[arg(long, default_value_t = 60)]
    pub top: usize,
    /// A font file for the words.
    #[arg(long, conflicts_with = "font_family")]
    pub font: Option<PathBuf>,
    /// A bundled font (inter, akronim, noto-sans) or an installed family.
    #[arg(long)]
    pub font_family: Option<String>,
    /// Font size of the lightest word, in pixels.
    #[arg(long, default_value_t = 18.0)]
    pub min_size: f64,
    /// Font size of the heaviest word, in pixels.
    #[arg(long, default_value_t = 96.0)]
    pub max_size: f64,
    /// How weights become sizes.
    #[arg(long, value_enum, default_value_t = ScalingArg::Sqrt)]
    pub scaling: ScalingArg,
    /// Shape of the frame the words fill: 16:9, 1:1, 2.5, ...
    #[arg(long, default_value = "16:9")]
    pub aspect: String,
    /// Pixels kept free around each word.
    #[arg(long, default_value_t = 3.0)]
    pub padding: f64,
    /// Share of the frame the words cover (smaller = a roomier frame).
    #[arg(long, default_value_t = 0.5)]
    pub density: f64,
    /// Seed of the layout and colour choice; the same seed gives the same cloud.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A built-in palette (vivid, ocean, sunset, forest, mono) or comma-separated CSS colours.
    #[arg(long, default_value = "vivid")]
    pub palette: String,
    /// Also deform each word's glyphs as the text pipeline does (else words move rigidly).
    #[arg(long)]
    pub deform_glyphs: bool,
    /// Key points from a JSON file instead of the tracker.
    #[arg(long)]
    pub keypoints_file: Option<PathBuf>,
    #[command(flatten)]
    pub params: ParamArgs<CloudParams>,
    #[command(flatten)]
    pub limits: crate::limits::LimitArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CsvArg {
    Auto,
    Yes,
    No,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ScalingArg {
    Sqrt,
    Linear,
}

const WORDCLOUD_EXAMPLES: &str = "\
Examples:
  wakey sample -o blob.gif
  wakey wordcloud --words speech.txt --gif blob.gif -o cloud.gif            # the 60 most frequent words
  wakey wordcloud --words weights.csv --gif blob.gif --aspect 1:1 --palette ocean -o cloud.svg
  wakey wordcloud --words weights.csv --gif blob.gif --deform-glyphs --seed 7 -o cloud.lottie
A .csv file holds word,weight lines; any other file is counted as plain text.";

#[derive(Debug, Args)]
pub struct BatchArgs {
    /// The CSV file of jobs.
    pub csv: PathBuf,
    /// Jobs run at once (default: one per core).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Run every job, also those already done.
    #[arg(long)]
    pub force: bool,
    /// Run only share I of N of the jobs (rows I, I+N, I+2N, ... of the CSV, counting from 0),
    /// for spreading one CSV over N workers or machines.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Put the outputs in an object store instead of the local disk: s3://BUCKET/PREFIX
    /// (credentials and endpoint from AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY, AWS_REGION,
    /// AWS_ENDPOINT_URL) or file:///DIR. Each output goes to PREFIX/<its output path>, and
    /// the resume state to PREFIX/.wakey-done/<its output path>, so shards on any machine
    /// skip what any of them finished. Output paths must then be relative. See docs/scale.md.
    #[arg(long, value_name = "URL")]
    pub storage: Option<String>,
}

/// `--shard I/N`: which share of a batch this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This share, from 0 to `count - 1`.
    pub index: usize,
    /// How many shares the jobs are split into.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("'{s}' is not a shard: expected I/N with 0 <= I < N, like 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) =
            (i.trim().parse::<usize>().map_err(|_| bad())?, n.trim().parse::<usize>().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

const BATCH_EXAMPLES: &str = "\
Examples:
  wakey batch jobs.csv
  wakey batch jobs.csv --jobs 2 --force
  wakey batch jobs.csv --shard 2/4        # the third of four workers

jobs.csv has a header row naming its columns: gif, text, output, then any option of
`wakey animate` without its dashes (size, color, font-family, format, compose, speed, loop,
ping-pong, trim, ...). An empty cell leaves the option out; flags take true/false. Relative
paths are relative to the CSV's folder.

  gif,text,output,color,compose,ping-pong
  dog.gif,Hello,out/hello.gif,tomato,,
  dog.gif,Bye,out/bye.mp4,,left,true

With --shard, each worker takes every N-th row and keeps its own state file, so workers may
share one folder, and any worker re-run (or a re-run with another N) skips what any of them
finished. With --storage s3://BUCKET/PREFIX the outputs and the resume state live in the
object store instead, so the workers may run on different machines:

  wakey batch jobs.csv --shard $JOB_COMPLETION_INDEX/4 --storage s3://renders/run1";

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A project file (.json, from `wakey animate -o x.json`), or a GIF output with --text.
    pub input: PathBuf,
    /// The text a GIF shows (project files carry their own).
    #[arg(long)]
    pub text: Option<String>,
    /// Skip OCR.
    #[arg(long)]
    pub no_ocr: bool,
    /// Print the report as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// The Tesseract binary.
    #[arg(long, default_value = "tesseract", value_name = "PATH")]
    pub tesseract: PathBuf,
    /// Keep the images OCR read in this folder (rest.png, frame-0001.png, …, and each
    /// frame's posed rest, posed-0001.png, …), to see
    /// what a low score means.
    #[arg(long, value_name = "DIR")]
    pub ocr_dir: Option<PathBuf>,
}

const EVAL_EXAMPLES: &str = "\
Examples:
  wakey animate --gif dog.gif --text Hello -o hello.json && wakey eval hello.json
  wakey eval hello.json --json > hello-quality.json
  wakey eval hello.gif --text Hello          # an output file: OCR only
  wakey eval hello.json --no-ocr             # without Tesseract
  wakey eval hello.json --ocr-dir read/      # keep the images OCR read

OCR needs Tesseract: `apt install tesseract-ocr` (scripts/setup.sh installs it).";

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on. Keep 127.0.0.1 unless you mean to serve other machines.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Port; 0 picks a free one.
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Folder for the database and uploads [default: $XDG_DATA_HOME/wakey or ~/.local/share/wakey].
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Generations that run at once [default: the number of cores, at most 8].
    #[arg(long)]
    pub workers: Option<usize>,
    /// Generations that may wait for a worker; beyond that the answer is "busy" (HTTP 503).
    #[arg(long, default_value_t = 16)]
    pub queue: usize,
    /// Largest upload in MB.
    #[arg(long, default_value_t = 20)]
    pub max_upload_mb: usize,
    /// Largest GIF width and height in pixels (the server's --max-width and --max-height).
    #[arg(long, value_name = "PX", default_value_t = 1024, help_heading = LIMITS)]
    pub max_dimension: u32,
    /// Most GIF frames.
    #[arg(long, value_name = "N", default_value_t = 300, help_heading = LIMITS)]
    pub max_frames: usize,
    /// Most GIF pixels over all frames (width × height × frames; also what the decoder inflates).
    #[arg(long, value_name = "N", default_value_t = 150_000_000, help_heading = LIMITS)]
    pub max_pixels: u64,
    /// The same in millions (older spelling of --max-pixels).
    #[arg(long, hide = true, conflicts_with = "max_pixels")]
    pub max_megapixels: Option<u64>,
    /// Most characters of text.
    #[arg(long, visible_alias = "max-text-chars", value_name = "CHARS", default_value_t = 500, help_heading = LIMITS)]
    pub max_text: usize,
    /// Longest one generation (tracking, deformation) may run, in seconds.
    #[arg(long, value_name = "SECS", default_value_t = 120.0, help_heading = LIMITS)]
    pub timeout: f64,
    /// An origin that may call the API from elsewhere (the browser extension's); repeatable.
    #[arg(long)]
    pub allow_origin: Vec<String>,
    /// A host name the server also answers to besides localhost, 127.0.0.1 and `[::1]`
    /// (requests naming any other host are refused: DNS rebinding); repeatable.
    #[arg(long)]
    pub allow_host: Vec<String>,
    /// FOMM key point detector weights (safetensors): the Input view then offers FOMM key
    /// points. Needs a build with `--features fomm` (see docs/fomm.md).
    #[arg(long, value_name = "kp.safetensors")]
    pub fomm_weights: Option<PathBuf>,
    /// PostgreSQL for projects and uploads' metadata, shared by any number of servers:
    /// postgres://USER@HOST:PORT/DB, never with a password (that goes in
    /// WAKEY_DATABASE_URL, a --database-file or PGPASSWORD) [default: WAKEY_DATABASE_URL,
    /// else SQLite in the data folder]. See docs/scale.md.
    #[arg(long, value_name = "URL")]
    pub database: Option<String>,
    /// A file that holds the database URL, password and all (e.g. a mounted secret).
    #[arg(long, value_name = "FILE", conflicts_with = "database")]
    pub database_file: Option<PathBuf>,
    /// Workers that take queued jobs (POST /api/jobs) from the database; each runs a job
    /// only when one of the --workers is free; 0 runs none here [default: --workers].
    #[arg(long, value_name = "N")]
    pub job_workers: Option<usize>,
    /// Seconds a queued job's lease lasts without renewal: a job whose server died is taken
    /// up by another server this long after its last renewal (renewed every 0.5 s).
    #[arg(long, value_name = "SECS", default_value_t = 30.0)]
    pub job_lease: f64,
    /// Jobs that may wait in the queue; beyond that POST /api/jobs answers "busy" (HTTP 503).
    #[arg(long, value_name = "N", default_value_t = 10_000)]
    pub max_queued_jobs: usize,
    /// Where uploaded files go: s3://BUCKET/PREFIX (credentials and endpoint from
    /// AWS_ACCESS_KEY_ID, AWS_SECRET_ACCESS_KEY, AWS_REGION, AWS_ENDPOINT_URL) or file:///DIR
    /// [default: WAKEY_STORAGE_URL, else the data folder's files/].
    #[arg(long, value_name = "URL")]
    pub storage: Option<String>,
}

const LIMITS: &str = "Limits (0 = no limit; a job past one gets HTTP 422 naming it)";

/// `wakey animate --help` examples.
const ANIMATE_EXAMPLES: &str = "\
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
const RENDER_EXAMPLES: &str = "\
Examples:
  wakey render hello.json -o hello.gif
  wakey render hello.json -o hello.svg --color navy
  wakey render hello.json -o hello.mp4 --speed 0.5
  wakey render hello.json --gif dog.gif --compose behind -o behind.webm
  wakey render hello.json --loop 1 --format svg-css -o once.svg
  wakey render hello.json --interpolate -o smooth.lottie.json
  wakey render hello.json --preset discord -o hello.apng";

const SERVE_EXAMPLES: &str = "\
Examples:
  wakey serve                                   # http://127.0.0.1:8080/, data under $XDG_DATA_HOME/wakey
  wakey serve --port 0 --data-dir /tmp/wk       # any free port; the URL is the first line printed
  wakey serve --allow-origin chrome-extension://abcdefghijklmnopabcdefghijklmnop";

/// Which of the schema's parameters a command takes as flags.
pub trait ParamSet {
    fn wants(p: &Param) -> bool;
}

/// Every parameter (`wakey animate`).
#[derive(Debug, Clone, Default)]
pub struct AllParams;
impl ParamSet for AllParams {
    fn wants(_: &Param) -> bool {
        true
    }
}

/// The style and the output settings (`wakey render`: the project has the rest).
#[derive(Debug, Clone, Default)]
pub struct RenderParams;
impl ParamSet for RenderParams {
    fn wants(p: &Param) -> bool {
        matches!(p.group, Group::Style | Group::Output)
    }
}

/// The tracker's parameters (`wakey keypoints`).
#[derive(Debug, Clone, Default)]
pub struct TrackerParams;
impl ParamSet for TrackerParams {
    fn wants(p: &Param) -> bool {
        p.group == Group::Tracker
    }
}

/// Motion, deformation and the background (`wakey wordcloud`: its words have their own
/// sizes and colours).
#[derive(Debug, Clone, Default)]
pub struct CloudParams;
impl ParamSet for CloudParams {
    fn wants(p: &Param) -> bool {
        matches!(p.group, Group::Tracker | Group::Deformation | Group::Guards)
            || ["background", "margin"].contains(&p.name)
    }
}

/// The flags of the schema's parameters, generated from [`PARAMS`]: `--alpha 4`,
/// `--mode absolute`, `--couple-glyphs` (a flag for a parameter that is off by default),
/// `--no-guard` (for one that is on). A value is checked as it is parsed, so a wrong one
/// is a usage error (exit 2) naming the flag.
#[derive(Debug, Clone, Default)]
pub struct ParamArgs<S> {
    /// The parameters given on the command line, by name, checked.
    pub given: Vec<(&'static str, Value)>,
    set: PhantomData<S>,
}

impl<S> ParamArgs<S> {
    /// The default settings with the given parameters applied.
    pub fn settings(&self) -> Settings {
        let mut s = Settings::default();
        for (name, v) in &self.given {
            s.set(name, v.clone()).expect("checked while parsing");
        }
        s
    }
}

/// The id clap knows a parameter's flag by (distinct from hand-written args).
fn id(p: &Param) -> String {
    format!("param:{}", p.name)
}

/// Whether a boolean parameter is on by default, so that its flag is `--no-<name>`.
fn on_by_default(p: &Param) -> bool {
    p.kind == Kind::Bool && p.default_value() == Value::Bool(true)
}

/// The flag a parameter has on the command line.
pub fn flag_of(p: &Param) -> String {
    if on_by_default(p) {
        format!("--no-{}", p.name.replace('_', "-"))
    } else {
        p.flag()
    }
}

fn heading(g: Group) -> &'static str {
    match g {
        Group::Text => "Text",
        Group::Tracker => "Key points",
        Group::Deformation => "Deformation",
        Group::Guards => "Legibility guards",
        Group::Style => "Style",
        Group::Output => "Output",
        _ => "Parameters",
    }
}

fn arg_of(p: &'static Param) -> Arg {
    let long = flag_of(p).trim_start_matches("--").to_string();
    let arg = Arg::new(id(p)).long(long).help_heading(heading(p.group));
    if p.kind == Kind::Bool {
        let help = if on_by_default(p) { format!("Turn off: {}", p.help) } else { p.help.to_string() };
        return arg.action(ArgAction::SetTrue).help(help);
    }
    let default = match p.default_value() {
        Value::Null => "none".to_string(),
        Value::String(s) => s,
        v => v.to_string(),
    };
    let help = match p.kind {
        Kind::Choice(c) => format!("{} [{}] [default: {default}]", p.help, c.join(", ")),
        Kind::Auto => format!("{} [auto, yes, no] [default: auto]", p.help),
        _ => format!("{} [default: {default}]", p.help),
    };
    let parser = move |s: &str| p.parse_str(s).map_err(|e| e.expected);
    let mut arg = arg.action(ArgAction::Set).help(help).value_parser(parser).value_name(p.name.to_ascii_uppercase());
    if matches!(p.kind, Kind::Float { .. } | Kind::Int { .. }) {
        arg = arg.allow_negative_numbers(true);
    }
    arg
}

impl<S: ParamSet + Clone + Default + Send + Sync + 'static> Args for ParamArgs<S> {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        cmd.args(PARAMS.iter().filter(|p| S::wants(p)).map(arg_of))
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

impl<S: ParamSet + Clone + Default> FromArgMatches for ParamArgs<S> {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut a = ParamArgs::default();
        a.update_from_arg_matches(m)?;
        Ok(a)
    }
    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        for p in PARAMS.iter().filter(|p| S::wants(p)) {
            let id = id(p);
            if p.kind == Kind::Bool {
                if m.get_flag(&id) {
                    self.given.push((p.name, Value::Bool(!on_by_default(p))));
                }
            } else if let Some(v) = m.get_one::<Value>(&id) {
                self.given.push((p.name, v.clone()));
            }
        }
        Ok(())
    }
}

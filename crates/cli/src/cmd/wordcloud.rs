//! `wakey wordcloud`: a word cloud whose words move with a GIF's character.

use std::sync::Arc;

use anyhow::{bail, Context, Result};
use wakey::shapes::wordcloud::{self, CloudParams, Scaling};
use wakey::{export, generate, Budget, Format, Motion, RunOptions, Source};

use crate::args::{CsvArg, ScalingArg, WordcloudArgs};
use crate::inputs::{
    file_name, format_for, is_std, load_gif, read_input, read_keypoints, resolve_fonts, write_and_print,
};
use crate::limits::{start_clock, Usage};
use crate::ui::Ui;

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

pub fn run(ui: &Ui, a: WordcloudArgs) -> Result<()> {
    let format = format_for(&a.output, a.format.as_deref())?;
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
    let mut settings = a.params.settings();
    settings.validate().map_err(|e| Usage(e.to_string()))?;

    let limits = a.limits.limits()?;
    let clock = start_clock();
    let budget = Budget::new(limits, Some(&clock));
    let gif = load_gif(&a.gif, &limits)?;
    let (fonts, font) = resolve_fonts(a.font.as_deref(), a.font_family.as_deref())?;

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
    let placed = cloud.words.len();
    let source = Source::WordCloud { cloud: Arc::new(cloud), font, deform_glyphs: a.deform_glyphs };
    let motion = match &a.keypoints_file {
        Some(p) => Motion::Keypoints(read_keypoints(p, &gif)?),
        None => Motion::Tracker,
    };
    settings.text = Default::default();
    let mut report = ui.progress();
    let mut progress = |s, d, t| report.report(s, d, t);
    let opts = RunOptions { budget, progress: Some(&mut progress), gif_name: file_name(&a.gif) };
    let project = generate(&source, motion, &settings, &gif, opts)?.project;
    drop(report);
    let budget = Budget::new(limits, Some(&clock));
    budget.check_time_during("encoding")?;
    let s = ui.spinner("encoding");
    let size = if format == Format::Json && !is_std(&a.output) {
        // The project file is written as it is made: a word cloud's is 200 MB, which
        // would otherwise be held whole next to the project.
        let size = crate::inputs::write_atomic_with(&a.output, |w| project.write_json(w))?;
        s.finish_and_clear();
        println!("{}", a.output.display());
        size
    } else {
        let bytes = export(&project, format)?;
        s.finish_and_clear();
        budget.check_time_during("writing the output")?;
        write_and_print(&a.output, &bytes)?;
        bytes.len() as u64
    };
    ui.note(&format!("{placed} words placed, {} frames, {} KB", project.animation.frame_count(), size.div_ceil(1024)));
    Ok(())
}

//! `wakey animate`: text (or an SVG) and a driving GIF in, an animation out.

use anyhow::{bail, Result};
use clap::Parser;
use serde_json::json;
use wakey::{generate, Budget, Motion, RunOptions, Settings};

use crate::args::{AnimateArgs, Cli, Command};
use crate::inputs::{self, file_name, load_gif, read_keypoints, write_output};
use crate::limits::{start_clock, Usage};
use crate::output;
use crate::ui::Ui;

pub fn run(ui: &Ui, a: AnimateArgs) -> Result<()> {
    run_with(ui, a, true)
}

/// [`run`], printing the output's path on stdout only when `announce` (a batch that moves
/// the file elsewhere, to an object store, says nothing of the temporary path).
fn run_with(ui: &Ui, a: AnimateArgs, announce: bool) -> Result<()> {
    let mut settings = a.params.settings();
    let format = output::format(&settings.output, &a.output, a.format.as_deref())?;
    output::validate(&settings.output, format)?;
    let limits = a.limits.limits()?;
    let clock = start_clock();
    let budget = Budget::new(limits, Some(&clock));
    settings.text.text = a.text.text.replace("\\n", "\n");
    // Combinations a single flag's range cannot refuse; before the long work.
    settings.validate().map_err(|e| Usage(e.to_string()))?;
    if inputs::is_std(&a.gif) && a.motion.keypoints_file.as_deref().is_some_and(inputs::is_std) {
        bail!(Usage("--gif - and --keypoints-file - cannot both read standard input".into()));
    }
    let gif = load_gif(&a.gif, &limits)?;
    let source = match &a.svg {
        Some(svg) => inputs::load_svg(ui, svg)?,
        None => inputs::text_source(a.text.font.as_deref(), a.text.font_family.as_deref())?,
    };
    let keypoints = a.motion.keypoints_file.as_deref().map(|p| read_keypoints(p, &gif)).transpose()?;
    let fomm = a.motion.detector.fomm()?;
    let motion = match (&fomm, keypoints) {
        (Some(_), Some(_)) => {
            bail!(Usage("--keypoints-file and --detector fomm are two sources of key points; give one".into()))
        }
        (Some(f), None) => Motion::Detector { detector: crate::detector::as_motion(f), driving: None },
        (None, Some(t)) => Motion::Keypoints(t),
        (None, None) => Motion::Tracker,
    };
    let mut report = ui.progress();
    let mut progress = |s, d, t| report.report(s, d, t);
    let opts = RunOptions { budget, progress: Some(&mut progress), gif_name: file_name(&a.gif) };
    let generated = generate(&source, motion, &settings, &gif, opts).map_err(|e| match &source {
        wakey::Source::Text { font, .. } if matches!(e, wakey::Error::Text(_)) => {
            let name = font.source.split_once(':').map_or(font.source.as_str(), |(_, s)| s);
            anyhow::Error::new(e).context(format!("cannot set the text in the font '{name}'"))
        }
        _ => e.into(),
    })?;
    drop(report);
    let project = generated.project;
    let budget = Budget::new(limits, Some(&clock));
    budget.check_time_during("encoding")?;
    let s = ui.spinner("encoding");
    let exported = output::export_file(&project, format, &settings.output, Some(&gif))?;
    s.finish_and_clear();
    let bytes = &exported.bytes;
    budget.check_time_during("writing the output")?;
    let path = write_output(&a.output, bytes)?;
    let frames = project.animation.frame_count();
    if a.json {
        let summary = json!({
            "output": path.as_ref().map(|p| p.display().to_string()),
            "format": format.name(),
            "frames": frames,
            "bytes": bytes.len(),
            "keypoints": project.keypoints.keypoints.first().map_or(0, Vec::len),
            "settings": Settings { output: settings.output.clone(), ..project.settings() }.to_json(),
            "preset": output::sticker_json(&exported),
        });
        // With -o - the animation is on stdout; the summary goes to stderr.
        match path {
            Some(_) if announce => println!("{summary}"),
            Some(_) => {}
            None => eprintln!("{summary}"),
        }
    } else if let Some(p) = path.as_ref().filter(|_| announce) {
        println!("{}", p.display());
    }
    match output::sticker_note(&exported) {
        Some(n) => ui.note(&n),
        None => ui.note(&format!("{frames} frames, {} KB", bytes.len().div_ceil(1024))),
    }
    Ok(())
}

/// One `animate` from its command line, quietly (`wakey batch` runs rows this way); with
/// `announce`, the output's path is printed on stdout as a lone `animate` prints it.
pub fn run_argv(argv: &[std::ffi::OsString], announce: bool) -> Result<()> {
    match Cli::try_parse_from(argv)?.command {
        Command::Animate(a) => run_with(&Ui::new(true), a, announce),
        _ => bail!("not an animate command"),
    }
}

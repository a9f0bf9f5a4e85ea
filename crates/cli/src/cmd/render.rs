//! `wakey render`: a saved project in another format.

use anyhow::{Context, Result};
use wakey::{Budget, Project};

use crate::args::RenderArgs;
use crate::inputs::{load_gif, read_input_within, write_and_print, MAX_PROJECT_BYTES};
use crate::limits::{start_clock, Usage};
use crate::output;
use crate::ui::Ui;

pub fn run(ui: &Ui, a: RenderArgs) -> Result<()> {
    let out = a.params.settings().output;
    let format = output::format(&out, &a.output, a.format.as_deref())?;
    output::validate(&out, format)?;
    let text = String::from_utf8(read_input_within(&a.project, "project", MAX_PROJECT_BYTES)?)
        .with_context(|| format!("the project '{}' is not UTF-8 text", a.project.display()))?;
    let mut project = Project::from_json(&text).with_context(|| format!("cannot open '{}'", a.project.display()))?;
    // The style flags given (--color, --background, --margin) replace the project's.
    let mut settings = project.settings();
    for (name, value) in &a.params.given {
        settings.set(name, value.clone()).map_err(|e| Usage(e.to_string()))?;
    }
    project.style = settings.style;
    let limits = a.limits.limits()?;
    let clock = start_clock();
    let budget = Budget::new(limits, Some(&clock));
    let gif = a.gif.as_deref().map(|g| load_gif(g, &limits)).transpose()?;
    let exported = output::export_file(&project, format, &out, gif.as_ref())?;
    budget.check_time_during("writing the output")?;
    write_and_print(&a.output, &exported.bytes)?;
    match output::sticker_note(&exported) {
        Some(n) => ui.note(&n),
        None => {
            ui.note(&format!("{} frames, {} KB", project.animation.frame_count(), exported.bytes.len().div_ceil(1024)));
        }
    }
    Ok(())
}

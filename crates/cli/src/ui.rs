//! What the user sees besides the output: notes and progress bars on stderr.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use wakey::Progress;

/// Notes and progress on stderr, or nothing with `--quiet`.
pub struct Ui {
    quiet: bool,
}

impl Ui {
    /// A `Ui` that prints (`quiet: false`) or keeps still.
    pub fn new(quiet: bool) -> Ui {
        Ui { quiet }
    }

    pub fn quiet(&self) -> bool {
        self.quiet
    }

    pub fn note(&self, s: &str) {
        if !self.quiet {
            eprintln!("{s}");
        }
    }

    pub fn bar(&self, len: u64, msg: &'static str) -> ProgressBar {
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

    pub fn spinner(&self, msg: &'static str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let s = ProgressBar::new_spinner();
        s.set_message(msg);
        s.enable_steady_tick(Duration::from_millis(100));
        s
    }

    /// The pipeline's progress as a bar while tracking and one while deforming.
    pub fn progress(&self) -> Reporter<'_> {
        Reporter { ui: self, tracking: None, bar: None }
    }
}

/// Turns [`wakey::Progress`] reports into bars.
pub struct Reporter<'a> {
    ui: &'a Ui,
    tracking: Option<ProgressBar>,
    bar: Option<ProgressBar>,
}

impl Reporter<'_> {
    pub fn report(&mut self, stage: Progress, done: usize, total: usize) {
        match stage {
            Progress::Tracking if done < total => {
                let bar = self.tracking.get_or_insert_with(|| self.ui.bar(total as u64, "tracking"));
                bar.set_position(done as u64);
            }
            Progress::Tracking => {
                if let Some(s) = self.tracking.take() {
                    s.finish_and_clear();
                }
            }
            Progress::Deforming => {
                let bar = self.bar.get_or_insert_with(|| self.ui.bar(total as u64, "deforming"));
                bar.set_position(done as u64);
            }
            _ => {}
        }
    }
}

impl Drop for Reporter<'_> {
    fn drop(&mut self) {
        for b in [self.tracking.take(), self.bar.take()].into_iter().flatten() {
            b.finish_and_clear();
        }
    }
}

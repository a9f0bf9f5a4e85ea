//! One module per command; `run` dispatches. Commands use `args`, `ui`, `inputs` and
//! `output`, never each other (but `batch`, which runs `animate` on every row).

pub mod animate;
pub mod batch;
pub mod demo;
pub mod eval;
pub mod info;
pub mod keypoints;
pub mod render;
pub mod serve;
pub mod wordcloud;

use anyhow::Result;

use crate::args::{Cli, Command};
use crate::ui::Ui;

pub fn run(cli: Cli) -> Result<()> {
    let ui = Ui::new(cli.quiet);
    match cli.command {
        Command::Demo(a) => demo::run(&ui, a),
        Command::Animate(a) => animate::run(&ui, a),
        Command::Keypoints(a) => keypoints::run(&ui, a),
        Command::Render(a) => render::run(&ui, a),
        Command::Fonts { json, licenses } => info::fonts(json, licenses),
        Command::Formats { json } => info::formats(json),
        Command::Completions { shell } => info::completions(shell),
        Command::Man => info::man(),
        Command::Serve(a) => serve::serve(a),
        Command::Wordcloud(a) => wordcloud::run(&ui, a),
        Command::Batch(a) => batch::batch(&ui, a),
        Command::Eval(a) => eval::run(&ui, a),
        Command::Sample { output } => info::sample(&ui, &output),
    }
}

//! The commands that print what this build has: `fonts`, `formats`, `completions`, `man`,
//! and `sample`, which writes the bundled driving GIF.

use std::path::Path;

use anyhow::Result;
use clap::CommandFactory;
use serde_json::json;
use wakey::Format;

use crate::args::Cli;
use crate::inputs::{sample_gif_bytes, write_output};
use crate::ui::Ui;

/// `wakey fonts`: the bundled fonts, their family and licence; `--licenses` adds each
/// licence's full text (in JSON, as `license_text`).
pub fn fonts(as_json: bool, licenses: bool) -> Result<()> {
    use wakey::text::bundled;
    let list: Vec<(&str, String, &bundled::FontLicense)> = bundled::NAMES
        .iter()
        .map(|name| {
            let family = bundled::by_name(name).expect("bundled font loads").family_name();
            (*name, family, bundled::license(name).expect("every bundled font has its licence"))
        })
        .collect();
    if as_json {
        let fonts: Vec<_> = list
            .iter()
            .map(|(n, f, l)| {
                let mut v = json!({"name": n, "family": f, "source": format!("bundled:{n}"), "file": l.file, "license": l.spdx});
                if licenses {
                    v["license_text"] = json!(l.text);
                }
                v
            })
            .collect();
        println!("{}", json!({ "bundled": fonts, "system": cfg!(feature = "system-fonts") }));
    } else if licenses {
        for (name, family, l) in list {
            println!("==== {family} ({name}, {}, {}) ====\n", l.file, l.spdx);
            println!("{}\n", l.text.trim_end());
        }
    } else {
        for (name, family, l) in list {
            println!("{name:<10} {family:<22} {}", l.spdx);
        }
    }
    Ok(())
}

/// What a format keeps of the animation.
pub fn keeps(f: Format) -> &'static str {
    match f {
        Format::Gif => "every frame as pixels, 256 colours a frame, 1-bit transparency, timing and loops",
        Format::Svg => "vector outlines animated with SMIL, colours, timing; plays in browsers",
        Format::SvgCss => "vector outlines animated with CSS keyframes (no SMIL), colours, timing",
        Format::Json => {
            "everything: settings, key points and every frame's control points (reopens with `wakey render`)"
        }
        Format::Png => "a contact sheet of every frame as pixels, with alpha; no timing",
        Format::Apng => "every frame as lossless pixels with alpha, timing and loops",
        Format::Webp => "every frame as pixels with alpha (lossless, or lossy with --quality), timing and loops",
        Format::Lottie => "vector glyphs as animated shape layers, colours, timing",
        Format::DotLottie => "the Lottie JSON zipped with a manifest",
        Format::Tgs => "Telegram's animated sticker: the Lottie JSON gzipped, 512×512, transparent, 60 fps",
        Format::Frames => "a zip of every frame as PNG with alpha, and frames.json giving the delays",
        Format::Sprites => "a zip of a sprite sheet PNG and its JSON atlas (Aseprite/TexturePacker layout)",
        Format::Mp4 => "H.264 video: pixels without alpha (flattened onto --matte), timing (needs ffmpeg)",
        Format::Webm => "VP9 video with alpha, timing (needs ffmpeg)",
    }
}

pub fn formats(as_json: bool) -> Result<()> {
    let all: Vec<Format> = Format::every().collect();
    if as_json {
        let list: Vec<_> = all
            .iter()
            .map(|f| json!({"name": f.name(), "extension": f.extension(), "mime": f.mime(), "keeps": keeps(*f)}))
            .collect();
        println!("{}", json!({ "formats": list }));
    } else {
        for f in all {
            println!("{:<10} .{:<12} {}", f.name(), f.extension(), keeps(f));
        }
    }
    Ok(())
}

pub fn completions(shell: clap_complete::Shell) -> Result<()> {
    let mut cmd = Cli::command();
    clap_complete::generate(shell, &mut cmd, "wakey", &mut std::io::stdout());
    Ok(())
}

pub fn man() -> Result<()> {
    let mut out = Vec::new();
    clap_mangen::Man::new(Cli::command()).render(&mut out)?;
    write_output(Path::new("-"), &out)?;
    Ok(())
}

pub fn sample(ui: &Ui, output: &Path) -> Result<()> {
    if let Some(path) = write_output(output, &sample_gif_bytes()?)? {
        ui.note(&format!("wrote {}", path.display()));
    }
    Ok(())
}

//! Output formats, chosen by file extension: the same code serves the CLI and the server.

use std::path::Path;

use wakey_core::Animation;
use wakey_render::{Background, Canvas, GifOptions, Rgba, Style};

use crate::color::parse_color;
use crate::pipeline::Error;
use crate::project::{Project, StyleSettings};

/// An output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Animated GIF, as the paper had.
    Gif,
    /// Animated SVG (SMIL), one file that plays in a browser.
    Svg,
    /// The project file, which can be reopened.
    Json,
    /// A PNG contact sheet of every frame.
    Png,
    /// Animated PNG: lossless, with alpha.
    Apng,
    /// Animated SVG driven by CSS animations (no SMIL); extension `.svg`, so only by name.
    SvgCss,
    /// Lottie JSON (`.lottie.json`): glyphs as animated shape layers.
    Lottie,
    /// Animated WebP: lossless, with alpha.
    Webp,
    /// A zip of every frame as PNG, with `frames.json` giving the delays.
    Frames,
    /// A zip of a sprite sheet PNG and its JSON atlas (Aseprite/TexturePacker layout).
    Sprites,
    /// dotLottie (`.lottie`): the Lottie JSON zipped with a manifest.
    DotLottie,
}

impl Format {
    pub const ALL: [Format; 11] = [
        Format::Gif,
        Format::Svg,
        Format::Json,
        Format::Png,
        Format::Apng,
        Format::SvgCss,
        Format::Lottie,
        Format::Webp,
        Format::Frames,
        Format::Sprites,
        Format::DotLottie,
    ];

    /// The name `--format` takes.
    pub fn name(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Svg => "svg",
            Format::Json => "json",
            Format::Png => "png",
            Format::Apng => "apng",
            Format::SvgCss => "svg-css",
            Format::Lottie => "lottie",
            Format::Webp => "webp",
            Format::Frames => "frames",
            Format::Sprites => "sprites",
            Format::DotLottie => "dotlottie",
        }
    }

    /// The file extension, without the dot (may contain one, as in `lottie.json`).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Gif => "gif",
            Format::Svg => "svg",
            Format::Json => "json",
            Format::Png => "png",
            Format::Apng => "apng",
            Format::SvgCss => "svg",
            Format::Lottie => "lottie.json",
            Format::Webp => "webp",
            Format::Frames => "zip",
            Format::Sprites => "sprites.zip",
            Format::DotLottie => "lottie",
        }
    }

    pub fn mime(self) -> &'static str {
        match self {
            Format::Gif => "image/gif",
            Format::Svg | Format::SvgCss => "image/svg+xml",
            Format::Json => "application/json",
            // Registered with IANA in 2025 by the Lottie Animation Community.
            Format::Lottie => "video/lottie+json",
            Format::Png => "image/png",
            Format::Apng => "image/apng",
            Format::Webp => "image/webp",
            Format::Frames | Format::Sprites | Format::DotLottie => "application/zip",
        }
    }

    fn names() -> String {
        Format::ALL.map(Format::name).join(", ")
    }

    pub fn from_name(name: &str) -> Result<Format, Error> {
        let n = name.trim().trim_start_matches('.').to_ascii_lowercase();
        Format::ALL
            .into_iter()
            .find(|f| f.name() == n)
            .ok_or_else(|| Error::Invalid(format!("unknown output format '{name}': use one of {}", Format::names())))
    }

    /// The format a file name implies. Multi-part extensions (`.lottie.json`) are matched on
    /// the whole name first, so that they win over their last part; where several formats
    /// share an extension, the first in [`Format::ALL`] is the default.
    pub fn from_path(path: &Path) -> Result<Format, Error> {
        let file = path.file_name().and_then(|n| n.to_str()).unwrap_or("").to_ascii_lowercase();
        let mut by_ext: Vec<Format> = Format::ALL.to_vec();
        // Longest extension first.
        by_ext.sort_by_key(|f| std::cmp::Reverse(f.extension().len()));
        by_ext
            .into_iter()
            .find(|f| file.len() > f.extension().len() + 1 && file.ends_with(&format!(".{}", f.extension())))
            .ok_or_else(|| {
                let exts: Vec<String> = Format::ALL.iter().map(|f| format!(".{}", f.extension())).collect();
                Error::Invalid(format!(
                    "cannot pick the format from the name '{}': end it in one of {}, or give --format",
                    path.display(),
                    exts.join(", ")
                ))
            })
    }
}

/// Parsed drawing style.
pub fn style_of(s: &StyleSettings) -> Result<Style, Error> {
    let color = parse_color(&s.color)?;
    let bg = parse_color(&s.background)?;
    Ok(Style { color, background: if bg[3] == 0 { Background::Transparent } else { Background::Color(bg) } })
}

/// The canvas every frame shares.
pub fn canvas_of(anim: &Animation, s: &StyleSettings) -> Result<Canvas, Error> {
    if !(s.margin.is_finite() && (0.0..=2000.0).contains(&s.margin)) {
        return Err(Error::Invalid(format!("margin must be from 0 to 2000 px, got {}", s.margin)));
    }
    Ok(Canvas::fit(anim, s.margin, 1.0))
}

/// Every frame as pixels.
pub fn render_frames(anim: &Animation, s: &StyleSettings) -> Result<Vec<Rgba>, Error> {
    let style = style_of(s)?;
    let canvas = canvas_of(anim, s)?;
    Ok(wakey_render::render_all(anim, &style, &canvas)?)
}

/// Encodes a project in a format.
pub fn export(project: &Project, format: Format) -> Result<Vec<u8>, Error> {
    let anim = &project.animation;
    let s = &project.style;
    Ok(match format {
        Format::Json => project.to_json().into_bytes(),
        Format::Svg => {
            let style = style_of(s)?;
            wakey_render::encode_svg(anim, &style, &canvas_of(anim, s)?, &project.text.text)?.into_bytes()
        }
        Format::SvgCss => {
            let style = style_of(s)?;
            wakey_render::encode_svg_css(anim, &style, &canvas_of(anim, s)?, &project.text.text)?.into_bytes()
        }
        Format::Lottie => {
            let style = style_of(s)?;
            wakey_render::encode_lottie(anim, &style, &canvas_of(anim, s)?, &project.text.text)?.into_bytes()
        }
        Format::DotLottie => {
            let style = style_of(s)?;
            wakey_render::encode_dotlottie(anim, &style, &canvas_of(anim, s)?, &project.text.text)?
        }
        Format::Gif => {
            let style = style_of(s)?;
            let frames = render_frames(anim, s)?;
            wakey_render::encode_gif(&frames, &anim.delays_ms, &GifOptions::for_style(&style))?
        }
        Format::Png => {
            let frames = render_frames(anim, s)?;
            let columns = (frames.len() as f64).sqrt().ceil().max(1.0) as u32;
            wakey_render::contact_sheet(&frames, columns)?
        }
        Format::Apng => wakey_render::encode_apng(&render_frames(anim, s)?, &anim.delays_ms)?,
        Format::Webp => wakey_render::encode_webp(&render_frames(anim, s)?, &anim.delays_ms)?,
        Format::Frames => wakey_render::encode_png_zip(&render_frames(anim, s)?, &anim.delays_ms)?,
        Format::Sprites => wakey_render::encode_sprites_zip(&render_frames(anim, s)?, &anim.delays_ms, 0)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_paths_pick_formats() {
        for f in Format::ALL {
            assert_eq!(Format::from_name(f.name()).unwrap(), f);
        }
        assert_eq!(Format::from_name(" .APNG").unwrap(), Format::Apng);
        assert!(Format::from_name("bmp").unwrap_err().to_string().contains("apng"));
        let p = |s: &str| Format::from_path(Path::new(s));
        assert_eq!(p("out/Hi.PNG").unwrap(), Format::Png);
        assert_eq!(p("hi.apng").unwrap(), Format::Apng);
        assert_eq!(p("hi.webp").unwrap(), Format::Webp);
        assert_eq!(p("hi.zip").unwrap(), Format::Frames);
        assert_eq!(p("hi.sprites.zip").unwrap(), Format::Sprites);
        assert_eq!(p("hi.svg").unwrap(), Format::Svg, "SMIL stays the .svg default");
        assert_eq!(Format::from_name("SVG-CSS").unwrap(), Format::SvgCss);
        assert_eq!(p("a.b/hi.json").unwrap(), Format::Json);
        assert_eq!(p("a.b/Hi.Lottie.JSON").unwrap(), Format::Lottie);
        assert_eq!(p("hi.lottie").unwrap(), Format::DotLottie);
        assert_eq!(p("lottie.json").unwrap(), Format::Json, "a bare 'lottie' stem is a project");
        assert!(p(".lottie.json").is_ok());
        assert!(p("hi").is_err());
        assert!(p(".gif").is_err());
        assert!(p("hi.bmp").is_err());
    }

    /// Size and encoding time of every format for one project (docs/formats.md). Make the demo
    /// project with `wakey sample -o s.gif && wakey animate --gif s.gif --text Wakey --size 120
    /// --color '#2b59c3' --margin 24 -o demo.json`, then
    /// `WAKEY_PROJECT=demo.json cargo test --release -p wakey --lib measure_formats -- --ignored --nocapture`.
    #[test]
    #[ignore = "measurement; prints a table"]
    fn measure_formats() {
        let Ok(path) = std::env::var("WAKEY_PROJECT") else {
            eprintln!("set WAKEY_PROJECT to a project file");
            return;
        };
        let text = std::fs::read_to_string(path).expect("readable project");
        let project = Project::from_json(&text).expect("a project");
        let median = |f: &mut dyn FnMut()| {
            let mut ts: Vec<f64> = (0..11)
                .map(|_| {
                    let t = std::time::Instant::now();
                    f();
                    t.elapsed().as_secs_f64() * 1000.0
                })
                .collect();
            ts.sort_by(f64::total_cmp);
            ts[5]
        };
        let (a, st) = (&project.animation, &project.style);
        let frames = render_frames(a, st).unwrap();
        let render = median(&mut || {
            render_frames(a, st).unwrap();
        });
        let style = style_of(st).unwrap();
        let c = canvas_of(a, st).unwrap();
        // The encoder alone: raster formats from frames rendered beforehand.
        let encode = |f: Format| -> Vec<u8> {
            let d = &a.delays_ms;
            match f {
                Format::Gif => wakey_render::encode_gif(&frames, d, &GifOptions::for_style(&style)).unwrap(),
                Format::Png => wakey_render::contact_sheet(&frames, 5).unwrap(),
                Format::Apng => wakey_render::encode_apng(&frames, d).unwrap(),
                Format::Webp => wakey_render::encode_webp(&frames, d).unwrap(),
                Format::Frames => wakey_render::encode_png_zip(&frames, d).unwrap(),
                Format::Sprites => wakey_render::encode_sprites_zip(&frames, d, 0).unwrap(),
                _ => export(&project, f).unwrap(),
            }
        };
        println!("{} frames, {}x{} px; rendering all frames: {render:.1} ms", a.frames.len(), c.width, c.height);
        println!("| format | name | size (KB) | encode (ms) | export incl. rendering (ms) |");
        println!("|---|---|---:|---:|---:|");
        for f in Format::ALL {
            let len = export(&project, f).unwrap().len();
            let e = median(&mut || {
                encode(f);
            });
            let t = median(&mut || {
                export(&project, f).unwrap();
            });
            println!("| .{} | {} | {:.1} | {e:.1} | {t:.1} |", f.extension(), f.name(), len as f64 / 1024.0);
        }
    }
}

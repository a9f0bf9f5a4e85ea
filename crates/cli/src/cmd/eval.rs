//! `wakey eval`: the quality table of an animation (docs/method.md §4), with legibility read
//! by Tesseract OCR.

use std::path::Path;
use std::process::Command;

use anyhow::{bail, Context, Result};
use wakey::quality::{char_accuracy, evaluate, ocr_images, FrameQuality, QualityReport};
use wakey::render::{encode_png, Rgba};
use wakey::Project;

use crate::args::EvalArgs;
use crate::inputs::{read_input_within, MAX_PROJECT_BYTES};
use crate::ui::Ui;

pub fn run(ui: &Ui, a: EvalArgs) -> Result<()> {
    let bytes = read_input_within(&a.input, "project or GIF", MAX_PROJECT_BYTES)?;
    let is_gif = bytes.starts_with(b"GIF8");
    let (mut report, images, text) = if is_gif {
        let Some(text) = a.text.clone() else {
            bail!("{} is a GIF: give the text it shows with --text", a.input.display())
        };
        let gif = wakey::motion::decode_gif(&bytes, &wakey::motion::DecodeLimits::default())
            .with_context(|| format!("reading {}", a.input.display()))?;
        let frames: Vec<Rgba> = gif
            .frames
            .iter()
            .map(|f| Rgba::from_raw(gif.width, gif.height, f.rgba.clone()))
            .collect::<Result<_, _>>()?;
        let report = QualityReport {
            frames: frames
                .iter()
                .map(|_| FrameQuality {
                    shape_iou_mean: f64::NAN,
                    shape_iou_worst: f64::NAN,
                    defects: 0,
                    ocr: None,
                    ocr_text: None,
                    ocr_posed: None,
                    ocr_posed_text: None,
                })
                .collect(),
            motion_ratio: f64::NAN,
            motion_correlation: f64::NAN,
            jerk: f64::NAN,
            loop_gap: f64::NAN,
            rest_ocr: None,
            rest_ocr_text: None,
        };
        // No rest shape in a GIF: the first frame stands in for it.
        let mut images = vec![frames[0].clone()];
        images.extend(frames);
        (report, images, text)
    } else {
        let text = std::str::from_utf8(&bytes).context("the input is neither a GIF nor a project file")?;
        let project = Project::from_json(text).with_context(|| format!("reading {}", a.input.display()))?;
        let report = evaluate(&project)?;
        let images = if a.no_ocr { Vec::new() } else { ocr_images(&project.animation, true)? };
        (report, images, a.text.clone().unwrap_or(project.text.text.clone()))
    };
    if !a.no_ocr {
        let read = ocr(ui, &a.tesseract, &images, text.contains('\n'))?;
        report.rest_ocr = Some(char_accuracy(&text, &read[0]));
        report.rest_ocr_text = Some(read[0].clone());
        let n = report.frames.len();
        for (f, got) in report.frames.iter_mut().zip(&read[1..]) {
            f.ocr = Some(char_accuracy(&text, got));
            f.ocr_text = Some(got.clone());
        }
        // Project files also have each frame's posed rest, after the frames.
        for (f, got) in report.frames.iter_mut().zip(read.get(1 + n..).unwrap_or_default()) {
            f.ocr_posed = Some(char_accuracy(&text, got));
            f.ocr_posed_text = Some(got.clone());
        }
        if let Some(dir) = &a.ocr_dir {
            std::fs::create_dir_all(dir).with_context(|| format!("making {}", dir.display()))?;
            for (i, img) in images.iter().enumerate() {
                let name = match i {
                    0 => "rest.png".to_string(),
                    i if i <= n => format!("frame-{i:04}.png"),
                    i => format!("posed-{:04}.png", i - n),
                };
                let path = dir.join(name);
                std::fs::write(&path, encode_png(img)?).with_context(|| format!("writing {}", path.display()))?;
            }
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_tables(&report, is_gif);
    }
    Ok(())
}

/// Reads every image with Tesseract (two at a time, the machine's usual core count).
fn ocr(ui: &Ui, tesseract: &Path, images: &[Rgba], multiline: bool) -> Result<Vec<String>> {
    let probe = Command::new(tesseract).arg("--version").output();
    if probe.is_err() {
        bail!(
            "OCR needs Tesseract, which was not found as `{}`: install it (`apt install tesseract-ocr`) or pass --no-ocr",
            tesseract.display()
        );
    }
    let dir = tempfile::tempdir().context("making a temporary folder for OCR")?;
    let bar = ui.bar(images.len() as u64, "reading");
    let psm = if multiline { "6" } else { "7" };
    let mut out = vec![String::new(); images.len()];
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).min(4);
    let chunks: Vec<(usize, &Rgba)> = images.iter().enumerate().collect();
    std::thread::scope(|s| -> Result<()> {
        let handles: Vec<_> = chunks
            .chunks(images.len().div_ceil(threads).max(1))
            .map(|chunk| {
                let dir = dir.path();
                let bar = &bar;
                s.spawn(move || -> Result<Vec<(usize, String)>> {
                    let mut got = Vec::new();
                    for &(i, img) in chunk {
                        let path = dir.join(format!("frame-{i:05}.png"));
                        std::fs::write(&path, encode_png(img)?)?;
                        let o = Command::new(tesseract)
                            .arg(&path)
                            .arg("stdout")
                            .args(["--psm", psm, "-l", "eng"])
                            // We already run one per core; Tesseract's own threads would only contend.
                            .env("OMP_THREAD_LIMIT", "1")
                            .output()
                            .context("running tesseract")?;
                        if !o.status.success() {
                            bail!("tesseract failed: {}", String::from_utf8_lossy(&o.stderr).trim());
                        }
                        got.push((i, String::from_utf8_lossy(&o.stdout).trim().to_string()));
                        bar.inc(1);
                    }
                    Ok(got)
                })
            })
            .collect();
        for h in handles {
            for (i, t) in h.join().expect("OCR thread")? {
                out[i] = t;
            }
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    Ok(out)
}

fn print_tables(r: &QualityReport, gif: bool) {
    let f3 = |v: f64| if v.is_finite() { format!("{v:.3}") } else { "–".into() };
    let ocr = |v: Option<f64>| v.map_or("–".into(), f3);
    let posed = r.frames.iter().any(|f| f.ocr_posed.is_some());
    if posed {
        println!("frame  OCR    posed  glyph IoU (mean / worst)  defects  read");
    } else {
        println!("frame  OCR    glyph IoU (mean / worst)  defects  read");
    }
    for (i, f) in r.frames.iter().enumerate() {
        println!(
            "{:>5}  {:<5}  {}{:>5} / {:<5}             {:<7}  {}",
            i + 1,
            ocr(f.ocr),
            if posed { format!("{:<5}  ", ocr(f.ocr_posed)) } else { String::new() },
            f3(f.shape_iou_mean),
            f3(f.shape_iou_worst),
            if gif { "–".into() } else { f.defects.to_string() },
            f.ocr_text.as_deref().unwrap_or("–").replace('\n', " ⏎ ")
        );
    }
    println!();
    println!("| measure | value |");
    println!("|---|---|");
    if let (Some(rest), Some((m, w))) = (r.rest_ocr, r.ocr_mean_worst()) {
        let rel = |v: f64| {
            if rest > 0.0 {
                format!(" ({:.0} % of the rest text's)", 100.0 * v / rest)
            } else {
                String::new()
            }
        };
        println!("| OCR accuracy, rest text | {} |", f3(rest));
        println!("| OCR accuracy, mean | {}{} |", f3(m), rel(m));
        println!("| OCR accuracy, worst frame | {}{} |", f3(w), rel(w));
    }
    if let Some((m, w)) = r.ocr_posed_mean_worst() {
        println!("| OCR against the posed rest (rigid text moved like the frame), mean | {} |", f3(m));
        println!("| OCR against the posed rest, worst frame | {} |", f3(w));
    }
    if !gif {
        println!("| glyph IoU after best similarity, mean | {} |", f3(r.shape_iou_mean()));
        println!("| glyph IoU, worst glyph | {} |", f3(r.shape_iou_worst()));
        println!("| motion kept (of the alignment's) | {} |", f3(r.motion_ratio));
        println!("| motion correlation | {} |", f3(r.motion_correlation));
        println!("| temporal jerk (px/frame³) | {} |", f3(r.jerk));
        println!("| loop gap (last→first over median step) | {} |", f3(r.loop_gap));
        println!("| invalid frames (crossings, flips, collapses) | {} of {} |", r.invalid_frames(), r.frames.len());
    }
}

//! Everything the CLI reads and writes: bounded reads (`-` is stdin), atomic writes (`-`
//! is stdout), GIFs, key point files, fonts and SVGs.

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{bail, Context, Result};
use wakey::core::KeypointTracks;
use wakey::motion::{DecodedGif, KeypointSource};
use wakey::shapes::{svg_outline, SvgOptions};
use wakey::text::{bundled, Font};
use wakey::{FontRef, Format, Limits, Source};

use crate::limits::{TooLarge, Usage};
use crate::ui::Ui;

/// Inputs larger than this are refused before they are read.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Project files (`wakey render`, `wakey eval`) may be larger: the CLI writes them, and a
/// 200-word cloud deformed over 72 frames is 200 MB.
pub const MAX_PROJECT_BYTES: u64 = 1024 * 1024 * 1024;

/// Whether a path is `-`, standard input or output.
pub fn is_std(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Reads a file the user named (`-`: standard input), refusing huge files and saying which
/// file failed.
pub fn read_input(path: &Path, what: &str) -> Result<Vec<u8>> {
    read_input_within(path, what, MAX_INPUT_BYTES)
}

/// [`read_input`] with the limit `max` bytes.
pub fn read_input_within(path: &Path, what: &str, max: u64) -> Result<Vec<u8>> {
    let too_large = |len: u64| {
        TooLarge(format!(
            "the {what} '{}' is {} MB; the limit for input files is {} MB",
            path.display(),
            len / (1024 * 1024),
            max / (1024 * 1024)
        ))
    };
    if is_std(path) {
        let mut buf = Vec::new();
        std::io::stdin()
            .lock()
            .take(max + 1)
            .read_to_end(&mut buf)
            .with_context(|| format!("cannot read the {what} from standard input"))?;
        if buf.len() as u64 > max {
            return Err(too_large(buf.len() as u64).into());
        }
        return Ok(buf);
    }
    let meta = fs::metadata(path).with_context(|| format!("cannot read the {what} '{}'", path.display()))?;
    if meta.is_dir() {
        bail!("the {what} '{}' is a folder, not a file", path.display());
    }
    if meta.len() > max {
        return Err(too_large(meta.len()).into());
    }
    fs::read(path).with_context(|| format!("cannot read the {what} '{}'", path.display()))
}

/// Writes an output: `-` to standard output, any other path through a temporary file in
/// the same folder renamed into place, so a failure never leaves a half-written file.
/// Returns the path written, `None` for standard output.
pub fn write_output(path: &Path, bytes: &[u8]) -> Result<Option<PathBuf>> {
    if is_std(path) {
        let mut out = std::io::stdout().lock();
        out.write_all(bytes).and_then(|_| out.flush()).context("cannot write to standard output")?;
        return Ok(None);
    }
    write_atomic(path, bytes).map(Some)
}

/// Writes an output and prints its path on stdout (nothing when it went to stdout).
pub fn write_and_print(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(p) = write_output(path, bytes)? {
        println!("{}", p.display());
    }
    Ok(())
}

/// Writes through a temporary file in the same folder and renames it into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    write_atomic_with(path, |w| w.write_all(bytes))?;
    Ok(path.to_path_buf())
}

/// [`write_atomic`] for a file written as it is made: `write` fills a buffered writer on
/// the temporary file, which is then synced and renamed into place; returns the file's
/// size in bytes. A failure removes the temporary file and leaves `path` as it was.
pub fn write_atomic_with(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<u64> {
    // A device or a pipe (`-o /dev/null`, a FIFO) is written to as it is: a file renamed over
    // it would replace it (as root, /dev/null itself), and there is nothing to keep whole.
    if fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        return write_in_place(path, write).with_context(|| format!("cannot write '{}'", path.display()));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!("the folder '{}' for the output does not exist", dir.display());
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("output");
    // Unique per process and call: `wakey batch` writes from several threads.
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let seq = SEQ.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{}-{seq}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<u64> {
        let mut w = std::io::BufWriter::with_capacity(1 << 20, fs::File::create(&tmp)?);
        write(&mut w)?;
        let f = w.into_inner().map_err(std::io::IntoInnerError::into_error)?;
        f.sync_all()?;
        let size = f.metadata()?.len();
        fs::rename(&tmp, path)?;
        Ok(size)
    })();
    result.or_else(|e| {
        let _ = fs::remove_file(&tmp);
        Err(e).with_context(|| format!("cannot write '{}'", path.display()))
    })
}

/// Writes straight into an existing device or pipe; returns the bytes written.
fn write_in_place(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> std::io::Result<u64> {
    /// Counts what passes through to the file.
    struct Counted<W> {
        inner: W,
        bytes: u64,
    }
    impl<W: Write> Write for Counted<W> {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let n = self.inner.write(buf)?;
            self.bytes += n as u64;
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            self.inner.flush()
        }
    }
    let file = fs::OpenOptions::new().write(true).open(path)?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, Counted { inner: file, bytes: 0 });
    write(&mut w)?;
    let counted = w.into_inner().map_err(std::io::IntoInnerError::into_error)?;
    Ok(counted.bytes)
}

/// The output format: `--format`, else the extension; `-o -` needs `--format`.
pub fn format_for(path: &Path, explicit: Option<&str>) -> Result<Format> {
    Ok(match explicit {
        Some(f) => Format::from_name(f).map_err(|e| Usage(format!("--format: {e}")))?,
        None if is_std(path) => {
            return Err(Usage(
                "-o - writes to standard output: give its format with --format (e.g. --format gif)".into(),
            )
            .into())
        }
        None => Format::from_path(path).map_err(|_| {
            // Each extension once (svg and svg-css share `.svg`).
            let mut exts: Vec<String> = Vec::new();
            for f in Format::every() {
                let e = format!(".{}", f.extension());
                if !exts.contains(&e) {
                    exts.push(e);
                }
            }
            Usage(format!(
                "-o: cannot pick the format from the name '{}': end it in one of {}, or give --format",
                path.display(),
                exts.join(", ")
            ))
        })?,
    })
}

/// The file name a project keeps for an input (none for stdin).
pub fn file_name(path: &Path) -> Option<String> {
    if is_std(path) {
        return None;
    }
    path.file_name().map(|n| n.to_string_lossy().into_owned())
}

/// Reads the driving animation: GIF, APNG, animated WebP, or (with the `video` feature,
/// through the ffmpeg program) MP4, MOV, WebM; told apart by their first bytes, not the name.
pub fn load_gif(path: &Path, limits: &Limits) -> Result<DecodedGif> {
    let bytes = read_input(path, "driving animation")?;
    limits.decode_animation(&bytes).with_context(|| format!("cannot use the driving animation '{}'", path.display()))
}

/// Reads a key point JSON file for `gif`, naming the file and, for the `NaN` that
/// Python's `json.dump` writes, the reason.
pub fn read_keypoints(path: &Path, gif: &DecodedGif) -> Result<KeypointTracks> {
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

/// Reads and converts an SVG for `wakey animate --svg`, printing what was simplified.
pub fn load_svg(ui: &Ui, path: &Path) -> Result<Source> {
    let bytes = read_input(path, "SVG")?;
    let shape = svg_outline(&bytes, &SvgOptions::default())
        .with_context(|| format!("cannot use the SVG '{}'", path.display()))?;
    for w in &shape.warnings {
        ui.note(&format!("note: {w}"));
    }
    let name = file_name(path).unwrap_or_default();
    ui.note(&format!("{}: {} paths, {} control points", name, shape.outline.parts.len(), shape.outline.points.len()));
    Ok(Source::Outline { outline: std::sync::Arc::new(shape.outline), reference: FontRef::svg(&name) })
}

/// The text in the font the user asked for: a file, a bundled font or a system family.
pub fn text_source(path: Option<&Path>, family: Option<&str>) -> Result<Source> {
    let (fonts, font) = resolve_fonts(path, family)?;
    Ok(Source::Text { fonts, font })
}

/// The primary font plus the bundled fallbacks, and how to name it in a project.
pub fn resolve_fonts(path: Option<&Path>, family: Option<&str>) -> Result<(Vec<Font>, FontRef)> {
    let (primary, source) = match (path, family) {
        (Some(p), _) => {
            let (file, index) = face_of(p);
            let bytes = read_input(&file, "font")?;
            let font =
                Font::from_bytes(bytes, index).with_context(|| format!("cannot use the font '{}'", p.display()))?;
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            (font, format!("file:{name}"))
        }
        (None, Some(name)) => match bundled::by_name(name) {
            Some(f) => (f, format!("bundled:{name}")),
            None => (system_font(name)?, format!("system:{name}")),
        },
        (None, None) => (bundled::sans(), "bundled:inter".to_string()),
    };
    let family = primary.family_name();
    let fonts = vec![primary, bundled::sans(), bundled::fallback()];
    Ok((fonts, FontRef { family, source }))
}

/// `fonts.ttc#2` names face 2 of a collection (0 when there is no `#N`); a file whose
/// name really ends in `#N` is taken as it is.
fn face_of(p: &Path) -> (PathBuf, u32) {
    let s = p.to_string_lossy();
    if let Some((file, n)) = s.rsplit_once('#') {
        if let Ok(i) = n.parse::<u32>() {
            if !p.exists() {
                return (PathBuf::from(file), i);
            }
        }
    }
    (p.to_path_buf(), 0)
}

#[cfg(feature = "system-fonts")]
fn system_font(name: &str) -> Result<Font> {
    Ok(wakey::text::system_font(name)?)
}

#[cfg(not(feature = "system-fonts"))]
fn system_font(name: &str) -> Result<Font> {
    anyhow::bail!("'{name}' is not a bundled font ({}), and this build has no system fonts", bundled::NAMES.join(", "))
}

/// The bundled sample: a blob character drawn by code, encoded as a GIF.
pub fn sample_gif_bytes() -> Result<Vec<u8>> {
    Ok(wakey::sample::gif()?)
}

//! Wakey for Python (`import wakey`): the pipeline as a PyO3 module, built with maturin.
//!
//! ```python
//! import wakey
//! wakey.animate(wakey.sample_gif(), "Hello", "hello.gif", alpha=4)   # writes the file
//! anim = wakey.run("dog.gif", "Hello", keypoints=8)                  # keeps the result
//! anim.keypoints          # numpy (frames, N, 2): the key points, GIF pixels
//! anim.points             # numpy (frames, M, 2): every glyph control point on every frame
//! anim.with_points(anim.points * 1.1).save("edited.svg")          # edited control points
//! anim.with_keypoints(anim.keypoints + [3, 0]).save("moved.gif")     # edited key points
//! ```
//!
//! This file only converts between Python and Rust: keyword arguments become a map of JSON
//! values handed to [`job::run`] (which reads them through the parameter schema and makes
//! the facade's one call), and results become numpy arrays. The type stubs are
//! `python/wakey/_wakey.pyi`; docs/install.md shows how to build and install the wheel.

pub mod job;

use std::path::PathBuf;
use std::sync::Arc;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyDict, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Value};
use wakey::core::{KeypointTracks, Point};
use wakey::motion::DecodedGif;
use wakey::{OutputSettings, PointOffset, Project};

create_exception!(
    _wakey,
    WakeyError,
    PyValueError,
    "Wakey refused the input: a bad GIF, font, parameter or key points, or a limit exceeded."
);

create_exception!(
    _wakey,
    ParameterError,
    WakeyError,
    "A keyword argument the parameter schema refused: `name`, `value` (as given) and `expected` say which, what and what it takes."
);

fn err(e: String) -> PyErr {
    WakeyError::new_err(e)
}

/// A pipeline error as a Python exception: a refused parameter as `ParameterError` with its
/// `name`, `value` and `expected`, anything else as `WakeyError`.
fn jerr(e: job::Error) -> PyErr {
    match e {
        job::Error::Param(p) => Python::attach(|py| {
            let e = ParameterError::new_err(p.to_string());
            let v = e.value(py);
            for (k, x) in [("name", &p.name), ("value", &p.value), ("expected", &p.expected)] {
                if let Err(e) = v.setattr(k, x) {
                    return e;
                }
            }
            e
        }),
        job::Error::Other(s) => err(s),
    }
}

/// A Python value as JSON: None, bool, int, float, str, and lists, tuples and dicts of them
/// (numpy scalars convert through `__index__` or `__float__`).
fn to_json(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(match v.extract::<i64>() {
            Ok(i) => Value::from(i),
            Err(_) => Value::from(v.extract::<f64>()?),
        });
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<Value>> = v.try_iter()?.map(|x| to_json(name, &x?)).collect();
        return Ok(Value::Array(items?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, x) in d.iter() {
            m.insert(k.extract::<String>()?, to_json(name, &x)?);
        }
        return Ok(Value::Object(m));
    }
    if v.hasattr("__index__")? {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(Value::from(f));
    }
    if v.hasattr("tolist")? {
        return to_json(name, &v.call_method0("tolist")?);
    }
    Err(PyTypeError::new_err(format!(
        "{name}: cannot use a {} as a parameter value (use a number, string, bool, list or None)",
        v.get_type().name()?
    )))
}

/// Keyword arguments (plus `text`) as the name → JSON map of [`job::run`].
fn param_map(text: Option<&str>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Map<String, Value>> {
    let mut m = Map::new();
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            let name: String = k.extract()?;
            let value = to_json(&name, &v)?;
            m.insert(name, value);
        }
    }
    if let Some(t) = text {
        m.insert("text".into(), Value::from(t));
    }
    Ok(m)
}

/// Bytes from `bytes`/`bytearray`/`memoryview`, or the contents of the file a `str` or
/// `os.PathLike` names.
fn bytes_or_file(what: &str, v: &Bound<'_, PyAny>) -> PyResult<(Vec<u8>, Option<String>)> {
    if let Ok(b) = v.cast::<PyBytes>() {
        return Ok((b.as_bytes().to_vec(), None));
    }
    if let Ok(b) = v.cast::<PyByteArray>() {
        return Ok((b.to_vec(), None));
    }
    if v.get_type().name()? == "memoryview" {
        let b = v.call_method0("tobytes")?;
        return Ok((b.cast::<PyBytes>()?.as_bytes().to_vec(), None));
    }
    let path: PathBuf = v.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: give a path or bytes, not a {}",
            v.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    let bytes = std::fs::read(&path)?;
    Ok((bytes, path.file_name().map(|n| n.to_string_lossy().into_owned())))
}

/// `gif=` decoded (outside the GIL), with its file name when it was a path.
fn decode_arg(py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<(DecodedGif, Option<String>)> {
    let (bytes, name) = bytes_or_file("gif", v)?;
    let g = py.detach(|| job::decode(&bytes)).map_err(jerr)?;
    Ok((g, name))
}

/// `font=`: bytes or a font file's path become font data; any other string is a font name.
fn font_arg(v: Option<&Bound<'_, PyAny>>, params: &mut Map<String, Value>) -> PyResult<Option<Vec<u8>>> {
    let Some(v) = v.filter(|v| !v.is_none()) else { return Ok(None) };
    if let Ok(s) = v.extract::<String>() {
        let p = std::path::Path::new(&s);
        if wakey::text::bundled::by_name(&s).is_none() && p.is_file() {
            return Ok(Some(std::fs::read(p)?));
        }
        params.insert(job::FONT.into(), Value::from(s));
        return Ok(None);
    }
    Ok(Some(bytes_or_file("font", v)?.0))
}

/// `tracks=`: an array-like of shape (frames, N, 2) in GIF pixels.
fn tracks_arg(v: &Bound<'_, PyAny>, width: u32, height: u32) -> PyResult<KeypointTracks> {
    let frames = points_arg(v, "tracks")?;
    Ok(KeypointTracks { width, height, frames, confidence: None, subject: None })
}

/// An array-like of shape (frames, points, 2) as points per frame.
fn points_arg(v: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec<Point>>> {
    let np = v.py().import("numpy")?;
    let a = np.call_method1("asarray", (v, "float64"))?;
    let a = a.cast::<PyArrayDyn<f64>>()?.readonly();
    let a = a.as_array();
    let s = a.shape();
    if s.len() != 3 || s[2] != 2 {
        return Err(err(format!("{what} must have the shape (frames, points, 2), got {s:?}")));
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(err(format!("{what} has a value that is not a finite number")));
    }
    Ok((0..s[0]).map(|f| (0..s[1]).map(|i| Point::new(a[[f, i, 0]], a[[f, i, 1]])).collect()).collect())
}

fn frames_array(frames: &[Vec<Point>]) -> Array3<f64> {
    let n = frames.first().map_or(0, Vec::len);
    Array3::from_shape_fn((frames.len(), n, 2), |(f, i, c)| if c == 0 { frames[f][i].x } else { frames[f][i].y })
}

/// The result of [`run`]: the text's control points on every frame, the key points that
/// moved them, and the settings, ready to encode, edit and encode again.
#[pyclass(module = "wakey", name = "Animation", frozen)]
pub struct Animation {
    project: Project,
    /// The output settings given to `run`/`animate` (`speed=2`, ...), which `encode` and
    /// `save` start from.
    output: OutputSettings,
    /// The GIF that drove it, for [`Animation::with_keypoints`] (`None` when reopened
    /// from a project file without one).
    gif: Option<Arc<DecodedGif>>,
}

#[pymethods]
impl Animation {
    /// Key points per frame, shape (frames, N, 2), in GIF pixels.
    #[getter]
    fn keypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let t = self.project.tracks().map_err(|e| err(e.to_string()))?;
        Ok(frames_array(&t.frames).into_pyarray(py))
    }

    /// Every glyph control point on every frame, shape (frames, M, 2), in the animation's
    /// pixels (y down).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        frames_array(&self.project.animation.frames).into_pyarray(py)
    }

    /// The control points of the text at rest, shape (M, 2).
    #[getter]
    fn rest<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = &self.project.animation.outline.points;
        Array2::from_shape_fn((p.len(), 2), |(i, c)| if c == 0 { p[i].x } else { p[i].y }).into_pyarray(py)
    }

    /// Which glyph (part of the outline) each control point belongs to, shape (M,).
    #[getter]
    fn glyphs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        Array1::from(self.project.animation.outline.point_parts()).into_pyarray(py)
    }

    /// Each frame's delay in milliseconds, shape (frames,).
    #[getter]
    fn delays_ms<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        Array1::from(self.project.animation.delays_ms.clone()).into_pyarray(py)
    }

    #[getter]
    fn frame_count(&self) -> usize {
        self.project.animation.frames.len()
    }

    #[getter]
    fn text(&self) -> String {
        self.project.text.text.clone()
    }

    /// The canvas every frame shares, (width, height) in pixels.
    #[getter]
    fn size(&self) -> PyResult<(u32, u32)> {
        let c =
            wakey::export::canvas_of(&self.project.animation, &self.project.style).map_err(|e| err(e.to_string()))?;
        Ok((c.width, c.height))
    }

    /// The same animation with every control point moved to `points` (shape (frames, M, 2),
    /// e.g. `anim.points` edited). The moves are kept as hand edits in the project file.
    fn with_points(&self, points: &Bound<'_, PyAny>) -> PyResult<Animation> {
        let new = points_arg(points, "points")?;
        let old = &self.project.animation.frames;
        if new.len() != old.len() || new.iter().zip(old).any(|(a, b)| a.len() != b.len()) {
            return Err(err(format!(
                "points must have the shape of anim.points, ({}, {}, 2)",
                old.len(),
                old.first().map_or(0, Vec::len)
            )));
        }
        let mut offsets = Vec::new();
        for (f, (a, b)) in new.iter().zip(old).enumerate() {
            for (i, (p, q)) in a.iter().zip(b).enumerate() {
                if p != q {
                    offsets.push(PointOffset { frame: f, point: i, dx: p.x - q.x, dy: p.y - q.y });
                }
            }
        }
        let mut project = self.project.clone();
        wakey::apply_point_offsets(&mut project.animation, &offsets).map_err(|e| err(e.to_string()))?;
        project.point_offsets.extend(offsets);
        Ok(Animation { project, output: self.output.clone(), gif: self.gif.clone() })
    }

    /// The animation deformed again with its key points moved to `keypoints` (shape of
    /// `anim.keypoints`, e.g. an edited copy): text, settings and font kept. `gif` is
    /// needed only for an animation reopened with `from_json` without its GIF.
    #[pyo3(signature = (keypoints, gif = None))]
    fn with_keypoints(
        &self,
        py: Python<'_>,
        keypoints: &Bound<'_, PyAny>,
        gif: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Animation> {
        let frames = points_arg(keypoints, "keypoints")?;
        let gif = match (gif, &self.gif) {
            (Some(g), _) => Arc::new(decode_arg(py, g)?.0),
            (None, Some(g)) => g.clone(),
            (None, None) => {
                return Err(err(
                    "with_keypoints needs the GIF: pass gif=... (this animation was reopened from a project file)"
                        .into(),
                ))
            }
        };
        let project = py.detach(|| job::with_keypoints(&self.project, &gif, frames)).map_err(jerr)?;
        Ok(Animation { project, output: self.output.clone(), gif: Some(gif) })
    }

    /// The animation encoded: "gif" (default), "svg", "svg-css", "lottie", "dotlottie",
    /// "tgs", "apng", "webp", "png" (contact sheet), "json" (project), "frames", "sprites",
    /// and "mp4" and "webm" when ffmpeg is installed. Keyword arguments are the output
    /// parameters of the schema (`speed=2`, `loop=1`, `preset="telegram"`, ...), on top of
    /// those given to `run`.
    #[pyo3(signature = (format = None, **output))]
    fn encode<'py>(
        &self,
        py: Python<'py>,
        format: Option<&str>,
        output: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let out = job::output(&self.output, &param_map(None, output)?).map_err(jerr)?;
        let f = job::format(&out, format, None).map_err(jerr)?;
        let bytes = py.detach(|| job::export(&self.project, f, &out, self.gif.as_deref())).map_err(jerr)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Writes the animation to `path`, in the format its extension names unless `format`
    /// is given; keyword arguments as for `encode`.
    #[pyo3(signature = (path, format = None, **output))]
    fn save(
        &self,
        py: Python<'_>,
        path: PathBuf,
        format: Option<&str>,
        output: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let out = job::output(&self.output, &param_map(None, output)?).map_err(jerr)?;
        let f = job::format(&out, format, Some(&path)).map_err(jerr)?;
        let bytes = py.detach(|| job::export(&self.project, f, &out, self.gif.as_deref())).map_err(jerr)?;
        std::fs::write(&path, bytes)?;
        Ok(())
    }

    /// Frame `i` as straight RGBA pixels, shape (height, width, 4), dtype uint8.
    fn render_frame<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let anim = &self.project.animation;
        if i >= anim.frames.len() {
            return Err(err(format!("frame {i} does not exist: the animation has {} frames", anim.frames.len())));
        }
        let style = wakey::export::style_of(&self.project.style).map_err(|e| err(e.to_string()))?;
        let canvas = wakey::export::canvas_of(anim, &self.project.style).map_err(|e| err(e.to_string()))?;
        let img = wakey::render::render_frame(anim, i, &style, &canvas).map_err(|e| err(e.to_string()))?;
        let a = Array3::from_shape_vec((img.height as usize, img.width as usize, 4), img.data)
            .map_err(|e| err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// The project file (what `wakey animate -o x.json` writes and the web app opens).
    fn to_json(&self) -> String {
        self.project.to_json()
    }

    /// Reopens a project file; with the `gif` that drove it, key points can be edited again.
    #[staticmethod]
    #[pyo3(signature = (json, gif = None))]
    fn from_json(py: Python<'_>, json: &str, gif: Option<&Bound<'_, PyAny>>) -> PyResult<Animation> {
        let project = Project::from_json(json).map_err(|e| err(e.to_string()))?;
        let gif = gif.map(|g| decode_arg(py, g)).transpose()?.map(|g| Arc::new(g.0));
        Ok(Animation { project, output: OutputSettings::default(), gif })
    }

    fn __repr__(&self) -> String {
        let a = &self.project.animation;
        format!(
            "<wakey.Animation {:?}: {} frames, {} key points, {} control points>",
            self.project.text.text,
            a.frames.len(),
            self.project.tracks().map_or(0, |t| t.count()),
            a.outline.points.len()
        )
    }
}

/// Tracks, aligns and optimises: the animation of `text` driven by `gif`.
#[pyfunction]
#[pyo3(signature = (gif, text, *, font = None, tracks = None, **params))]
fn run(
    py: Python<'_>,
    gif: &Bound<'_, PyAny>,
    text: &str,
    font: Option<&Bound<'_, PyAny>>,
    tracks: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Animation> {
    let mut map = param_map(Some(text), params)?;
    let font_data = font_arg(font, &mut map)?;
    let (decoded, name) = decode_arg(py, gif)?;
    let tracks = tracks.map(|t| tracks_arg(t, decoded.width, decoded.height)).transpose()?;
    let project = py.detach(|| job::run(&decoded, &map, font_data.as_deref(), tracks, name)).map_err(jerr)?;
    let output = job::Request::from_params(&map).map_err(jerr)?.settings.output;
    Ok(Animation { project, output, gif: Some(Arc::new(decoded)) })
}

/// [`run`], then the encoded animation: written to `output` (format from its extension
/// unless `format` is given) and `None` returned, or returned as bytes (GIF by default).
#[pyfunction]
#[pyo3(signature = (gif, text, output = None, *, format = None, font = None, tracks = None, **params))]
#[allow(clippy::too_many_arguments, reason = "the Python signature: keyword arguments, as the docs show them")]
fn animate<'py>(
    py: Python<'py>,
    gif: &Bound<'py, PyAny>,
    text: &str,
    output: Option<PathBuf>,
    format: Option<&str>,
    font: Option<&Bound<'py, PyAny>>,
    tracks: Option<&Bound<'py, PyAny>>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Option<Bound<'py, PyBytes>>> {
    // A bad format, file name or output setting fails before the long work.
    let out = job::Request::from_params(&param_map(Some(text), params)?).map_err(jerr)?.settings.output;
    let f = job::format(&out, format, output.as_deref()).map_err(jerr)?;
    out.check_for(f).map_err(|e| jerr(e.into()))?;
    let anim = run(py, gif, text, font, tracks, params)?;
    let bytes = py.detach(|| job::export(&anim.project, f, &anim.output, anim.gif.as_deref())).map_err(jerr)?;
    match output {
        Some(path) => {
            std::fs::write(path, bytes)?;
            Ok(None)
        }
        None => Ok(Some(PyBytes::new(py, &bytes))),
    }
}

/// The built-in tracker's key points on `gif`, shape (frames, N, 2), in GIF pixels.
#[pyfunction]
#[pyo3(signature = (gif, **params))]
fn track<'py>(
    py: Python<'py>,
    gif: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let map = param_map(None, params)?;
    let (g, _) = decode_arg(py, gif)?;
    let t = py.detach(|| job::track(&g, &map)).map_err(jerr)?;
    Ok(frames_array(&t.frames).into_pyarray(py))
}

/// The bundled sample character (drawn by code) as GIF bytes.
#[pyfunction]
fn sample_gif(py: Python<'_>) -> PyResult<Bound<'_, PyBytes>> {
    let b = py.detach(job::sample_gif).map_err(jerr)?;
    Ok(PyBytes::new(py, &b))
}

/// Every keyword argument `run` and `animate` take, with its default: `text`, `font`, and
/// the parameter schema's entries.
#[pyfunction]
fn parameters(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let json = serde_json::to_string(&job::defaults()).map_err(|e| err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (json,))
}

/// The parameter schema: one dict per parameter with its name, type, default, range, "off"
/// value and help line (what the server's `GET /api/params` lists).
#[pyfunction]
fn schema(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let json = serde_json::to_string(&job::schema()["params"]).map_err(|e| err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (json,))
}

/// The bundled fonts' short names, default first.
#[pyfunction]
fn fonts() -> Vec<&'static str> {
    wakey::text::bundled::NAMES.to_vec()
}

/// The licence text (SIL Open Font License 1.1, with its copyright line) of a bundled font.
#[pyfunction]
fn font_license(name: &str) -> PyResult<&'static str> {
    wakey::text::bundled::license(name).map(|l| l.text).ok_or_else(|| {
        err(format!("'{name}' is not a bundled font: they are {}", wakey::text::bundled::NAMES.join(", ")))
    })
}

/// The output format names.
#[pyfunction]
fn formats() -> Vec<&'static str> {
    wakey::Format::every().map(wakey::Format::name).collect()
}

#[pymodule]
fn _wakey(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("WakeyError", m.py().get_type::<WakeyError>())?;
    m.add("ParameterError", m.py().get_type::<ParameterError>())?;
    m.add_class::<Animation>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(animate, m)?)?;
    m.add_function(wrap_pyfunction!(track, m)?)?;
    m.add_function(wrap_pyfunction!(sample_gif, m)?)?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_function(wrap_pyfunction!(schema, m)?)?;
    m.add_function(wrap_pyfunction!(fonts, m)?)?;
    m.add_function(wrap_pyfunction!(font_license, m)?)?;
    m.add_function(wrap_pyfunction!(formats, m)?)?;
    Ok(())
}

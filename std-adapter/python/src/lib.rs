//! `lense._lense`: the native half of the Python package `lense` (pyo3). It turns Python
//! values into the library's and back, and nothing else: the agent is [`lense::agent`]'s,
//! the descriptors are the registry's ([`lense::representation`]), files are read by
//! [`lense::io`], answers are [`RecognitionReport`]s (as JSON, the shape `lense recognize
//! --json` prints). `lense/__init__.py` is the Python face: numpy arrays, dicts, the
//! scikit-learn classifier.
//!
//! A cloud crosses the boundary as the bytes of a C-contiguous little-endian float32 array
//! of `cols` columns: `x, y, z` (metres, sensor at the origin) and optionally `r, g, b`
//! (0–255). Every failure is a Python exception carrying the library's message
//! (`ValueError`, or `OSError` when the operating system refused a file); nothing panics.

use lense::agent::{self, MemoryFileError, RecognitionReport, ViewAgent};
use lense::io::{self, IoError, PointCloud};
use lense::representation::{
    Context, MemberDefaults, MemberSpec, Spec, parse_quantization, parse_unknown,
};
use lense::{label_check, view_limits};
use lense_core::{AgentConfig, Distance, Fusion, Point};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::Path;

fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// The points of a cloud given as float32 bytes of `cols` columns, as the command line would
/// take them from a file: bounded in density ([`view_limits::bound_density`]) like every view
/// `lense teach` and `lense recognize` read.
fn points(data: &[u8], cols: usize) -> PyResult<Vec<Point>> {
    if cols != 3 && cols != 6 {
        return Err(value_error(format!(
            "a cloud has 3 columns (x, y, z) or 6 (x, y, z, r, g, b), got {cols}"
        )));
    }
    let row = cols * 4;
    if !data.len().is_multiple_of(row) {
        return Err(value_error(format!(
            "{} bytes are not whole rows of {cols} float32 values",
            data.len()
        )));
    }
    if data.is_empty() {
        return Err(value_error("the cloud is empty: a view needs points"));
    }
    let mut points = Vec::with_capacity(data.len() / row);
    for (i, chunk) in data.chunks_exact(row).enumerate() {
        let mut v = [0f32; 6];
        for (value, bytes) in v.iter_mut().zip(chunk.chunks_exact(4)) {
            *value = f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
        }
        if !v[..3].iter().all(|c| c.is_finite()) {
            return Err(value_error(format!(
                "point {i} has a non-finite coordinate ({}, {}, {}): remove NaN and \
                 infinite points first",
                v[0], v[1], v[2]
            )));
        }
        let point = if cols == 6 {
            let mut rgb = [0u8; 3];
            for (channel, &value) in rgb.iter_mut().zip(&v[3..]) {
                if !(0.0..=255.0).contains(&value) {
                    return Err(value_error(format!(
                        "point {i} has the colour value {value}: r, g, b are 0 to 255"
                    )));
                }
                *channel = value.round() as u8;
            }
            Point::xyz_rgb(v[0], v[1], v[2], rgb[0], rgb[1], rgb[2])
        } else {
            Point::xyz(v[0], v[1], v[2])
        };
        points.push(point);
    }
    let (cloud, _) = view_limits::bound_density(
        PointCloud::from_points(points),
        view_limits::DEFAULT_MAX_POINTS,
    )
    .map_err(value_error)?;
    Ok(cloud.points)
}

fn io_error(e: IoError) -> PyErr {
    match e {
        IoError::Os { .. } => PyOSError::new_err(e.to_string()),
        e => value_error(e),
    }
}

fn memory_error(e: MemoryFileError) -> PyErr {
    match e {
        MemoryFileError::Io { .. } => PyOSError::new_err(e.to_string()),
        e => value_error(e),
    }
}

/// Reads a PCD or PLY file: `(bytes, n)`, the float32 rows `x, y, z, r, g, b` of its `n`
/// finite points (files without colour give grey, 128).
#[pyfunction]
fn read_cloud<'py>(py: Python<'py>, path: &str) -> PyResult<(Bound<'py, PyBytes>, usize)> {
    let cloud = io::read_cloud(Path::new(path)).map_err(io_error)?;
    let mut out = Vec::with_capacity(cloud.points.len() * 24);
    for p in &cloud.points {
        for v in [
            p.x,
            p.y,
            p.z,
            f32::from(p.r),
            f32::from(p.g),
            f32::from(p.b),
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    Ok((PyBytes::new(py, &out), cloud.points.len()))
}

/// The vector an agent's member `representation` (`esf`, `good(bins=15)`...) stores for the
/// view, as float32 bytes.
#[pyfunction]
fn describe<'py>(
    py: Python<'py>,
    data: &[u8],
    cols: usize,
    representation: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let points = points(data, cols)?;
    let spec: Spec = representation.parse().map_err(value_error)?;
    let built = spec.build(&Context::default()).map_err(value_error)?;
    let vector = built.describe(&points, [0.0; 3]).map_err(value_error)?;
    let bytes: Vec<u8> = vector.iter().flat_map(|v| v.to_le_bytes()).collect();
    Ok(PyBytes::new(py, &bytes))
}

/// The `lense` agent: an ensemble of k-NN learners over views, taught and corrected
/// without retraining, saved to and loaded from a memory file.
#[pyclass(module = "lense._lense", name = "Agent")]
struct Agent {
    inner: ViewAgent,
}

#[pymethods]
impl Agent {
    /// A new agent that knows nothing: members `representations` (`+`-separated, each
    /// `representation[:distance[:k[:unknown[:quantization]]]]`), whose unwritten distance,
    /// k, unknown threshold and quantisation are `distance`, `k`, `unknown` and `quantize`
    /// (`off`, `u16` or `u8`); answers fused by `fusion`.
    #[new]
    #[pyo3(signature = (representations = agent::DEFAULT_MEMBERS, k = 3, distance = "motyka", unknown = "auto", fusion = "vote", quantize = "off"))]
    fn new(
        representations: &str,
        k: usize,
        distance: &str,
        unknown: &str,
        fusion: &str,
        quantize: &str,
    ) -> PyResult<Self> {
        let distance = Distance::from_name(distance).ok_or_else(|| {
            let known: Vec<&str> = Distance::ALL.iter().map(|d| d.name()).collect();
            value_error(format!(
                "unknown distance `{distance}` (known: {})",
                known.join(", ")
            ))
        })?;
        let fusion = Fusion::from_name(fusion).ok_or_else(|| {
            let known: Vec<&str> = Fusion::ALL.iter().map(|f| f.name()).collect();
            value_error(format!(
                "unknown fusion `{fusion}` (known: {})",
                known.join(", ")
            ))
        })?;
        let defaults = MemberDefaults {
            distance,
            // The member syntax checks k's range (`good:motyka:0` is refused the same way).
            k,
            unknown: parse_unknown(unknown).map_err(value_error)?,
            quantization: parse_quantization(quantize).map_err(value_error)?,
        };
        let members = MemberSpec::parse_members(representations, &defaults).map_err(value_error)?;
        let range = 1..=lense_core::learning::knn::MAX_K;
        if let Some(m) = members.iter().find(|m| !range.contains(&m.k)) {
            return Err(value_error(format!(
                "k must be 1..={}, got {} for `{}`",
                range.end(),
                m.k,
                m.representation
            )));
        }
        let config = AgentConfig {
            fusion,
            ..AgentConfig::default()
        };
        let inner = agent::new_agent(&members, config, &Context::default()).map_err(value_error)?;
        Ok(Agent { inner })
    }

    /// Teaches the views, each `(bytes, cols)`, as the category `label`; all or nothing.
    fn teach(&mut self, label: &str, views: Vec<(Bound<'_, PyBytes>, usize)>) -> PyResult<()> {
        label_check::check_label(label).map_err(value_error)?;
        let clouds = views
            .iter()
            .map(|(data, cols)| points(data.as_bytes(), *cols))
            .collect::<PyResult<Vec<_>>>()?;
        let refs: Vec<&[Point]> = clouds.iter().map(Vec::as_slice).collect();
        self.inner
            .teach(label, &refs)
            .map_err(|e| value_error(format!("teaching `{label}`: {e}")))?;
        Ok(())
    }

    /// Recognises the view: the [`RecognitionReport`] as JSON.
    fn recognize(&mut self, data: &[u8], cols: usize) -> PyResult<String> {
        let view = points(data, cols)?;
        let recognition = self
            .inner
            .ask(&view)
            .map_err(|e| value_error(format!("recognising: {e}")))?;
        serde_json::to_string(&RecognitionReport::new(&self.inner, &recognition))
            .map_err(value_error)
    }

    /// Stores the view under its true category `label` (after a wrong answer).
    fn correct(&mut self, label: &str, data: &[u8], cols: usize) -> PyResult<()> {
        label_check::check_label(label).map_err(value_error)?;
        let view = points(data, cols)?;
        self.inner
            .correct(&view, label)
            .map_err(|e| value_error(format!("correcting to `{label}`: {e}")))?;
        Ok(())
    }

    /// The category names, in the order they were taught.
    fn categories(&self) -> Vec<String> {
        self.inner
            .labels()
            .iter()
            .map(|(_, name)| name.to_owned())
            .collect()
    }

    /// Each member's full specification, as the memory file records it.
    fn members(&self) -> Vec<String> {
        self.inner
            .members()
            .0
            .iter()
            .map(|l| l.representation.name().to_owned())
            .collect()
    }

    /// Saves the agent into the memory file `path` (atomically), readable by `lense
    /// recognize --memory` too.
    fn save(&self, path: &str) -> PyResult<()> {
        agent::save(Path::new(path), &self.inner).map_err(memory_error)
    }

    /// The agent saved in the memory file `path` (by this module or by `lense teach`).
    #[staticmethod]
    fn load(path: &str) -> PyResult<Self> {
        let inner = agent::load(Path::new(path), &Context::default()).map_err(memory_error)?;
        Ok(Agent { inner })
    }

    /// The bytes of the memory file that holds the agent (what [`Agent::save`] writes);
    /// for pickling.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = agent::to_bytes(Path::new("<bytes>"), &self.inner).map_err(memory_error)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// The agent held in `data`, the contents of a memory file.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        let inner = agent::from_bytes(Path::new("<bytes>"), data, &Context::default())
            .map_err(memory_error)?;
        Ok(Agent { inner })
    }
}

/// The native module.
#[pymodule]
fn _lense(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_cloud, m)?)?;
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    m.add_class::<Agent>()?;
    m.add("DEFAULT_MEMBERS", agent::DEFAULT_MEMBERS)?;
    m.add("MAX_POINTS", view_limits::DEFAULT_MAX_POINTS)?;
    Ok(())
}

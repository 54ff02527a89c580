//! Python bindings (`adr._core`): the only module that knows about pyo3.
//!
//! Arrays come in as NumPy views, are copied into plain Rust data, and the work runs with the
//! GIL released. Every error reaching Python is a `ValueError` (bad data or options) or a
//! `TypeError` (not an array of floats); nothing panics across the boundary.

use std::borrow::Cow;
use std::sync::Arc;

use numpy::ndarray::{Array1, Array2, ArrayView4, Dimension};
use numpy::{
    IntoPyArray, PyArray4, PyArrayDyn, PyArrayMethods, PyReadonlyArray, PyReadonlyArray1,
    PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyTuple};

use crate::build::{self, Omission, Options, Profile, ReachModel, Samples};
use crate::coverage::{self, PolarCoverage};
use crate::guard::Fault;
use crate::hull::P2;
use crate::inflection::InflectionParams;
use crate::mapping::{MapModel, Twist};
use crate::one_euro::OneEuroParams;
use crate::radial::Gate;
use crate::runtime::{Context, Runtime, RuntimeParams, TickState};
use crate::smoothing::{Alpha, Filter, SmoothingParams};
use crate::table::Lookup;

/// Batches at least this long are mapped with the GIL released.
const DETACH_ROWS: usize = 4096;

fn value_error(msg: String) -> PyErr {
    PyValueError::new_err(msg)
}

/// The option names `options_from_dict` reads.
const OPTION_NAMES: [&str; 20] = [
    "resolution",
    "z_bins",
    "gate",
    "lookup",
    "deadzone",
    "max_gain",
    "gamma",
    "anti_deadzone",
    "twist",
    "twist_deadzone",
    "blend",
    "omit_unstable",
    "f_rate",
    "window",
    "f_omit",
    "turn_deg",
    "min_step",
    "sample_rate",
    "min_bin_samples",
    "reach",
];

fn get<'py, T: FromPyObjectOwned<'py>>(
    d: &Bound<'py, PyDict>,
    key: &str,
    default: T,
) -> PyResult<T> {
    match d.get_item(key)? {
        None => Ok(default),
        Some(v) => {
            let shown = || {
                v.repr()
                    .map(|r| r.to_string())
                    .unwrap_or_else(|_| "?".into())
            };
            // Python's True is the integer 1 and converts to a number silently; an option that
            // is a number is never meant as a flag.
            if key != "omit_unstable" && is_bool(&v) {
                return Err(value_error(format!(
                    "{key} must be a number, not a boolean ({})",
                    shown()
                )));
            }
            v.extract::<T>().map_err(|_| {
                if v.is_instance_of::<PyInt>() {
                    value_error(format!("{key} is out of range: {}", shown()))
                } else {
                    value_error(format!("{key} has the wrong type: {}", shown()))
                }
            })
        }
    }
}

/// A Python or NumPy boolean.
fn is_bool(v: &Bound<'_, PyAny>) -> bool {
    v.is_instance_of::<PyBool>()
        || v.get_type()
            .name()
            .is_ok_and(|n| n == "bool" || n == "bool_")
}

/// Options from a dict of any subset of `OPTION_NAMES` (the rest take their defaults).
fn options_from_dict(d: &Bound<'_, PyDict>) -> PyResult<Options> {
    for key in d.keys() {
        let k: String = key.extract()?;
        if !OPTION_NAMES.contains(&k.as_str()) {
            return Err(value_error(format!(
                "unknown option {k:?}; options are {}",
                OPTION_NAMES.join(", ")
            )));
        }
    }
    let def = Options::default();
    let count = |key: &str, default: usize| -> PyResult<usize> {
        let v: i64 = get(d, key, default as i64)?;
        usize::try_from(v)
            .map_err(|_| value_error(format!("{key} must be a non-negative integer, got {v}")))
    };
    let o = Options {
        resolution: count("resolution", def.resolution)?,
        z_bins: count("z_bins", def.z_bins)?,
        gate: Gate::parse(&get::<String>(d, "gate", def.gate.name().into())?)
            .map_err(value_error)?,
        lookup: Lookup::parse(&get::<String>(d, "lookup", def.lookup.name().into())?)
            .map_err(value_error)?,
        deadzone: get(d, "deadzone", def.deadzone)?,
        max_gain: get(d, "max_gain", def.max_gain)?,
        gamma: get(d, "gamma", def.gamma)?,
        anti_deadzone: get(d, "anti_deadzone", def.anti_deadzone)?,
        twist: Twist::parse(&get::<String>(d, "twist", def.twist.name().into())?)
            .map_err(value_error)?,
        twist_deadzone: get(d, "twist_deadzone", def.twist_deadzone)?,
        blend: get(d, "blend", def.blend)?,
        omit_unstable: get(d, "omit_unstable", def.omit_unstable)?,
        inflection: InflectionParams {
            f_rate: get(d, "f_rate", def.inflection.f_rate)?,
            window: count("window", def.inflection.window)?,
            turn_deg: get(d, "turn_deg", def.inflection.turn_deg)?,
            min_step: get(d, "min_step", def.inflection.min_step)?,
        },
        f_omit: get(d, "f_omit", def.f_omit)?,
        sample_rate: get(d, "sample_rate", def.sample_rate)?,
        min_bin_samples: count("min_bin_samples", def.min_bin_samples)?,
        reach: ReachModel::parse(&get::<String>(d, "reach", def.reach.name().into())?)
            .map_err(value_error)?,
    };
    o.validate().map_err(value_error)?;
    Ok(o)
}

fn options_to_dict<'py>(py: Python<'py>, o: &Options) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("resolution", o.resolution)?;
    d.set_item("z_bins", o.z_bins)?;
    d.set_item("gate", o.gate.name())?;
    d.set_item("lookup", o.lookup.name())?;
    d.set_item("deadzone", o.deadzone)?;
    d.set_item("max_gain", o.max_gain)?;
    d.set_item("gamma", o.gamma)?;
    d.set_item("anti_deadzone", o.anti_deadzone)?;
    d.set_item("twist", o.twist.name())?;
    d.set_item("twist_deadzone", o.twist_deadzone)?;
    d.set_item("blend", o.blend)?;
    d.set_item("omit_unstable", o.omit_unstable)?;
    d.set_item("f_rate", o.inflection.f_rate)?;
    d.set_item("window", o.inflection.window)?;
    d.set_item("f_omit", o.f_omit)?;
    d.set_item("turn_deg", o.inflection.turn_deg)?;
    d.set_item("min_step", o.inflection.min_step)?;
    d.set_item("sample_rate", o.sample_rate)?;
    d.set_item("min_bin_samples", o.min_bin_samples)?;
    d.set_item("reach", o.reach.name())?;
    Ok(d)
}

fn points_array<'py>(py: Python<'py>, pts: &[P2]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = pts.iter().flatten().copied().collect();
    Array2::from_shape_vec((pts.len(), 2), flat)
        .expect("n x 2")
        .into_pyarray(py)
        .into_any()
}

fn points_from_array(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<P2>> {
    let v = a.as_array();
    if v.ncols() != 2 {
        return Err(value_error(format!(
            "{what} must have shape (k, 2), got {:?}",
            v.shape()
        )));
    }
    let pts: Vec<P2> = v.rows().into_iter().map(|r| [r[0], r[1]]).collect();
    if pts
        .iter()
        .flatten()
        .any(|c| !c.is_finite() || c.abs() > 1.0 + 1e-9)
    {
        return Err(value_error(format!(
            "{what} has a vertex that is not finite or outside [-1, 1]"
        )));
    }
    Ok(pts)
}

fn profile_to_dict<'py>(py: Python<'py>, p: &Profile) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("n_samples", p.n_samples)?;
    d.set_item("n_kept", p.n_kept)?;
    d.set_item("n_omitted_unstable", p.n_omitted_unstable)?;
    d.set_item("n_omitted_deadzone", p.n_omitted_deadzone)?;
    d.set_item("mean", p.mean.to_vec().into_pyarray(py))?;
    d.set_item("std", p.std.to_vec().into_pyarray(py))?;
    d.set_item("centroid", p.centroid.to_vec().into_pyarray(py))?;
    d.set_item("coverage", p.coverage)?;
    d.set_item("reach_model", p.reach_model.name())?;
    d.set_item("reach", p.reach.clone().into_pyarray(py))?;
    d.set_item("convex_reach", p.convex_reach.clone().into_pyarray(py))?;
    d.set_item("convex_hull", points_array(py, &p.convex_hull))?;
    let convex = PyList::empty(py);
    for h in &p.bin_convex_hulls {
        convex.append(points_array(py, h))?;
    }
    d.set_item("bin_convex_hulls", convex)?;
    d.set_item("z_reach", vec![p.z_reach.0, p.z_reach.1].into_pyarray(py))?;
    d.set_item("hull", points_array(py, &p.hull))?;
    d.set_item(
        "hull_weights",
        p.hull_weights
            .iter()
            .map(|&w| w as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("bin_edges", p.bin_edges.clone().into_pyarray(py))?;
    let hulls = PyList::empty(py);
    let weights = PyList::empty(py);
    for (h, w) in p.bin_hulls.iter().zip(&p.bin_weights) {
        hulls.append(points_array(py, h))?;
        weights.append(
            w.iter()
                .map(|&x| x as i64)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
    }
    d.set_item("bin_hulls", hulls)?;
    d.set_item("bin_weights", weights)?;
    d.set_item("fallback_bins", p.fallback_bins.clone())?;
    d.set_item("speed_bound", p.speed_bound)?;
    d.set_item("gate", p.gate.name())?;
    Ok(d)
}

/// The array's values in row-major (C) order: borrowed when the memory already is, copied
/// otherwise. `as_slice` alone would also hand out a Fortran-ordered buffer, in column order.
fn c_order<'a, D: Dimension>(a: &'a PyReadonlyArray<'_, f64, D>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// Validates (n, 2|3) samples and optional times read from NumPy (in place when they are in C
/// order, which saves a copy of the whole recording).
fn samples(
    xyz: &PyReadonlyArray2<'_, f64>,
    t: Option<&PyReadonlyArray1<'_, f64>>,
    sample_rate: f64,
) -> PyResult<Samples> {
    let cols = xyz.as_array().ncols();
    let t = t.map(c_order);
    Samples::new(&c_order(xyz), cols, t.as_deref(), sample_rate).map_err(value_error)
}

/// R_U: the distance from neutral to the gate's boundary ("square" or "circle") along each
/// direction, given as an angle in radians.
#[pyfunction]
fn gate_radius<'py>(
    py: Python<'py>,
    angles: PyReadonlyArray1<'py, f64>,
    gate: &str,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let g = Gate::parse(gate).map_err(value_error)?;
    let out: Array1<f64> = angles.as_array().mapv(|a| g.radius([a.cos(), a.sin()]));
    Ok(out.into_pyarray(py))
}

/// Rows of `fields` comma-separated floats from a recording's bytes after `start` (its data
/// lines), as an (n, fields) array, or None when any line is not exactly that (the caller then
/// finds and names it).
#[pyfunction]
fn parse_csv_rows<'py>(
    py: Python<'py>,
    data: &[u8],
    start: usize,
    fields: usize,
) -> PyResult<Option<Bound<'py, numpy::PyArray2<f64>>>> {
    let parsed = py.detach(|| crate::csvnum::parse_data(data, start, fields));
    let Some(values) = parsed else {
        return Ok(None);
    };
    let rows = values.len() / fields;
    let array = Array2::from_shape_vec((rows, fields), values)
        .map_err(|e| value_error(format!("parse_csv_rows: {e}")))?;
    Ok(Some(array.into_pyarray(py)))
}

/// The defaults of every build option, as a dict.
#[pyfunction]
fn default_options(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    options_to_dict(py, &Options::default())
}

/// Validates a recording and computes its bias profile (a dict of arrays and numbers).
#[pyfunction]
#[pyo3(signature = (xyz, t, options))]
fn bias_profile<'py>(
    py: Python<'py>,
    xyz: PyReadonlyArray2<'py, f64>,
    t: Option<PyReadonlyArray1<'py, f64>>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let o = options_from_dict(options)?;
    let s = samples(&xyz, t.as_ref(), o.sample_rate)?;
    let p = py.detach(|| build::profile(&s, &o)).map_err(value_error)?;
    profile_to_dict(py, &p)
}

/// Builds a map: returns (MapEngine, profile dict).
#[pyfunction]
#[pyo3(signature = (xyz, t, options))]
fn build_map<'py>(
    py: Python<'py>,
    xyz: PyReadonlyArray2<'py, f64>,
    t: Option<PyReadonlyArray1<'py, f64>>,
    options: &Bound<'py, PyDict>,
) -> PyResult<(MapEngine, Bound<'py, PyDict>)> {
    let o = options_from_dict(options)?;
    let s = samples(&xyz, t.as_ref(), o.sample_rate)?;
    let (p, m) = py.detach(|| build::build(&s, &o)).map_err(value_error)?;
    Ok((
        MapEngine {
            model: Arc::new(m),
            options: o,
        },
        profile_to_dict(py, &p)?,
    ))
}

/// A built map, immutable. Python's `adr.RemapSet` wraps it.
#[pyclass(frozen, module = "adr._core")]
pub struct MapEngine {
    pub model: Arc<MapModel>,
    options: Options,
}

#[pymethods]
impl MapEngine {
    /// Rebuilds a map from its parts: per-bin hull vertices, the measured twist reach (Z-, Z+),
    /// whether it is a 2-axis map, and its options. This is how saved maps come back.
    #[staticmethod]
    fn from_parts(
        py: Python<'_>,
        bin_hulls: Vec<PyReadonlyArray2<'_, f64>>,
        z_reach: (f64, f64),
        two_axis: bool,
        options: &Bound<'_, PyDict>,
    ) -> PyResult<Self> {
        let o = options_from_dict(options)?;
        let expected = if two_axis { 1 } else { o.z_bins };
        if bin_hulls.len() != expected {
            return Err(value_error(format!(
                "expected {expected} bin hulls, got {}",
                bin_hulls.len()
            )));
        }
        let hulls = bin_hulls
            .iter()
            .enumerate()
            .map(|(b, h)| points_from_array(h, &format!("bin hull {b}")))
            .collect::<PyResult<Vec<_>>>()?;
        if hulls.iter().any(|h| h.len() < 3) {
            return Err(value_error("a bin hull has fewer than 3 vertices".into()));
        }
        let (zm, zp) = z_reach;
        if !(zm.is_finite() && zp.is_finite() && -zm <= zp && zm.abs() <= 1.0 && zp.abs() <= 1.0) {
            return Err(value_error(format!(
                "z_reach must be (Z-, Z+) with -Z- <= Z+ inside [-1, 1], got ({zm}, {zp})"
            )));
        }
        let m = py.detach(|| build::map_from_hulls(hulls, z_reach, &o, two_axis));
        Ok(MapEngine {
            model: Arc::new(m),
            options: o,
        })
    }

    /// Number of input/output columns: 3, or 2 for a map built from x–y data.
    #[getter]
    fn columns(&self) -> usize {
        if self.model.two_axis {
            2
        } else {
            3
        }
    }

    #[getter]
    fn two_axis(&self) -> bool {
        self.model.two_axis
    }

    /// The options the map was built with.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        options_to_dict(py, &self.options)
    }

    /// The (z_bins, m, m, 2) tables as a read-only NumPy view of the map's own memory: no
    /// copy. The view's base is this map, which exports no buffer, so NumPy refuses to make the
    /// view (or any view of it) writeable.
    fn table(slf: Bound<'_, Self>) -> PyResult<Bound<'_, PyAny>> {
        let model = Arc::clone(&slf.get().model);
        let t = &model.tables;
        let m = t.resolution;
        let view = ArrayView4::from_shape((t.bins, m, m, 2), &t.values).expect("table shape");
        // SAFETY: the tables belong to the map behind `slf`, which is frozen (never changes
        // them) and which the array keeps alive as its base object.
        let array = unsafe { PyArray4::borrow_from_array(&view, slf.into_any()) };
        array.call_method1("setflags", (false,))?;
        Ok(array.into_any())
    }

    /// Per-bin hull vertices the map was built from.
    #[getter]
    fn bin_hulls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.model.hulls.iter().map(|h| points_array(py, h)))
    }

    /// Measured twist reach (Z-, Z+) before floors.
    #[getter]
    fn z_reach(&self) -> (f64, f64) {
        (-self.model.bins.z_lo, self.model.bins.z_hi)
    }

    /// Twist reach after floors (Z-, Z+): what the twist is divided by.
    #[getter]
    fn twist_limits(&self) -> (f64, f64) {
        (self.model.twist.z_minus, self.model.twist.z_plus)
    }

    #[getter]
    fn bin_edges(&self) -> Vec<f64> {
        self.model.bins.edges()
    }

    /// The twist bin that raw twist z selects (z clipped to the bins' range; a non-finite z
    /// gives 0); always 0 for a 2-axis map.
    fn bin_index(&self, z: f64) -> usize {
        if self.model.two_axis {
            0
        } else {
            self.model.bins.index(z)
        }
    }

    /// Applies the map to a float64 array of shape (c,) or (n, c); c = `columns`.
    /// Raises TypeError for anything that is not a float64 NumPy array.
    fn apply<'py>(&self, py: Python<'py>, u: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let cols = self.columns();
        // One sample, the common call of a control loop: read its values in place and hand
        // back a new NumPy-owned array, with no intermediate Vec, shape or borrow bookkeeping.
        if let Some(c) = single_sample(u, cols) {
            let out = self.model.apply(c);
            return Ok(numpy::PyArray1::from_slice(py, &out[..cols]).into_any());
        }
        let arr: PyReadonlyArrayDyn<'py, f64> = match u.extract() {
            Ok(a) => a,
            Err(_) => {
                // One sample as a plain sequence of numbers: no NumPy round trip needed.
                let v: Vec<f64> = u
                    .extract()
                    .map_err(|_| PyTypeError::new_err("expected a float64 NumPy array"))?;
                if v.len() != cols {
                    return Err(value_error(format!(
                        "expected an input of shape ({cols},) or (n, {cols}), got ({},)",
                        v.len()
                    )));
                }
                let out = self
                    .model
                    .apply([v[0], v[1], if cols == 3 { v[2] } else { 0.0 }]);
                return Ok(Array1::from_vec(out[..cols].to_vec())
                    .into_pyarray(py)
                    .into_any());
            }
        };
        let shape = arr.shape().to_vec();
        let ok = match shape.as_slice() {
            [c] => *c == cols,
            [_, c] => *c == cols,
            _ => false,
        };
        if !ok {
            return Err(value_error(format!(
                "expected an input of shape ({cols},) or (n, {cols}), got {:?}",
                shape
            )));
        }
        let model = &*self.model;
        if let [_] = shape.as_slice() {
            let view = arr.as_array();
            let z = if cols == 3 { view[2] } else { 0.0 };
            let v = model.apply([view[0], view[1], z]);
            return Ok(Array1::from_vec(v[..cols].to_vec())
                .into_pyarray(py)
                .into_any());
        }
        let input = c_order(&arr);
        let input: &[f64] = &input;
        let mut out = vec![0.0; input.len()];
        if shape[0] >= DETACH_ROWS {
            py.detach(|| model.apply_rows(input, cols, &mut out));
        } else {
            model.apply_rows(input, cols, &mut out);
        }
        let out: Bound<'py, PyArrayDyn<f64>> = out.into_pyarray(py).reshape(shape)?;
        Ok(out.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "MapEngine({} bins, {}x{} cells, gate={}, lookup={})",
            self.model.tables.bins,
            self.model.tables.resolution,
            self.model.tables.resolution,
            self.options.gate.name(),
            self.options.lookup.name()
        )
    }
}

/// The values of one sample given as a 1-D float64 array, a list or a tuple of `cols` numbers
/// (z = 0 for 2 columns); None for anything else, which the general path then judges.
fn single_sample(u: &Bound<'_, PyAny>, cols: usize) -> Option<[f64; 3]> {
    let mut c = [0.0; 3];
    if let Ok(a) = u.cast::<numpy::PyArray1<f64>>() {
        if a.len() != cols {
            return None;
        }
        for (k, v) in c.iter_mut().take(cols).enumerate() {
            *v = a.get_owned(k)?;
        }
    } else if let Ok(l) = u.cast::<PyList>() {
        if l.len() != cols {
            return None;
        }
        for (k, v) in c.iter_mut().take(cols).enumerate() {
            *v = l.get_item(k).ok()?.extract().ok()?;
        }
    } else if let Ok(t) = u.cast::<PyTuple>() {
        if t.len() != cols {
            return None;
        }
        for (k, v) in c.iter_mut().take(cols).enumerate() {
            *v = t.get_borrowed_item(k).ok()?.extract().ok()?;
        }
    } else {
        return None;
    }
    Some(c)
}

/// Reads one sample: None is missing; a float64 array or a sequence of `cols` numbers.
fn read_sample(u: Option<&Bound<'_, PyAny>>, cols: usize) -> PyResult<Option<[f64; 3]>> {
    let Some(u) = u else { return Ok(None) };
    let values: Vec<f64> = match u.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(a) => a.as_array().to_vec(),
        Err(_) => match u.extract::<Vec<f64>>() {
            Ok(v) => v,
            // Slow path: a number too large for a float (10**400) is an infinity, which the
            // guard treats like any non-finite value; anything else is not a sample.
            Err(_) => u
                .try_iter()
                .and_then(|it| it.map(|v| v.and_then(|v| number(&v))).collect())
                .map_err(|_| {
                    PyTypeError::new_err(format!("a sample must be None or {cols} numbers"))
                })?,
        },
    };
    if values.len() != cols {
        return Err(value_error(format!(
            "a sample must have {cols} values, got {}",
            values.len()
        )));
    }
    Ok(Some([
        values[0],
        values[1],
        if cols == 3 { values[2] } else { 0.0 },
    ]))
}

/// A Python number as f64; an integer too large for a float is ±infinity, not an error: in the
/// control loop it is a broken reading like any other non-finite value.
fn number(v: &Bound<'_, PyAny>) -> PyResult<f64> {
    match v.extract::<f64>() {
        Ok(x) => Ok(x),
        Err(e) if e.is_instance_of::<PyOverflowError>(v.py()) => Ok(if v.gt(0)? {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }),
        Err(e) => Err(e),
    }
}

fn fault_name(f: Option<Fault>) -> Option<&'static str> {
    f.map(|f| match f {
        Fault::Missing => "missing",
        Fault::NotFinite => "non_finite",
        Fault::TimeNotFinite => "time_not_finite",
        Fault::TimeNotAdvancing => "time_not_advancing",
        Fault::TooFast => "too_fast",
    })
}

/// The per-tick runtime (guard, map with context crossfade, ADR_s). Python's `adr.Remapper`
/// wraps it.
#[pyclass(module = "adr._core", name = "Runtime")]
pub struct PyRuntime {
    inner: Runtime,
    columns: usize,
}

#[pymethods]
impl PyRuntime {
    #[new]
    #[pyo3(signature = (maps, names, speed_bounds, inflection, active, *, smoothing, smooth_window,
                        alpha, f_lower, f_upper, cutoff, min_cutoff, beta, d_cutoff, guard,
                        max_hold, decay, speed_margin))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        maps: Vec<PyRef<'_, MapEngine>>,
        names: Vec<String>,
        speed_bounds: Vec<f64>,
        inflection: Vec<(f64, i64, f64, f64)>,
        active: usize,
        smoothing: Option<String>,
        smooth_window: f64,
        alpha: Option<f64>,
        f_lower: f64,
        f_upper: f64,
        cutoff: f64,
        min_cutoff: f64,
        beta: f64,
        d_cutoff: f64,
        guard: bool,
        max_hold: f64,
        decay: f64,
        speed_margin: f64,
    ) -> PyResult<Self> {
        let n = maps.len();
        if names.len() != n || speed_bounds.len() != n || inflection.len() != n {
            return Err(value_error(
                "maps, names, speed_bounds and inflection must have the same length".into(),
            ));
        }
        let columns = maps.first().map_or(3, |m| m.columns());
        if maps.iter().any(|m| m.columns() != columns) {
            return Err(value_error(
                "all context maps must take the same number of axes".into(),
            ));
        }
        let mut contexts = Vec::with_capacity(n);
        for (((m, name), speed_bound), (f_rate, window, turn_deg, min_step)) in
            maps.iter().zip(names).zip(speed_bounds).zip(inflection)
        {
            let window = usize::try_from(window).map_err(|_| {
                value_error(format!("window must be at least 1 step, got {window}"))
            })?;
            contexts.push(Context {
                name,
                map: m.model.clone(),
                speed_bound,
                inflection: InflectionParams {
                    f_rate,
                    window,
                    turn_deg,
                    min_step,
                },
            });
        }
        let filter = match smoothing.as_deref().unwrap_or("moving_average") {
            "moving_average" => Filter::MovingAverage,
            "one_euro" => Filter::OneEuro(OneEuroParams {
                min_cutoff,
                beta,
                d_cutoff,
            }),
            "lowpass" => Filter::Lowpass(cutoff),
            other => {
                return Err(value_error(format!(
                    "unknown smoothing {other:?}; choose \"moving_average\", \"one_euro\" or \"lowpass\""
                )))
            }
        };
        // Checked even when smoothing is off, so a typo does not wait for the day it is turned on.
        let smoothing_params = SmoothingParams {
            filter,
            alpha: alpha.map_or(Alpha::Inflection { f_lower, f_upper }, Alpha::Fixed),
            window: smooth_window,
        };
        smoothing_params.validate().map_err(value_error)?;
        let p = RuntimeParams {
            smoothing: smoothing.is_some().then_some(smoothing_params),
            guard_enabled: guard,
            max_hold,
            decay,
            speed_margin,
        };
        let inner = Runtime::new(p, contexts, active).map_err(value_error)?;
        Ok(PyRuntime { inner, columns })
    }

    /// One tick: the command (columns,) for sample `u` (None when missing) at `t` seconds.
    #[pyo3(signature = (u, t))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u: Option<&Bound<'py, PyAny>>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let sample = read_sample(u, self.columns)?;
        let t = number(t).map_err(|_| PyTypeError::new_err("t must be a number of seconds"))?;
        let v = self.inner.step(sample, t);
        Ok(Array1::from_vec(v[..self.columns].to_vec())
            .into_pyarray(py)
            .into_any())
    }

    /// Replays (n, columns) samples at times (n,) as `step` would, one by one; returns
    /// (n, columns).
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        xyz: PyReadonlyArray2<'py, f64>,
        t: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let v = xyz.as_array();
        let cols = self.columns;
        if v.ncols() != cols {
            return Err(value_error(format!(
                "xyz must have shape (n, {cols}), got {:?}",
                v.shape()
            )));
        }
        if t.len() != v.nrows() {
            return Err(value_error(format!(
                "t has {} values but xyz has {} rows",
                t.len(),
                v.nrows()
            )));
        }
        // Copied (Python code may write to the array while the GIL is released); an array in
        // C order, which `Remapper.run` passes, in one block rather than value by value.
        let rows: Vec<f64> = match v.as_slice() {
            Some(s) => s.to_vec(),
            None => v.iter().copied().collect(),
        };
        let times: Vec<f64> = t.as_array().to_vec();
        let mut out = vec![0.0; rows.len()];
        let inner = &mut self.inner;
        py.detach(|| inner.run(&rows, cols, &times, &mut out));
        Ok(Array2::from_shape_vec((times.len(), cols), out)
            .expect("n x cols")
            .into_pyarray(py)
            .into_any())
    }

    /// Crossfades to context `index` over `seconds`.
    fn switch(&mut self, index: usize, seconds: f64) -> PyResult<()> {
        self.inner.switch(index, seconds).map_err(value_error)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The last tick, as a dict.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s: &TickState = self.inner.state();
        let c = self.columns;
        let d = PyDict::new(py);
        d.set_item("t", s.t)?;
        d.set_item("raw", s.raw[..c].to_vec().into_pyarray(py))?;
        d.set_item("mapped", s.mapped[..c].to_vec().into_pyarray(py))?;
        d.set_item("smoothed", s.smoothed[..c].to_vec().into_pyarray(py))?;
        d.set_item("output", s.output[..c].to_vec().into_pyarray(py))?;
        d.set_item("alpha", s.alpha)?;
        d.set_item("frequency", s.frequency)?;
        d.set_item("fault", s.fault.is_some())?;
        d.set_item("fault_reason", fault_name(s.fault))?;
        d.set_item("interlocked", s.interlocked)?;
        d.set_item("context", self.inner.contexts()[s.context].name.clone())?;
        d.set_item("crossfade", s.fade)?;
        Ok(d)
    }

    /// The rebuild hint's statistic: per direction sector (45°, counter-clockwise from +x), the
    /// decayed active seconds, the shares at the edge and beyond the reach, and the drifted
    /// sectors.
    fn saturation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.saturation();
        let d = PyDict::new(py);
        d.set_item("active", s.active().to_vec())?;
        d.set_item("edge", s.edge_share())?;
        d.set_item("beyond", s.beyond_share())?;
        d.set_item("drifted", s.drifted())?;
        Ok(d)
    }

    /// Context names in index order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner
            .contexts()
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    #[getter]
    fn columns(&self) -> usize {
        self.columns
    }
}

/// The reach ratio R_H/R_U of a hull (k, 2) at 360 angles, as in a profile's `reach`.
#[pyfunction]
#[pyo3(signature = (hull, gate))]
fn hull_reach<'py>(
    py: Python<'py>,
    hull: PyReadonlyArray2<'py, f64>,
    gate: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let gate = Gate::parse(gate).map_err(value_error)?;
    let pts = points_from_array(&hull, "hull")?;
    if pts.len() < 3 {
        return Err(value_error(format!(
            "hull needs at least 3 vertices, got {}",
            pts.len()
        )));
    }
    Ok(build::reach_ratios(&pts, gate).into_pyarray(py).into_any())
}

/// The inflection frequency (Hz) of every sample, as omission computes it.
#[pyfunction]
#[pyo3(signature = (xyz, t, options))]
fn inflection_frequency<'py>(
    py: Python<'py>,
    xyz: PyReadonlyArray2<'py, f64>,
    t: Option<PyReadonlyArray1<'py, f64>>,
    options: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    let o = options_from_dict(options)?;
    o.validate().map_err(value_error)?;
    let s = samples(&xyz, t.as_ref(), o.sample_rate)?;
    let f = py.detach(|| Omission::new(&s, &o).frequency);
    Ok(f.into_pyarray(py).into_any())
}

/// The live polar coverage of a recording being made (see rust/coverage.rs).
#[pyclass(module = "adr._core", name = "PolarCoverage")]
pub struct PyPolarCoverage {
    inner: PolarCoverage,
}

#[pymethods]
impl PyPolarCoverage {
    #[new]
    fn new() -> Self {
        PyPolarCoverage {
            inner: PolarCoverage::new(),
        }
    }

    /// Adds samples: one (3,) sample or (n, 3) rows; non-finite rows are ignored.
    fn add(&mut self, u: PyReadonlyArrayDyn<'_, f64>) -> PyResult<()> {
        let v = u.as_array();
        let cols = *v.shape().last().unwrap_or(&0);
        if !(v.ndim() == 1 || v.ndim() == 2) || cols != 3 {
            return Err(value_error(format!(
                "samples must have shape (3,) or (n, 3), got {:?}",
                v.shape()
            )));
        }
        let flat: Vec<f64> = v.iter().copied().collect();
        for row in flat.chunks_exact(3) {
            self.inner.add([row[0], row[1], row[2]]);
        }
        Ok(())
    }

    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples()
    }

    #[getter]
    fn sectors(&self) -> usize {
        coverage::SECTORS
    }

    /// (min, max) twist seen, None before the first sample.
    #[getter]
    fn z_range(&self) -> Option<(f64, f64)> {
        self.inner.z_range()
    }

    /// (z_bins, sectors) reach ratios per twist bin and direction sector.
    fn bins<'py>(&self, py: Python<'py>, z_bins: usize, gate: &str) -> PyResult<Bound<'py, PyAny>> {
        let gate = Gate::parse(gate).map_err(value_error)?;
        if z_bins == 0 {
            return Err(value_error("z_bins must be at least 1".to_string()));
        }
        let rows = self.inner.bins(z_bins, gate);
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        Ok(Array2::from_shape_vec((z_bins, coverage::SECTORS), flat)
            .expect("bins x sectors")
            .into_pyarray(py)
            .into_any())
    }

    /// Per twist bin, the outline's area as a fraction of the gate's.
    fn coverage(&self, z_bins: usize, gate: &str) -> PyResult<Vec<f64>> {
        let gate = Gate::parse(gate).map_err(value_error)?;
        if z_bins == 0 {
            return Err(value_error("z_bins must be at least 1".to_string()));
        }
        Ok(self.inner.coverage(z_bins, gate))
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<MapEngine>()?;
    m.add_class::<PyRuntime>()?;
    m.add_function(wrap_pyfunction!(default_options, m)?)?;
    m.add_function(wrap_pyfunction!(gate_radius, m)?)?;
    m.add_function(wrap_pyfunction!(parse_csv_rows, m)?)?;
    m.add_function(wrap_pyfunction!(bias_profile, m)?)?;
    m.add_function(wrap_pyfunction!(build_map, m)?)?;
    m.add_function(wrap_pyfunction!(hull_reach, m)?)?;
    m.add_function(wrap_pyfunction!(inflection_frequency, m)?)?;
    m.add_class::<PyPolarCoverage>()?;
    Ok(())
}

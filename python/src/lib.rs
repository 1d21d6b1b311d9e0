//! `prsviz._prsviz`: the Python bindings, a thin layer over the library crates `prsviz_core`
//! and `prsviz_render` (never the app: no window, no command line). Every function calls the
//! very code the command line runs (`export::pose::pose_json`, `export::records`,
//! `sweep::sweep_columns`, `frames::render_pose`, `design::evaluate`,
//! `simulate::plan::SimulationPlan`), so results are those of the CLI to the bit; errors carry
//! the CLI's messages, and the library's warnings become Python warnings
//! (`prsviz.TrajectoryWarning`). The GIL is released while Rust computes.

mod args;
mod quiet;

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use numpy::ndarray::{Array3, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use prsviz_core::choice::Choice;
use prsviz_core::export::{ExportRecord, SimulationRecord};
use prsviz_core::model::{AnalysisError, Kinematics, Mechanism, Pose, Wrench};
use prsviz_core::simulate::SetpointStep;
use prsviz_core::simulate::plan::{
    ControlKind, FeedforwardKind, SimulateRequest, SimulationPlan, Spelling,
};
use prsviz_core::sweep::Axis;
use prsviz_core::trajectory::check::ValidateError;
use prsviz_core::trajectory::{self, Trajectory, TrajectoryFile};

/// The thread pool every computation runs on: the module's own, not rayon's global one, so that
/// a process forked after a call (`multiprocessing`'s default on Linux) can make a new one (a
/// fork copies only the thread that forks; a pool's workers are gone in the child, and a call
/// there would wait for them forever).
static POOL: Mutex<Option<std::sync::Arc<rayon::ThreadPool>>> = Mutex::new(None);

fn pool() -> Option<std::sync::Arc<rayon::ThreadPool>> {
    let mut slot = POOL.lock().ok()?;
    if let Some(p) = slot.as_ref() {
        return Some(p.clone());
    }
    let p = std::sync::Arc::new(
        rayon::ThreadPoolBuilder::new()
            .thread_name(|k| format!("prsviz-{k}"))
            .build()
            .ok()?,
    );
    *slot = Some(p.clone());
    Some(p)
}

/// Runs `f` without the GIL on the module's thread pool (on a thread of its own if no pool can
/// be started), while this thread waits and looks for signals every 50 ms: a Ctrl-C (or a
/// Jupyter interrupt) raises the library's stop flag, which its loops poll (sweeps by α row,
/// the integrator at each evaluation, the optimiser, frames), waits for `f` to stop, and raises
/// `KeyboardInterrupt`. The flag is process-wide: a stop stops every computation running.
fn compute<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    let stops_before = prsviz_core::interrupt::stops();
    let pool = pool();
    let waiting = std::thread::current();
    std::thread::scope(|scope| {
        let job = scope.spawn(move || {
            let out = match pool {
                Some(pool) => pool.install(f),
                None => f(),
            };
            waiting.unpark();
            out
        });
        loop {
            py.detach(|| {
                if !job.is_finished() {
                    std::thread::park_timeout(std::time::Duration::from_millis(50));
                }
            });
            if job.is_finished() {
                let out = job
                    .join()
                    .map_err(|_| PyRuntimeError::new_err("a computation panicked"))?;
                // A stop asked meanwhile (a Ctrl-C seen by a call in another thread: only the
                // main thread sees signals) may have made this one skip work, even if it was
                // withdrawn since: its result is not complete.
                if prsviz_core::interrupt::stops() != stops_before {
                    return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                        "stopped by an interrupt that came while it ran (the stop is \
                         process-wide: it ends the calls of every thread)",
                    ));
                }
                return Ok(out);
            }
            if let Err(signal) = py.check_signals() {
                prsviz_core::interrupt::request();
                let _ = py.detach(|| job.join());
                prsviz_core::interrupt::clear();
                return Err(signal);
            }
        }
    })
}

/// Called in a forked child (registered with `os.register_at_fork` by the package): the
/// parent's pool has no threads here. It is left as it is (dropping it would wake threads that
/// do not exist), and the next call starts a pool of the child's own.
#[pyfunction]
fn _after_fork_in_child() {
    // A lock held by another thread of the parent at the fork stays held in the child: start
    // from a fresh one.
    let old = match POOL.try_lock() {
        Ok(mut slot) => slot.take(),
        Err(_) => None,
    };
    std::mem::forget(old);
}

pyo3::create_exception!(
    prsviz,
    TrajectoryWarning,
    pyo3::exceptions::PyUserWarning,
    "A trajectory the mechanism can follow, but near a singularity or where some M_i <= 0 \
     (the ICI is not valid there): the command line's `warning:` lines."
);

pyo3::create_exception!(
    prsviz,
    PoseError,
    PyValueError,
    "A pose (or a trajectory's pose) the mechanism cannot take: a leg cannot reach, a rail \
     ends, or J is singular. The message says which leg and why, as the command line does."
);

pyo3::create_exception!(
    prsviz,
    SimulationStopped,
    PoseError,
    "A simulation that stopped before its end: a leg left its reach or a rail, or J became \
     singular or unbounded. The message names the time, the leg and the reason, as the command \
     line's; the rows computed before it are the exception's `columns` (a dict like \
     `simulate`'s)."
);

/// Formats an error with its causes, as `prsviz` prints it.
fn message(e: &anyhow::Error) -> String {
    format!("{e:#}")
}

fn value_error(e: impl Into<anyhow::Error>) -> PyErr {
    PyValueError::new_err(message(&e.into()))
}

fn pose_error(e: impl Into<anyhow::Error>) -> PyErr {
    PoseError::new_err(message(&e.into()))
}

/// ValueError, or FileNotFoundError when `path` does not exist.
fn file_error(path: &Path, e: impl Into<anyhow::Error>) -> PyErr {
    let text = message(&e.into());
    if path.exists() {
        PyValueError::new_err(text)
    } else {
        PyFileNotFoundError::new_err(text)
    }
}

/// A failed write of `path` as Python's OSError of its errno (PermissionError for a read-only
/// folder, OSError with errno ENOSPC for a full disk, …), the message prsviz gives; a failure
/// without an errno is an OSError too.
fn write_error(path: &Path, e: anyhow::Error) -> PyErr {
    let text = message(&e);
    // The errno of the first I/O error down the chain, looking inside the I/O errors that
    // wrap others (tempfile's, which keep the path and the OS error as their source).
    fn errno_of(error: &(dyn std::error::Error + 'static)) -> Option<i32> {
        let mut next = Some(error);
        while let Some(e) = next {
            if let Some(io) = e.downcast_ref::<std::io::Error>() {
                if let Some(n) = io.raw_os_error() {
                    return Some(n);
                }
                if let Some(n) = io.get_ref().and_then(|inner| errno_of(inner)) {
                    return Some(n);
                }
                // A wrapped OS error whose number was not kept (tempfile's keeps the path and
                // the kind): the kind's errno.
                use std::io::ErrorKind as K;
                let by_kind = match io.kind() {
                    K::NotFound => Some(libc::ENOENT),
                    K::PermissionDenied => Some(libc::EACCES),
                    K::AlreadyExists => Some(libc::EEXIST),
                    K::StorageFull => Some(libc::ENOSPC),
                    K::ReadOnlyFilesystem => Some(libc::EROFS),
                    K::NotADirectory => Some(libc::ENOTDIR),
                    K::IsADirectory => Some(libc::EISDIR),
                    K::QuotaExceeded => Some(libc::EDQUOT),
                    _ => None,
                };
                if by_kind.is_some() {
                    return by_kind;
                }
            }
            next = e.source();
        }
        None
    }
    let errno = e.chain().find_map(errno_of);
    match errno {
        Some(errno) => {
            pyo3::exceptions::PyOSError::new_err((errno, text, path.display().to_string()))
        }
        None => pyo3::exceptions::PyOSError::new_err(text),
    }
}

/// A 3-PRS mechanism: a preset, a mechanism file, or mechanism TOML text (format:
/// docs/file-formats.md). Its fields are read-only attributes, in SI units.
#[pyclass(name = "Mechanism", module = "prsviz", frozen, from_py_object)]
#[derive(Clone)]
struct PyMechanism {
    inner: Mechanism,
}

fn matrix(m: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// A 3 × 3 matrix as a (3, 3) float64 array.
fn numpy_matrix<'py>(
    py: Python<'py>,
    m: &nalgebra::Matrix3<f64>,
) -> Bound<'py, numpy::PyArray2<f64>> {
    numpy::ndarray::Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]).into_pyarray(py)
}

#[pymethods]
impl PyMechanism {
    /// A shipped preset by name (`presets()` lists them).
    #[staticmethod]
    fn preset(name: &Bound<'_, PyAny>) -> PyResult<Self> {
        Mechanism::preset(&args::text("name", name)?)
            .map(|inner| Self { inner })
            .map_err(value_error)
    }

    /// The names of the shipped presets.
    #[staticmethod]
    fn presets() -> Vec<String> {
        prsviz_core::model::mechanism::PRESETS
            .iter()
            .map(|(n, _)| (*n).to_owned())
            .collect()
    }

    /// Loads and validates a mechanism file.
    #[staticmethod]
    fn from_toml(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = args::path("path", path)?;
        Mechanism::from_file(&path)
            .map(|inner| Self { inner })
            .map_err(|e| file_error(&path, e))
    }

    /// Parses and validates mechanism TOML text.
    #[staticmethod]
    #[pyo3(name = "from_str")]
    fn from_text(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        Mechanism::from_toml_str(&args::text("text", text)?, "the mechanism text")
            .map(|inner| Self { inner })
            .map_err(value_error)
    }

    /// The fields `with_fields` takes, by their TOML paths (as `design sweep --vary` names
    /// them; an inertia's diagonal entry as `[k]`).
    #[staticmethod]
    fn design_fields() -> Vec<String> {
        prsviz_core::design::DESIGN_FIELDS
            .iter()
            .map(|(n, _)| (*n).to_owned())
            .collect()
    }

    /// This design with fields changed, by TOML path (`{"geometry.rail_inclination_deg": 75}`),
    /// validated as a mechanism file is. While R, r, l or θ change and `geometry.home_z_m` is
    /// not given, the home height follows so that the sliders keep their home travel, as in
    /// `design sweep` and the window's design panel.
    fn with_fields(&self, fields: &Bound<'_, PyAny>) -> PyResult<Self> {
        let fields = fields
            .cast::<PyDict>()
            .map_err(|_| PyTypeError::new_err("fields must be a dict of TOML paths to numbers"))?;
        let values = fields
            .iter()
            .map(|(k, v)| {
                let path = args::text("fields: a field's name (its TOML path)", &k)?;
                let field = prsviz_core::design::DesignField::parse(&path)
                    .map_err(|e| PyValueError::new_err(format!("fields: {e}")))?;
                let value = args::real(&format!("fields[{path:?}]"), &v)?;
                Ok((field, value))
            })
            .collect::<PyResult<Vec<_>>>()?;
        prsviz_core::design::design(&self.inner, &values)
            .map(|inner| Self { inner })
            .map_err(|e| PyValueError::new_err(e.0))
    }

    /// The mechanism as a mechanism file's text (it loads back to the same mechanism).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }
    #[getter]
    fn base_radius_m(&self) -> f64 {
        self.inner.geometry.base_radius_m
    }
    #[getter]
    fn platform_radius_m(&self) -> f64 {
        self.inner.geometry.platform_radius_m
    }
    #[getter]
    fn link_length_m(&self) -> f64 {
        self.inner.geometry.link_length_m
    }
    #[getter]
    fn rail_inclination_deg(&self) -> f64 {
        self.inner.geometry.rail_inclination_deg
    }
    #[getter]
    fn home_z_m(&self) -> f64 {
        self.inner.geometry.home_z_m
    }
    #[getter]
    fn rail_min_m(&self) -> Option<f64> {
        self.inner.geometry.rail_min_m
    }
    #[getter]
    fn rail_max_m(&self) -> Option<f64> {
        self.inner.geometry.rail_max_m
    }
    #[getter]
    fn platform_mass_kg(&self) -> f64 {
        self.inner.platform.mass_kg
    }
    #[getter]
    fn platform_inertia_kgm2<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        numpy_matrix(py, &self.inner.platform.inertia_kgm2)
    }
    #[getter]
    fn link_mass_kg(&self) -> f64 {
        self.inner.link.mass_kg
    }
    #[getter]
    fn link_inertia_kgm2<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        numpy_matrix(py, &self.inner.link.inertia_kgm2)
    }
    #[getter]
    fn slider_mass_kg(&self) -> f64 {
        self.inner.slider_mass_kg
    }
    #[getter]
    fn actuator_stiffness_n_per_m(&self) -> Option<f64> {
        self.inner.actuator_stiffness_n_per_m
    }
    #[getter]
    fn gravity_mps2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let g = self.inner.gravity_mps2;
        PyArray1::from_slice(py, &[g.x, g.y, g.z])
    }

    /// The page of `prsviz html` of the design holding its home pose (the 3D view, the
    /// workspace map), for a notebook to show in full (about 0.8 MB).
    fn page(&self, py: Python<'_>) -> PyResult<PyPage> {
        let m = self.inner.clone();
        let text = format!(
            "name = \"home\"\ndescription = \"the home pose\"\nduration = 1.0\n\
             alpha = \"0\"\nbeta = \"0\"\nz = {:?}\n",
            m.geometry.home_z_m
        );
        let traj = TrajectoryFile::from_toml_str(&text, "the home pose").map_err(value_error)?;
        let options = prsviz_render::html::PageOptions {
            samples: 2,
            ..Default::default()
        };
        let page =
            compute(py, || prsviz_render::html::page(&m, &traj, &options))?.map_err(pose_error)?;
        let title = format!("home on {}", m.name);
        Ok(PyPage { text: page, title })
    }

    /// The design in a notebook, lightly: a still of its home pose (PNG, 480 × 300) and its
    /// key numbers, about 65 kB in all; `page()` is the full interactive page. Without a graphics
    /// adapter the numbers alone, and the reason.
    fn _repr_html_(&self, py: Python<'_>) -> PyResult<String> {
        let m = self.inner.clone();
        let home = Pose::new(0.0, 0.0, m.geometry.home_z_m);
        let still = compute(py, || -> anyhow::Result<Vec<u8>> {
            let style = prsviz_render::frames::FrameStyle {
                width: 480,
                height: 300,
                text: false,
                ..Default::default()
            };
            let frame = with_headless(|gpu| {
                prsviz_render::frames::render_pose(gpu, &m, home, None, &style)
            })?;
            let mut png = Vec::new();
            prsviz_render::frames::encode_png_compact(&frame, &mut png)?;
            Ok(png)
        })?;
        Ok(light_display(&m, home, still))
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        let g = &m.geometry;
        let opt = |v: Option<f64>| v.map_or_else(|| "None".to_owned(), |x| format!("{x:?}"));
        let inertia = |i: &nalgebra::Matrix3<f64>| {
            let d = i.diagonal();
            if (i - nalgebra::Matrix3::from_diagonal(&d)).amax() == 0.0 {
                format!("[{:?}, {:?}, {:?}]", d.x, d.y, d.z)
            } else {
                let rows = matrix(i).map(|r| format!("[{:?}, {:?}, {:?}]", r[0], r[1], r[2]));
                format!("[{}]", rows.join(", "))
            }
        };
        let gr = m.gravity_mps2;
        format!(
            "<prsviz.Mechanism name={:?}, base_radius_m={:?}, platform_radius_m={:?}, \
             link_length_m={:?}, rail_inclination_deg={:?}, home_z_m={:?}, rail_min_m={}, \
             rail_max_m={}, platform_mass_kg={:?}, platform_inertia_kgm2={}, link_mass_kg={:?}, \
             link_inertia_kgm2={}, slider_mass_kg={:?}, actuator_stiffness_n_per_m={}, \
             gravity_mps2=[{:?}, {:?}, {:?}]>",
            m.name,
            g.base_radius_m,
            g.platform_radius_m,
            g.link_length_m,
            g.rail_inclination_deg,
            g.home_z_m,
            opt(g.rail_min_m),
            opt(g.rail_max_m),
            m.platform.mass_kg,
            inertia(&m.platform.inertia_kgm2),
            m.link.mass_kg,
            inertia(&m.link.inertia_kgm2),
            m.slider_mass_kg,
            opt(m.actuator_stiffness_n_per_m),
            gr.x,
            gr.y,
            gr.z
        )
    }

    /// Equal when every field is (name and description included), to the bit.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyMechanism>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    /// The hash of the mechanism file it writes (equal mechanisms write equal files).
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.inner.to_toml().hash(&mut h);
        h.finish()
    }

    /// Pickles as its mechanism file, which parses back to the same bits.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_str = slf.get_type().getattr("from_str")?;
        Ok((from_str, (slf.get().inner.to_toml(),)))
    }

    /// It is immutable: a copy is itself.
    fn __copy__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    fn __deepcopy__<'py>(slf: Bound<'py, Self>, _memo: &Bound<'py, PyAny>) -> Bound<'py, Self> {
        slf
    }
}

/// The `mech` argument: a `Mechanism`, else a TypeError that names the parameter.
fn mechanism<'a, 'py>(v: &'a Bound<'py, PyAny>) -> PyResult<&'a Bound<'py, PyMechanism>> {
    v.cast::<PyMechanism>().map_err(|_| {
        PyTypeError::new_err(format!(
            "mech must be a prsviz.Mechanism, not {}",
            args::type_name(v)
        ))
    })
}

/// The pose (α, β, z) of three real numbers; z defaults to the home height.
fn one_pose(
    mech: &Mechanism,
    alpha: &Bound<'_, PyAny>,
    beta: &Bound<'_, PyAny>,
    z: Option<&Bound<'_, PyAny>>,
) -> PyResult<Pose> {
    Ok(Pose::new(
        args::real("alpha", alpha)?,
        args::real("beta", beta)?,
        args::real_opt("z", z)?.unwrap_or(mech.geometry.home_z_m),
    ))
}

/// The shape numpy broadcasts the named shapes to, or a ValueError naming them.
fn broadcast(shapes: &[(&str, &[usize])]) -> PyResult<Vec<usize>> {
    let ndim = shapes.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    let mut out = vec![1; ndim];
    for (name, shape) in shapes {
        for (k, &n) in shape.iter().rev().enumerate() {
            let o = &mut out[ndim - 1 - k];
            if *o == 1 {
                *o = n;
            } else if n != 1 && n != *o {
                let all: Vec<String> = shapes.iter().map(|(n, s)| format!("{n} {s:?}")).collect();
                return Err(PyValueError::new_err(format!(
                    "{name}: shapes do not broadcast together ({})",
                    all.join(", ")
                )));
            }
        }
    }
    Ok(out)
}

/// One task's stretch of each float buffer and each flag buffer.
type TaskBuffers<'a> = (
    Vec<&'a mut [f64]>,
    Vec<&'a mut [bool]>,
    Vec<&'a mut [&'static str]>,
);

/// How a pose field is kept: floats, flags, or names (`limited_by`).
#[derive(Clone, Copy, PartialEq)]
enum Kept {
    Float,
    Flag,
    Name,
}

/// Poses one parallel task of `pose` analyses.
const POSE_TASK: usize = 1024;

/// Everything `prsviz pose` reports at a pose, as a dict named in the sweep CSV's vocabulary
/// (`alpha`, `ici1`, `m1`, `detJ`, ...; docs/python.md lists every key, its shape and unit), the
/// vectors and matrices as numpy arrays (`J`, `M`, `M_g` of shape (3, 3)). alpha, beta and z
/// (default: the home height) may be arrays of any shapes that broadcast: each value is then an
/// array of the broadcast shape S (a vector (*S, 3), a matrix (*S, 3, 3)), and a pose the
/// mechanism cannot take is NaN there with `reachable` False, as in `sweep`; one pose it cannot
/// take raises PoseError. With `stiffness` (N/m, one value or three) the natural modes are added.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None, stiffness=None))]
fn pose<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    z: Option<&Bound<'py, PyAny>>,
    stiffness: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    use prsviz_core::export::pose::{PoseAnalysis, PoseValue, unusable_fields};
    let m = &mech.inner;
    let stiffness = stiffness
        .filter(|k| !k.is_none())
        .map(|k| positive_per_leg("stiffness", k))
        .transpose()?;
    let with_modes = stiffness.is_some() || m.actuator_stiffness_n_per_m.is_some();
    let real = prsviz_core::model::RealLimits::of(m);
    let with_limits = real.is_some();
    let a = args::real_array("alpha", alpha)?;
    let b = args::real_array("beta", beta)?;
    let zs = match z.filter(|z| !z.is_none()) {
        Some(z) => args::real_array("z", z)?,
        None => ArrayD::from_elem(IxDyn(&[]), m.geometry.home_z_m),
    };
    let shape = broadcast(&[("alpha", a.shape()), ("beta", b.shape()), ("z", zs.shape())])?;
    if shape.is_empty() {
        // One pose: a pose it cannot take is an error that says why.
        let p = Pose::new(a[IxDyn(&[])], b[IxDyn(&[])], zs[IxDyn(&[])]);
        let report = py
            .detach(|| PoseAnalysis::at(m, p, stiffness).map(|r| r.report(m)))
            .map_err(pose_error)?;
        let out = PyDict::new(py);
        for (name, value) in report.fields() {
            match value {
                PoseValue::Number(x) => out.set_item(name, x)?,
                PoseValue::Flag(x) => out.set_item(name, x)?,
                PoseValue::Name(x) => out.set_item(name, x)?,
                PoseValue::Vector(v) => out.set_item(name, PyArray1::from_slice(py, &v))?,
                PoseValue::Flags(v) => out.set_item(name, PyArray1::from_slice(py, &v))?,
                PoseValue::Matrix(v) => out.set_item(
                    name,
                    numpy::PyArray2::from_owned_array(
                        py,
                        numpy::ndarray::Array2::from_shape_fn((3, 3), |(i, j)| v[i][j]),
                    ),
                )?,
            }
        }
        return Ok(out);
    }
    let n: usize = shape.iter().product();
    // Each field's values a pose, and whether they are floats (else flags).
    let layout = unusable_fields(Pose::new(0.0, 0.0, 0.0), with_modes, with_limits);
    let widths: Vec<(usize, Kept)> = layout
        .iter()
        .map(|(_, v)| match v {
            PoseValue::Number(_) => (1, Kept::Float),
            PoseValue::Flag(_) => (1, Kept::Flag),
            PoseValue::Name(_) => (1, Kept::Name),
            PoseValue::Vector(_) => (3, Kept::Float),
            PoseValue::Flags(_) => (3, Kept::Flag),
            PoseValue::Matrix(_) => (9, Kept::Float),
        })
        .collect();
    // Bytes a pose's results take: 8 a float, 1 a flag, a name's reference and, in Python, its
    // string (at most 12 characters: 64 bytes bounds it).
    let bytes: u64 = widths
        .iter()
        .map(|&(w, kept)| {
            w as u64
                * match kept {
                    Kept::Float => 8,
                    Kept::Flag => 1,
                    Kept::Name => 64,
                }
        })
        .sum();
    prsviz_core::limits::in_memory("pose: the broadcast alpha, beta, z", n as u64, bytes)
        .map_err(value_error)?;
    let (a, b, zs) = (
        a.broadcast(IxDyn(&shape))
            .map(|v| v.iter().copied().collect::<Vec<f64>>()),
        b.broadcast(IxDyn(&shape))
            .map(|v| v.iter().copied().collect::<Vec<f64>>()),
        zs.broadcast(IxDyn(&shape))
            .map(|v| v.iter().copied().collect::<Vec<f64>>()),
    );
    let (Some(a), Some(b), Some(zs)) = (a, b, zs) else {
        return Err(PyRuntimeError::new_err("pose: a shape failed to broadcast"));
    };
    // One buffer per field (floats or flags, `width` values a pose), split into tasks.
    let sized = |w: usize, kept: Kept, wanted: Kept| if kept == wanted { n * w } else { 0 };
    let mut floats: Vec<Vec<f64>> = widths
        .iter()
        .map(|&(w, k)| vec![0.0; sized(w, k, Kept::Float)])
        .collect();
    let mut flags: Vec<Vec<bool>> = widths
        .iter()
        .map(|&(w, k)| vec![false; sized(w, k, Kept::Flag)])
        .collect();
    let mut names: Vec<Vec<&'static str>> = widths
        .iter()
        .map(|&(w, k)| vec![""; sized(w, k, Kept::Name)])
        .collect();
    compute(py, || {
        let tasks = n.div_ceil(POSE_TASK);
        let mut per_task: Vec<TaskBuffers<'_>> = (0..tasks)
            .map(|_| (Vec::new(), Vec::new(), Vec::new()))
            .collect();
        for (&(w, _), ((fl, bl), nl)) in widths.iter().zip(
            floats
                .iter_mut()
                .zip(flags.iter_mut())
                .zip(names.iter_mut()),
        ) {
            if !fl.is_empty() {
                for (t, c) in fl.chunks_mut(POSE_TASK * w).enumerate() {
                    per_task[t].0.push(c);
                }
            }
            if !bl.is_empty() {
                for (t, c) in bl.chunks_mut(POSE_TASK * w).enumerate() {
                    per_task[t].1.push(c);
                }
            }
            if !nl.is_empty() {
                for (t, c) in nl.chunks_mut(POSE_TASK * w).enumerate() {
                    per_task[t].2.push(c);
                }
            }
        }
        use rayon::prelude::*;
        per_task
            .into_par_iter()
            .enumerate()
            .for_each(|(t, (mut fs, mut bs, mut ns))| {
                if prsviz_core::interrupt::requested() {
                    return;
                }
                for j in 0..(n - t * POSE_TASK).min(POSE_TASK) {
                    let i = t * POSE_TASK + j;
                    let p = Pose::new(a[i], b[i], zs[i]);
                    let fields = match PoseAnalysis::at(m, p, stiffness) {
                        Ok(r) => r.report_with(m, real.as_ref()).fields(),
                        Err(_) => unusable_fields(p, with_modes, with_limits),
                    };
                    let (mut kf, mut kb, mut kn) = (0, 0, 0);
                    for (_, v) in fields {
                        match v {
                            PoseValue::Number(x) => {
                                fs[kf][j] = x;
                                kf += 1;
                            }
                            PoseValue::Vector(v) => {
                                fs[kf][3 * j..3 * j + 3].copy_from_slice(&v);
                                kf += 1;
                            }
                            PoseValue::Matrix(v) => {
                                for (r, row) in v.iter().enumerate() {
                                    fs[kf][9 * j + 3 * r..9 * j + 3 * r + 3].copy_from_slice(row);
                                }
                                kf += 1;
                            }
                            PoseValue::Flag(x) => {
                                bs[kb][j] = x;
                                kb += 1;
                            }
                            PoseValue::Name(x) => {
                                ns[kn][j] = x;
                                kn += 1;
                            }
                            PoseValue::Flags(v) => {
                                bs[kb][3 * j..3 * j + 3].copy_from_slice(&v);
                                kb += 1;
                            }
                        }
                    }
                }
            });
    })?;
    let out = PyDict::new(py);
    for ((((name, value), fl), bl), nl) in layout.iter().zip(floats).zip(flags).zip(names) {
        let mut dims = shape.clone();
        match value {
            PoseValue::Vector(_) | PoseValue::Flags(_) => dims.push(3),
            PoseValue::Matrix(_) => dims.extend([3, 3]),
            _ => {}
        }
        if matches!(value, PoseValue::Name(_)) {
            // A NumPy array of str, shaped like the grid.
            let list = pyo3::types::PyList::new(py, nl)?;
            let array = py.import("numpy")?.call_method1("array", (list,))?;
            out.set_item(
                name,
                array.call_method1("reshape", (pyo3::types::PyTuple::new(py, &dims)?,))?,
            )?;
            continue;
        }
        let dims = IxDyn(&dims);
        if matches!(value, PoseValue::Flag(_) | PoseValue::Flags(_)) {
            out.set_item(name, shaped(dims, bl)?.into_pyarray(py))?;
        } else {
            out.set_item(name, shaped(dims, fl)?.into_pyarray(py))?;
        }
    }
    Ok(out)
}

fn shaped<T>(dims: IxDyn, v: Vec<T>) -> PyResult<ArrayD<T>> {
    ArrayD::from_shape_vec(dims, v).map_err(|e| PyRuntimeError::new_err(format!("a result: {e}")))
}

/// One positive, finite number for every leg, or three.
fn positive_per_leg(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let k = args::per_leg(name, v)?;
    if k.iter().all(|x| *x > 0.0) {
        Ok(k)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: every value must be positive, got {k:?}"
        )))
    }
}

/// A trajectory: a `pathlib.Path` (or any `os.PathLike`) is a file; a `str` with a newline is
/// TOML text; any other `str` is a built-in's name, else a file's path when a file of that name
/// exists or it looks like one (a `/`, or `.toml` at its end), else an unknown name (ValueError).
/// A path is never read as TOML text, whatever its name.
fn resolve_trajectory(spec: &Bound<'_, PyAny>) -> PyResult<TrajectoryFile> {
    let from_file =
        |path: PathBuf| TrajectoryFile::from_file(&path).map_err(|e| file_error(&path, e));
    if args::is_path_like(spec) {
        return from_file(args::path("trajectory", spec)?);
    }
    let text = args::text("trajectory", spec).map_err(|_| {
        PyTypeError::new_err(
            "trajectory must be a built-in's name, a path (str or pathlib.Path) or TOML text",
        )
    })?;
    if text.contains('\n') {
        return TrajectoryFile::from_toml_str(&text, "the trajectory text").map_err(value_error);
    }
    if let Ok(b) = trajectory::builtin(&text) {
        return Ok(b.clone());
    }
    let path = PathBuf::from(&text);
    if path.exists() || text.contains('/') || text.ends_with(".toml") {
        return from_file(path);
    }
    let hint = if text.contains('=') {
        " (TOML text needs a newline: end it with \"\\n\")"
    } else {
        ""
    };
    Err(PyValueError::new_err(format!(
        "trajectory {text:?}: no built-in of that name ({}) and no such file{hint}",
        trajectory::builtin_names()
    )))
}

/// The `export` columns of `samples` samples of a trajectory over [0, duration] (default: the
/// file's `samples`, else 301), each a float64 array.
#[pyfunction]
#[pyo3(signature = (mech, trajectory, samples=None))]
fn export<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    trajectory: &Bound<'py, PyAny>,
    samples: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let traj = resolve_trajectory(trajectory)?;
    let samples = prsviz_core::limits::check(
        "samples",
        args::count_opt("samples", samples)?.unwrap_or(traj.samples_or_default()),
        prsviz_core::limits::MAX_EXPORT_ROWS,
    )
    .map_err(value_error)? as usize;
    if samples == 0 {
        return Err(PyValueError::new_err("samples must be at least 1"));
    }
    let m = &mech.inner;
    let (warnings, rows): (Vec<String>, Vec<ExportRecord>) = compute(py, || {
        let warnings = trajectory::check::validate(m, &traj, samples)?;
        anyhow::Ok((warnings, prsviz_core::export::records(m, &traj, samples)?))
    })?
    .map_err(pose_error)?;
    warn_all(py, &warnings)?;
    let out = columns(
        py,
        prsviz_core::export::EXPORT_COLUMNS,
        rows.iter().map(ExportRecord::values),
    )?;
    // A built machine's limits (docs/real-machine.md): the sweep's limits' columns, the angles
    // and clearance float64 (NaN where not checked), `limited_by` an array of str.
    if rows.first().is_some_and(|r| r.limits.is_some()) {
        let limits: Vec<_> = rows.iter().filter_map(|r| r.limits).collect();
        for (k, name) in prsviz_core::sweep::SWEEP_LIMIT_FLOAT_COLUMNS
            .iter()
            .enumerate()
        {
            let v: Vec<f64> = limits
                .iter()
                .map(|l| l.floats()[k].unwrap_or(f64::NAN))
                .collect();
            out.set_item(*name, PyArray1::from_vec(py, v))?;
        }
        let names = pyo3::types::PyList::new(py, limits.iter().map(|l| l.limited_by))?;
        out.set_item(
            "limited_by",
            py.import("numpy")?.call_method1("array", (names,))?,
        )?;
    }
    Ok(out)
}

/// A measured run's arrays, copied out of numpy and their shapes checked: `t` (N,), `h` (N, 3),
/// and optionally `tau`, `href` (N, 3). [`RunArrays::into_run`] makes the run of them without
/// the GIL, inside the interruptible computation (400 000 samples take a second here).
struct RunArrays {
    times: ArrayD<f64>,
    h: ArrayD<f64>,
    tau: Option<ArrayD<f64>>,
    href: Option<ArrayD<f64>>,
}

fn measured_arrays(
    t: &Bound<'_, PyAny>,
    h: &Bound<'_, PyAny>,
    tau: Option<&Bound<'_, PyAny>>,
    href: Option<&Bound<'_, PyAny>>,
) -> PyResult<RunArrays> {
    let times = args::real_array("t", t)?;
    if times.ndim() != 1 {
        return Err(PyValueError::new_err(format!(
            "t must be one-dimensional (N,), got shape {:?}",
            times.shape()
        )));
    }
    let n = times.len();
    prsviz_core::limits::check(
        "t's samples",
        n as u64,
        prsviz_core::measured::MAX_RUN_SAMPLES,
    )
    .map_err(value_error)?;
    let legs = |name: &str, v: &Bound<'_, PyAny>| -> PyResult<ArrayD<f64>> {
        let a = args::real_array(name, v)?;
        if a.shape() != [n, 3] {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape ({n}, 3) (a row of three legs per time in t), got {:?}",
                a.shape()
            )));
        }
        Ok(a)
    };
    let tau = tau.filter(|v| !v.is_none());
    let href = href.filter(|v| !v.is_none());
    Ok(RunArrays {
        times,
        h: legs("h", h)?,
        tau: tau.map(|v| legs("tau", v)).transpose()?,
        href: href.map(|v| legs("href", v)).transpose()?,
    })
}

impl RunArrays {
    fn into_run(
        self,
        mech: &Mechanism,
    ) -> Result<prsviz_core::measured::MeasuredRun, prsviz_core::measured::RunError> {
        // Row-major (N, 3) as one slice: a copy at memory speed, even in the dev profile.
        let legs = |a: &ArrayD<f64>| -> Vec<nalgebra::Vector3<f64>> {
            let a = a.as_standard_layout();
            a.as_slice()
                .unwrap_or_default()
                .chunks_exact(3)
                .map(nalgebra::Vector3::from_column_slice)
                .collect()
        };
        prsviz_core::measured::MeasuredRun::from_arrays(
            "sample",
            self.times.iter().copied().collect(),
            legs(&self.h),
            self.tau.as_ref().map(legs),
            self.href.as_ref().map(legs),
            mech,
        )
    }
}

/// The smoothing of `window` (s) and `degree`.
fn smoothing(
    window: Option<&Bound<'_, PyAny>>,
    degree: Option<&Bound<'_, PyAny>>,
) -> PyResult<prsviz_core::measured::replay::ReplayOptions> {
    let smoothing = prsviz_core::measured::smooth::LocalPolynomial {
        window_secs: args::real_opt("window", window)?,
        degree: args::count_opt("degree", degree)?.unwrap_or(3) as usize,
    };
    smoothing
        .validate()
        .map_err(|e| PyValueError::new_err(format!("window/degree: {e}")))?;
    Ok(prsviz_core::measured::replay::ReplayOptions {
        smoothing,
        ..Default::default()
    })
}

/// A measured run replayed on the model, as `prsviz replay` writes it: a dict of float64
/// arrays named by its CSV header (docs/measured-data.md).
#[pyfunction]
#[pyo3(signature = (mech, t, h, *, tau=None, href=None, window=None, degree=None),
    text_signature = "(mech, t, h, *, tau=None, href=None, window=None, degree=3)")]
#[allow(clippy::too_many_arguments)]
fn replay<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    h: &Bound<'py, PyAny>,
    tau: Option<&Bound<'py, PyAny>>,
    href: Option<&Bound<'py, PyAny>>,
    window: Option<&Bound<'py, PyAny>>,
    degree: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let m = &mech.get().inner;
    let options = smoothing(window, degree)?;
    let arrays = measured_arrays(t, h, tau, href)?;
    let replayed = compute(py, || -> anyhow::Result<_> {
        let run = arrays.into_run(m)?;
        Ok(prsviz_core::measured::replay::replay(m, &run, &options)?)
    })?
    .map_err(value_error)?;
    let header = replayed.header();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(replayed.rows.len()); header.len()];
    for row in &replayed.rows {
        for (c, v) in cols
            .iter_mut()
            .zip(prsviz_core::measured::replay::Replay::values(row))
        {
            c.push(v);
        }
    }
    let out = PyDict::new(py);
    for (name, values) in header.iter().zip(cols) {
        out.set_item(name, PyArray1::from_vec(py, values))?;
    }
    Ok(out)
}

/// The robot's masses, inertias and friction identified from a run with forces, starting
/// from `mech`: the identified Mechanism and the report `prsviz identify --json` prints.
#[pyfunction]
#[pyo3(signature = (mech, t, h, tau, *, window=None, degree=None, t_from=None, t_to=None),
    text_signature = "(mech, t, h, tau, *, window=None, degree=3, t_from=None, t_to=None)")]
#[allow(clippy::too_many_arguments)]
fn identify<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    h: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    window: Option<&Bound<'py, PyAny>>,
    degree: Option<&Bound<'py, PyAny>>,
    t_from: Option<&Bound<'py, PyAny>>,
    t_to: Option<&Bound<'py, PyAny>>,
) -> PyResult<(PyMechanism, Bound<'py, PyAny>)> {
    let mech = mechanism(mech)?;
    let m = &mech.get().inner;
    let options = smoothing(window, degree)?;
    let time = |name: &str, v: Option<&Bound<'py, PyAny>>| -> PyResult<Option<f64>> {
        let Some(v) = v.filter(|v| !v.is_none()) else {
            return Ok(None);
        };
        let x: f64 = v.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "identify(): {name} must be a number of seconds"
            ))
        })?;
        if !x.is_finite() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "identify(): {name} must be finite, got {x}"
            )));
        }
        Ok(Some(x))
    };
    let (from_secs, to_secs) = (time("t_from", t_from)?, time("t_to", t_to)?);
    if let (Some(f), Some(t)) = (from_secs, to_secs)
        && f >= t
    {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "identify(): t_from = {} must be before t_to = {}",
            prsviz_core::human::Num(f),
            prsviz_core::human::Num(t)
        )));
    }
    let id_options = prsviz_core::measured::identify::IdentifyOptions {
        from_secs,
        to_secs,
        ..Default::default()
    };
    let arrays = measured_arrays(t, h, Some(tau), None)?;
    let id = compute(py, || -> anyhow::Result<_> {
        let run = arrays.into_run(m)?;
        let replayed = prsviz_core::measured::replay::replay(m, &run, &options)?;
        Ok(prsviz_core::measured::identify::identify(
            m,
            &replayed,
            &id_options,
        )?)
    })?
    .map_err(value_error)?;
    let report = serde_json::to_string(&id.report()).map_err(value_error)?;
    let report = py.import("json")?.call_method1("loads", (report,))?;
    let mut inner = id.mechanism;
    inner.name = format!("{} (identified)", m.name);
    Ok((PyMechanism { inner }, report))
}

/// Rows of N values as a dict of N float64 arrays, named by the CSV header `names`.
fn columns<'py, const N: usize>(
    py: Python<'py>,
    names: &str,
    rows: impl ExactSizeIterator<Item = [f64; N]>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut columns: Vec<Vec<f64>> = (0..N).map(|_| Vec::with_capacity(rows.len())).collect();
    for row in rows {
        for (column, v) in columns.iter_mut().zip(row) {
            column.push(v);
        }
    }
    let out = PyDict::new(py);
    for (name, v) in names.split(',').zip(columns) {
        out.set_item(name, PyArray1::from_vec(py, v))?;
    }
    Ok(out)
}

/// A set-point step: the command line's `LEG=DH@T[~RISE]` text (`"1=2mm@0.05"`), or a sequence
/// `(leg, delta_m, at_s)` or `(leg, delta_m, at_s, rise_s)` with the leg 1, 2 or 3.
fn setpoint_step(v: &Bound<'_, PyAny>) -> PyResult<SetpointStep> {
    if let Ok(text) = v.cast::<pyo3::types::PyString>() {
        return text
            .extract::<String>()?
            .parse()
            .map_err(|e: String| PyValueError::new_err(format!("steps: {e}")));
    }
    let items = args::sequence("a step", v)?;
    let (leg, delta, at, rise) = match items.as_slice() {
        [leg, delta, at] => (leg, delta, at, None),
        [leg, delta, at, rise] => (leg, delta, at, Some(rise)),
        _ => {
            return Err(PyValueError::new_err(
                "steps: a step is `LEG=DH@T[~RISE]` text such as \"1=2mm@0.05\", or \
                 (leg, delta_m, at_s) or (leg, delta_m, at_s, rise_s)",
            ));
        }
    };
    let leg = args::count("a step's leg", leg)?;
    if !(1..=3).contains(&leg) {
        return Err(PyValueError::new_err(format!(
            "steps: a step's leg must be 1, 2 or 3, got {leg}"
        )));
    }
    // The remaining checks (not negative, within the run) are the library's.
    Ok(SetpointStep {
        leg: (leg - 1) as usize,
        delta_m: args::real("a step's delta_m", delta)?,
        at_secs: args::real("a step's at_s", at)?,
        rise_secs: rise
            .map(|r| args::real("a step's rise_s", r))
            .transpose()?
            .unwrap_or(0.0),
    })
}

/// The forward simulation, as `prsviz simulate` runs it: a trajectory tracked open loop (the
/// default) or by PD control, or a held pose (without a trajectory, with `control="pd"` or
/// `"none"`). Returns the `simulate` CSV's columns, each a float64 array; a run that stops early
/// raises `SimulationStopped`, whose `columns` hold the rows before the stop.
#[pyfunction]
#[pyo3(signature = (mech, trajectory=None, *, alpha=None, beta=None, z=None, control=None,
    kp=None, kd=None, feedforward=None, steps=None, duration=None, samples=None,
    wrench=None, controller=None),
    text_signature = "(mech, trajectory=None, *, alpha=0.0, beta=0.0, z=None, control=None, \
    kp=None, kd=None, feedforward='reference', steps=None, duration=None, samples=None, \
    wrench=None, controller=None)")]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    trajectory: Option<&Bound<'py, PyAny>>,
    alpha: Option<&Bound<'py, PyAny>>,
    beta: Option<&Bound<'py, PyAny>>,
    z: Option<&Bound<'py, PyAny>>,
    control: Option<&Bound<'py, PyAny>>,
    kp: Option<&Bound<'py, PyAny>>,
    kd: Option<&Bound<'py, PyAny>>,
    feedforward: Option<&Bound<'py, PyAny>>,
    steps: Option<&Bound<'py, PyAny>>,
    duration: Option<&Bound<'py, PyAny>>,
    samples: Option<&Bound<'py, PyAny>>,
    wrench: Option<&Bound<'py, PyAny>>,
    controller: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let given = |v: Option<&Bound<'py, PyAny>>| v.filter(|v| !v.is_none()).cloned();
    let m = &mech.inner;
    let trajectory = given(trajectory)
        .map(|t| resolve_trajectory(&t))
        .transpose()?;
    let pose = Pose::new(
        args::real_opt("alpha", alpha)?.unwrap_or(0.0),
        args::real_opt("beta", beta)?.unwrap_or(0.0),
        args::real_opt("z", z)?.unwrap_or(m.geometry.home_z_m),
    );
    let control = given(control)
        .map(|c| named::<ControlKind>("control", &c))
        .transpose()?;
    let feedforward = given(feedforward)
        .map(|f| named::<FeedforwardKind>("feedforward", &f))
        .transpose()?
        .unwrap_or(FeedforwardKind::Reference);
    let steps = match given(steps) {
        None => Vec::new(),
        Some(s) => args::sequence("steps", &s)?
            .iter()
            .map(setpoint_step)
            .collect::<PyResult<_>>()?,
    };
    let request = SimulateRequest {
        trajectory,
        pose,
        control,
        kp_n_per_m: given(kp).map(|k| args::per_leg("kp", &k)).transpose()?,
        kd_ns_per_m: given(kd).map(|k| args::per_leg("kd", &k)).transpose()?,
        feedforward,
        steps,
        duration_secs: args::real_opt("duration", duration)?,
        samples: args::count_opt("samples", samples)?,
        wrench: given(wrench)
            .map(|w| args::reals::<6>("wrench", &w))
            .transpose()?
            .map(|w| Wrench {
                force_n: nalgebra::Vector3::new(w[0], w[1], w[2]),
                moment_nm: nalgebra::Vector3::new(w[3], w[4], w[5]),
            }),
        controller: match given(controller) {
            Some(c) => Some(
                c.cast::<PyMechanism>()
                    .map_err(|_| {
                        PyTypeError::new_err(format!(
                            "controller must be a prsviz.Mechanism, not {}",
                            args::type_name(&c)
                        ))
                    })?
                    .get()
                    .inner
                    .clone(),
            ),
            None => None,
        },
    };
    // The plan checks the trajectory densely (up to 10⁷ samples): inside the computation, so
    // that Ctrl-C stops it too. A held pose the mechanism cannot take, or a trajectory it
    // cannot follow, is a PoseError; anything else a ValueError.
    let planned = compute(py, || {
        SimulationPlan::new(m.clone(), request, Spelling::Parameters)
            .map(|plan| (plan.warnings().to_vec(), plan.run()))
    })?;
    let (warnings, outcome) = planned.map_err(|e| {
        if e.downcast_ref::<AnalysisError>().is_some()
            || matches!(
                e.downcast_ref::<ValidateError>(),
                Some(ValidateError::Unusable(_))
            )
        {
            pose_error(e)
        } else {
            value_error(e)
        }
    })?;
    warn_all(py, &warnings)?;
    let outcome = outcome.map_err(pose_error)?;
    let out = columns(
        py,
        prsviz_core::export::SIMULATION_COLUMNS,
        outcome.records.iter().map(SimulationRecord::values),
    )?;
    // A drive force limit (docs/real-machine.md): whether each drive was saturated, bool.
    if mech.inner.drives.force_max_n.is_some() {
        for (k, name) in prsviz_core::export::SATURATION_COLUMNS
            .split(',')
            .enumerate()
        {
            let v: Vec<bool> = outcome
                .records
                .iter()
                .map(|r| r.saturation.is_some_and(|s| s.flags()[k]))
                .collect();
            out.set_item(name, PyArray1::from_vec(py, v))?;
        }
    }
    match outcome.stop_message("are this exception's `columns`") {
        None => Ok(out),
        Some(text) => {
            let err = SimulationStopped::new_err(text);
            err.value(py).setattr("columns", out)?;
            Err(err)
        }
    }
}

/// The gains and step of `crosstalk` and `crosstalk_map`: K_p and K_d per slider (default
/// 2000 N/m and 4 N·s/m, `prsviz crosstalk`'s), the step in metres (default 1 mm).
fn crosstalk_loop(
    kp: Option<&Bound<'_, PyAny>>,
    kd: Option<&Bound<'_, PyAny>>,
    step: Option<&Bound<'_, PyAny>>,
) -> PyResult<(prsviz_core::simulate::PdGains, f64)> {
    use prsviz_core::limits::physical;
    fn given<'py>(v: Option<&Bound<'py, PyAny>>) -> Option<Bound<'py, PyAny>> {
        v.filter(|v| !v.is_none()).cloned()
    }
    let kp = given(kp)
        .map(|k| args::per_leg("kp", &k))
        .transpose()?
        .unwrap_or([2000.0; 3]);
    let kd = given(kd)
        .map(|k| args::per_leg("kd", &k))
        .transpose()?
        .unwrap_or([4.0; 3]);
    prsviz_core::simulate::plan::check_gains("kp", Some(kp), physical::MAX_STIFFNESS_N_PER_M)
        .map_err(value_error)?;
    prsviz_core::simulate::plan::check_gains("kd", Some(kd), physical::MAX_DAMPING_NS_PER_M)
        .map_err(value_error)?;
    let step_m = args::real_opt("step", step)?.unwrap_or(1e-3);
    if !(step_m.is_finite() && step_m != 0.0 && step_m.abs() <= physical::MAX_LENGTH_M) {
        return Err(PyValueError::new_err(format!(
            "step must be a finite travel, not zero, within ±{} m, got {}",
            prsviz_core::human::Num(physical::MAX_LENGTH_M),
            prsviz_core::human::Num(step_m)
        )));
    }
    Ok((
        prsviz_core::simulate::PdGains {
            kp_n_per_m: kp,
            kd_ns_per_m: kd,
        },
        step_m,
    ))
}

/// A crosstalk error as Python sees it: a pose the mechanism cannot take (or a run that leaves
/// its workspace) is a PoseError; a loop that does not settle a ValueError naming kp and kd.
fn crosstalk_error(e: prsviz_core::crosstalk::CrosstalkError) -> PyErr {
    use prsviz_core::crosstalk::CrosstalkError as E;
    match e {
        E::Unstable { .. } | E::TooSlow { .. } | E::TooStiff { .. } => {
            PyValueError::new_err(format!("kp, kd: {e}"))
        }
        E::Step { .. } => PyValueError::new_err(format!("step: {e}")),
        other => pose_error(other),
    }
}

/// (3, 3) float64.
fn matrix_array<'py>(py: Python<'py>, m: &[[f64; 3]; 3]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    Ok(shaped(IxDyn(&[3, 3]), flat)?.into_pyarray(py).into_any())
}

/// The crosstalk matrix at a pose held by slider PD, as `prsviz crosstalk --json` prints it
/// (docs/crosstalk.md): each leg's set-point stepped by `step` (m) in turn; `nonlinear_m` from
/// the simulation and `linear_m` from the linearised loop, (3, 3) with row i the stepped leg;
/// `ici`, `delta` (3,), `kappa` (3, 3), `poles_per_s` (6, 2) arrays; `pose` and `gains` dicts;
/// `step_m`, `rise_secs`, `duration_secs`, `decay_fraction` floats. `rise_time` (s) moves each
/// set-point along the minimum-jerk profile instead of stepping it.
#[pyfunction]
#[pyo3(signature = (mech, alpha=None, beta=None, z=None, *, kp=None, kd=None, step=None,
    rise_time=None, control=None, controller=None),
    text_signature = "(mech, alpha=0.0, beta=0.0, z=None, *, kp=2000.0, kd=4.0, step=0.001, \
    rise_time=0.0, control='pd', controller=None)")]
#[allow(clippy::too_many_arguments)]
fn crosstalk<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    alpha: Option<&Bound<'py, PyAny>>,
    beta: Option<&Bound<'py, PyAny>>,
    z: Option<&Bound<'py, PyAny>>,
    kp: Option<&Bound<'py, PyAny>>,
    kd: Option<&Bound<'py, PyAny>>,
    step: Option<&Bound<'py, PyAny>>,
    rise_time: Option<&Bound<'py, PyAny>>,
    control: Option<&Bound<'py, PyAny>>,
    controller: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let m = &mech.inner;
    let pose = Pose::new(
        args::real_opt("alpha", alpha)?.unwrap_or(0.0),
        args::real_opt("beta", beta)?.unwrap_or(0.0),
        args::real_opt("z", z)?.unwrap_or(m.geometry.home_z_m),
    );
    let (gains, step_m) = crosstalk_loop(kp, kd, step)?;
    let kind = control
        .filter(|c| !c.is_none())
        .map(|c| named::<ControlKind>("control", c))
        .transpose()?
        .unwrap_or(ControlKind::Pd);
    let model = match controller.filter(|c| !c.is_none()) {
        Some(c) => Some(
            c.cast::<PyMechanism>()
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "controller must be a prsviz.Mechanism, not {}",
                        args::type_name(c)
                    ))
                })?
                .get()
                .inner
                .clone(),
        ),
        None => None,
    };
    let controller =
        prsviz_core::crosstalk::Controller::resolve(kind, m, model, Spelling::Parameters)
            .map_err(value_error)?;
    let settings = prsviz_core::crosstalk::CrosstalkSettings::default();
    let rise_secs = args::real_opt("rise_time", rise_time)?.unwrap_or(0.0);
    if !(rise_secs.is_finite() && (0.0..=settings.max_duration_secs).contains(&rise_secs)) {
        return Err(PyValueError::new_err(format!(
            "rise_time must be from 0 to {} s, got {}",
            prsviz_core::human::Num(settings.max_duration_secs),
            prsviz_core::human::Num(rise_secs)
        )));
    }
    let settings = settings.with_rise(rise_secs);
    let r = compute(py, || {
        prsviz_core::crosstalk::CrosstalkReport::at(m, pose, &controller, &gains, step_m, &settings)
    })?
    .map_err(crosstalk_error)?;
    let out = PyDict::new(py);
    out.set_item("nonlinear_m", matrix_array(py, &r.nonlinear_m)?)?;
    out.set_item("linear_m", matrix_array(py, &r.linear_m)?)?;
    out.set_item("kappa", matrix_array(py, &r.kappa)?)?;
    out.set_item("ici", r.ici.to_vec().into_pyarray(py))?;
    out.set_item("delta", r.delta.to_vec().into_pyarray(py))?;
    let poles: Vec<f64> = r.poles_per_s.iter().flatten().copied().collect();
    out.set_item(
        "poles_per_s",
        shaped(IxDyn(&[6, 2]), poles)?.into_pyarray(py),
    )?;
    let p = PyDict::new(py);
    p.set_item("alpha_rad", r.pose.alpha_rad)?;
    p.set_item("beta_rad", r.pose.beta_rad)?;
    p.set_item("z_m", r.pose.z_m)?;
    out.set_item("pose", p)?;
    let g = PyDict::new(py);
    g.set_item("kp_n_per_m", r.gains.kp_n_per_m.to_vec().into_pyarray(py))?;
    g.set_item("kd_ns_per_m", r.gains.kd_ns_per_m.to_vec().into_pyarray(py))?;
    out.set_item("gains", g)?;
    out.set_item("step_m", r.step_m)?;
    out.set_item("rise_secs", r.rise_secs)?;
    out.set_item("control", r.control)?;
    out.set_item("controller_mechanism", r.controller_mechanism.clone())?;
    let p = PyDict::new(py);
    p.set_item("alpha_rad", r.start_pose.alpha_rad)?;
    p.set_item("beta_rad", r.start_pose.beta_rad)?;
    p.set_item("z_m", r.start_pose.z_m)?;
    out.set_item("start_pose", p)?;
    out.set_item("duration_secs", r.duration_secs)?;
    out.set_item("decay_fraction", r.decay_fraction)?;
    Ok(out)
}

/// Bytes a crosstalk map cell returns: five float64 columns and X (9 float64).
const CROSSTALK_CELL_BYTES: u64 = (5 + 9) * 8;

/// The linearised crosstalk over the grid alpha × beta at height z (each of alpha and beta a
/// float or a 1-D array; z one float, default home): arrays shaped as the grid (as `sweep`'s),
/// `crosstalk_max_m` (the largest off-diagonal X), `crosstalk_mean_m`, `kappa_max`, `ici_max`,
/// `detJ`, and `linear_m` (*grid, 3, 3); NaN where the pose cannot be reached, J is singular or
/// the loop does not settle. Computed in Rust in parallel.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None, *, kp=None, kd=None, step=None),
    text_signature = "(mech, alpha, beta, z=None, *, kp=2000.0, kd=4.0, step=0.001)")]
#[allow(clippy::too_many_arguments)]
fn crosstalk_map<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    z: Option<&Bound<'py, PyAny>>,
    kp: Option<&Bound<'py, PyAny>>,
    kd: Option<&Bound<'py, PyAny>>,
    step: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let m = &mech.inner;
    let (alphas, alpha_scalar) = values(alpha, "alpha")?;
    let (betas, beta_scalar) = values(beta, "beta")?;
    let z_m = args::real_opt("z", z)?.unwrap_or(m.geometry.home_z_m);
    let (gains, step_m) = crosstalk_loop(kp, kd, step)?;
    prsviz_core::limits::in_memory(
        "crosstalk_map: alpha × beta",
        alphas.len() as u64 * betas.len() as u64,
        CROSSTALK_CELL_BYTES,
    )
    .map_err(value_error)?;
    let cells = compute(py, || {
        prsviz_core::crosstalk::map::linear_map(
            m,
            &alphas,
            &betas,
            z_m,
            &gains,
            step_m,
            &prsviz_core::crosstalk::CrosstalkSettings::default(),
        )
    })?
    .map_err(crosstalk_error)?;
    let shape: Vec<usize> = [(alphas.len(), alpha_scalar), (betas.len(), beta_scalar)]
        .into_iter()
        .filter(|(_, scalar)| !scalar)
        .map(|(n, _)| n)
        .collect();
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let out = PyDict::new(py);
    type Column<'a> = (
        &'a str,
        &'a dyn Fn(&prsviz_core::crosstalk::map::MapCell) -> f64,
    );
    let columns: [Column; 5] = [
        ("crosstalk_max_m", &|c| nan(c.largest_m())),
        ("crosstalk_mean_m", &|c| nan(c.mean_m())),
        ("kappa_max", &|c| nan(c.kappa_max)),
        ("ici_max", &|c| nan(c.ici_max)),
        ("detJ", &|c| nan(c.det_j)),
    ];
    for (name, f) in columns {
        let v: Vec<f64> = cells.iter().map(f).collect();
        out.set_item(name, shaped(IxDyn(&shape), v)?.into_pyarray(py))?;
    }
    let x: Vec<f64> = cells
        .iter()
        .flat_map(|c| match c.linear_m {
            Some(x) => std::array::from_fn::<f64, 9, _>(|k| x[(k / 3, k % 3)]),
            None => [f64::NAN; 9],
        })
        .collect();
    let mut dims = shape;
    dims.extend([3, 3]);
    out.set_item("linear_m", shaped(IxDyn(&dims), x)?.into_pyarray(py))?;
    Ok(out)
}

/// A self-contained HTML page (`prsviz html`): its text, saved by `save`, shown inline in a
/// notebook by `_repr_html_` (in an iframe, so its scripts are its own).
#[pyclass(name = "Page", module = "prsviz", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyPage {
    text: String,
    title: String,
}

#[pymethods]
impl PyPage {
    /// The page's HTML text.
    #[getter]
    fn html(&self) -> String {
        self.text.clone()
    }

    /// Its size in bytes.
    fn __len__(&self) -> usize {
        self.text.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<prsviz.Page {:?}, {:.2} MB>",
            self.title,
            self.text.len() as f64 / 1e6
        )
    }

    /// Writes the page to `path` (whole, or not at all).
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = args::path("path", path)?;
        prsviz_core::output::write_atomically(&path, |w| Ok(w.write_all(self.text.as_bytes())?))
            .map_err(|e| write_error(&path, e))
    }

    /// The page in an iframe (`srcdoc`), for Jupyter and other notebooks.
    fn _repr_html_(&self) -> String {
        iframe(&self.text, &self.title)
    }
}

/// The page in a sandboxed iframe: its scripts run in the frame, apart from the notebook's.
fn iframe(page: &str, title: &str) -> String {
    let escaped = page.replace('&', "&amp;").replace('"', "&quot;");
    format!(
        "<iframe title=\"{}\" sandbox=\"allow-scripts\" style=\"width: 100%; height: 980px; \
         border: 0\" srcdoc=\"{escaped}\"></iframe>",
        prsviz_render::html::html_text(title)
    )
}

/// The page of `trajectory` on `mech` (as `prsviz html`): `samples` over [0, duration]
/// (default: the file's `samples`, else 301), a `ghost` design, the 3D view's `size`.
#[pyfunction]
#[pyo3(signature = (mech, trajectory, samples=None, ghost=None, size=None))]
fn html(
    py: Python<'_>,
    mech: &Bound<'_, PyAny>,
    trajectory: &Bound<'_, PyAny>,
    samples: Option<&Bound<'_, PyAny>>,
    ghost: Option<&Bound<'_, PyAny>>,
    size: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyPage> {
    let mech = mechanism(mech)?.get().inner.clone();
    let traj = resolve_trajectory(trajectory)?;
    let max = prsviz_render::html::MAX_PAGE_SAMPLES as u64;
    let samples =
        args::count_opt("samples", samples)?.unwrap_or(traj.samples_or_default().min(max));
    if !(2..=max).contains(&samples) {
        return Err(PyValueError::new_err(format!(
            "samples must be 2 to {max}, got {samples}"
        )));
    }
    let ghost = match ghost {
        Some(g) if !g.is_none() => {
            let g = g.cast::<PyMechanism>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "ghost must be a prsviz.Mechanism or None, not {}",
                    args::type_name(g)
                ))
            })?;
            Some(std::sync::Arc::new(g.get().inner.clone()))
        }
        _ => None,
    };
    let [width, height] = match size {
        Some(s) if !s.is_none() => {
            let [w, h] = args::reals::<2>("size", s)?;
            // The command line's range (`html --size`): one range for both.
            let (lo, hi) = (
                f64::from(prsviz_core::limits::MIN_IMAGE_SIDE),
                f64::from(prsviz_core::limits::MAX_IMAGE_SIDE),
            );
            if !(w.fract() == 0.0
                && h.fract() == 0.0
                && (lo..=hi).contains(&w)
                && (lo..=hi).contains(&h))
            {
                return Err(PyValueError::new_err(format!(
                    "size ({}, {}): each side must be a whole number of pixels, {lo} to {hi}",
                    prsviz_core::human::Num(w),
                    prsviz_core::human::Num(h)
                )));
            }
            [w as u32, h as u32]
        }
        _ => [800, 500],
    };
    let options = prsviz_render::html::PageOptions {
        samples: samples as usize,
        width,
        height,
        ghost,
        ..Default::default()
    };
    let (warnings, text) = compute(py, || {
        let warnings = trajectory::check::validate(&mech, &traj, samples as usize)?;
        anyhow::Ok((warnings, prsviz_render::html::page(&mech, &traj, &options)?))
    })?
    .map_err(pose_error)?;
    warn_all(py, &warnings)?;
    Ok(PyPage {
        text,
        title: format!("{} on {}", traj.name(), mech.name),
    })
}

/// The mechanism as a MuJoCo model (MJCF text), as `prsviz mjcf` writes it: load it with
/// `mujoco.MjModel.from_xml_string`. `timestep` is the model's integrator step (s).
#[pyfunction]
#[pyo3(signature = (mech, timestep=None), text_signature = "(mech, timestep=0.0001)")]
fn mjcf(mech: &Bound<'_, PyAny>, timestep: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let timestep = args::real_opt("timestep", timestep)?.unwrap_or(1e-4);
    let (lo, hi) = prsviz_core::limits::physical::TIMESTEP_RANGE_S;
    prsviz_core::limits::within("timestep", timestep, lo, hi, "s")
        .map_err(PyValueError::new_err)?;
    prsviz_core::mjcf::model_text(&mech.inner, timestep).map_err(pose_error)
}

/// One of a closed set of names (`control`, `feedforward`): a ValueError lists the names.
fn named<T: Choice>(parameter: &str, name: &Bound<'_, PyAny>) -> PyResult<T> {
    let name = args::text(parameter, name)?;
    T::from_name(&name).ok_or_else(|| {
        let names: Vec<String> = T::ALL.iter().map(|c| format!("{:?}", c.name())).collect();
        PyValueError::new_err(format!(
            "{parameter} must be one of {}, got {name:?}",
            names.join(", ")
        ))
    })
}

/// The library's warnings (a trajectory near a singularity, or where some M_i ≤ 0) as Python
/// warnings of category `prsviz.TrajectoryWarning`, which `warnings.filterwarnings` can silence or
/// turn into errors.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<TrajectoryWarning>();
    for w in warnings {
        let text =
            std::ffi::CString::new(w.as_str()).map_err(|e| PyValueError::new_err(e.to_string()))?;
        PyErr::warn(py, &category, &text, 1)?;
    }
    Ok(())
}

/// The values of a grid axis (a real number or a 1-D array), and whether it was one number
/// (whose axis the result drops).
fn values(v: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    // A tuple is a range (start, stop, count) where a parameter takes one (design_indices):
    // here, where values are taken, it would read as three values, so it is refused.
    if v.is_instance_of::<pyo3::types::PyTuple>() {
        return Err(PyTypeError::new_err(format!(
            "{name} takes values, as a number, a list or an array: a tuple reads as (start, \
             stop, count) in design_indices; for a range here give \
             numpy.linspace(start, stop, count)"
        )));
    }
    let a = args::real_array(name, v)?;
    match a.ndim() {
        0 => Ok((a.iter().copied().collect(), true)),
        1 => Ok((a.iter().copied().collect(), false)),
        _ => Err(PyValueError::new_err(format!(
            "{name} must be a number or a 1-D array, got shape {:?}",
            a.shape()
        ))),
    }
}

/// Bytes a sweep pose's plain columns take (13 float64, 2 bool), and with `matrices` the
/// three 3 × 3 float64 matrices more.
const SWEEP_POSE_BYTES: u64 = 13 * 8 + 2;
const MATRICES_POSE_BYTES: u64 = 3 * 9 * 8;
/// With a built machine's limits: six float64 angles and `limited_by` (a reference, and in
/// NumPy a str of at most 10 characters: 64 bytes bounds both).
const LIMITS_POSE_BYTES: u64 = 6 * 8 + 64;

/// The sweep of every pose in the grid alpha × beta × z (each a float or a 1-D array; z defaults
/// to the home height): the columns of `prsviz sweep`, each an array shaped as the grid (float64,
/// NaN where the CSV field is empty; `reachable` and `beyond_singularity` bool). An axis given
/// as an array is a dimension, in the order alpha, beta, z (`[i, j, k]` is alpha[i], beta[j],
/// z[k], numpy's `indexing="ij"`); one given as a float, or z left out, has none: a sweep over
/// two arrays at the home height is 2-D. `ravel()` gives the CSV's row order. With
/// `matrices=True`, `J`, `M` and `M_g` too, shaped (*grid, 3, 3) (what `pose` gives, NaN where
/// the pose is unreachable). Computed in Rust in parallel.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None, *, matrices=None),
    text_signature = "(mech, alpha, beta, z=None, *, matrices=False)")]
fn sweep<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    z: Option<&Bound<'py, PyAny>>,
    matrices: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let (alphas, alpha_scalar) = values(alpha, "alpha")?;
    let (betas, beta_scalar) = values(beta, "beta")?;
    let (zs, z_scalar) = match z.filter(|z| !z.is_none()) {
        Some(z) => values(z, "z")?,
        None => (vec![mech.inner.geometry.home_z_m], true),
    };
    let matrices = matrices
        .filter(|v| !v.is_none())
        .map(|v| args::flag("matrices", v))
        .transpose()?
        .unwrap_or(false);
    let shape: Vec<usize> = [
        (alphas.len(), alpha_scalar),
        (betas.len(), beta_scalar),
        (zs.len(), z_scalar),
    ]
    .into_iter()
    .filter(|(_, scalar)| !scalar)
    .map(|(n, _)| n)
    .collect();
    let poses = alphas.len() as u64 * betas.len() as u64 * zs.len() as u64;
    prsviz_core::limits::in_memory(
        "sweep: alpha × beta × z",
        poses,
        SWEEP_POSE_BYTES
            + if matrices { MATRICES_POSE_BYTES } else { 0 }
            + if prsviz_core::model::RealLimits::apply_to(&mech.inner) {
                LIMITS_POSE_BYTES
            } else {
                0
            },
    )
    .map_err(value_error)?;
    let m = &mech.inner;
    let (cols, mats) = compute(py, || {
        let cols = prsviz_core::sweep::sweep_columns(
            m,
            &alphas,
            &betas,
            &zs,
            &prsviz_core::model::AnalysisOptions::default(),
        );
        let mats = matrices.then(|| prsviz_core::sweep::sweep_matrices(m, &alphas, &betas, &zs));
        (cols, mats)
    })?;
    // The columns are α outer, β, then z inner: row-major in (α, β, z), so each reshapes as it is.
    let out = PyDict::new(py);
    for (name, v) in cols.floats {
        out.set_item(name, shaped(IxDyn(&shape), v)?.into_pyarray(py))?;
    }
    for (name, v) in cols.flags {
        out.set_item(name, shaped(IxDyn(&shape), v)?.into_pyarray(py))?;
    }
    // `limited_by` (with a built machine's limits): a NumPy array of str shaped like the grid.
    for (name, v) in cols.names {
        let list = pyo3::types::PyList::new(py, v)?;
        let array = py.import("numpy")?.call_method1("array", (list,))?;
        out.set_item(
            name,
            array.call_method1("reshape", (pyo3::types::PyTuple::new(py, &shape)?,))?,
        )?;
    }
    if let Some(mats) = mats {
        let mut dims = shape.clone();
        dims.extend([3, 3]);
        for (name, v) in mats {
            out.set_item(name, shaped(IxDyn(&dims), v)?.into_pyarray(py))?;
        }
    }
    Ok(out)
}

/// The renderer, made once (asking for a GPU takes a while) and shared.
static HEADLESS: Mutex<Option<prsviz_render::Headless>> = Mutex::new(None);

/// Runs `f` on the shared renderer, made at the first call.
fn with_headless<T>(
    f: impl FnOnce(&mut prsviz_render::Gpu<'_>) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let mut guard = HEADLESS
        .lock()
        .map_err(|_| anyhow::anyhow!("the renderer failed earlier"))?;
    if guard.is_none() {
        *guard = Some(quiet::without_runtime_dir_complaint(
            prsviz_render::Headless::new,
        )?);
    }
    let headless = guard
        .as_mut()
        .ok_or_else(|| anyhow::anyhow!("no renderer"))?;
    f(&mut headless.gpu())
}

/// A design's light display in a notebook: the still (or why there is none) beside a table
/// of its geometry, masses and home pose's coupling.
fn light_display(m: &Mechanism, home: Pose, still: anyhow::Result<Vec<u8>>) -> String {
    use base64::Engine;
    use prsviz_core::human::Num;
    use prsviz_render::html::html_text as esc;
    let g = &m.geometry;
    let mut rows: Vec<(String, String)> = vec![
        (
            "base radius R".into(),
            format!("{} m", Num(g.base_radius_m)),
        ),
        (
            "platform radius r".into(),
            format!("{} m", Num(g.platform_radius_m)),
        ),
        (
            "link length l".into(),
            format!("{} m", Num(g.link_length_m)),
        ),
        (
            "rails".into(),
            format!(
                "{}{}",
                if g.rail_inclination_deg == 90.0 {
                    "vertical".to_owned()
                } else {
                    format!("inclined {}° from the base", Num(g.rail_inclination_deg))
                },
                match (g.rail_min_m, g.rail_max_m) {
                    (Some(lo), Some(hi)) => format!(", h from {} to {} m", Num(lo), Num(hi)),
                    _ => String::new(),
                }
            ),
        ),
        ("home height z".into(), format!("{} m", Num(g.home_z_m))),
        (
            "platform mass".into(),
            format!("{} kg", Num(m.platform.mass_kg)),
        ),
        ("link mass".into(), format!("{} kg", Num(m.link.mass_kg))),
        (
            "slider mass".into(),
            format!("{} kg", Num(m.slider_mass_kg)),
        ),
    ];
    match prsviz_core::model::StaticAnalysis::at(
        m,
        home,
        &prsviz_core::model::AnalysisOptions::default(),
    ) {
        Ok(a) => {
            let c = &a.coupling;
            rows.push((
                "ICI at home".into(),
                prsviz_core::human::per_leg(&c.ici, " / "),
            ));
            rows.push((
                "M_i at home".into(),
                format!("{} kg", prsviz_core::human::per_leg(&c.dominance_kg, " / ")),
            ));
            rows.push(("det J at home".into(), format!("{} m²", Num(c.det_j))));
        }
        Err(e) => rows.push(("home pose".into(), e.to_string())),
    }
    let table: String = rows
        .iter()
        .map(|(k, v)| {
            format!(
                "<tr><th style=\"text-align:left;padding-right:1em;white-space:nowrap\">{}</th>\
                 <td>{}</td></tr>",
                esc(k),
                esc(v)
            )
        })
        .collect();
    let picture = match still {
        Ok(png) => format!(
            "<img alt=\"{} at its home pose\" width=\"480\" height=\"300\" \
             src=\"data:image/png;base64,{}\">",
            esc(&m.name),
            base64::engine::general_purpose::STANDARD.encode(png)
        ),
        Err(e) => format!("<p>(no picture: {})</p>", esc(&format!("{e:#}"))),
    };
    format!(
        "<div class=\"prsviz-mechanism\" style=\"display:flex;gap:1em;align-items:flex-start;\
         flex-wrap:wrap\">{picture}<div style=\"flex:1 1 320px;max-width:560px\"><b>{}</b><br>\
         <i>{}</i><table>{table}</table>\
         <small>.page() for the interactive page</small></div></div>",
        esc(&m.name),
        esc(&m.description)
    )
}

/// A frame of the mechanism at one pose, as the CLI's `render` draws it: an H × W × 4 uint8
/// array (RGBA, sRGB). Camera: azimuth and elevation in degrees, distance in m (default frames
/// the mechanism), target (x, y, z) in m, orthographic; `ici_range` the colour map's range;
/// `text` the overlay's text block.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None, size=None, azimuth=None, elevation=None,
    distance=None, target=None, orthographic=None, ici_range=None, text=None),
    text_signature = "(mech, alpha, beta, z=None, size=(1280, 720), azimuth=75.0, \
    elevation=24.0, distance=None, target=None, orthographic=False, ici_range=(0.0, 0.6), \
    text=True)")]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    z: Option<&Bound<'py, PyAny>>,
    size: Option<&Bound<'py, PyAny>>,
    azimuth: Option<&Bound<'py, PyAny>>,
    elevation: Option<&Bound<'py, PyAny>>,
    distance: Option<&Bound<'py, PyAny>>,
    target: Option<&Bound<'py, PyAny>>,
    orthographic: Option<&Bound<'py, PyAny>>,
    ici_range: Option<&Bound<'py, PyAny>>,
    text: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let given = |v: Option<&Bound<'py, PyAny>>| v.filter(|v| !v.is_none()).cloned();
    let pose = one_pose(&mech.inner, alpha, beta, z)?;
    let (width, height) = match given(size) {
        None => (1280, 720),
        Some(s) => {
            let items = args::sequence("size", &s)?;
            let [w, h] = items.as_slice() else {
                return Err(PyValueError::new_err(
                    "size must be (width, height) in pixels",
                ));
            };
            (
                args::count("size's width", w)?,
                args::count("size's height", h)?,
            )
        }
    };
    let (lo, hi) = (
        prsviz_core::limits::MIN_IMAGE_SIDE,
        prsviz_core::limits::MAX_IMAGE_SIDE,
    );
    if ![width, height]
        .iter()
        .all(|s| (lo as u64..=hi as u64).contains(s))
    {
        return Err(PyValueError::new_err(format!(
            "size {width}x{height}: each side must be {lo} to {hi} pixels"
        )));
    }
    let azimuth = args::real_opt("azimuth", azimuth)?.unwrap_or(75.0);
    let elevation = args::real_opt("elevation", elevation)?.unwrap_or(24.0);
    if !(-89.0..=89.0).contains(&elevation) {
        return Err(PyValueError::new_err(format!(
            "elevation must be between -89 and 89 degrees, got {}",
            prsviz_core::human::Num(elevation)
        )));
    }
    let distance = args::real_opt("distance", distance)?;
    if distance.is_some_and(|d| !(d > 0.0 && d <= 1000.0)) {
        return Err(PyValueError::new_err(format!(
            "distance must be positive and at most 1000 m, got {}",
            prsviz_core::human::Num(distance.unwrap_or_default())
        )));
    }
    let target = given(target)
        .map(|t| args::reals::<3>("target", &t))
        .transpose()?;
    if target.is_some_and(|t| t.iter().any(|x| x.abs() > 1000.0)) {
        return Err(PyValueError::new_err(
            "target: each coordinate must be within 1000 m of the origin",
        ));
    }
    let orthographic = given(orthographic)
        .map(|o| args::flag("orthographic", &o))
        .transpose()?
        .unwrap_or(false);
    let ici_range = given(ici_range)
        .map(|r| args::reals::<2>("ici_range", &r))
        .transpose()?
        .unwrap_or([0.0, 0.6]);
    let text = given(text)
        .map(|t| args::flag("text", &t))
        .transpose()?
        .unwrap_or(true);
    Kinematics::at(&mech.inner, pose).map_err(|e| {
        PoseError::new_err(format!(
            "pose α = {} rad, β = {} rad, z = {} m cannot be drawn: {e}",
            prsviz_core::human::Num(pose.alpha_rad),
            prsviz_core::human::Num(pose.beta_rad),
            prsviz_core::human::Num(pose.z_m)
        ))
    })?;
    let style = prsviz_render::frames::FrameStyle {
        width: width as u32,
        height: height as u32,
        camera: prsviz_render::Camera {
            azimuth_deg: azimuth as f32,
            elevation_deg: elevation as f32,
            distance_m: distance.map(|d| d as f32),
            target_m: target.map(|t| glam::Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32)),
            orthographic,
            ..Default::default()
        },
        colormap: prsviz_render::IciColormap::checked(ici_range[0], ici_range[1])
            .map_err(|e| PyValueError::new_err(format!("ici_range: {e}")))?,
        text,
        ..Default::default()
    };
    let m = &mech.inner;
    let frame = compute(py, || {
        with_headless(|gpu| prsviz_render::frames::render_pose(gpu, m, pose, None, &style))
    })?
    .map_err(|e| PyRuntimeError::new_err(message(&e)))?;
    let (w, h) = (frame.width as usize, frame.height as usize);
    let array = Array3::from_shape_vec((h, w, 4), frame.rgba)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// An axis from a real number (one value) or a tuple (start, stop, count). One convention
/// across the package: a tuple is a range where a parameter takes one (here), a list or an
/// array is values (`sweep`, `pose`); each refuses the other with how to write it.
fn axis(v: &Bound<'_, PyAny>, name: &str) -> PyResult<Axis> {
    if !v.is_instance_of::<pyo3::types::PyTuple>()
        && !v.is_instance_of::<pyo3::types::PyString>()
        && args::sequence(name, v).is_ok()
    {
        return Err(PyTypeError::new_err(format!(
            "{name} is a range here: a tuple (start, stop, count), in radians (z in m), or a \
             number; a {} is values, as sweep takes them",
            args::type_name(v)
        )));
    }
    if v.is_instance_of::<pyo3::types::PyTuple>()
        && let Ok(items) = args::sequence(name, v)
    {
        let [start, stop, count] = items.as_slice() else {
            return Err(PyValueError::new_err(format!(
                "{name} must be a number or (start, stop, count), in radians (z in m)"
            )));
        };
        let count = args::count(&format!("{name}'s count"), count)?;
        if count == 0 || count > prsviz_core::limits::MAX_AXIS_COUNT {
            return Err(PyValueError::new_err(format!(
                "{name}: the count must be 1 to {}",
                prsviz_core::limits::MAX_AXIS_COUNT
            )));
        }
        return Ok(Axis {
            start: args::real(&format!("{name}'s start"), start)?,
            stop: args::real(&format!("{name}'s stop"), stop)?,
            count: count as usize,
        });
    }
    Ok(Axis::single(args::real(name, v)?))
}

/// The global coupling indices of a design over a region (docs/design-study.md): ici_mean,
/// ici_max, dominance_min_kg, detj_min_m2, usable_fraction, rho_mean, cond_mean,
/// crosstalk_mean_m, crosstalk_max_m, cells. Each of alpha, beta, z is a float or (start, stop,
/// count); the defaults are ±10° on 21 × 21 at the home height. An index with no usable cell is
/// None; the crosstalk indices are computed with `crosstalk=True` (slider PD with `kp`, `kd`,
/// default 2000 N/m and 4 N·s/m), None otherwise.
#[pyfunction]
#[pyo3(signature = (mech, alpha=None, beta=None, z=None, *, crosstalk=None, kp=None, kd=None),
    text_signature = "(mech, alpha=None, beta=None, z=None, *, crosstalk=False, kp=None, kd=None)")]
#[allow(clippy::too_many_arguments)]
fn design_indices<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyAny>,
    alpha: Option<&Bound<'py, PyAny>>,
    beta: Option<&Bound<'py, PyAny>>,
    z: Option<&Bound<'py, PyAny>>,
    crosstalk: Option<&Bound<'py, PyAny>>,
    kp: Option<&Bound<'py, PyAny>>,
    kd: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    // A bool, named in the TypeError when it is not one.
    let crosstalk = match crosstalk.filter(|v| !v.is_none()) {
        Some(v) => args::flag("crosstalk", v)?,
        None => false,
    };
    let mech = mechanism(mech)?;
    let mech = mech.get();
    let mut region = prsviz_core::design::Region::default();
    if let Some(a) = alpha.filter(|v| !v.is_none()) {
        region.alpha = axis(a, "alpha")?;
    }
    if let Some(b) = beta.filter(|v| !v.is_none()) {
        region.beta = axis(b, "beta")?;
    }
    if let Some(z) = z.filter(|v| !v.is_none()) {
        region.z = Some(axis(z, "z")?);
    }
    let gains_given = [kp, kd].iter().any(|g| g.is_some_and(|g| !g.is_none()));
    if gains_given && !crosstalk {
        return Err(PyValueError::new_err(
            "kp and kd are the crosstalk indices' gains: give crosstalk=True with them",
        ));
    }
    if crosstalk {
        let (gains, _) = crosstalk_loop(kp, kd, None)?;
        region.crosstalk_gains = Some(gains);
    }
    prsviz_core::limits::check(
        "the region's cells",
        region.cells() as u64,
        prsviz_core::limits::MAX_REGION_CELLS,
    )
    .map_err(value_error)?;
    let m = &mech.inner;
    let g = compute(py, || prsviz_core::design::evaluate(m, &region))?;
    let out = PyDict::new(py);
    out.set_item("ici_mean", g.ici_mean)?;
    out.set_item("ici_max", g.ici_max)?;
    out.set_item("dominance_min_kg", g.dominance_min_kg)?;
    out.set_item("detj_min_m2", g.detj_min_m2)?;
    out.set_item("usable_fraction", g.usable_fraction)?;
    out.set_item("rho_mean", g.rho_mean)?;
    out.set_item("cond_mean", g.cond_mean)?;
    out.set_item("crosstalk_mean_m", g.crosstalk_mean_m)?;
    out.set_item("crosstalk_max_m", g.crosstalk_max_m)?;
    // A built machine's limits (docs/real-machine.md): the keys `design evaluate --json` adds.
    if prsviz_core::model::RealLimits::apply_to(m) {
        out.set_item("real_fraction", g.real_fraction)?;
        out.set_item("limit_removing_most", g.limit_removing_most)?;
    }
    out.set_item("cells", g.cells)?;
    Ok(out)
}

#[pymodule]
fn _prsviz(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The environment is left as it is: Mesa's complaint without XDG_RUNTIME_DIR is kept off
    // standard error where the renderer starts (`quiet`).
    // numpy's C API is loaded on its first use, by importing numpy's module and its capsule:
    // a first use after a long call was interrupted met the pending KeyboardInterrupt there
    // and panicked ("Failed to access NumPy array API capsule"). Loaded here, at import, the
    // calls never load it.
    let _ = numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add_class::<PyMechanism>()?;
    m.add("PoseError", m.py().get_type::<PoseError>())?;
    m.add("SimulationStopped", m.py().get_type::<SimulationStopped>())?;
    m.add("TrajectoryWarning", m.py().get_type::<TrajectoryWarning>())?;
    m.add_function(wrap_pyfunction!(pose, m)?)?;
    m.add_function(wrap_pyfunction!(_after_fork_in_child, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(design_indices, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(mjcf, m)?)?;
    m.add_function(wrap_pyfunction!(crosstalk, m)?)?;
    m.add_function(wrap_pyfunction!(crosstalk_map, m)?)?;
    m.add_function(wrap_pyfunction!(replay, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(html, m)?)?;
    m.add_class::<PyPage>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

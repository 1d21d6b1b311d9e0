//! `prsviz._prsviz`: the Python bindings, a thin layer over the library crates `prsviz_core`
//! and `prsviz_render` (never the app: no window, no command line). Every function calls the
//! very code the command line runs (`export::pose::pose_json`, `export::records`,
//! `sweep::sweep_columns`, `frames::render_pose`, `design::evaluate`,
//! `simulate::plan::SimulationPlan`), so results are those of the CLI to the bit; errors carry
//! the CLI's messages, and the library's warnings become Python warnings
//! (`prsviz.TrajectoryWarning`). The GIL is released while Rust computes.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use prsviz_core::choice::Choice;
use prsviz_core::export::{ExportRecord, SimulationRecord};
use prsviz_core::model::{AnalysisError, Kinematics, Mechanism, Pose, Wrench};
use prsviz_core::simulate::SetpointStep;
use prsviz_core::simulate::plan::{ControlKind, FeedforwardKind, SimulateRequest, SimulationPlan};
use prsviz_core::sweep::Axis;
use prsviz_core::trajectory::check::UnusableTrajectory;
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
                return job
                    .join()
                    .map_err(|_| PyRuntimeError::new_err("a computation panicked"));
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
     singular. The message names the time, the leg and the reason, as the command line's; \
     the rows computed before it are the exception's `columns` (a dict like `simulate`'s)."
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

#[pymethods]
impl PyMechanism {
    /// A shipped preset by name (`presets()` lists them).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Mechanism::preset(name)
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
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        Mechanism::from_file(&path)
            .map(|inner| Self { inner })
            .map_err(|e| file_error(&path, e))
    }

    /// Parses and validates mechanism TOML text.
    #[staticmethod]
    #[pyo3(name = "from_str")]
    fn from_text(text: &str) -> PyResult<Self> {
        Mechanism::from_toml_str(text, "the mechanism text")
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
    fn with_fields(&self, fields: &Bound<'_, PyDict>) -> PyResult<Self> {
        let values = fields
            .iter()
            .map(|(k, v)| {
                let path: String = k
                    .extract()
                    .map_err(|_| PyValueError::new_err("a field's name is its TOML path, a str"))?;
                let field = prsviz_core::design::DesignField::parse(&path)
                    .map_err(PyValueError::new_err)?;
                let value: f64 = v.extract().map_err(|_| {
                    PyValueError::new_err(format!("{path}: the value must be a number"))
                })?;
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
    fn platform_inertia_kgm2(&self) -> [[f64; 3]; 3] {
        matrix(&self.inner.platform.inertia_kgm2)
    }
    #[getter]
    fn link_mass_kg(&self) -> f64 {
        self.inner.link.mass_kg
    }
    #[getter]
    fn link_inertia_kgm2(&self) -> [[f64; 3]; 3] {
        matrix(&self.inner.link.inertia_kgm2)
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
    fn gravity_mps2(&self) -> [f64; 3] {
        let g = self.inner.gravity_mps2;
        [g.x, g.y, g.z]
    }

    /// Every field, by the attribute names above, each number as it round-trips.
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
            "Mechanism(name={:?}, base_radius_m={:?}, platform_radius_m={:?}, \
             link_length_m={:?}, rail_inclination_deg={:?}, home_z_m={:?}, rail_min_m={}, \
             rail_max_m={}, platform_mass_kg={:?}, platform_inertia_kgm2={}, link_mass_kg={:?}, \
             link_inertia_kgm2={}, slider_mass_kg={:?}, actuator_stiffness_n_per_m={}, \
             gravity_mps2=[{:?}, {:?}, {:?}])",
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

fn finite(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be finite, got {v}"
        )))
    }
}

/// Everything `prsviz pose --json` reports at one pose, as a dict; z defaults to the home height.
/// With `stiffness` (N/m, one value or three) the natural frequencies are added.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None, stiffness=None))]
fn pose<'py>(
    py: Python<'py>,
    mech: &PyMechanism,
    alpha: f64,
    beta: f64,
    z: Option<f64>,
    stiffness: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let z = z.unwrap_or(mech.inner.geometry.home_z_m);
    let p = Pose::new(
        finite("alpha", alpha)?,
        finite("beta", beta)?,
        finite("z", z)?,
    );
    let stiffness = match stiffness {
        None => None,
        Some(k) => Some(per_leg(&k, "stiffness")?),
    };
    let m = &mech.inner;
    // Microseconds of work: no thread to watch for signals (it would cost more than the pose).
    let text = py
        .detach(|| prsviz_core::export::pose::pose_json(m, p, stiffness))
        .map_err(pose_error)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// One number for every slider, or three.
fn three(v: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    if let Ok(x) = v.extract::<f64>() {
        Ok([x; 3])
    } else {
        v.extract::<[f64; 3]>()
            .map_err(|_| PyValueError::new_err(format!("{name} must be a number or three numbers")))
    }
}

fn per_leg(v: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let k = three(v, name)?;
    if k.iter().all(|x| x.is_finite() && *x > 0.0) {
        Ok(k)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: every value must be positive and finite, got {k:?}"
        )))
    }
}

/// A trajectory by built-in name, path, or TOML text (anything with a newline or `=`).
fn resolve_trajectory(spec: &str) -> PyResult<TrajectoryFile> {
    if spec.contains('\n') || spec.contains('=') {
        return TrajectoryFile::from_toml_str(spec, "the trajectory text").map_err(value_error);
    }
    trajectory::resolve(spec).map_err(|e| {
        let path = Path::new(spec);
        if (spec.contains('/') || spec.ends_with(".toml")) && !path.exists() {
            PyFileNotFoundError::new_err(message(&e.into()))
        } else {
            value_error(e)
        }
    })
}

/// The `export` columns of `samples` samples of a trajectory over [0, duration] (default: the
/// file's `samples`, else 301), each a float64 array.
#[pyfunction]
#[pyo3(signature = (mech, trajectory, samples=None))]
fn export<'py>(
    py: Python<'py>,
    mech: &PyMechanism,
    trajectory: &str,
    samples: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let traj = resolve_trajectory(trajectory)?;
    let samples = prsviz_core::limits::check(
        "export rows",
        count("samples", samples)?.unwrap_or(traj.samples_or_default()),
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
    columns(
        py,
        prsviz_core::export::EXPORT_COLUMNS,
        rows.iter().map(ExportRecord::values),
    )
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

/// A set-point step: the command line's `LEG=DH@T` text (`"1=2mm@0.05"`), or a tuple
/// `(leg, delta_m, at_s)` with the leg 1, 2 or 3.
fn setpoint_step(v: &Bound<'_, PyAny>) -> PyResult<SetpointStep> {
    if let Ok(text) = v.extract::<String>() {
        return text.parse().map_err(PyValueError::new_err);
    }
    let (leg, delta_m, at_secs) = v.extract::<(i64, f64, f64)>().map_err(|_| {
        PyValueError::new_err(
            "a step is `LEG=DH@T` text such as \"1=2mm@0.05\", or (leg, delta_m, at_s)",
        )
    })?;
    if !(1..=3).contains(&leg) {
        return Err(PyValueError::new_err(format!(
            "a step's leg must be 1, 2 or 3, got {leg}"
        )));
    }
    // The remaining checks (finite, not negative, within the run) are the library's.
    Ok(SetpointStep {
        leg: (leg - 1) as usize,
        delta_m,
        at_secs,
    })
}

/// The forward simulation, as `prsviz simulate` runs it: a trajectory tracked open loop (the
/// default) or by PD control, or a held pose (without a trajectory, with `control="pd"` or
/// `"none"`). Returns the `simulate` CSV's columns, each a float64 array; a run that stops early
/// raises `SimulationStopped`, whose `columns` hold the rows before the stop.
#[pyfunction]
#[pyo3(signature = (mech, trajectory=None, *, alpha=0.0, beta=0.0, z=None, control=None,
    kp=None, kd=None, feedforward="reference", steps=None, duration=None, samples=None,
    wrench=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    mech: &PyMechanism,
    trajectory: Option<&str>,
    alpha: f64,
    beta: f64,
    z: Option<f64>,
    control: Option<&str>,
    kp: Option<Bound<'py, PyAny>>,
    kd: Option<Bound<'py, PyAny>>,
    feedforward: &str,
    steps: Option<Vec<Bound<'py, PyAny>>>,
    duration: Option<f64>,
    samples: Option<i64>,
    wrench: Option<[f64; 6]>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &mech.inner;
    let trajectory = trajectory.map(resolve_trajectory).transpose()?;
    let pose = Pose::new(
        finite("alpha", alpha)?,
        finite("beta", beta)?,
        finite("z", z.unwrap_or(m.geometry.home_z_m))?,
    );
    let control = control
        .map(|c| named::<ControlKind>("control", c))
        .transpose()?;
    let feedforward = named::<FeedforwardKind>("feedforward", feedforward)?;
    let request = SimulateRequest {
        trajectory,
        pose,
        control,
        kp_n_per_m: kp.map(|k| three(&k, "kp")).transpose()?,
        kd_ns_per_m: kd.map(|k| three(&k, "kd")).transpose()?,
        feedforward,
        steps: steps
            .unwrap_or_default()
            .iter()
            .map(setpoint_step)
            .collect::<PyResult<_>>()?,
        duration_secs: duration,
        samples: count("samples", samples)?,
        wrench: wrench.map(|w| Wrench {
            force_n: nalgebra::Vector3::new(w[0], w[1], w[2]),
            moment_nm: nalgebra::Vector3::new(w[3], w[4], w[5]),
        }),
    };
    // A held pose the mechanism cannot take, or a trajectory it cannot follow, is a PoseError;
    // anything else a ValueError.
    let plan = SimulationPlan::new(m.clone(), request).map_err(|e| {
        if e.downcast_ref::<AnalysisError>().is_some()
            || e.downcast_ref::<UnusableTrajectory>().is_some()
        {
            pose_error(e)
        } else {
            value_error(e)
        }
    })?;
    warn_all(py, plan.warnings())?;
    let outcome = compute(py, || plan.run())?.map_err(pose_error)?;
    let out = columns(
        py,
        prsviz_core::export::SIMULATION_COLUMNS,
        outcome.records.iter().map(SimulationRecord::values),
    )?;
    match outcome.stop_message("are this exception's `columns`") {
        None => Ok(out),
        Some(text) => {
            let err = SimulationStopped::new_err(text);
            err.value(py).setattr("columns", out)?;
            Err(err)
        }
    }
}

/// The mechanism as a MuJoCo model (MJCF text), as `prsviz mjcf` writes it: load it with
/// `mujoco.MjModel.from_xml_string`. `timestep` is the model's integrator step (s).
#[pyfunction]
#[pyo3(signature = (mech, timestep=1e-4))]
fn mjcf(mech: &PyMechanism, timestep: f64) -> PyResult<String> {
    let (lo, hi) = prsviz_core::limits::physical::TIMESTEP_RANGE_S;
    prsviz_core::limits::within("timestep", timestep, lo, hi, "s")
        .map_err(PyValueError::new_err)?;
    prsviz_core::mjcf::model_text(&mech.inner, timestep).map_err(pose_error)
}

/// One of a closed set of names (`control`, `feedforward`): a ValueError lists the names.
fn named<T: Choice>(parameter: &str, name: &str) -> PyResult<T> {
    T::from_name(name).ok_or_else(|| {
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

/// A count given from Python (an int of any sign): a negative one is a ValueError that names
/// it, not an OverflowError.
fn count(name: &str, v: Option<i64>) -> PyResult<Option<u64>> {
    v.map(|n| {
        u64::try_from(n)
            .map_err(|_| PyValueError::new_err(format!("{name} must not be negative, got {n}")))
    })
    .transpose()
}

/// A float or a 1-D array of floats, as values.
/// The values of a grid axis, and whether it was one number (whose axis the result drops).
fn values(v: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, bool)> {
    let mut scalar = false;
    let out = if let Ok(x) = v.extract::<f64>() {
        scalar = true;
        vec![x]
    } else if let Ok(a) = v.extract::<PyReadonlyArray1<'_, f64>>() {
        a.as_slice()
            .map(<[f64]>::to_vec)
            .unwrap_or_else(|_| a.as_array().to_vec())
    } else if let Ok(list) = v.extract::<Vec<f64>>() {
        list
    } else {
        return Err(PyValueError::new_err(format!(
            "{name} must be a float or a 1-D array of floats"
        )));
    };
    if let Some(bad) = out.iter().find(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name} must be finite, got {bad}"
        )));
    }
    Ok((out, scalar))
}

/// The sweep of every pose in the grid alpha × beta × z (each a float or a 1-D array; z defaults
/// to the home height): the columns of `prsviz sweep`, each an array shaped as the grid (float64,
/// NaN where the CSV field is empty; `reachable` and `beyond_singularity` bool). An axis given
/// as an array is a dimension, in the order alpha, beta, z (`[i, j, k]` is alpha[i], beta[j],
/// z[k], numpy's `indexing="ij"`); one given as a float, or z left out, has none: a sweep over
/// two arrays at the home height is 2-D. `ravel()` gives the CSV's row order. Computed in Rust
/// in parallel.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None))]
fn sweep<'py>(
    py: Python<'py>,
    mech: &PyMechanism,
    alpha: Bound<'py, PyAny>,
    beta: Bound<'py, PyAny>,
    z: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (alphas, alpha_scalar) = values(&alpha, "alpha")?;
    let (betas, beta_scalar) = values(&beta, "beta")?;
    let (zs, z_scalar) = match z {
        Some(z) => values(&z, "z")?,
        None => (vec![mech.inner.geometry.home_z_m], true),
    };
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
    prsviz_core::limits::check(
        "the grid's poses held in memory (alpha × beta × z)",
        poses,
        prsviz_core::limits::MAX_IN_MEMORY_POSES,
    )
    .map_err(value_error)?;
    let m = &mech.inner;
    let cols = compute(py, || {
        prsviz_core::sweep::sweep_columns(
            m,
            &alphas,
            &betas,
            &zs,
            &prsviz_core::model::AnalysisOptions::default(),
        )
    })?;
    // The columns are α outer, β, then z inner: row-major in (α, β, z), so each reshapes as it is.
    let grid = |v| {
        numpy::ndarray::ArrayD::from_shape_vec(numpy::ndarray::IxDyn(&shape), v)
            .map_err(|e| PyRuntimeError::new_err(format!("a sweep column: {e}")))
    };
    let out = PyDict::new(py);
    for (name, v) in cols.floats {
        out.set_item(name, grid(v)?.into_pyarray(py))?;
    }
    for (name, v) in cols.flags {
        let a = numpy::ndarray::ArrayD::from_shape_vec(numpy::ndarray::IxDyn(&shape), v)
            .map_err(|e| PyRuntimeError::new_err(format!("a sweep column: {e}")))?;
        out.set_item(name, a.into_pyarray(py))?;
    }
    Ok(out)
}

/// The renderer, made once (asking for a GPU takes a while) and shared.
static HEADLESS: Mutex<Option<prsviz_render::Headless>> = Mutex::new(None);

/// A frame of the mechanism at one pose, as the CLI's `render` draws it: an H × W × 4 uint8
/// array (RGBA, sRGB). Camera: azimuth and elevation in degrees, distance in m (default frames
/// the mechanism), target (x, y, z) in m, orthographic; `ici_range` the colour map's range;
/// `text` the overlay's text block.
#[pyfunction]
#[pyo3(signature = (mech, alpha, beta, z=None, size=(1280, 720), azimuth=75.0, elevation=24.0,
    distance=None, target=None, orthographic=false, ici_range=(0.0, 0.6), text=true),
    text_signature = "(mech, alpha, beta, z=None, size=(1280, 720), azimuth=75.0, \
    elevation=24.0, distance=None, target=None, orthographic=False, ici_range=(0.0, 0.6), \
    text=True)")]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    mech: &PyMechanism,
    alpha: f64,
    beta: f64,
    z: Option<f64>,
    size: (u32, u32),
    azimuth: f32,
    elevation: f32,
    distance: Option<f32>,
    target: Option<[f32; 3]>,
    orthographic: bool,
    ici_range: (f64, f64),
    text: bool,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    let z = z.unwrap_or(mech.inner.geometry.home_z_m);
    let pose = Pose::new(
        finite("alpha", alpha)?,
        finite("beta", beta)?,
        finite("z", z)?,
    );
    let (lo, hi) = (
        prsviz_core::limits::MIN_IMAGE_SIDE,
        prsviz_core::limits::MAX_IMAGE_SIDE,
    );
    if !(lo..=hi).contains(&size.0) || !(lo..=hi).contains(&size.1) {
        return Err(PyValueError::new_err(format!(
            "size {}x{}: each side must be {lo} to {hi} pixels",
            size.0, size.1
        )));
    }
    if !(-89.0..=89.0).contains(&elevation) || !azimuth.is_finite() {
        return Err(PyValueError::new_err(
            "the elevation must be between -89 and 89 degrees and the azimuth finite",
        ));
    }
    if distance.is_some_and(|d| !(d > 0.0 && d <= 1000.0)) {
        return Err(PyValueError::new_err(
            "the distance must be positive and at most 1000 m",
        ));
    }
    Kinematics::at(&mech.inner, pose).map_err(|e| {
        PoseError::new_err(format!(
            "pose α = {alpha} rad, β = {beta} rad, z = {z} m cannot be drawn: {e}"
        ))
    })?;
    let style = prsviz_render::frames::FrameStyle {
        width: size.0,
        height: size.1,
        camera: prsviz_render::Camera {
            azimuth_deg: azimuth,
            elevation_deg: elevation,
            distance_m: distance,
            target_m: target.map(glam_vec),
            orthographic,
            ..Default::default()
        },
        colormap: prsviz_render::IciColormap::checked(ici_range.0, ici_range.1)
            .map_err(|e| PyValueError::new_err(format!("ici_range: {e}")))?,
        text,
        ..Default::default()
    };
    let m = &mech.inner;
    let frame = compute(py, || -> anyhow::Result<prsviz_render::frames::Frame> {
        let mut guard = HEADLESS
            .lock()
            .map_err(|_| anyhow::anyhow!("the renderer failed earlier"))?;
        if guard.is_none() {
            *guard = Some(prsviz_render::Headless::new()?);
        }
        let headless = guard
            .as_mut()
            .ok_or_else(|| anyhow::anyhow!("no renderer"))?;
        prsviz_render::frames::render_pose(&mut headless.gpu(), m, pose, None, &style)
    })?
    .map_err(|e| PyRuntimeError::new_err(message(&e)))?;
    let (w, h) = (frame.width as usize, frame.height as usize);
    let array = Array3::from_shape_vec((h, w, 4), frame.rgba)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

fn glam_vec(v: [f32; 3]) -> glam::Vec3 {
    glam::Vec3::from(v)
}

/// An axis from a float (one value) or (start, stop, count).
fn axis(v: &Bound<'_, PyAny>, name: &str) -> PyResult<Axis> {
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Axis::single(finite(name, x)?));
    }
    let (start, stop, count) = v.extract::<(f64, f64, usize)>().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a float or (start, stop, count), in radians (z in m)"
        ))
    })?;
    if count == 0 || count as u64 > prsviz_core::limits::MAX_AXIS_COUNT {
        return Err(PyValueError::new_err(format!(
            "{name}: the count must be 1 to {}",
            prsviz_core::limits::MAX_AXIS_COUNT
        )));
    }
    Ok(Axis {
        start: finite(name, start)?,
        stop: finite(name, stop)?,
        count,
    })
}

/// The global coupling indices of a design over a region (docs/design-study.md): ici_mean,
/// ici_max, dominance_min_kg, detj_min_m2, usable_fraction, rho_mean, cond_mean, cells. Each of
/// alpha, beta, z is a float or (start, stop, count); the defaults are ±10° on 21 × 21 at the
/// home height. An index with no usable cell is None.
#[pyfunction]
#[pyo3(signature = (mech, alpha=None, beta=None, z=None))]
fn design_indices<'py>(
    py: Python<'py>,
    mech: &PyMechanism,
    alpha: Option<Bound<'py, PyAny>>,
    beta: Option<Bound<'py, PyAny>>,
    z: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut region = prsviz_core::design::Region::default();
    if let Some(a) = alpha {
        region.alpha = axis(&a, "alpha")?;
    }
    if let Some(b) = beta {
        region.beta = axis(&b, "beta")?;
    }
    if let Some(z) = z {
        region.z = Some(axis(&z, "z")?);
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
    out.set_item("cells", g.cells)?;
    Ok(out)
}

#[pymodule]
fn _prsviz(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Mesa wants a runtime folder (it prints an error on every GPU start without one). Set at
    // import, which is when a Python program is most likely single-threaded: changing the
    // environment later, with threads reading it, would not be sound.
    prsviz_render::runtime_dir::ensure();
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
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

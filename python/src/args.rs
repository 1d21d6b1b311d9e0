//! Arguments from Python, checked once, as numpy users expect: a real number is an `int` or a
//! `float` (numpy's too, and 0-d arrays); a sequence a list, a tuple or an array alike; a path
//! a `str` or any `os.PathLike`. A wrong type is a `TypeError`, a wrong value a `ValueError`,
//! each naming the Python parameter. `bool` and complex values are refused (numpy would turn
//! them into 1.0 or drop the imaginary part), and so are masked arrays (their mask would be
//! lost).

use std::path::PathBuf;

use numpy::ndarray::ArrayD;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};

/// The Python type's name of `v`, for messages.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// `v` as a float64 array of any shape, after the type checks every numeric parameter gets.
pub fn real_array(name: &str, v: &Bound<'_, PyAny>) -> PyResult<ArrayD<f64>> {
    let py = v.py();
    let numpy = py.import("numpy")?;
    if v.is_instance(&numpy.getattr("ma")?.getattr("MaskedArray")?)? {
        return Err(PyTypeError::new_err(format!(
            "{name} is a masked array: its mask would be lost; pass {name}.filled(value) or \
             {name}.compressed()"
        )));
    }
    if v.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a real number or an array of them, not str"
        )));
    }
    let array = numpy.call_method1("asarray", (v,)).map_err(|e| {
        // Ragged nesting ("inhomogeneous shape") is a value error of this parameter.
        if e.is_instance_of::<PyValueError>(py) {
            PyValueError::new_err(format!("{name}: {}", e.value(py)))
        } else {
            PyTypeError::new_err(format!(
                "{name} must be a real number or an array of them, got {}",
                type_name(v)
            ))
        }
    })?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    match kind.as_str() {
        "f" | "i" | "u" => {}
        "b" => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be a real number or an array of them, not bool"
            )));
        }
        "c" => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be real, not complex"
            )));
        }
        _ => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be a real number or an array of them, got {} of dtype {}",
                type_name(v),
                array.getattr("dtype")?.str()?
            )));
        }
    }
    // No copy when it is float64 already; then one copy, and the check over a slice (the
    // iterator of an n-dimensional array is slow in the dev profile: 0.1 s a million).
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("copy", false)?;
    let array = array.call_method("astype", ("float64",), Some(&kwargs))?;
    let array = array.cast::<PyArrayDyn<f64>>()?.readonly();
    let out = array.as_array().as_standard_layout().into_owned();
    let values = out.as_slice().unwrap_or_default();
    if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name} must be finite, got {bad}"
        )));
    }
    Ok(out)
}

/// One real number, finite.
pub fn real(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    // The common cases without numpy: a Python float, or an int that is not a bool.
    let x = if v.is_exact_instance_of::<PyFloat>() {
        v.extract::<f64>()?
    } else if v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>() {
        v.extract::<f64>()
            .map_err(|_| PyValueError::new_err(format!("{name}: {v} is out of range")))?
    } else {
        let a = real_array(name, v)?;
        if a.ndim() != 0 {
            return Err(PyTypeError::new_err(format!(
                "{name} must be one number, got an array of shape {:?}",
                a.shape()
            )));
        }
        return Ok(a.iter().copied().next().unwrap_or(f64::NAN));
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be finite, got {x}"
        )))
    }
}

/// An optional real number.
pub fn real_opt(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    v.filter(|v| !v.is_none())
        .map(|v| real(name, v))
        .transpose()
}

/// A sequence of exactly N real numbers (a list, a tuple, a 1-D array).
pub fn reals<const N: usize>(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    let a = real_array(name, v)?;
    if a.ndim() != 1 || a.len() != N {
        return Err(PyValueError::new_err(format!(
            "{name} must be {N} numbers, got {}",
            if a.ndim() == 0 {
                "one".to_string()
            } else {
                format!("shape {:?}", a.shape())
            }
        )));
    }
    let mut out = [0.0; N];
    out.iter_mut().zip(a.iter()).for_each(|(o, x)| *o = *x);
    Ok(out)
}

/// One number for every leg, or three.
pub fn per_leg(name: &str, v: &Bound<'_, PyAny>) -> PyResult<[f64; 3]> {
    let a = real_array(name, v)?;
    match (a.ndim(), a.len()) {
        (0, _) => Ok([a.iter().copied().next().unwrap_or(f64::NAN); 3]),
        _ => reals::<3>(name, v).map_err(|_| {
            PyValueError::new_err(format!(
                "{name} must be one number or three (one per leg), got shape {:?}",
                a.shape()
            ))
        }),
    }
}

/// A count: an int (numpy's too), not a bool, not negative.
pub fn count(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyFloat>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an int, not {}",
            type_name(v)
        )));
    }
    let index = v.call_method0("__index__").map_err(|_| {
        PyTypeError::new_err(format!("{name} must be an int, not {}", type_name(v)))
    })?;
    let n: i128 = index
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{name}: {v} is out of range")))?;
    u64::try_from(n).map_err(|_| {
        PyValueError::new_err(if n < 0 {
            format!("{name} must not be negative, got {n}")
        } else {
            format!("{name} = {n} is beyond any count (at most 2**64 - 1)")
        })
    })
}

/// An optional count.
pub fn count_opt(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    v.filter(|v| !v.is_none())
        .map(|v| count(name, v))
        .transpose()
}

/// A flag: a bool (numpy's too), not a number.
pub fn flag(name: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    let numpy_bool = v
        .py()
        .import("numpy")
        .and_then(|np| np.getattr("bool_"))
        .and_then(|t| v.is_instance(&t))
        .unwrap_or(false);
    if v.is_instance_of::<PyBool>() || numpy_bool {
        v.is_truthy()
    } else {
        Err(PyTypeError::new_err(format!(
            "{name} must be True or False, not {}",
            type_name(v)
        )))
    }
}

/// Text: a `str`.
pub fn text(name: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    v.cast::<PyString>()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be a str, not {}", type_name(v))))?
        .extract::<String>()
        // A str Python holds but UTF-8 cannot (a lone surrogate): a ValueError that names it,
        // as the UnicodeEncodeError would not.
        .map_err(|e| {
            PyValueError::new_err(format!(
                "{name} is not valid Unicode text (it holds a lone surrogate, which no file can): \
                 {e}"
            ))
        })
}

/// A path: a `str` or an `os.PathLike` (`pathlib.Path`).
pub fn path(name: &str, v: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    let fspath = v
        .py()
        .import("os")?
        .call_method1("fspath", (v,))
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a path (str or os.PathLike), not {}",
                type_name(v)
            ))
        })?;
    if fspath.is_instance_of::<PyString>() {
        Ok(PathBuf::from(fspath.extract::<String>()?))
    } else {
        Err(PyTypeError::new_err(format!(
            "{name} must be a text path (str or os.PathLike), not bytes"
        )))
    }
}

/// Whether `v` is an `os.PathLike` (a `pathlib.Path`), which is always read as a path.
pub fn is_path_like(v: &Bound<'_, PyAny>) -> bool {
    v.hasattr("__fspath__").unwrap_or(false)
}

/// A sequence (list, tuple, or any iterable but a str) of items.
pub fn sequence<'py>(name: &str, v: &Bound<'py, PyAny>) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if v.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a list or tuple, not a str"
        )));
    }
    v.try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a list or tuple, not {}",
                type_name(v)
            ))
        })?
        .collect()
}

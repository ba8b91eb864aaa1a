//! Reading numpy arrays and dict fields with messages that name what is wrong.
use crate::InvalidSceneError;
use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};

fn dtype_name(obj: &Bound<'_, PyAny>) -> String {
    obj.getattr("dtype")
        .and_then(|d| d.str())
        .map(|s| s.to_string())
        .unwrap_or_else(|_| obj.get_type().name().map(|n| n.to_string()).unwrap_or_default())
}

/// A float32 array of shape (n, inner...) copied into rows of `N` floats.
pub fn f32_rows<const N: usize>(obj: &Bound<'_, PyAny>, name: &str, inner: &[usize]) -> PyResult<Vec<[f32; N]>> {
    let arr: PyReadonlyArrayDyn<f32> =
        obj.extract().map_err(|_| InvalidSceneError::new_err(format!("{name} must be a float32 numpy array, got {}", dtype_name(obj))))?;
    check_shape(arr.shape(), name, inner)?;
    let view = arr.as_array();
    let flat: Vec<f32> = view.iter().copied().collect();
    if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
        return Err(InvalidSceneError::new_err(format!("{name} holds a non-finite value at row {} ({})", i / N, flat[i])));
    }
    Ok(flat.chunks_exact(N).map(|c| c.try_into().unwrap()).collect())
}

pub fn u32_rows<const N: usize>(obj: &Bound<'_, PyAny>, name: &str, inner: &[usize]) -> PyResult<Vec<[u32; N]>> {
    let arr: PyReadonlyArrayDyn<u32> =
        obj.extract().map_err(|_| InvalidSceneError::new_err(format!("{name} must be a uint32 numpy array, got {}", dtype_name(obj))))?;
    check_shape(arr.shape(), name, inner)?;
    let flat: Vec<u32> = arr.as_array().iter().copied().collect();
    Ok(flat.chunks_exact(N).map(|c| c.try_into().unwrap()).collect())
}

fn check_shape(shape: &[usize], name: &str, inner: &[usize]) -> PyResult<()> {
    let ok = shape.len() == inner.len() + 1 && shape[1..] == *inner;
    if ok {
        return Ok(());
    }
    let want: Vec<String> = std::iter::once("N".to_string()).chain(inner.iter().map(|d| d.to_string())).collect();
    Err(InvalidSceneError::new_err(format!("{name} must have shape ({}), got {shape:?}", want.join(", "))))
}

/// A dict read field by field. It remembers the keys it was asked for, so that
/// `no_unknown_keys` can report a key nothing read (a misspelt field is an error, not a
/// silently ignored setting).
pub struct Fields<'a, 'py> {
    dict: &'a Bound<'py, PyDict>,
    what: String,
    read: std::cell::RefCell<Vec<String>>,
}

impl<'a, 'py> Fields<'a, 'py> {
    pub fn new(obj: &'a Bound<'py, PyAny>, what: impl Into<String>) -> PyResult<Fields<'a, 'py>> {
        let what = what.into();
        let dict = obj.cast::<PyDict>().map_err(|_| InvalidSceneError::new_err(format!("{what} must be a dict")))?;
        Ok(Fields { dict, what, read: Default::default() })
    }

    fn note(&self, key: &str) {
        let mut read = self.read.borrow_mut();
        if !read.iter().any(|k| k == key) {
            read.push(key.to_string());
        }
    }

    /// An error naming the first key of the dict that none of the reads asked for.
    pub fn no_unknown_keys(&self) -> PyResult<()> {
        let read = self.read.borrow();
        for key in self.dict.keys() {
            let key = key.str()?.to_string();
            if !read.contains(&key) {
                return Err(InvalidSceneError::new_err(format!(
                    "{} has an unknown key '{key}' (it takes: {})",
                    self.what,
                    read.join(", ")
                )));
            }
        }
        Ok(())
    }

    pub fn get<T: FromPyObjectOwned<'py>>(&self, key: &str) -> PyResult<T> {
        self.note(key);
        let v = self.dict.get_item(key)?.ok_or_else(|| InvalidSceneError::new_err(format!("{} has no '{key}'", self.what)))?;
        v.extract::<T>().map_err(|e| {
            let e: PyErr = e.into();
            InvalidSceneError::new_err(format!("{}['{key}']: {e}", self.what))
        })
    }

    pub fn get_or<T: FromPyObjectOwned<'py>>(&self, key: &str, default: T) -> PyResult<T> {
        self.note(key);
        match self.dict.get_item(key)? {
            Some(v) if !v.is_none() => v.extract::<T>().map_err(|e| {
                let e: PyErr = e.into();
                InvalidSceneError::new_err(format!("{}['{key}']: {e}", self.what))
            }),
            _ => Ok(default),
        }
    }

    pub fn item(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.note(key);
        Ok(self.dict.get_item(key)?.filter(|v| !v.is_none()))
    }

    pub fn vec3(&self, key: &str) -> PyResult<glam::Vec3> {
        let v: (f32, f32, f32) = self.get(key)?;
        let v = glam::Vec3::new(v.0, v.1, v.2);
        if !v.is_finite() {
            return Err(InvalidSceneError::new_err(format!("{}['{key}'] = {v} is not finite", self.what)));
        }
        Ok(v)
    }

    pub fn finite(&self, key: &str, default: Option<f32>) -> PyResult<f32> {
        let v = match default {
            Some(d) => self.get_or(key, d)?,
            None => self.get(key)?,
        };
        if !v.is_finite() {
            return Err(InvalidSceneError::new_err(format!("{}['{key}'] = {v} is not finite", self.what)));
        }
        Ok(v)
    }

    pub fn what(&self) -> &str {
        &self.what
    }
}

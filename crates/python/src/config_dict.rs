//! Config dicts (Python dicts with the TOML file's tables) to JSON values and TOML text.
//!
//! A dict is walked here rather than by `json.dumps`, so that numpy scalars and arrays are
//! accepted (`np.int64`, `np.float32`, `np.bool_`, `np.ndarray` become TOML integers, floats,
//! booleans and arrays), a NaN or an infinity is refused naming its dotted path
//! (`road.points[1].speed`), and the TOML text is written with a record of which key each
//! line belongs to, so that a type error of the parser names the key instead of a line of the
//! generated text.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};
use serde_json::{Map, Value};

/// `parent.key` (or `key` at the top).
fn child(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The path as written in messages (`<top>` for the whole dict).
fn shown(path: &str) -> &str {
    if path.is_empty() {
        "<top>"
    } else {
        path
    }
}

/// Python's spelling of a non-finite float.
fn non_finite(v: f64) -> &'static str {
    if v.is_nan() {
        "nan"
    } else if v > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// Whether `obj` is a numpy object (scalar or array), by its type's module.
fn is_numpy(obj: &Bound<'_, PyAny>) -> bool {
    obj.get_type()
        .getattr("__module__")
        .and_then(|m| m.extract::<String>())
        .is_ok_and(|m| m == "numpy" || m.starts_with("numpy."))
}

/// The JSON value of one config value at `path` (dotted, with `[i]` for list items):
/// dicts (string keys), lists and tuples, strings, booleans, integers (64-bit), finite floats,
/// and numpy scalars and arrays (through `tolist()`). `None`, NaN, infinities and other types
/// raise `ValueError` naming the path; `what` prefixes the message (e.g. `<dict>`).
pub(crate) fn json_value(obj: &Bound<'_, PyAny>, path: &str, what: &str) -> PyResult<Value> {
    let bad = |msg: String| PyValueError::new_err(format!("{what}: {msg}"));
    if obj.is_none() {
        return Err(bad(format!(
            "`{}` is None: TOML has no null value (leave the key out instead)",
            shown(path)
        )));
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(Value::from(i)),
            Err(_) => Err(bad(format!(
                "`{}` = {} does not fit a 64-bit integer",
                shown(path),
                obj.str().map(|s| s.to_string()).unwrap_or_default()
            ))),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        let v: f64 = obj.extract()?;
        return match serde_json::Number::from_f64(v) {
            Some(n) if v.is_finite() => Ok(Value::Number(n)),
            _ => Err(bad(format!(
                "`{}` = {} is not a finite number",
                shown(path),
                non_finite(v)
            ))),
        };
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return table(&d.items().into_any(), path, what);
    }
    if let Ok(m) = obj.cast::<PyMapping>() {
        return table(&m.items()?.into_any(), path, what);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            out.push(json_value(&item?, &format!("{path}[{i}]"), what)?);
        }
        return Ok(Value::Array(out));
    }
    if is_numpy(obj) && obj.hasattr("tolist")? {
        // A numpy scalar's `tolist()` is the Python scalar, an array's the nested lists.
        let plain = obj.call_method0("tolist")?;
        if !is_numpy(&plain) {
            return json_value(&plain, path, what);
        }
    }
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    Err(bad(format!(
        "`{}`: a {ty} is not a config value (numbers, strings, booleans, lists and dicts are)",
        shown(path)
    )))
}

/// The JSON object of a mapping (`items` its `(key, value)` pairs); keys must be strings.
fn table(items: &Bound<'_, PyAny>, path: &str, what: &str) -> PyResult<Value> {
    let mut out = Map::new();
    for pair in items.try_iter()? {
        let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = pair?.extract()?;
        let key: String = match k.cast::<PyString>() {
            Ok(s) => s.to_str()?.to_string(),
            Err(_) => {
                return Err(PyValueError::new_err(format!(
                    "{what}: `{}`: the key {} is not a string",
                    shown(path),
                    k.repr().map(|s| s.to_string()).unwrap_or_default()
                )))
            }
        };
        let value = json_value(&v, &child(path, &key), what)?;
        out.insert(key, value);
    }
    Ok(Value::Object(out))
}

/// TOML text of a table, with the dotted path of the key each byte range belongs to.
pub(crate) struct TomlText {
    /// The text.
    pub(crate) text: String,
    /// `(start byte, path)` of every `key = value` line and table header, in text order.
    pub(crate) starts: Vec<(usize, String)>,
}

impl TomlText {
    /// Writes `table` as TOML: at each level the plain keys first (`key = inline value`),
    /// then the sub-tables (`[a.b]`) and arrays of tables (`[[a.b]]`).
    pub(crate) fn new(table: &toml::Table) -> Self {
        let mut t = Self {
            text: String::new(),
            starts: Vec::new(),
        };
        t.table(table, "", &[]);
        t
    }

    /// The dotted path of the key at byte `offset` (`None` before the first key).
    pub(crate) fn path_at(&self, offset: usize) -> Option<&str> {
        let i = self.starts.partition_point(|(s, _)| *s <= offset);
        i.checked_sub(1).map(|i| self.starts[i].1.as_str())
    }

    fn table(&mut self, table: &toml::Table, path: &str, header: &[String]) {
        for (k, v) in table {
            if is_table(v) || is_array_of_tables(v) {
                continue;
            }
            self.starts.push((self.text.len(), child(path, k)));
            self.text.push_str(&key(k));
            self.text.push_str(" = ");
            self.text.push_str(&v.to_string());
            self.text.push('\n');
        }
        for (k, v) in table {
            let mut h = header.to_vec();
            h.push(key(k));
            let p = child(path, k);
            match v {
                toml::Value::Table(sub) => {
                    self.starts.push((self.text.len(), p.clone()));
                    self.text.push_str(&format!("[{}]\n", h.join(".")));
                    self.table(sub, &p, &h);
                }
                toml::Value::Array(items) if is_array_of_tables(v) => {
                    for (i, item) in items.iter().enumerate() {
                        let pi = format!("{p}[{i}]");
                        self.starts.push((self.text.len(), pi.clone()));
                        self.text.push_str(&format!("[[{}]]\n", h.join(".")));
                        if let toml::Value::Table(sub) = item {
                            self.table(sub, &pi, &h);
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

fn is_table(v: &toml::Value) -> bool {
    matches!(v, toml::Value::Table(_))
}

fn is_array_of_tables(v: &toml::Value) -> bool {
    matches!(v, toml::Value::Array(a) if !a.is_empty() && a.iter().all(is_table))
}

/// A TOML key: bare when it may be, else a basic string.
fn key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        serde_json::to_string(k).unwrap_or_else(|_| format!("{k:?}"))
    }
}

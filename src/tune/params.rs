//! A tuned parameter: a dotted key under `cueing.` (`cueing.tilt_lp_rad_s`,
//! `cueing.translation_scale[0]`, `cueing.mpc.weight_fx`), its range, and the map between the
//! search's unit interval and the key's value in a `[cueing]` table.
//!
//! The key is looked up in the composed base `[cueing]` table, so any numeric key the section
//! has (a later `[cueing.mpc]` table's too) can be tuned without this module knowing it. A key
//! whose base value is an integer is searched continuously and rounded to the nearest integer.

use std::fmt;

/// Why a parameter's key is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeyProblem {
    /// The key is not under `cueing.`.
    #[error("only keys of the [cueing] section are tuned (`cueing.KEY`)")]
    NotCueing,
    /// The key is not of the form `cueing.a.b` or `cueing.a[i]`.
    #[error("not a dotted key (`cueing.KEY` or `cueing.KEY[i]`)")]
    Malformed,
    /// No such key in the composed `[cueing]`.
    #[error("no such key in the composed [cueing] (every key is listed in assets/sp120.toml)")]
    Unknown,
    /// The key holds something other than a number.
    #[error("holds {found}, not a number")]
    NotANumber {
        /// What it holds.
        found: &'static str,
    },
    /// The index is past the list's end.
    #[error("the list has {len} elements")]
    NoSuchElement {
        /// Its length.
        len: usize,
    },
}

/// One parameter of the search.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// The dotted key as written, `cueing.` included.
    pub key: String,
    /// The path inside `[cueing]`.
    path: Vec<String>,
    /// The list element, for `KEY[i]`.
    index: Option<usize>,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// The base's value, where the search starts.
    pub start: f64,
    /// The base's value is an integer: candidates are rounded.
    pub integer: bool,
}

fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) | toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "a list",
        toml::Value::Table(_) => "a table",
    }
}

impl Param {
    /// `key` with its range, checked against the composed base `[cueing]` table.
    pub fn parse(key: &str, lo: f64, hi: f64, cueing: &toml::Table) -> Result<Self, KeyProblem> {
        let rest = key.strip_prefix("cueing.").ok_or(KeyProblem::NotCueing)?;
        let (dotted, index) = match rest.strip_suffix(']').and_then(|r| r.split_once('[')) {
            Some((d, i)) => (
                d,
                Some(i.parse::<usize>().map_err(|_| KeyProblem::Malformed)?),
            ),
            None => (rest, None),
        };
        let word =
            |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        let path: Vec<String> = dotted.split('.').map(str::to_string).collect();
        if !path.iter().all(|s| word(s)) {
            return Err(KeyProblem::Malformed);
        }
        let mut param = Self {
            key: key.to_string(),
            path,
            index,
            lo,
            hi,
            start: 0.0,
            integer: false,
        };
        let value = param.get(cueing)?;
        param.integer = value.is_integer();
        param.start = match value {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return Err(KeyProblem::NotANumber { found: kind(other) }),
        };
        Ok(param)
    }

    /// The base value the key holds in `cueing`.
    fn get<'a>(&self, cueing: &'a toml::Table) -> Result<&'a toml::Value, KeyProblem> {
        let mut table = cueing;
        let (last, heads) = self.path.split_last().ok_or(KeyProblem::Malformed)?;
        for head in heads {
            match table.get(head) {
                Some(toml::Value::Table(t)) => table = t,
                _ => return Err(KeyProblem::Unknown),
            }
        }
        let value = table.get(last).ok_or(KeyProblem::Unknown)?;
        match (self.index, value) {
            (None, v) => Ok(v),
            (Some(i), toml::Value::Array(a)) => {
                a.get(i).ok_or(KeyProblem::NoSuchElement { len: a.len() })
            }
            (Some(_), other) => Err(KeyProblem::NotANumber { found: kind(other) }),
        }
    }

    /// The value at `u` in [0, 1] of the range (rounded for an integer key).
    pub fn value_at(&self, u: f64) -> f64 {
        let v = self.lo + u.clamp(0.0, 1.0) * (self.hi - self.lo);
        if self.integer {
            v.round().clamp(self.lo.ceil(), self.hi.floor())
        } else {
            v
        }
    }

    /// Where `value` lies in the range, in [0, 1].
    pub fn unit_of(&self, value: f64) -> f64 {
        ((value - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
    }

    /// Sets the key to `value` in `cueing` (which holds it: [`Self::parse`] checked).
    pub fn set(&self, cueing: &mut toml::Table, value: f64) {
        let new = if self.integer {
            toml::Value::Integer(value.round() as i64)
        } else {
            toml::Value::Float(value)
        };
        let mut table = cueing;
        let Some((last, heads)) = self.path.split_last() else {
            return;
        };
        for head in heads {
            match table.get_mut(head) {
                Some(toml::Value::Table(t)) => table = t,
                _ => return,
            }
        }
        match (self.index, table.get_mut(last)) {
            (None, Some(slot)) => *slot = new,
            (Some(i), Some(toml::Value::Array(a))) => {
                if let Some(slot) = a.get_mut(i) {
                    *slot = new;
                }
            }
            _ => {}
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} in [{}, {}]", self.key, self.lo, self.hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cueing() -> toml::Table {
        "a = 0.5\nv = [1.0, 2.0, 3.0]\nn = 3\ns = \"x\"\n[mpc]\nweight_fx = 2.0\n"
            .parse()
            .unwrap()
    }

    #[test]
    fn keys_find_scalars_elements_and_nested_tables_and_set_them() {
        let mut c = cueing();
        let p = Param::parse("cueing.v[1]", 0.0, 4.0, &c).unwrap();
        assert_eq!(p.start, 2.0);
        p.set(&mut c, 3.5);
        assert_eq!(c["v"].as_array().unwrap()[1].as_float(), Some(3.5));
        let m = Param::parse("cueing.mpc.weight_fx", 0.0, 4.0, &c).unwrap();
        assert_eq!(m.start, 2.0);
        let n = Param::parse("cueing.n", 1.0, 10.0, &c).unwrap();
        assert!(n.integer);
        assert_eq!(n.value_at(0.5), 6.0);
        n.set(&mut c, 6.0);
        assert_eq!(c["n"].as_integer(), Some(6));
    }

    #[test]
    fn bad_keys_say_why() {
        let c = cueing();
        let e = |k: &str| Param::parse(k, 0.0, 1.0, &c).unwrap_err();
        assert_eq!(e("run.duration_s"), KeyProblem::NotCueing);
        assert_eq!(e("cueing.v[x]"), KeyProblem::Malformed);
        assert_eq!(e("cueing.nope"), KeyProblem::Unknown);
        assert_eq!(e("cueing.s"), KeyProblem::NotANumber { found: "a string" });
        assert_eq!(e("cueing.v[3]"), KeyProblem::NoSuchElement { len: 3 });
    }
}

//! How the analyzers' results are written as JSON. Each result is a
//! `#[derive(Serialize)]` struct whose fields are declared in the order the
//! physics reads; files that scripts diff are written with every object's
//! keys sorted ([`to_string_pretty_sorted`], by the serialiser in
//! [`sorted`], through the sorted [`tree`]), the bytes earlier versions
//! wrote from sorted maps.
//! Non-finite numbers are written as null.

mod sorted;
pub mod tree;

use serde::Serializer;
use serde::ser::SerializeSeq;

/// Serialises an f64 as a number, or null when not finite
/// (`#[serde(serialize_with = "finite_or_null")]`).
pub fn finite_or_null<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() { s.serialize_f64(*x) } else { s.serialize_unit() }
}

/// [`finite_or_null`] for an optional f64: null when absent or not finite.
pub fn finite_opt<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(x) => finite_or_null(x, s),
        None => s.serialize_unit(),
    }
}

/// An f64 written by [`finite_or_null`], for the fields of JSON views.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finite(pub f64);

/// Absent: written as null.
impl Default for Finite {
    fn default() -> Self {
        Finite(f64::NAN)
    }
}

impl Finite {
    /// The value, or None where it was written as null (not finite).
    pub fn get(self) -> Option<f64> {
        finite_value(self.0)
    }
}

/// `x`, or None when it is not finite (what [`finite_or_null`] writes as null).
pub fn finite_value(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl serde::Serialize for Finite {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        finite_or_null(&self.0, s)
    }
}

/// [`finite_or_null`] for each element of a sequence.
pub fn finite_seq<S: Serializer>(xs: &[f64], s: S) -> Result<S::Ok, S::Error> {
    let mut seq = s.serialize_seq(Some(xs.len()))?;
    for x in xs {
        seq.serialize_element(&Finite(*x))?;
    }
    seq.end()
}

/// Pretty JSON with the keys of every object in sorted order, whatever the
/// order of the struct's fields: result structs declare their fields in the
/// order the physics reads, and files that scripts diff keep sorted keys.
pub fn to_string_pretty_sorted<T: serde::Serialize + ?Sized>(t: &T) -> serde_json::Result<String> {
    sorted::to_string(t, true)
}

/// [`to_string_pretty_sorted`] on one line.
pub fn to_string_sorted<T: serde::Serialize + ?Sized>(t: &T) -> serde_json::Result<String> {
    sorted::to_string(t, false)
}

/// NaN: the value of a number a result does not have, and of a key an older
/// granlog did not write (`#[serde(default = "...::nan")]`), read as null is.
pub fn nan() -> f64 {
    f64::NAN
}

/// Reads what [`finite_or_null`] wrote: a number, or null as NaN
/// (`#[serde(deserialize_with = "nan_if_null")]`).
pub fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let x: Option<f64> = serde::Deserialize::deserialize(d)?;
    Ok(x.unwrap_or(f64::NAN))
}

impl<'de> serde::Deserialize<'de> for Finite {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        nan_if_null(d).map(Finite)
    }
}

/// [`finite_or_null`] and [`nan_if_null`] as one `#[serde(with = "...")]` module.
pub mod finite {
    pub use super::finite_or_null as serialize;
    pub use super::nan_if_null as deserialize;
}

/// Reads what [`finite_seq`] wrote: numbers, each null as NaN.
pub fn nan_if_null_seq<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let xs: Vec<Finite> = serde::Deserialize::deserialize(d)?;
    Ok(xs.into_iter().map(|x| x.0).collect())
}

/// [`finite_seq`] and [`nan_if_null_seq`] as one `#[serde(with = "...")]` module.
pub mod finite_vec {
    pub use super::finite_seq as serialize;
    pub use super::nan_if_null_seq as deserialize;
}

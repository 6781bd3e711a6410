//! A group's `axes` table: the named and dotted axes in expansion order,
//! and the `seeds` axis.

use super::spec_err;
use crate::error::Result;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Amplitude,
    Restitution,
    ContactTime,
    CellSide,
    CellLength,
    Duration,
    Dotted,
    VolumeFraction,
    Count,
}

const NAMED: &[(&str, Kind, &str)] = &[
    ("amplitude", Kind::Amplitude, "drive.amplitude_d"),
    ("restitution", Kind::Restitution, "contact.restitution"),
    ("contact_time", Kind::ContactTime, "contact.contact_time_s"),
    ("cell_side", Kind::CellSide, "cell.size_d"),
    ("cell_length", Kind::CellLength, "cell.size_d"),
    ("duration", Kind::Duration, "run.duration_s"),
    ("volume_fraction", Kind::VolumeFraction, "particles.volume_fraction"),
    ("count", Kind::Count, "particles.count"),
];

pub(super) struct Axis {
    pub name: String,
    kind: Kind,
    pub key: String,
    pub values: Vec<toml::Value>,
}

pub(super) fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `section.key` of a config table.
fn get<'a>(base: &'a toml::Table, section: &str, key: &str) -> Option<&'a toml::Value> {
    base.get(section)?.as_table()?.get(key)
}

/// The base config's seed: the one seed of a group without a `seeds` axis.
fn base_seed(base: &toml::Table) -> u64 {
    get(base, "run", "seed").and_then(toml::Value::as_integer).map_or(0, |s| s as u64)
}

/// The base config's `cell.size_d`, what the cell axes keep of it.
fn base_cell(base: &toml::Table) -> [f64; 3] {
    let v: Vec<f64> = get(base, "cell", "size_d").and_then(toml::Value::as_array).map(|a| a.iter().filter_map(number).collect()).unwrap_or_default();
    [0, 1, 2].map(|i| v.get(i).copied().unwrap_or(f64::NAN))
}

/// The axes of one group, in expansion order, and its seeds.
pub(super) fn parse_axes(path: &Path, group: &str, axes: Option<&toml::Table>, base: &toml::Table) -> Result<(Vec<Axis>, Vec<u64>)> {
    let mut out: Vec<Axis> = Vec::new();
    let mut seeds = vec![base_seed(base)];
    let Some(axes) = axes else { return Ok((out, seeds)) };
    let here = |name: &str| format!("group '{group}': axes.{name}");
    for (name, value) in axes {
        if name == "seeds" {
            seeds = parse_seeds(path, &here(name), value)?;
            continue;
        }
        let (kind, key) = axis_kind(path, &here(name), name)?;
        let values = axis_values(path, &here(name), kind, value, base_cell(base))?;
        if let Some(other) = out.iter().find(|a| a.key == key || config_partners(&a.key, &key)) {
            return Err(spec_err(path, format!("{}: sets {key}, which axis '{}' already sets", here(name), other.name)));
        }
        out.push(Axis { name: name.clone(), kind, key, values });
    }
    out.sort_by(|a, b| a.kind.cmp(&b.kind).then_with(|| a.key.cmp(&b.key)));
    Ok((out, seeds))
}

/// `seeds = N` (seeds 1..=N) or `seeds = [s, ...]`.
fn parse_seeds(path: &Path, here: &str, value: &toml::Value) -> Result<Vec<u64>> {
    match value {
        toml::Value::Integer(n) if (1..=100_000).contains(n) => Ok((1..=*n as u64).collect()),
        toml::Value::Integer(n) => Err(spec_err(path, format!("{here}: {n} must be a count in [1, 100000] (seeds 1..=N) or a list of seeds"))),
        toml::Value::Array(a) if !a.is_empty() => {
            let mut s = Vec::new();
            for v in a {
                match v {
                    toml::Value::Integer(i) if *i >= 0 => s.push(*i as u64),
                    _ => return Err(spec_err(path, format!("{here}: {v} is not a seed (an integer >= 0)"))),
                }
            }
            let mut sorted = s.clone();
            sorted.sort_unstable();
            if sorted.windows(2).any(|w| w[0] == w[1]) {
                return Err(spec_err(path, format!("{here}: a seed appears twice")));
            }
            Ok(s)
        }
        _ => Err(spec_err(path, format!("{here}: give a count N (seeds 1..=N) or a non-empty list of seeds"))),
    }
}

/// A named axis, or a dotted config key.
fn axis_kind(path: &Path, here: &str, name: &str) -> Result<(Kind, String)> {
    if let Some((_, k, key)) = NAMED.iter().find(|(n, _, _)| *n == name) {
        Ok((*k, key.to_string()))
    } else if name.contains('.') {
        if name == "run.seed" {
            return Err(spec_err(path, format!("{here}: use the `seeds` axis for seeds")));
        }
        Ok((Kind::Dotted, name.to_string()))
    } else {
        let names: Vec<&str> = NAMED.iter().map(|n| n.0).chain(["seeds"]).collect();
        Err(spec_err(
            path,
            format!("{here}: unknown axis; named axes are {}, or give a dotted config key such as \"drive.amplitude_d\"", names.join(", ")),
        ))
    }
}

/// An axis's list, checked and each value as the config key takes it (a
/// cell axis sets the whole `cell.size_d`).
fn axis_values(path: &Path, here: &str, kind: Kind, value: &toml::Value, cell: [f64; 3]) -> Result<Vec<toml::Value>> {
    let toml::Value::Array(list) = value else {
        return Err(spec_err(path, format!("{here}: must be a list of values, e.g. [0.05, 0.1]")));
    };
    if list.is_empty() {
        return Err(spec_err(path, format!("{here}: the list is empty")));
    }
    let mut values = Vec::new();
    for v in list {
        let v = match kind {
            Kind::Dotted => v.clone(),
            Kind::Count => match v {
                toml::Value::Integer(i) if *i > 0 => v.clone(),
                _ => return Err(spec_err(path, format!("{here}: {v} is not a particle count (an integer > 0)"))),
            },
            _ => match number(v) {
                Some(x) if x.is_finite() => toml::Value::Float(x),
                _ => return Err(spec_err(path, format!("{here}: {v} is not a number"))),
            },
        };
        let v = match (kind, number(&v)) {
            (Kind::CellSide, Some(l)) => toml::Value::Array(vec![l.into(), l.into(), cell[2].into()]),
            (Kind::CellLength, Some(l)) => toml::Value::Array(vec![l.into(), cell[1].into(), cell[2].into()]),
            _ => v,
        };
        if values.contains(&v) {
            return Err(spec_err(path, format!("{here}: the value {v} appears twice")));
        }
        values.push(v);
    }
    Ok(values)
}

/// Keys that exclude each other in a config (setting both is ambiguous).
pub(super) fn config_partners(a: &str, b: &str) -> bool {
    const PAIRS: &[(&str, &str)] = &[("particles.volume_fraction", "particles.count")];
    PAIRS.iter().any(|(x, y)| (a == *x && b == *y) || (a == *y && b == *x))
}

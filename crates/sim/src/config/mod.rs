//! Configuration in two levels: [`RawConfig`] is the file as written (or a
//! preset), [`RunConfig`] is the validated run with every derived quantity.

mod describe;
pub mod presets;
pub mod raw;
mod resolve;

pub use presets::{PRESETS, preset};
pub use raw::*;
pub use resolve::{RunConfig, available_cpus, resolve};

use crate::error::{Error, Result, Toml};
use std::path::Path;

/// Keys that exclude each other: setting one removes the others.
const EXCLUSIVE: &[&[&str]] = &[
    &["particles.volume_fraction", "particles.count"],
    &["contact.contact_time_s", "contact.max_overlap_fraction"],
    &["contact.contact_time_s", "contact.reference_speed_m_per_s"],
];

fn preset_table(name: &str) -> Result<toml::Table> {
    let raw = preset(name).ok_or_else(|| {
        let names: Vec<_> = PRESETS.iter().map(|p| p.name).collect();
        Error::config("preset", format!("unknown preset '{name}'; known presets: {}", names.join(", ")))
    })?;
    to_table(&raw)
}

fn to_table(raw: &RawConfig) -> Result<toml::Table> {
    toml::Table::try_from(raw).map_err(|e| Error::config_source("config", e))
}

fn remove_path(table: &mut toml::Table, dotted: &str) {
    let mut parts: Vec<&str> = dotted.split('.').collect();
    let Some(last) = parts.pop() else { return };
    let mut t = table;
    for p in parts {
        match t.get_mut(p).and_then(|v| v.as_table_mut()) {
            Some(next) => t = next,
            None => return,
        }
    }
    t.remove(last);
}

fn exclusive_partners(dotted: &str) -> impl Iterator<Item = &'static str> + '_ {
    EXCLUSIVE
        .iter()
        .filter(move |g| g.contains(&dotted))
        .flat_map(|g| g.iter().copied())
        .filter(move |k| *k != dotted)
}

/// Drops the keys that a freshly set `dotted` key excludes.
fn clear_exclusive(table: &mut toml::Table, dotted: &str) {
    for other in exclusive_partners(dotted) {
        remove_path(table, other);
    }
}

/// Deep-merges `over` onto `base`; returns the dotted keys that were set.
fn merge(base: &mut toml::Table, over: toml::Table, prefix: &str, set: &mut Vec<String>) {
    for (k, v) in over {
        let dotted = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o, &dotted, set),
            (_, v) => {
                base.insert(k, v);
                set.push(dotted);
            }
        }
    }
}

fn from_table(table: toml::Table, origin: &str) -> Result<RawConfig> {
    RawConfig::deserialize(toml::Value::Table(table))
        .map_err(|e| Error::config_source(origin, Toml::boxed(e)))
}

use serde::Deserialize;

/// Parses a `--set` value as TOML (number, bool, array, quoted string), or
/// as a bare string when it is not valid TOML (`--set init.placement=slab`).
fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// Applies `KEY=VALUE` overrides to a complete base config table and
/// deserializes it (the same path at plan and at task time).
pub fn apply_overrides(mut table: toml::Table, sets: &[String]) -> Result<RawConfig> {
    for s in sets {
        apply_set(&mut table, s)?;
    }
    RawConfig::deserialize(toml::Value::Table(table)).map_err(|e| Error::config_source("config", Toml::boxed(e)))
}

/// Applies one `KEY=VALUE` override with a dotted key.
pub fn apply_set(table: &mut toml::Table, assignment: &str) -> Result<()> {
    let (key, value) = assignment
        .split_once('=')
        .ok_or_else(|| Error::config(assignment, "--set takes KEY=VALUE, e.g. --set particles.volume_fraction=0.1"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(Error::config("--set", format!("empty key in '{assignment}'; use --set section.key=value")));
    }
    let parts: Vec<&str> = key.split('.').collect();
    let mut t: &mut toml::Table = table;
    for p in &parts[..parts.len() - 1] {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| Error::config(key, format!("'{p}' is a value, not a section")))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), parse_value(value.trim()));
    clear_exclusive(table, key);
    Ok(())
}

/// Builds the raw config from a preset or a file, then `--set` overrides.
/// A file with a `preset = "..."` key is merged onto that preset, so a short
/// file of differences works as well as the complete file `granlog config` prints.
pub fn load(preset_name: Option<&str>, file: Option<&Path>, sets: &[String]) -> Result<RawConfig> {
    let mut table = match (preset_name, file) {
        (Some(_), Some(_)) => return Err(Error::config("--preset/--config", "give either --preset or --config, not both")),
        (None, None) => return Err(Error::config("--preset/--config", "give --preset NAME or --config FILE")),
        (Some(name), None) => preset_table(name)?,
        (None, Some(path)) => {
            // An unreadable config is bad input (exit 2), like a malformed one.
            let text = std::fs::read_to_string(path)
                .map_err(|source| Error::ConfigUnreadable { path: path.to_path_buf(), source })?;
            file_table(&text, path)?
        }
    };
    for s in sets {
        apply_set(&mut table, s)?;
    }
    let origin = file.map(|p| p.display().to_string()).unwrap_or_else(|| "config".into());
    from_table(table, &origin)
}

/// [`load`] of config text that is not in a file (a checkpoint, a fuzzer):
/// `origin` names it in errors, as a file path would.
pub fn load_str(text: &str, origin: &Path, sets: &[String]) -> Result<RawConfig> {
    let mut table = file_table(text, origin)?;
    for s in sets {
        apply_set(&mut table, s)?;
    }
    from_table(table, &origin.display().to_string())
}

/// The table of a config file's text, merged onto its preset if it names one.
fn file_table(text: &str, path: &Path) -> Result<toml::Table> {
    let file_table: toml::Table = toml::from_str(text)
        .map_err(|e| Error::ConfigParse { path: path.to_path_buf(), source: Toml::new(e) })?;
    Ok(match file_table.get("preset") {
        Some(toml::Value::String(name)) => {
            let mut base = preset_table(name)?;
            let mut set = Vec::new();
            merge(&mut base, file_table, "", &mut set);
            // A key the file gives displaces the preset's exclusive partners,
            // but two partners both given stay an error for resolve() to name.
            for k in &set {
                for other in exclusive_partners(k) {
                    if !set.iter().any(|s| s == other) {
                        remove_path(&mut base, other);
                    }
                }
            }
            base
        }
        Some(_) => return Err(Error::ConfigFile { path: path.to_path_buf(), message: "preset must be a string".into() }),
        None => file_table,
    })
}

/// The complete raw config as TOML, followed by the derived quantities as
/// comments (so the file reads back unchanged).
pub fn to_toml(run: &RunConfig) -> Result<String> {
    let mut s = toml::to_string_pretty(&run.raw).map_err(|e| Error::config_source("config", e))?;
    s.push_str("\n# Derived by granlog (not read back):\n");
    for (k, v) in run.derived_summary() {
        s.push_str(&format!("#   {k} = {v}\n"));
    }
    Ok(s)
}

/// Keys only the soft engine reads (the event engine's collisions are
/// instantaneous and it keeps no neighbour lists).
pub const SOFT_ONLY_KEYS: &[&str] = &[
    "contact_time_s",
    "max_overlap_fraction",
    "reference_speed_m_per_s",
    "steps_per_contact",
    "neighbour_skin_d",
    "abort_overlap_d",
    "observe_every_steps",
];

/// `to_toml`'s text with a comment beside every soft-only key, for
/// `granlog config` (the log's attachment stays unannotated). TOML
/// comments, so the text still reads back.
pub fn annotate_soft_only(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 512);
    for line in text.lines() {
        out.push_str(line);
        let key = line.split('=').next().unwrap_or("").trim();
        if !line.trim_start().starts_with('#') && line.contains('=') && SOFT_ONLY_KEYS.contains(&key) {
            out.push_str("  # soft engine only: engine.kind = \"event\" ignores it");
        }
        out.push('\n');
    }
    out
}

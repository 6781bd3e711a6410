//! `granlog presets` and `granlog config`.

use super::resolve;
use crate::cli::ConfigSource;
use granlog::config;

pub fn presets(json: bool) -> anyhow::Result<()> {
    if json {
        let v: Vec<PresetJson> = config::PRESETS.iter().map(|p| PresetJson { name: p.name, summary: p.summary }).collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for p in config::PRESETS {
            println!("{:<12} {}", p.name, p.summary);
        }
    }
    Ok(())
}

pub fn show(source: &ConfigSource, from_log: Option<&std::path::Path>, json: bool) -> anyhow::Result<()> {
    let source = match from_log {
        Some(log) => {
            if !granlog::replay::embedded::is_mcap(log) {
                let what = if log.is_dir() { "a directory" } else if log.exists() { "not an MCAP log" } else { "not found" };
                anyhow::bail!(granlog::Error::config("--from-log", format!("{}: {what}", log.display())));
            }
            if source.sets.is_empty() && !json {
                print!("{}", granlog::replay::embedded::embedded_config(log)?);
                return Ok(());
            }
            &ConfigSource { preset: None, config: Some(log.to_path_buf()), sets: source.sets.clone() }
        }
        None => source,
    };
    let cfg = resolve(source, &[])?;
    if json {
        let derived = cfg.derived_summary().into_iter().map(|(k, v)| (k.to_string(), v.parse::<f64>().map_or(Derived::Text(v), Derived::Number))).collect();
        println!("{}", granlog::analysis::json::to_string_pretty_sorted(&ConfigJson { config: &cfg.raw, derived })?);
    } else {
        print!("{}", config::annotate_soft_only(&config::to_toml(&cfg)?));
    }
    Ok(())
}

/// One entry of `granlog presets --json`.
#[derive(serde::Serialize)]
struct PresetJson {
    name: &'static str,
    summary: &'static str,
}

/// A derived value of `granlog config --json`: a number where it reads as one.
#[derive(serde::Serialize)]
#[serde(untagged)]
enum Derived {
    Number(f64),
    Text(String),
}

/// `granlog config --json`: the config and its derived values (keys sorted).
#[derive(serde::Serialize)]
struct ConfigJson<'a> {
    config: &'a config::RawConfig,
    derived: std::collections::BTreeMap<String, Derived>,
}

//! `granlog presets` and `granlog config`.

use super::resolve;
use crate::cli::ConfigSource;
use granlog::config;

pub fn presets(json: bool) -> anyhow::Result<()> {
    if json {
        let v: Vec<_> = config::PRESETS.iter().map(|p| serde_json::json!({"name": p.name, "summary": p.summary})).collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for p in config::PRESETS {
            println!("{:<12} {}", p.name, p.summary);
        }
    }
    Ok(())
}

pub fn show(source: &ConfigSource, json: bool) -> anyhow::Result<()> {
    let cfg = resolve(source, &[])?;
    if json {
        let derived: serde_json::Map<String, serde_json::Value> = cfg
            .derived_summary()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.parse::<f64>().map(serde_json::Value::from).unwrap_or(serde_json::Value::String(v))))
            .collect();
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({"config": cfg.raw, "derived": derived}))?);
    } else {
        print!("{}", config::annotate_soft_only(&config::to_toml(&cfg)?));
    }
    Ok(())
}

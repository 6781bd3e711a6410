//! The protocols as data: reproduction/protocols/{quick,standard,paper}.toml,
//! built into the binary (so `reproduce --protocol quick` works outside the
//! repository), or a user's own file (`--protocol PATH.toml`). Each is
//! parsed with unknown keys refused and checked here before anything is
//! planned; the sweep plan then checks every task's config as for any spec.

use super::{Protocol, Stage};
use crate::Presets;
use crate::error::{Error, Result};
use crate::manifest::Role;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The built-in protocols: name and the text of reproduction/protocols/NAME.toml.
pub const BUILTIN: &[(&str, &str)] = &[
    ("quick", include_str!("../../../../reproduction/protocols/quick.toml")),
    ("standard", include_str!("../../../../reproduction/protocols/standard.toml")),
    ("paper", include_str!("../../../../reproduction/protocols/paper.toml")),
    ("paper-amplitudes", include_str!("../../../../reproduction/protocols/paper-amplitudes.toml")),
];

/// The copy of a protocol read from a file, written into the sweep
/// directory so that `--report-only` and REPORT.md find it later.
pub const PROTOCOL_COPY: &str = "protocol.toml";

/// A protocol by built-in name or by path (anything that is not a built-in
/// name is read as a file), its presets checked against `presets`.
pub fn protocol(name_or_path: &str, presets: &dyn Presets) -> Result<Protocol> {
    match BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        Some((n, text)) => {
            let path = PathBuf::from(format!("reproduction/protocols/{n}.toml (built in)"));
            let p = parse(text, &path)?;
            check_presets(&p, presets).map_err(|message| Error::ConfigFile { path, message })?;
            Ok(p)
        }
        None => {
            let path = Path::new(name_or_path);
            if !path.exists() && !name_or_path.ends_with(".toml") {
                let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
                return Err(Error::config("--protocol", format!("unknown protocol `{name_or_path}`: give one of {} or a PATH.toml", names.join(", "))));
            }
            let p = read(path)?;
            check_presets(&p, presets).map_err(|message| Error::ConfigFile { path: path.to_path_buf(), message })?;
            Ok(p)
        }
    }
}

/// The built-in protocol `name`, if there is one (its presets are those of
/// this granlog: a test checks them).
pub fn builtin(name: &str) -> Option<Protocol> {
    BUILTIN.iter().find(|(n, _)| *n == name).and_then(|(n, text)| parse(text, Path::new(n)).ok())
}

/// A protocol file, parsed and validated, its presets unchecked (as the
/// reports read the copy in a sweep directory, checked when it was planned).
pub fn read(path: &Path) -> Result<Protocol> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path)
}

/// A protocol file, parsed and validated, its presets checked against `presets`.
pub fn load(path: &Path, presets: &dyn Presets) -> Result<Protocol> {
    let p = read(path)?;
    check_presets(&p, presets).map_err(|message| Error::ConfigFile { path: path.to_path_buf(), message })?;
    Ok(p)
}

/// `Ok` when every stage names a preset of `presets`; else the first that does not.
pub fn check_presets(p: &Protocol, presets: &dyn Presets) -> std::result::Result<(), String> {
    for (i, st) in p.stages.iter().enumerate() {
        if presets.preset_size_d(&st.preset).is_none() {
            let m = format!("preset = {:?} is not a preset (granlog config --help lists them)", st.preset);
            return Err(format!("stage[{i}] (group {:?}): {m}", st.group));
        }
    }
    Ok(())
}

fn parse(text: &str, path: &Path) -> Result<Protocol> {
    let bad = |message: String| Error::ConfigFile { path: path.to_path_buf(), message };
    let p: Protocol = toml::from_str(text).map_err(|e| bad(e.to_string().trim_end().to_string()))?;
    validate(&p).map_err(bad)?;
    Ok(p)
}

/// `Ok` when `x` is finite and inside (lo, hi]; else the problem.
fn in_range(key: &str, x: f64, lo: f64, hi: f64) -> std::result::Result<(), String> {
    if x.is_finite() && x > lo && x <= hi { Ok(()) } else { Err(format!("{key} = {x} is outside ({lo}, {hi}]")) }
}

fn validate(p: &Protocol) -> std::result::Result<(), String> {
    let name_ok = !p.name.is_empty() && p.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if !name_ok {
        return Err(format!("name = {:?}: use letters, digits, '-' and '_' (it names the sweep)", p.name));
    }
    in_range("contact_time_s", p.contact_time_s, 0.0, 1.0)?;
    if let Some(t) = p.reference_contact_time_s
        && !(t.is_finite() && (0.0..=1.0).contains(&t))
    {
        return Err(format!("reference_contact_time_s = {t} is outside [0, 1] (0: the event engine's curves)"));
    }
    in_range("snapshot_interval_s", p.snapshot_interval_s, 0.0, f64::MAX)?;
    in_range("slab_phi_liquid", p.slab_phi_liquid, 0.0, 0.74)?;
    in_range("slab_phi_gas", p.slab_phi_gas, 0.0, 0.74)?;
    if p.slab_phi_gas >= p.slab_phi_liquid {
        return Err(format!("slab_phi_gas = {} must be below slab_phi_liquid = {}", p.slab_phi_gas, p.slab_phi_liquid));
    }
    if p.stages.is_empty() {
        return Err("no [[stage]]: a protocol needs at least one".into());
    }
    let mut groups = BTreeSet::new();
    for (i, st) in p.stages.iter().enumerate() {
        validate_stage(st).map_err(|m| format!("stage[{i}] (group {:?}): {m}", st.group))?;
        if !groups.insert(st.group.as_str()) {
            return Err(format!("stage[{i}]: group {:?} appears twice", st.group));
        }
        if let Some(target) = &st.refines {
            validate_refines(p, i, target)?;
        }
    }
    if let Some(g) = &p.refine_group
        && !p.stages.iter().any(|st| &st.group == g && st.role == Role::Eos)
    {
        return Err(format!("refine_group = {g:?} names no stage with role = \"eos\""));
    }
    Ok(())
}

/// A stage's `refines` names an earlier EOS stage with the same settings
/// but its densities and seeds, so its runs join that stage's curves.
fn validate_refines(p: &Protocol, i: usize, target: &str) -> std::result::Result<(), String> {
    let st = &p.stages[i];
    let here = format!("stage[{i}] (group {:?}): refines = {target:?}", st.group);
    let Some(t) = p.stages[..i].iter().find(|t| t.group == target) else {
        return Err(format!("{here} names no earlier stage"));
    };
    if st.role != Role::Eos || t.role != Role::Eos {
        return Err(format!("{here}: both stages must have role = \"eos\""));
    }
    // Each axis value must be one of the stage's, so that every run lands
    // on one of its curves; a refinement may cover some of them only.
    let within = |a: &[f64], b: &[f64]| if b.is_empty() { a.is_empty() } else { !a.is_empty() && a.iter().all(|x| b.contains(x)) };
    let same = st.preset == t.preset
        && st.size_d == t.size_d
        && within(&st.amplitudes_d, &t.amplitudes_d)
        && within(&st.cell_sides_d, &t.cell_sides_d)
        && within(&st.cell_lengths_d, &t.cell_lengths_d)
        && within(&st.restitutions, &t.restitutions)
        && within(&st.contact_times_s, &t.contact_times_s)
        && st.relaxation_s == t.relaxation_s
        && st.averaging_s == t.averaging_s
        && st.threads == t.threads
        && st.placement == t.placement
        && st.sets == t.sets;
    if !same {
        return Err(format!("{here}: a refinement differs from its stage only in volume_fractions, seeds and which of its axis values it covers (preset, size, times, placement and set must match, and each axis value must be one of the stage's)"));
    }
    let (a, b) = (st.first_seed.unwrap_or(1), t.first_seed.unwrap_or(1));
    if a < b + u64::from(t.seeds) && b < a + u64::from(st.seeds) {
        return Err(format!("{here}: its seeds {a}..{} overlap {target:?}'s {b}..{}: a density both stages run would repeat a run", a + u64::from(st.seeds) - 1, b + u64::from(t.seeds) - 1));
    }
    if st.eos_phi_max.is_some() {
        return Err(format!("{here}: eos_phi_max is the refined stage's (set it there)"));
    }
    Ok(())
}

fn validate_stage(st: &Stage) -> std::result::Result<(), String> {
    if st.group.is_empty() || !st.group.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err("group: use letters, digits, '-' and '_'".into());
    }
    if !matches!(st.placement.as_str(), "random" | "slab") {
        return Err(format!("placement = {:?}: use \"random\" or \"slab\"", st.placement));
    }
    if st.seeds == 0 || st.threads == 0 {
        return Err("seeds and threads must be at least 1".into());
    }
    in_range("averaging_s", st.averaging_s, 0.0, f64::MAX)?;
    if !(st.relaxation_s >= 0.0 && st.relaxation_s.is_finite()) {
        return Err(format!("relaxation_s = {} must be ≥ 0", st.relaxation_s));
    }
    if st.volume_fractions.is_empty() {
        return Err("volume_fractions is empty".into());
    }
    let axes: [(&str, &[f64], f64); 6] = [
        ("amplitudes_d", &st.amplitudes_d, 1e3),
        ("volume_fractions", &st.volume_fractions, 0.74),
        ("cell_sides_d", &st.cell_sides_d, 1e5),
        ("cell_lengths_d", &st.cell_lengths_d, 1e5),
        ("restitutions", &st.restitutions, 1.0),
        ("contact_times_s", &st.contact_times_s, 1.0),
    ];
    for (key, values, hi) in axes {
        for x in values {
            in_range(key, *x, 0.0, hi)?;
        }
    }
    if !st.cell_sides_d.is_empty() && !st.cell_lengths_d.is_empty() {
        return Err("cell_sides_d and cell_lengths_d are two size axes: give one".into());
    }
    if let Some(s) = st.sets.iter().find(|s| !s.contains('=')) {
        return Err(format!("set entry {s:?} is not KEY=VALUE"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two presets the built-in protocols name (the root crate's tests
    /// check them against granlog-sim's).
    struct TwoPresets;
    impl Presets for TwoPresets {
        fn preset_size_d(&self, name: &str) -> Option<[f64; 3]> {
            match name {
                "small-cell" => Some([20.0, 20.0, 16.4]),
                "long-cell" => Some([160.0, 20.0, 16.4]),
                _ => None,
            }
        }
    }

    #[test]
    fn every_builtin_protocol_parses_and_validates() {
        for (name, _) in BUILTIN {
            let p = protocol(name, &TwoPresets).unwrap();
            assert_eq!(p.name, *name);
        }
    }

    fn with(edit: impl Fn(&mut toml::Table)) -> std::result::Result<Protocol, String> {
        let mut t: toml::Table = toml::from_str(BUILTIN[0].1).unwrap();
        edit(&mut t);
        let path = Path::new("p.toml");
        let p = parse(&toml::to_string(&t).unwrap(), path).map_err(|e| e.to_string())?;
        check_presets(&p, &TwoPresets).map_err(|m| format!("{}: {m}", path.display()))?;
        Ok(p)
    }

    fn stage0(t: &mut toml::Table) -> &mut toml::Table {
        t["stage"].as_array_mut().unwrap()[0].as_table_mut().unwrap()
    }

    #[test]
    fn bad_protocols_name_the_file_and_key() {
        let e = with(|t| {
            stage0(t).insert("seed".into(), 3.into());
        })
        .unwrap_err();
        assert!(e.contains("p.toml") && e.contains("unknown field `seed`"), "{e}");
        let e = with(|t| {
            stage0(t).insert("volume_fractions".into(), toml::Value::Array(vec![0.8.into()]));
        })
        .unwrap_err();
        assert!(e.contains("stage[0]") && e.contains("volume_fractions = 0.8"), "{e}");
        let e = with(|t| {
            t.insert("refine_group".into(), "long".into());
        })
        .unwrap_err();
        assert!(e.contains("refine_group"), "{e}");
        let e = with(|t| {
            let s = stage0(t).clone();
            t["stage"].as_array_mut().unwrap().push(toml::Value::Table(s));
        })
        .unwrap_err();
        assert!(e.contains("appears twice"), "{e}");
        let e = with(|t| {
            stage0(t).insert("preset".into(), "big-cell".into());
        })
        .unwrap_err();
        assert!(e.contains("preset = \"big-cell\""), "{e}");
        assert!(protocol("quik", &TwoPresets).unwrap_err().to_string().contains("unknown protocol `quik`"));
    }

    /// A copy of stage 0 (an EOS stage) that refines it, edited by `edit`.
    fn refining(edit: impl Fn(&mut toml::Table)) -> std::result::Result<Protocol, String> {
        with(|t| {
            let mut s = stage0(t).clone();
            s.insert("group".into(), "dense".into());
            s.insert("refines".into(), stage0(t)["group"].clone());
            let seeds = stage0(t)["seeds"].as_integer().unwrap();
            s.insert("first_seed".into(), (seeds + 1).into());
            s.remove("eos_phi_max");
            edit(&mut s);
            t["stage"].as_array_mut().unwrap().push(toml::Value::Table(s));
        })
    }

    #[test]
    fn a_refining_stage_differs_from_its_stage_in_densities_seeds_and_covered_axis_values_only() {
        let p = refining(|_| {}).unwrap();
        let dense = p.stages.last().unwrap();
        assert_eq!(dense.refines.as_deref(), Some(p.stages[0].group.as_str()));
        let spec = super::super::spec::spec_text(&p, "granlog reproduce", None, &[]);
        assert!(spec.contains("name = \"dense\"\nrole = \"eos\"\npreset = \"small-cell\"\nrefines = "), "{spec}");
        // Part of the stage's amplitudes: allowed.
        assert!(refining(|s| {
            let first = s["amplitudes_d"].as_array().unwrap()[0].clone();
            s.insert("amplitudes_d".into(), toml::Value::Array(vec![first]));
        })
        .is_ok());
        let bad: [(&str, toml::Value, &str); 5] = [
            ("refines", "nowhere".into(), "names no earlier stage"),
            ("averaging_s", 9.0.into(), "differs from its stage only in"),
            ("amplitudes_d", toml::Value::Array(vec![9.5.into()]), "each axis value must be one of the stage's"),
            ("first_seed", 1.into(), "overlap"),
            ("eos_phi_max", 0.2.into(), "eos_phi_max is the refined stage's"),
        ];
        for (key, value, want) in bad {
            let e = refining(|s| {
                s.insert(key.into(), value.clone());
            })
            .unwrap_err();
            assert!(e.contains(want), "{key}: {e}");
        }
    }
}

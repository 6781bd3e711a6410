//! The bad-input table for sweep specs and the sweep/reproduce CLI: every
//! case exits with the documented code (2 invalid input, 1 other) and an
//! error that names the file, key or flag at fault, without a panic and
//! without writing a plan.

mod common;
use common::sweeps::*;

struct Case {
    name: &'static str,
    /// Spec file text (written to SPEC), or None for no file.
    spec: Option<&'static str>,
    /// Arguments; SPEC, DIR and TMP are replaced.
    args: &'static [&'static str],
    code: i32,
    /// Every one of these must appear in stderr.
    stderr: &'static [&'static str],
}

const BASE: &str = "preset = \"small-cell\"\nset = [\"run.duration_s=0.02\"]\n";

macro_rules! spec {
    ($body:expr) => {
        Some(concat!("preset = \"small-cell\"\nset = [\"run.duration_s=0.02\"]\n", $body))
    };
}

const PLAN: &[&str] = &["sweep", "plan", "SPEC", "--dir", "DIR"];

const CASES: &[Case] = &[
    Case { name: "missing spec file", spec: None, args: PLAN, code: 1, stderr: &["spec.toml", "No such file"] },
    Case { name: "not TOML", spec: Some("preset = \n"), args: PLAN, code: 2, stderr: &["spec.toml"] },
    Case { name: "unknown top-level key", spec: spec!("axis = {}\n"), args: PLAN, code: 2, stderr: &["spec.toml", "unknown field `axis`"] },
    Case { name: "no base", spec: Some("[axes]\nseeds = 2\n"), args: PLAN, code: 2, stderr: &["spec.toml", "give preset"] },
    Case { name: "preset and config", spec: Some("preset = \"small-cell\"\nconfig = \"c.toml\"\n"), args: PLAN, code: 2, stderr: &["give preset"] },
    Case { name: "unknown preset", spec: Some("preset = \"tiny\"\n"), args: PLAN, code: 2, stderr: &["unknown preset 'tiny'"] },
    Case { name: "missing base config file", spec: Some("config = \"nope.toml\"\n"), args: PLAN, code: 2, stderr: &["spec.toml", "nope.toml"] },
    Case { name: "bad fixed override", spec: Some("preset = \"small-cell\"\nset = [\"drive.amplitude_d\"]\n"), args: PLAN, code: 2, stderr: &["KEY=VALUE"] },
    Case {
        name: "refines an unknown group",
        spec: Some("[[group]]\nname = \"a\"\nrole = \"eos\"\npreset = \"small-cell\"\n[[group]]\nname = \"b\"\nrole = \"eos\"\nrefines = \"c\"\npreset = \"small-cell\"\n"),
        args: PLAN,
        code: 2,
        stderr: &["spec.toml", "group 'b'", "refines = \"c\"", "earlier group"],
    },
    Case {
        name: "refines a group that is not an EOS",
        spec: Some("[[group]]\nname = \"a\"\npreset = \"small-cell\"\n[[group]]\nname = \"b\"\nrole = \"eos\"\nrefines = \"a\"\npreset = \"small-cell\"\n"),
        args: PLAN,
        code: 2,
        stderr: &["group 'b'", "role = \"eos\""],
    },
    Case {
        name: "eos_phi_max outside an EOS group",
        spec: Some("[[group]]\nname = \"a\"\npreset = \"small-cell\"\neos_phi_max = 0.25\n"),
        args: PLAN,
        code: 2,
        stderr: &["spec.toml", "group 'a'", "eos_phi_max", "role = \"eos\""],
    },
    Case {
        name: "eos_phi_max not a volume fraction",
        spec: Some("[[group]]\nname = \"a\"\nrole = \"eos\"\npreset = \"small-cell\"\neos_phi_max = 1.5\n"),
        args: PLAN,
        code: 2,
        stderr: &["group 'a'", "eos_phi_max: 1.5"],
    },
    Case { name: "unknown named axis", spec: spec!("[axes]\namplitudes = [2.1]\n"), args: PLAN, code: 2, stderr: &["axes.amplitudes", "unknown axis"] },
    Case { name: "axis not a list", spec: spec!("[axes]\namplitude = 2.1\n"), args: PLAN, code: 2, stderr: &["axes.amplitude", "must be a list"] },
    Case { name: "empty axis", spec: spec!("[axes]\nvolume_fraction = []\n"), args: PLAN, code: 2, stderr: &["axes.volume_fraction", "empty"] },
    Case { name: "repeated axis value", spec: spec!("[axes]\nvolume_fraction = [0.1, 0.1]\n"), args: PLAN, code: 2, stderr: &["appears twice"] },
    Case { name: "non-number amplitude", spec: spec!("[axes]\namplitude = [\"big\"]\n"), args: PLAN, code: 2, stderr: &["axes.amplitude", "not a number"] },
    Case { name: "fractional count", spec: spec!("[axes]\ncount = [10.5]\n"), args: PLAN, code: 2, stderr: &["axes.count", "not a particle count"] },
    Case { name: "zero seeds", spec: spec!("[axes]\nseeds = 0\n"), args: PLAN, code: 2, stderr: &["axes.seeds"] },
    Case { name: "repeated seed", spec: spec!("[axes]\nseeds = [1, 1]\n"), args: PLAN, code: 2, stderr: &["axes.seeds", "twice"] },
    Case { name: "seeds as a string", spec: spec!("[axes]\nseeds = \"3\"\n"), args: PLAN, code: 2, stderr: &["axes.seeds"] },
    Case { name: "run.seed as an axis", spec: spec!("[axes]\n\"run.seed\" = [1, 2]\n"), args: PLAN, code: 2, stderr: &["`seeds` axis"] },
    Case { name: "unknown dotted key", spec: spec!("[axes]\n\"drive.amplitud\" = [2.0]\n"), args: PLAN, code: 2, stderr: &["task 0", "amplitud"] },
    Case { name: "out-of-range axis value", spec: spec!("[axes]\nvolume_fraction = [0.1, 0.7]\n"), args: PLAN, code: 2, stderr: &["task 1", "particles.volume_fraction", "0.7"] },
    Case { name: "wrong type at a dotted key", spec: spec!("[axes]\n\"sampling.window_s\" = [\"long\"]\n"), args: PLAN, code: 2, stderr: &["task 0"] },
    Case { name: "key both fixed and swept", spec: Some("preset = \"small-cell\"\nset = [\"drive.amplitude_d=2\"]\n[axes]\namplitude = [2.1]\n"), args: PLAN, code: 2, stderr: &["drive.amplitude_d", "both in set"] },
    Case { name: "cell_side and cell_length", spec: spec!("[axes]\ncell_side = [20]\ncell_length = [40]\n"), args: PLAN, code: 2, stderr: &["cell.size_d", "already sets"] },
    Case { name: "volume_fraction and count", spec: spec!("[axes]\nvolume_fraction = [0.1]\ncount = [100]\n"), args: PLAN, code: 2, stderr: &["already sets"] },
    Case { name: "too many tasks", spec: spec!("[axes]\nseeds = 100000\nvolume_fraction = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1, 0.11]\n"), args: PLAN, code: 2, stderr: &["at most 1000000"] },
    Case { name: "groups and top-level base", spec: Some("preset = \"small-cell\"\n[[group]]\nname = \"a\"\npreset = \"small-cell\"\n"), args: PLAN, code: 2, stderr: &["not both"] },
    Case { name: "duplicate group", spec: Some("[[group]]\nname = \"a\"\npreset = \"small-cell\"\n[[group]]\nname = \"a\"\npreset = \"small-cell\"\n"), args: PLAN, code: 2, stderr: &["'a' appears twice"] },
    Case { name: "bad group name", spec: Some("[[group]]\nname = \"a b\"\npreset = \"small-cell\"\n"), args: PLAN, code: 2, stderr: &["group name 'a b'"] },
    Case { name: "bad sweep name", spec: spec!("name = \"my sweep\"\n"), args: PLAN, code: 2, stderr: &["name 'my sweep'"] },
    Case { name: "unknown role", spec: spec!("role = \"fit\"\n"), args: PLAN, code: 2, stderr: &["role", "fit"] },
    Case { name: "unknown slurm key", spec: spec!("[slurm]\nqueue = \"x\"\n"), args: PLAN, code: 2, stderr: &["unknown field `queue`"] },
    Case { name: "slurm extra not an option", spec: spec!("[slurm]\nextra = [\"account=x\"]\n"), args: PLAN, code: 2, stderr: &["slurm.extra"] },
    Case { name: "zero cpus per task", spec: spec!("[slurm]\ncpus_per_task = 0\n"), args: PLAN, code: 2, stderr: &["cpus_per_task"] },
    Case { name: "negative skip", spec: spec!("[collect]\nskip_s = -1.0\n"), args: PLAN, code: 2, stderr: &["collect.skip_s"] },
    Case { name: "zero MaxArraySize", spec: spec!(""), args: &["sweep", "plan", "SPEC", "--dir", "DIR", "--max-array-size", "0"], code: 2, stderr: &["--max-array-size"] },
    Case { name: "dir with a space", spec: spec!(""), args: &["sweep", "plan", "SPEC", "--dir", "TMP/a b"], code: 2, stderr: &["Slurm", "spaces"] },
    Case { name: "status of a non-sweep dir", spec: None, args: &["sweep", "status", "TMP"], code: 2, stderr: &["not a sweep directory"] },
    Case { name: "run of a missing dir", spec: None, args: &["sweep", "run", "TMP/none"], code: 2, stderr: &["not a sweep directory"] },
    Case { name: "collect of a non-sweep dir", spec: None, args: &["sweep", "collect", "TMP"], code: 2, stderr: &["not a sweep directory"] },
    Case { name: "task without --index", spec: None, args: &["sweep", "task", "TMP"], code: 2, stderr: &["--index"] },
    Case { name: "unknown protocol", spec: None, args: &["reproduce", "--protocol", "slow", "--dir", "DIR"], code: 2, stderr: &["slow"] },
    Case { name: "plan-only with report-only", spec: None, args: &["reproduce", "--protocol", "quick", "--dir", "DIR", "--plan-only", "--report-only"], code: 2, stderr: &["cannot be used with"] },
];

fn subst(a: &str, spec: &str, dir: &str, tmp: &str) -> String {
    a.replace("SPEC", spec).replace("DIR", dir).replace("TMP", tmp)
}

#[test]
fn bad_sweep_inputs_table() {
    let mut failures = Vec::new();
    for case in CASES {
        let tmp = tempfile::tempdir().unwrap();
        let spec = tmp.path().join("spec.toml");
        if let Some(s) = case.spec {
            std::fs::write(&spec, s).unwrap();
        }
        let dir = tmp.path().join("out");
        let (s, d, t) = (spec.to_str().unwrap(), dir.to_str().unwrap(), tmp.path().to_str().unwrap());
        let args: Vec<String> = case.args.iter().map(|a| subst(a, s, d, t)).collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = granlog(&args);
        let (_, err) = text(&o);
        let mut why = Vec::new();
        if o.status.code() != Some(case.code) {
            why.push(format!("exit {:?}, expected {}", o.status.code(), case.code));
        }
        for want in case.stderr {
            if !err.contains(want) {
                why.push(format!("stderr lacks {want:?}"));
            }
        }
        if err.contains("panicked") {
            why.push("panicked".into());
        }
        if dir.join("manifest.json").exists() {
            why.push("a manifest was written".into());
        }
        if !why.is_empty() {
            failures.push(format!("{}: {}\n    stderr: {}", case.name, why.join("; "), err.trim()));
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), CASES.len(), failures.join("\n"));
}

#[test]
fn replanning_a_different_spec_and_corrupt_manifests() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tmp.path().join("a.toml");
    std::fs::write(&spec, format!("{BASE}[axes]\nseeds = 2\n")).unwrap();
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    std::fs::write(&spec, format!("{BASE}[axes]\nseeds = 3\n")).unwrap();
    let o = granlog(&["sweep", "plan", spec.to_str().unwrap(), "--dir", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("manifest.json already exists; pass --force"), "{:?}", text(&o));

    let d = dir.to_str().unwrap();
    for (what, content) in [("not JSON", "{"), ("foreign JSON", "{\"format\": \"other/1\"}")] {
        std::fs::write(dir.join("manifest.json"), content).unwrap();
        let o = granlog(&["sweep", "status", d]);
        assert_eq!(o.status.code(), Some(2), "{what}");
        assert!(text(&o).1.contains("manifest.json"), "{what}: {:?}", text(&o));
    }
    // A manifest whose task escapes DIR is refused, not followed.
    plan(&spec, &dir, &["--force"]);
    let text_m = std::fs::read_to_string(dir.join("manifest.json")).unwrap().replace("runs/00000-main.mcap", "../../etc/x.mcap");
    std::fs::write(dir.join("manifest.json"), text_m).unwrap();
    let o = granlog(&["sweep", "task", d, "--index", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("inconsistent"), "{:?}", text(&o));

    // reproduce --report-only on a sweep that is not a reproduction.
    plan(&spec, &dir, &["--force"]);
    let o = granlog(&["reproduce", "--protocol", "quick", "--dir", d, "--report-only"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("not a reproduction"), "{:?}", text(&o));
}

//! The Python snippet of docs/analysis.md (stock `mcap` reader + `mcap_protobuf`
//! decoder + pandas) run against real logs, and checked against
//! `granlog analyze eos`. Needs $GRANLOG_PYTHON (an interpreter with those
//! packages, e.g. .venv/bin/python from .ci/python-venv.sh); skipped with a
//! message otherwise, unless GRANLOG_REQUIRE_PYTHON=1.

mod common;
use granlog::config;
use granlog::record::McapSink;
use granlog::run::run_config;
use std::path::{Path, PathBuf};
use std::process::Command;

fn snippet() -> String {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/analysis.md")).unwrap();
    let start = doc.find("<!-- python-eos-snippet -->").expect("snippet start marker");
    let end = doc.find("<!-- /python-eos-snippet -->").expect("snippet end marker");
    let block = &doc[start..end];
    let code_start = block.find("```python\n").expect("python fence") + "```python\n".len();
    let code_end = block[code_start..].find("```").expect("closing fence") + code_start;
    block[code_start..code_end].to_string()
}

fn make(path: &Path, phi: f64, seed: u64) {
    let sets = vec![
        "cell.size_d=[8,8,16.4]".to_string(),
        "contact.contact_time_s=1e-4".into(),
        format!("particles.volume_fraction={phi}"),
        "run.duration_s=0.25".into(),
        format!("run.seed={seed}"),
    ];
    let cfg = config::resolve(config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    run_config(cfg, McapSink::create(path, true).unwrap()).unwrap();
}

fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let cols: Vec<String> = lines.next().unwrap().split(',').map(|s| s.to_string()).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect()).collect();
    (cols, rows)
}

#[test]
fn readme_python_snippet_matches_granlog_eos() {
    let Ok(python) = std::env::var("GRANLOG_PYTHON") else {
        if std::env::var("GRANLOG_REQUIRE_PYTHON").as_deref() == Ok("1") {
            panic!("GRANLOG_REQUIRE_PYTHON=1 but GRANLOG_PYTHON is not set");
        }
        eprintln!("skipped: set GRANLOG_PYTHON to a Python with mcap, mcap-protobuf-support and pandas (.ci/python-venv.sh makes one)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let logs: Vec<PathBuf> = [(0.08, 1), (0.08, 2), (0.12, 1)]
        .iter()
        .map(|&(phi, seed)| {
            let p = dir.path().join(format!("run_{phi}_{seed}.mcap"));
            make(&p, phi, seed);
            p
        })
        .collect();
    let script = dir.path().join("eos.py");
    std::fs::write(&script, snippet()).unwrap();
    let out = Command::new(&python).arg(&script).args(&logs).output().unwrap();
    assert!(out.status.success(), "python failed: {}", String::from_utf8_lossy(&out.stderr));
    let (pcols, prows) = parse_csv(&String::from_utf8_lossy(&out.stdout));
    assert_eq!(pcols, ["v", "phi", "p_pa", "p_err_pa", "n_runs", "periods"]);

    let csv = dir.path().join("eos.csv");
    let mut args: Vec<&str> = vec!["analyze", "eos"];
    args.extend(logs.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--output", csv.to_str().unwrap()]);
    let g = Command::new(common::bin()).args(&args).output().unwrap();
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    let (_, grows) = parse_csv(&std::fs::read_to_string(&csv).unwrap());
    assert_eq!(prows.len(), 2);
    assert_eq!(grows.len(), 2);
    for (p, g) in prows.iter().zip(&grows) {
        // granlog columns: v, phi, p_pa, p_err_pa, temperature_j, n_runs, periods, p_err_seeds_pa, p_err_blocks_pa, tau_windows
        assert!((p[0] - g[0]).abs() < 1e-12 * g[0] && (p[1] - g[1]).abs() < 1e-15);
        assert!((p[2] - g[2]).abs() < 1e-12 * g[2], "P: python {} granlog {}", p[2], g[2]);
        assert_eq!(p[4], g[5], "n_runs");
        assert_eq!(p[5], g[6], "periods");
        if g[5] >= 2.0 {
            assert!((p[3] - g[7]).abs() < 1e-9 * g[7], "P_err over seeds: python {} granlog {}", p[3], g[7]);
            assert!(g[3] >= g[7], "P_err is at least the seed error");
        }
    }
}

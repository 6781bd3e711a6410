//! Planning with a host that is not granlog-sim (tests/common): the crate
//! expands axes and seeds, chunks arrays, writes the directory, and keeps the
//! host's errors as the sources of its own.

mod common;
use common::{Toy, opts, spec};
use granlog_sweep::spec::plan_text;
use granlog_sweep::{Error, Manifest, Sweep};
use std::path::Path;

const TWO_AXES: &str = "name = \"t\"\npreset = \"toy\"\n[axes]\ncount = [10, 20]\n\"run.dt_s\" = [0.01, 0.02, 0.05]\nseeds = [3, 4]\n";

#[test]
fn axes_expand_with_seeds_outermost_and_the_first_axis_slowest() {
    let p = plan_text(&Toy, Path::new("t.toml"), TWO_AXES, 1000).unwrap().manifest;
    assert_eq!(p.tasks.len(), 12);
    // Named axes come before dotted keys in expansion order (count is the
    // last named kind, after the dotted ones): run.dt_s varies slowest.
    let set: Vec<&[String]> = p.tasks.iter().map(|t| &t.set[..]).collect();
    assert_eq!(set[0], ["run.dt_s=0.01", "particles.count=10", "run.seed=3"]);
    assert_eq!(set[1], ["run.dt_s=0.01", "particles.count=20", "run.seed=3"]);
    assert_eq!(set[2], ["run.dt_s=0.02", "particles.count=10", "run.seed=3"]);
    assert_eq!(set[6], ["run.dt_s=0.01", "particles.count=10", "run.seed=4"]);
    assert!(p.tasks.iter().enumerate().all(|(i, t)| t.index == i && t.output == format!("runs/{i:05}-main.mcap")));
    // The cost is the host's resolution: particles x duration / dt.
    assert_eq!((p.tasks[1].n_particles, p.tasks[1].steps), (20, 100));
    assert_eq!((p.tasks[5].n_particles, p.tasks[5].steps), (20, 20));
}

#[test]
fn arrays_are_chunked_below_max_array_size() {
    let p = plan_text(&Toy, Path::new("t.toml"), TWO_AXES, 5).unwrap().manifest;
    let chunks: Vec<(usize, usize)> = p.chunks.iter().map(|c| (c.offset, c.count)).collect();
    assert_eq!(chunks, [(0, 5), (5, 5), (10, 2)]);
    // One thread per task unless the spec says otherwise.
    assert!(p.chunks.iter().all(|c| c.cpus_per_task == 1));
}

#[test]
fn a_config_the_host_refuses_names_the_task_and_keeps_the_host_error() {
    let text = "preset = \"toy\"\n[axes]\n\"particles.count\" = [10, -1]\n";
    let e = plan_text(&Toy, Path::new("bad.toml"), text, 1000).unwrap_err();
    let Error::Config { context, source, .. } = &e else { panic!("{e:?}") };
    assert_eq!(context, "group 'main' task 1 (particles.count=-1, seed=7)");
    assert_eq!(source.to_string(), "particles.count: -1 must be > 0");
    // The CLI's one line (its exit code, 2, is the binary's: tests/sweep_bad_inputs.rs).
    let line = granlog_schema::error::with_causes(&e);
    assert_eq!(line, "invalid config file bad.toml: group 'main' task 1 (particles.count=-1, seed=7): particles.count: -1 must be > 0");
}

#[test]
fn a_preset_the_host_does_not_know_is_a_base_config_error() {
    let e = plan_text(&Toy, Path::new("s.toml"), "preset = \"nope\"\n", 1000).unwrap_err();
    assert_eq!(granlog_schema::error::with_causes(&e), "invalid config file s.toml: group 'main': base config: no preset 'nope'");
}

#[test]
fn a_value_given_twice_is_refused() {
    let text = "preset = \"toy\"\nset = [\"run.seed=1\"]\n[axes]\n\"run.dt_s\" = [0.01, 1e-2]\n";
    let e = plan_text(&Toy, Path::new("s.toml"), text, 1000).unwrap_err();
    assert!(e.to_string().contains("the value 0.01 appears twice"), "{e}");
}

#[test]
fn plan_writes_the_directory_and_keeps_a_different_plan_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let s = spec(tmp.path(), "t", TWO_AXES);
    let dir = tmp.path().join("sw");
    let r = granlog_sweep::plan(&Toy, &s, &dir, &opts(1000)).unwrap();
    assert_eq!((r.tasks, r.unchanged, r.array_commands.len()), (12, false, 1));
    for f in ["manifest.json", "sweep.toml", "base-main.toml", "array.sbatch", "collect.sbatch", "submit.sh"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let sw = Sweep::open(&dir).unwrap();
    // The task's table is the base file plus the task's overrides.
    let t = sw.task_table(&Toy, &sw.manifest.tasks[7]).unwrap();
    assert_eq!(t["particles"]["count"].as_integer(), Some(20));
    assert_eq!(t["run"]["seed"].as_integer(), Some(4));
    assert_eq!(t["run"]["threads"].as_integer(), Some(1));
    // Again: unchanged. Another spec: refused without --force.
    assert!(granlog_sweep::plan(&Toy, &s, &dir, &opts(1000)).unwrap().unchanged);
    let other = spec(tmp.path(), "t", &TWO_AXES.replace("[3, 4]", "[3]"));
    let e = granlog_sweep::plan(&Toy, &other, &dir, &opts(1000)).unwrap_err();
    assert!(matches!(e, Error::OutputExists(_)), "{e:?}");
    let forced = granlog_sweep::PlanOptions { force: true, ..opts(1000) };
    assert_eq!(granlog_sweep::plan(&Toy, &other, &dir, &forced).unwrap().tasks, 6);
}

#[test]
fn a_manifest_that_is_not_one_keeps_the_parser_error_as_its_source() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("manifest.json"), "{ not json").unwrap();
    let e = Manifest::read(tmp.path()).unwrap_err();
    let Error::Manifest { source, .. } = &e else { panic!("{e:?}") };
    assert!(std::error::Error::source(&e).is_some());
    assert!(granlog_schema::error::with_causes(&e).ends_with(&format!("not a granlog sweep manifest: {source}")));
    let missing = Sweep::open(&tmp.path().join("nowhere")).unwrap_err();
    assert!(missing.to_string().contains("is not a sweep directory"), "{missing}");
}

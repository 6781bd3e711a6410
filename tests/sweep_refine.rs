//! Adaptive EOS sampling in `reproduce`: the densities `analyze maxwell
//! --suggest` names become groups that refine the EOS group, appended to the
//! plan (every earlier task keeps its index, config and log), and collect
//! pools their runs into the curves they were planned for.

mod common;
use granlog::sweep::collect::Curve;
use granlog::sweep::manifest::Role;
use granlog::sweep::refine::{self, CurveRefinement, RefinePlan};
use granlog::sweep::reproduce::{protocol, spec_text};
use std::collections::BTreeMap;
use std::path::Path;
use common::sweeps::*;

fn quick_refinement() -> RefinePlan {
    RefinePlan {
        format: refine::REFINE_FORMAT.into(),
        from_group: "eos".into(),
        points_per_curve: 2,
        curves: vec![CurveRefinement {
            curve: "eos".into(),
            group: "eos-refine".into(),
            parameters: BTreeMap::from([("drive.amplitude_d".to_string(), granlog::sweep::manifest::ParamValue::Float(2.1))]),
            suggest_phi: vec![0.01809, 0.0339],
            seeds: vec![1001, 1002, 1003],
            p_coex_pa_before: 17.2,
            p_coex_err_pa_before: 0.06,
            linear_p_coex_err_pa_before: Some(0.06),
            expected_p_coex_err_pa_after: Some(0.04),
        }],
        skipped: vec![],
    }
}

#[test]
fn a_refinement_appends_runs_that_match_the_curve_they_refine() {
    let p = protocol("quick", &granlog::sweep::SimConfig).unwrap();
    let path = Path::new("sweep.toml");
    let before = granlog::sweep::spec::plan_text(path, &spec_text(&p, "granlog reproduce", None, &[]), 1000).unwrap().manifest;
    let r = quick_refinement();
    let planned = granlog::sweep::spec::plan_text(path, &spec_text(&p, "granlog reproduce", Some(&r), &[]), 1000).unwrap();
    let after = &planned.manifest;
    assert!(after.extends(&before), "refinement only appends");
    assert!(!before.extends(after));
    assert_eq!(after.tasks.len(), before.tasks.len() + 6);
    let g = after.group("eos-refine").unwrap();
    assert_eq!(g.refines.as_deref(), Some("eos"));
    assert_eq!(g.role, Role::Eos);
    let eos = before.tasks.iter().find(|t| t.group == "eos").unwrap();
    let base_of = |group: &str| {
        let g = after.group(group).unwrap();
        let text = &planned.base_configs.iter().find(|b| b.0 == g.base_config).unwrap().1;
        toml::from_str::<toml::Table>(text).unwrap()
    };
    // Same stage settings as the grid: base config and every override but the
    // density and seed.
    assert_eq!(base_of("eos-refine"), base_of("eos"));
    let mut phis = vec![];
    for t in after.tasks.iter().filter(|t| t.group == "eos-refine") {
        assert_eq!(t.parameters.keys().collect::<Vec<_>>(), eos.parameters.keys().collect::<Vec<_>>());
        assert_eq!(t.parameters["drive.amplitude_d"], eos.parameters["drive.amplitude_d"]);
        assert!(t.seed >= refine::SEED_BASE);
        assert_eq!(t.steps, eos.steps);
        phis.push(t.parameters["particles.volume_fraction"].as_f64().unwrap());
    }
    phis.sort_by(f64::total_cmp);
    phis.dedup();
    assert_eq!(phis, [0.01809, 0.0339]);
}

#[test]
fn a_plan_that_only_appends_needs_extend_and_keeps_every_log() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let p = protocol("quick", &granlog::sweep::SimConfig).unwrap();
    let spec_path = dir.join("sweep.toml");
    let opts = |extend| granlog::sweep::PlanOptions { max_array_size: 1000, force: false, extend, granlog: bin().into() };
    std::fs::create_dir_all(&dir).unwrap();
    let first = granlog::sweep::spec::plan_text(&spec_path, &spec_text(&p, "c", None, &[]), 1000).unwrap();
    let r = granlog::sweep::plan_planned(&spec_path, first, &dir, &opts(false)).unwrap();
    assert_eq!(r.appended_tasks, 0);
    let n = r.tasks;
    let refined = || granlog::sweep::spec::plan_text(&spec_path, &spec_text(&p, "c", Some(&quick_refinement()), &[]), 1000).unwrap();
    // Without `extend`, a changed plan is refused as before.
    assert!(granlog::sweep::plan_planned(&spec_path, refined(), &dir, &opts(false)).is_err());
    let r = granlog::sweep::plan_planned(&spec_path, refined(), &dir, &opts(true)).unwrap();
    assert_eq!((r.tasks, r.appended_tasks, r.unchanged), (n + 6, 6, false));
    // Planned again: unchanged.
    let r = granlog::sweep::plan_planned(&spec_path, refined(), &dir, &opts(true)).unwrap();
    assert!(r.unchanged && r.appended_tasks == 0);
    // A plan that changes an existing task is not an extension.
    let mut q = p.clone();
    q.stages[0].seeds = 2;
    let changed = granlog::sweep::spec::plan_text(&spec_path, &spec_text(&q, "c", Some(&quick_refinement()), &[]), 1000).unwrap();
    assert!(granlog::sweep::plan_planned(&spec_path, changed, &dir, &opts(true)).is_err());
}

/// Stand-in analyzers: maxwell answers with a suggestion list.
const JSON: &str = r#"'{"p_ea_pa": 1.25, "p_ea_err_pa": 0.5, "linear_p_ea_err_pa": 0.5, "suggest_phi": [0.015, 0.015000001, 0.025, 0.03], "suggest": [{"phi": 0.015, "v": 66.7, "expected_p_ea_err_pa": 0.4}, {"phi": 0.015000001, "v": 66.7, "expected_p_ea_err_pa": 0.35}, {"phi": 0.025, "v": 40, "expected_p_ea_err_pa": 0.3}, {"phi": 0.03, "v": 33, "expected_p_ea_err_pa": 0.2}]}'"#;

#[test]
fn refinement_runs_join_their_curve_and_decide_reads_the_suggestions() {
    let tmp = tempfile::tempdir().unwrap();
    let fake = fake_analyzers(tmp.path(), "--skip <S> --json --plot <P> --output <O> --suggest <N>", JSON);
    let calls = tmp.path().join("calls.log");
    let spec = tmp.path().join("r.toml");
    std::fs::write(
        &spec,
        format!(
            "name = \"r\"\n\
             [[group]]\nname = \"eos\"\nrole = \"eos\"\npreset = \"small-cell\"\n{TINY_SETS}\nskip_s = 0.0\n[group.axes]\namplitude = [2.1]\nvolume_fraction = [0.01, 0.02]\n\
             [[group]]\nname = \"eos-refine\"\nrole = \"eos\"\nrefines = \"eos\"\npreset = \"small-cell\"\n{TINY_SETS}\nskip_s = 0.0\n\
             [group.axes]\n\"drive.amplitude_d\" = [2.1]\nvolume_fraction = [0.015]\nseeds = [1001]\n"
        ),
    )
    .unwrap();
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    ok(granlog(&["sweep", "run", d, "--jobs", "2", "--quiet"]));
    let env = [("GRANLOG_ANALYZE_BIN", fake.to_str().unwrap()), ("FAKE_LOG", calls.to_str().unwrap())];
    let out = ok(granlog_env(&["sweep", "collect", d, "--json", "--quiet"], &env));
    let c: serde_json::Value = serde_json::from_str(&out).unwrap();
    let curves = c["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 1, "one curve, not one per group: {curves:?}");
    assert_eq!(curves[0]["id"], "eos");
    assert_eq!(curves[0]["tasks"], serde_json::json!([0, 1, 2]));
    let log = std::fs::read_to_string(&calls).unwrap();
    let eos_call = log.lines().find(|l| l.starts_with("eos ")).unwrap();
    assert!(eos_call.contains("-eos-refine.mcap"), "the refinement's log is in the curve's EOS: {eos_call}");
    assert!(log.lines().any(|l| l.starts_with("maxwell ") && l.contains("--suggest 4")), "{log}");

    // decide: distinct densities (after rounding to 4 digits), the expected
    // error of the last one kept, seeds from SEED_BASE.
    let curve = Curve {
        id: "eos".into(),
        group: "eos".into(),
        role: Role::Eos,
        parameters: BTreeMap::from([("drive.amplitude_d".to_string(), granlog::sweep::manifest::ParamValue::Float(2.1))]),
        tasks: vec![0, 1, 2],
        complete: vec![0, 1, 2],
        eos_curve: None,
    };
    let other = Curve { id: "gone".into(), ..curve.clone() };
    let plan = refine::decide(&dir, &[curve, other], "eos", 2, 3);
    assert_eq!(plan.curves.len(), 1);
    let r = &plan.curves[0];
    assert_eq!((r.group.as_str(), r.suggest_phi.clone(), r.seeds.clone()), ("eos-refine-0", vec![0.015, 0.025], vec![1001, 1002, 1003]));
    assert_eq!(r.expected_p_coex_err_pa_after, Some(0.3));
    assert_eq!((r.p_coex_pa_before, r.p_coex_err_pa_before), (1.25, 0.5));
    assert_eq!(plan.skipped.len(), 1, "the curve without a maxwell result is listed: {:?}", plan.skipped);
    assert!(plan.skipped[0].reason.contains("maxwell-gone.json"));
    plan.write(&dir).unwrap();
    assert_eq!(RefinePlan::read(&dir).unwrap(), Some(plan));
    std::fs::write(dir.join(refine::REFINE_FILE), "{}").unwrap();
    let e = RefinePlan::read(&dir).unwrap_err().to_string();
    assert!(e.contains("refine.json") && e.contains("not a granlog refinement plan"), "{e}");
}

#[test]
fn a_stage_added_to_a_refined_protocol_only_appends() {
    // A directory planned with the protocol and its refinement, then a
    // protocol that has gained a stage: the groups already planned keep
    // their order (and their tasks their indices), the new stage follows.
    let mut p = protocol("quick", &granlog::sweep::SimConfig).unwrap();
    let path = Path::new("sweep.toml");
    let r = quick_refinement();
    let before = granlog::sweep::spec::plan_text(path, &spec_text(&p, "c", Some(&r), &[]), 1000).unwrap().manifest;
    let planned: Vec<String> = before.groups.iter().map(|g| g.name.clone()).collect();
    assert_eq!(planned.last().map(String::as_str), Some("eos-refine"));
    let mut extra = p.stages.iter().find(|s| s.group == "eos").unwrap().clone();
    extra.group = "eos-late".into();
    extra.restitutions = vec![0.9];
    p.stages.insert(1, extra);
    // Without the planned order the new stage would land in the middle...
    let naive = granlog::sweep::spec::plan_text(path, &spec_text(&p, "c", Some(&r), &[]), 1000).unwrap().manifest;
    assert!(!naive.extends(&before), "inserting in protocol order moves planned tasks");
    // ...with it, after every planned group.
    let after = granlog::sweep::spec::plan_text(path, &spec_text(&p, "c", Some(&r), &planned), 1000).unwrap().manifest;
    assert!(after.extends(&before), "the new stage only appends");
    assert!(after.tasks.len() > before.tasks.len());
    assert_eq!(after.groups.last().map(|g| g.name.as_str()), Some("eos-late"));
    assert!(after.tasks[before.tasks.len()..].iter().all(|t| t.group == "eos-late"));
}

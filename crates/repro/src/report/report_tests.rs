use granlog_analysis::analysis::json::to_string_pretty_sorted;

/// `text` read into `T` and written again: the same keys, each with
/// the same value (a number through its shortest round-trip form).
fn same<T: serde::de::DeserializeOwned + serde::Serialize>(text: &str) -> Result<(), String> {
    let t: T = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let back = to_string_pretty_sorted(&t).map_err(|e| e.to_string())?;
    let (a, mut b): (serde_json::Value, serde_json::Value) = (serde_json::from_str(text).unwrap(), serde_json::from_str(&back).unwrap());
    crate::json_compare_tests::drop_added_nulls(&a, &mut b);
    if a == b { Ok(()) } else { Err(format!("does not survive a round trip through its type:\n{}\n---\n{back}", text.chars().take(2000).collect::<String>())) }
}

/// What the current analyzers write survives a round trip through their
/// types (the paper-amplitudes collect was written by them; a file kept
/// from an earlier collect, its logs gone, may lack keys added since, which
/// come back null and are not counted as a difference).
fn round_trip(sub: &str, text: &str) -> Result<(), String> {
    struct Same;
    impl super::WithResult for Same {
        type Out = Result<(), String>;
        fn with<T: serde::de::DeserializeOwned + serde::Serialize>(self, text: &str) -> Self::Out {
            same::<T>(text)
        }
    }
    super::with_result_of(sub, text, Same).unwrap_or_else(|| Err(format!("no result type for `analyze {sub}`")))
}

/// Every analyzer step output of the committed reproductions reads into
/// its result type: a field retyped fails here, where the summary's
/// reader would take the file as absent. A key the type no longer has
/// (renamed or dropped) fails the round trip below.
#[test]
fn every_committed_step_output_reads_into_its_result_type() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reproduction");
    let mut read = std::collections::BTreeMap::<String, usize>::new();
    for name in ["quick", "standard", "paper-amplitudes"] {
        let dir = root.join(name);
        let collected: super::Collected = serde_json::from_str(&std::fs::read_to_string(dir.join("collect/collected.json")).unwrap()).unwrap();
        for step in collected.steps.iter().filter(|s| s.state == super::StepState::Ok) {
            let Some(f) = &step.stdout_file else { continue };
            let text = std::fs::read_to_string(dir.join(f)).unwrap();
            if name == "paper-amplitudes" {
                round_trip(&step.subcommand, &text).unwrap_or_else(|e| panic!("{name}/{f}: {e}"));
            }
            match super::result_cells(&step.subcommand, &text) {
                Some(r) => {
                    let r = r.unwrap_or_else(|e| panic!("{name}/{f}: not an `analyze {}` result: {e}", step.subcommand));
                    if name == "paper-amplitudes" {
                        assert!(r.unknown.is_empty(), "{name}/{f}: keys the type lacks: {:?}", r.unknown);
                    }
                    *read.entry(step.subcommand.clone()).or_default() += 1;
                }
                None => panic!("{name}/{f}: no result type for `analyze {}`", step.subcommand),
            }
        }
    }
    for sub in ["maxwell", "coexistence", "lever", "compare", "correlate", "work", "sizes", "phases"] {
        assert!(read.get(sub).copied().unwrap_or(0) > 0, "no committed output of `analyze {sub}` was read: {read:?}");
    }
}

#[test]
fn a_json_object_of_other_keys_is_not_a_result_though_every_field_has_a_default() {
    let e = super::result_cells("maxwell", r#"{"analyzer": "maxwell", "p_coex": 1.25}"#).unwrap().err().unwrap();
    assert_eq!(e, "none of its keys is one of the result's: analyzer, p_coex");
    // One key it knows and one it does not: read, the other key named.
    let r = super::result_cells("correlate", r#"{"correlation_zero_lag": -0.4, "renamed_key": 1}"#).unwrap().unwrap();
    assert_eq!(r.unknown, ["renamed_key"]);
    assert!(super::result_cells("eos", "{}").is_none());
}

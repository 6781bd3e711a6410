//! A test helper shared by the library's tests and tests/analyzer_json.rs
//! (which includes this file by path): comparing a committed file with its
//! read-back through the current type.

/// Removes from `back` (a file read into its type and written again) the
/// keys `written` (the file as it was) lacks that came back null: a key
/// added after a file was written reads as its default and is written
/// null, so a file of an older granlog that reads back to the same values
/// equals `written` afterwards. A key `written` has that `back` lacks
/// (dropped or renamed), or any other difference, is left to differ.
pub fn drop_added_nulls(written: &serde_json::Value, back: &mut serde_json::Value) {
    use serde_json::Value;
    match (written, back) {
        (Value::Object(t), Value::Object(b)) => {
            b.retain(|k, v| t.contains_key(k) || !v.is_null());
            for (k, v) in b.iter_mut() {
                if let Some(tv) = t.get(k) {
                    drop_added_nulls(tv, v);
                }
            }
        }
        (Value::Array(t), Value::Array(b)) => t.iter().zip(b.iter_mut()).for_each(|(t, b)| drop_added_nulls(t, b)),
        _ => {}
    }
}

#[test]
fn an_added_null_key_is_dropped_and_a_dropped_key_still_differs() {
    let v = |s: &str| -> serde_json::Value { serde_json::from_str(s).unwrap() };
    let written = v(r#"{"runs": [{"a": 1, "b": null}]}"#);
    let mut added = v(r#"{"runs": [{"a": 1, "b": null, "c": null}]}"#);
    drop_added_nulls(&written, &mut added);
    assert_eq!(added, written);
    let mut dropped = v(r#"{"runs": [{"a": 1}]}"#);
    drop_added_nulls(&written, &mut dropped);
    assert_ne!(dropped, written);
    let mut added_value = v(r#"{"runs": [{"a": 1, "b": null, "c": 2}]}"#);
    drop_added_nulls(&written, &mut added_value);
    assert_ne!(added_value, written);
}

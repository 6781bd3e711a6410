//! The sorting serialiser against its oracle: serde_json's own map (which
//! sorts its keys) printed by serde_json. Every serde data-model shape a
//! result can take is covered, in pretty and compact form.

use granlog_analysis::analysis::json::{to_string_pretty_sorted, to_string_sorted};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};

#[derive(Serialize)]
enum Shape {
    Unit,
    Newtype(f64),
    Tuple(u32, String),
    Struct { zeta: f64, alpha: Vec<f64> },
}

#[derive(Serialize)]
struct Inner {
    z_last: Option<f64>,
    a_first: bool,
}

#[derive(Serialize)]
#[serde(tag = "kind")]
enum Tagged {
    Plate { y_m: f64 },
}

#[derive(Serialize)]
struct Unit;

#[derive(Serialize)]
struct Newtype(i64);

#[derive(Serialize)]
struct Outer {
    zz: f64,
    nan: f64,
    neg_zero: f64,
    tiny: f64,
    big: u64,
    neg: i32,
    text: &'static str,
    escaped: String,
    ch: char,
    none: Option<u8>,
    unit: (),
    unit_struct: Unit,
    newtype: Newtype,
    empty_vec: Vec<f64>,
    empty_map: BTreeMap<String, f64>,
    empty_inner: Vec<Inner>,
    inners: Vec<Inner>,
    nested: Vec<Vec<f64>>,
    shapes: Vec<Shape>,
    tagged: Tagged,
    int_keys: HashMap<u32, &'static str>,
    str_keys: HashMap<String, Inner>,
    tuple: (f64, &'static str),
    #[serde(flatten)]
    flat: Inner,
    #[serde(skip_serializing_if = "Option::is_none")]
    skipped: Option<f64>,
    #[serde(rename = "b_renamed")]
    renamed: f32,
}

fn sample() -> Outer {
    Outer {
        zz: 1.0,
        nan: f64::NAN,
        neg_zero: -0.0,
        tiny: 1.234e-300,
        big: u64::MAX,
        neg: -7,
        text: "plain",
        escaped: "quote \" tab \t newline \n é ∂".into(),
        ch: 'φ',
        none: None,
        unit: (),
        unit_struct: Unit,
        newtype: Newtype(-3),
        empty_vec: vec![],
        empty_map: BTreeMap::new(),
        empty_inner: vec![],
        inners: vec![Inner { z_last: Some(0.1), a_first: true }, Inner { z_last: None, a_first: false }],
        nested: vec![vec![], vec![1.5, f64::INFINITY]],
        shapes: vec![Shape::Unit, Shape::Newtype(2.5), Shape::Tuple(4, "x".into()), Shape::Struct { zeta: 0.3, alpha: vec![1.0] }],
        tagged: Tagged::Plate { y_m: 1e-3 },
        int_keys: HashMap::from([(10, "ten"), (2, "two"), (33, "thirty-three")]),
        str_keys: HashMap::from([("b".to_string(), Inner { z_last: Some(2.0), a_first: true }), ("a".to_string(), Inner { z_last: None, a_first: false })]),
        tuple: (0.5, "half"),
        flat: Inner { z_last: Some(9.0), a_first: false },
        skipped: None,
        renamed: 0.1,
    }
}

#[test]
fn pretty_matches_serde_json_sorted_map() {
    let v = sample();
    let oracle = serde_json::to_string_pretty(&serde_json::to_value(&v).unwrap()).unwrap();
    assert_eq!(to_string_pretty_sorted(&v).unwrap(), oracle);
    // The layout is serde_json's, not something the comparison shares.
    assert!(oracle.contains("\"empty_vec\": [],\n"), "{oracle}");
    assert!(oracle.contains("\"a_first\": false,\n  \"b_renamed\""), "{oracle}");
}

#[test]
fn compact_matches_serde_json_sorted_map() {
    let v = sample();
    let oracle = serde_json::to_string(&serde_json::to_value(&v).unwrap()).unwrap();
    assert_eq!(to_string_sorted(&v).unwrap(), oracle);
    assert!(oracle.starts_with("{\"a_first\":false,\"b_renamed\":"), "{oracle}");
}

#[test]
fn keys_sort_whatever_the_field_order() {
    #[derive(Serialize)]
    struct Physics {
        p_pa: f64,
        phi: f64,
        a_d: f64,
    }
    let s = to_string_sorted(&Physics { p_pa: 17.2, phi: 0.1, a_d: 2.1 }).unwrap();
    assert_eq!(s, r#"{"a_d":2.1,"p_pa":17.2,"phi":0.1}"#);
    let top = to_string_pretty_sorted(&vec![1u8, 2]).unwrap();
    assert_eq!(top, "[\n  1,\n  2\n]");
}

#[test]
fn a_key_that_is_not_a_scalar_is_an_error() {
    let m: BTreeMap<Vec<u8>, u8> = BTreeMap::from([(vec![1], 1)]);
    assert!(to_string_sorted(&m).is_err());
    assert!(serde_json::to_string(&m).is_err());
}

use super::*;
use serde::Serialize;
use granlog_analysis::analysis::json::Finite;

#[derive(Serialize)]
struct Point {
    p_pa: f64,
    p_err_pa: f64,
    phi: Finite,
    phi_err: Finite,
    runs: usize,
}

#[derive(Serialize)]
struct Fit {
    /// Declared out of order: the report sorts, as the JSON does.
    zeta: f64,
    path: &'static str,
    inner: Point,
    points: Vec<Point>,
    small: Vec<f64>,
    long: Vec<f64>,
    kind: Kind,
    missing: Option<f64>,
}

#[derive(Serialize)]
enum Kind {
    Linear,
}

fn point(p: f64) -> Point {
    Point { p_pa: p, p_err_pa: 0.25, phi: Finite(0.1), phi_err: Finite(f64::NAN), runs: 3 }
}

fn fit() -> Fit {
    Fit {
        zeta: 2.0e-5,
        path: "/runs/x/00042-long.mcap",
        inner: point(17.5),
        points: vec![point(1.0), point(2.0)],
        small: vec![1.0, 0.5],
        long: vec![0.0; 9],
        kind: Kind::Linear,
        missing: None,
    }
}

#[test]
fn scalars_become_rows_with_their_errors_beside_them() {
    let md = markdown(&Node::of(&fit()).unwrap());
    let rows: Vec<&str> = md.lines().take_while(|l| !l.is_empty()).collect();
    assert_eq!(
        rows,
        [
            "| key | value |",
            "|---|---|",
            "| inner.p_pa | 17.500000 ± 0.250000 |",
            "| inner.phi | 0.100000 |",
            "| inner.runs | 3 |",
            "| kind | Linear |",
            "| long | [9 values] |",
            "| missing | null |",
            "| path | 00042-long.mcap |",
            "| small | [1.000000, 0.500000] |",
            "| zeta | 2.0000e-5 |",
        ]
    );
}

#[test]
fn a_list_of_objects_is_a_table_and_a_result_that_is_one_too() {
    let md = markdown(&Node::of(&fit()).unwrap());
    assert!(md.contains("\n`points`:\n\n| p_pa | phi | runs |\n|---|---|---|\n| 1.000000 ± 0.250000 | 0.100000 | 3 |\n| 2.000000 ± 0.250000 | 0.100000 | 3 |\n"), "{md}");
    let top = markdown(&Node::of(&vec![fit()]).unwrap());
    let head = top.lines().nth(1).unwrap();
    assert_eq!(head, "| inner.p_pa | inner.phi | inner.runs | kind | long | missing | path | points | small | zeta |");
    assert!(top.contains("| [2 values] |"), "{top}");
}

#[test]
fn non_finite_numbers_are_null_and_an_absent_error_is_not_shown() {
    assert_eq!(Node::of(&f64::NAN).unwrap(), Node::Null);
    assert_eq!(Node::of(&Finite(f64::INFINITY)).unwrap(), Node::Null);
    let md = markdown(&Node::of(&point(1.0)).unwrap());
    assert!(md.contains("| phi | 0.100000 |") && !md.contains("phi_err"), "{md}");
}

#[test]
fn a_table_leaves_deeper_structure_to_the_json() {
    #[derive(Serialize)]
    struct Run {
        p_pa: f64,
        fit: Fit,
    }
    let md = markdown(&Node::of(&vec![Run { p_pa: 1.0, fit: fit() }]).unwrap());
    assert_eq!(md, "\n| p_pa |\n|---|\n| 1.000000 |\n");
}

//! What REPORT.md shows of an analyzer's result: the result read into its
//! own type (granlog-analysis), then serialised into a [`Node`] tree (each
//! object's members sorted by key, as the analyzer's JSON has them), which
//! [`markdown`] lays out as tables. A cell needs its siblings: `x` is shown
//! as "x ± x_err", and `x_err` is then not a row of its own
//! (docs/glossary.md names the error keys).

pub(super) use granlog_analysis::analysis::json::tree::Node;
use std::collections::BTreeMap;

/// The cell's text: paths by their file name (it says which run), long
/// or nested lists by their length.
fn cell(v: &Node) -> String {
    match v {
        Node::Float(x) if *x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) => format!("{x:.4e}"),
        Node::Float(x) => format!("{x:.6}"),
        Node::Exact(s) => s.clone(),
        Node::Text(s) if s.ends_with(".mcap") || s.ends_with(".csv") => {
            std::path::Path::new(s).file_name().map_or(s.clone(), |f| f.to_string_lossy().into_owned())
        }
        Node::Text(s) => s.clone(),
        Node::Null => "null".into(),
        Node::List(a) if a.len() > 8 || a.iter().any(Node::is_nested) => format!("[{} values]", a.len()),
        Node::List(a) => format!("[{}]", a.iter().map(cell).collect::<Vec<_>>().join(", ")),
        Node::Object(m) => format!("{{{} keys}}", m.len()),
    }
}

/// A list of objects, shown as a table of its own.
fn as_table(v: &Node) -> Option<&[Node]> {
    match v {
        Node::List(a) if !a.is_empty() && a.iter().all(Node::is_object) => Some(a),
        _ => None,
    }
}

/// The key of the value whose error `k` is: `x` for `x_err`, and `x_pa`
/// for `x_err_pa` (a unit suffix follows the `_err`, docs/glossary.md).
fn value_key_of_err(k: &str) -> Option<String> {
    if let Some(b) = k.strip_suffix("_err") {
        return Some(b.to_string());
    }
    let i = k.rfind("_err_")?;
    Some(format!("{}{}", &k[..i], &k[i + 4..]))
}

/// Whether `k` is the error of another member of `m` (shown beside it).
fn is_paired_err(m: &BTreeMap<String, Node>, k: &str) -> bool {
    value_key_of_err(k).is_some_and(|v| m.contains_key(&v))
}

/// The error sibling of `k`: `k_err`, or for `x_UNIT` the key `x_err_UNIT`.
fn err_of<'a>(m: &'a BTreeMap<String, Node>, k: &str) -> Option<&'a Node> {
    m.get(&format!("{k}_err")).or_else(|| {
        let i = k.rfind('_')?;
        m.get(&format!("{}_err{}", &k[..i], &k[i..]))
    })
}

/// Member `k` of `m` with its error as "x ± err".
fn with_err(m: &BTreeMap<String, Node>, k: &str, v: &Node) -> String {
    match err_of(m, k) {
        Some(e) if *e != Node::Null => format!("{} ± {}", cell(v), cell(e)),
        _ => cell(v),
    }
}

/// Scalars (nested objects by dotted key) as rows; lists of objects apart.
fn flatten<'a>(prefix: &str, v: &'a Node, rows: &mut Vec<(String, String)>, tables: &mut Vec<(String, &'a [Node])>) {
    let Node::Object(m) = v else {
        match as_table(v) {
            Some(items) => tables.push((prefix.to_string(), items)),
            None => rows.push((prefix.to_string(), cell(v))),
        }
        return;
    };
    for (k, x) in m {
        if is_paired_err(m, k) {
            continue;
        }
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match (x, as_table(x)) {
            (Node::Object(_), _) => flatten(&key, x, rows, tables),
            (_, Some(items)) => tables.push((key, items)),
            _ => rows.push((key, with_err(m, k, x))),
        }
    }
}

/// A list of objects as one table: a column per key, errors beside their
/// values, "-" where an object lacks the key. A nested object of scalars
/// shows by dotted key (`point.p_pa`); deeper structure (profiles, nested
/// regions) is left to the JSON file.
fn table(s: &mut String, name: &str, items: &[Node]) {
    use std::fmt::Write as _;
    let rows: Vec<Vec<(String, String)>> = items
        .iter()
        .map(|it| {
            let Node::Object(m) = it else { return vec![(String::new(), cell(it))] };
            let mut cells = Vec::new();
            for (k, x) in m.iter().filter(|(k, _)| !is_paired_err(m, k)) {
                match x {
                    Node::Object(inner) if inner.values().all(|y| !y.is_nested()) => {
                        let pairs = inner.iter().filter(|(j, _)| !is_paired_err(inner, j));
                        cells.extend(pairs.map(|(j, y)| (format!("{k}.{j}"), with_err(inner, j, y))));
                    }
                    Node::Object(_) => {}
                    _ => cells.push((k.clone(), with_err(m, k, x))),
                }
            }
            cells
        })
        .collect();
    let mut cols: Vec<&str> = Vec::new();
    for (k, _) in rows.iter().flatten() {
        if !cols.contains(&k.as_str()) {
            cols.push(k);
        }
    }
    if name.is_empty() {
        s.push('\n');
    } else {
        let _ = writeln!(s, "\n`{name}`:\n");
    }
    let _ = writeln!(s, "| {} |\n|{}", cols.join(" | "), "---|".repeat(cols.len()));
    for row in &rows {
        let cells: Vec<&str> = cols.iter().map(|c| row.iter().find(|(k, _)| k == c).map_or("-", |(_, x)| x.as_str())).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
}

/// A result as markdown: its scalars as a key/value table, then each list
/// of objects as a table (a result that is itself such a list: one table).
pub(super) fn markdown(v: &Node) -> String {
    use std::fmt::Write as _;
    let (mut rows, mut tables) = (Vec::new(), Vec::new());
    flatten("", v, &mut rows, &mut tables);
    let mut s = String::new();
    if !rows.is_empty() {
        s.push_str("| key | value |\n|---|---|\n");
        for (k, x) in rows {
            let _ = writeln!(s, "| {k} | {x} |");
        }
    }
    for (name, items) in tables {
        table(&mut s, &name, items);
    }
    s
}

#[cfg(test)]
#[path = "cells_tests.rs"]
mod tests;

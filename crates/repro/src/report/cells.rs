//! What REPORT.md shows of an analyzer's result: the result read into its
//! own type (granlog-analysis), then serialised into [`Node`]s, a tree of
//! display cells, which [`markdown`] lays out as tables.
//!
//! The tree exists because a cell needs its siblings: `x` is shown as
//! "x ± x_err" and `x_err` is then not a row of its own (docs/glossary.md
//! names the error keys). It holds only what a cell shows, and each
//! object's members in the sorted order of their keys, as the analyzer's
//! JSON has them.

use serde::Serialize;
use serde::ser::{self, Error as _};
use std::collections::BTreeMap;

type Error = serde_json::Error;

/// One value of a result, as REPORT.md shows it.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Node {
    /// A finite float (shown with 6 decimals, or 4 significant in exponent form).
    Float(f64),
    /// An integer, or a bool, as written.
    Exact(String),
    Text(String),
    /// Absent, or not finite.
    Null,
    List(Vec<Node>),
    Object(BTreeMap<String, Node>),
}

impl Node {
    /// `t` as a tree of cells.
    pub(super) fn of<T: Serialize + ?Sized>(t: &T) -> Result<Node, Error> {
        t.serialize(Cells)
    }

    fn is_object(&self) -> bool {
        matches!(self, Node::Object(_))
    }

    fn is_nested(&self) -> bool {
        matches!(self, Node::Object(_) | Node::List(_))
    }

    /// The cell's text: paths by their file name (it says which run), long
    /// or nested lists by their length.
    fn cell(&self) -> String {
        match self {
            Node::Float(x) if *x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) => format!("{x:.4e}"),
            Node::Float(x) => format!("{x:.6}"),
            Node::Exact(s) => s.clone(),
            Node::Text(s) if s.ends_with(".mcap") || s.ends_with(".csv") => {
                std::path::Path::new(s).file_name().map_or(s.clone(), |f| f.to_string_lossy().into_owned())
            }
            Node::Text(s) => s.clone(),
            Node::Null => "null".into(),
            Node::List(a) if a.len() > 8 || a.iter().any(Node::is_nested) => format!("[{} values]", a.len()),
            Node::List(a) => format!("[{}]", a.iter().map(Node::cell).collect::<Vec<_>>().join(", ")),
            Node::Object(m) => format!("{{{} keys}}", m.len()),
        }
    }

    /// A list of objects, shown as a table of its own.
    fn as_table(&self) -> Option<&[Node]> {
        match self {
            Node::List(a) if !a.is_empty() && a.iter().all(Node::is_object) => Some(a),
            _ => None,
        }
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
        Some(e) if *e != Node::Null => format!("{} ± {}", v.cell(), e.cell()),
        _ => v.cell(),
    }
}

/// Scalars (nested objects by dotted key) as rows; lists of objects apart.
fn flatten<'a>(prefix: &str, v: &'a Node, rows: &mut Vec<(String, String)>, tables: &mut Vec<(String, &'a [Node])>) {
    let Node::Object(m) = v else {
        match v.as_table() {
            Some(items) => tables.push((prefix.to_string(), items)),
            None => rows.push((prefix.to_string(), v.cell())),
        }
        return;
    };
    for (k, x) in m {
        if is_paired_err(m, k) {
            continue;
        }
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match (x, x.as_table()) {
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
            let Node::Object(m) = it else { return vec![(String::new(), it.cell())] };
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

/// The serialiser into [`Node`]s.
struct Cells;

/// An object's key: a string, or a number or bool as its text.
fn key_of<T: Serialize + ?Sized>(key: &T) -> Result<String, Error> {
    match key.serialize(Cells)? {
        Node::Text(s) | Node::Exact(s) => Ok(s),
        Node::Float(x) => Ok(x.to_string()),
        _ => Err(Error::custom("an object key must be a string, a number or a bool")),
    }
}

/// `{variant: value}`, as serde_json writes a non-unit enum variant.
fn tagged(variant: &str, value: Node) -> Node {
    Node::Object(BTreeMap::from([(variant.to_string(), value)]))
}

impl ser::Serializer for Cells {
    type Ok = Node;
    type Error = Error;
    type SerializeSeq = List;
    type SerializeTuple = List;
    type SerializeTupleStruct = List;
    type SerializeTupleVariant = List;
    type SerializeMap = Object;
    type SerializeStruct = Object;
    type SerializeStructVariant = Object;

    fn serialize_bool(self, v: bool) -> Result<Node, Error> {
        Ok(Node::Exact(v.to_string()))
    }
    fn serialize_i64(self, v: i64) -> Result<Node, Error> {
        Ok(Node::Exact(v.to_string()))
    }
    fn serialize_u64(self, v: u64) -> Result<Node, Error> {
        Ok(Node::Exact(v.to_string()))
    }
    fn serialize_i8(self, v: i8) -> Result<Node, Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<Node, Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<Node, Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_u8(self, v: u8) -> Result<Node, Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<Node, Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<Node, Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_f32(self, v: f32) -> Result<Node, Error> {
        self.serialize_f64(v.into())
    }
    /// A non-finite number is null, as the analyzers' JSON writes it.
    fn serialize_f64(self, v: f64) -> Result<Node, Error> {
        Ok(if v.is_finite() { Node::Float(v) } else { Node::Null })
    }
    fn serialize_char(self, v: char) -> Result<Node, Error> {
        Ok(Node::Text(v.to_string()))
    }
    fn serialize_str(self, v: &str) -> Result<Node, Error> {
        Ok(Node::Text(v.to_string()))
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<Node, Error> {
        Ok(Node::List(v.iter().map(|b| Node::Exact(b.to_string())).collect()))
    }
    fn serialize_none(self) -> Result<Node, Error> {
        Ok(Node::Null)
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<Node, Error> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<Node, Error> {
        Ok(Node::Null)
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<Node, Error> {
        Ok(Node::Null)
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> Result<Node, Error> {
        Ok(Node::Text(variant.to_string()))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> Result<Node, Error> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(self, _: &'static str, _: u32, variant: &'static str, v: &T) -> Result<Node, Error> {
        Ok(tagged(variant, v.serialize(self)?))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<List, Error> {
        Ok(List { items: Vec::with_capacity(len.unwrap_or(0)), variant: None })
    }
    fn serialize_tuple(self, len: usize) -> Result<List, Error> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<List, Error> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(self, _: &'static str, _: u32, variant: &'static str, len: usize) -> Result<List, Error> {
        Ok(List { items: Vec::with_capacity(len), variant: Some(variant) })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Object, Error> {
        Ok(Object { members: BTreeMap::new(), key: None, variant: None })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Object, Error> {
        self.serialize_map(None)
    }
    fn serialize_struct_variant(self, _: &'static str, _: u32, variant: &'static str, _: usize) -> Result<Object, Error> {
        Ok(Object { members: BTreeMap::new(), key: None, variant: Some(variant) })
    }
}

struct List {
    items: Vec<Node>,
    variant: Option<&'static str>,
}

impl List {
    fn push<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.items.push(v.serialize(Cells)?);
        Ok(())
    }
    fn finish(self) -> Node {
        let list = Node::List(self.items);
        match self.variant {
            Some(name) => tagged(name, list),
            None => list,
        }
    }
}

impl ser::SerializeSeq for List {
    type Ok = Node;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

impl ser::SerializeTuple for List {
    type Ok = Node;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

impl ser::SerializeTupleStruct for List {
    type Ok = Node;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

impl ser::SerializeTupleVariant for List {
    type Ok = Node;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

struct Object {
    members: BTreeMap<String, Node>,
    key: Option<String>,
    variant: Option<&'static str>,
}

impl Object {
    fn insert<T: Serialize + ?Sized>(&mut self, key: String, v: &T) -> Result<(), Error> {
        self.members.insert(key, v.serialize(Cells)?);
        Ok(())
    }
    fn finish(self) -> Node {
        let object = Node::Object(self.members);
        match self.variant {
            Some(name) => tagged(name, object),
            None => object,
        }
    }
}

impl ser::SerializeMap for Object {
    type Ok = Node;
    type Error = Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Error> {
        self.key = Some(key_of(key)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        let key = self.key.take().ok_or_else(|| Error::custom("a map value came before its key"))?;
        self.insert(key, v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

impl ser::SerializeStruct for Object {
    type Ok = Node;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Result<(), Error> {
        self.insert(key.to_string(), v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

impl ser::SerializeStructVariant for Object {
    type Ok = Node;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Result<(), Error> {
        self.insert(key.to_string(), v)
    }
    fn end(self) -> Result<Node, Error> {
        Ok(self.finish())
    }
}

#[cfg(test)]
#[path = "cells_tests.rs"]
mod tests;

//! The writer that sorts: JSON text with every object's keys in sorted
//! order, whatever the order in which a struct declares its fields. The
//! result is serialised into a [`Node`] tree (its objects sorted by key),
//! and each scalar is then written by serde_json, so the output is the
//! bytes serde_json writes for a sorted map, in compact or pretty form
//! (two-space indent, `"key": value`, `[]` and `{}` when empty).

use super::tree::Node;
use serde::Serialize;

type Error = serde_json::Error;

/// Serialises `t` as sorted JSON: compact, or pretty when `pretty`.
pub(super) fn to_string<T: Serialize + ?Sized>(t: &T, pretty: bool) -> Result<String, Error> {
    let mut out = String::new();
    write(&Node::of(t)?, pretty.then_some(0), &mut out)?;
    Ok(out)
}

/// Writes `v` at indent level `depth` (None: compact).
fn write(v: &Node, depth: Option<usize>, out: &mut String) -> Result<(), Error> {
    match v {
        Node::Float(x) => out.push_str(&serde_json::to_string(x)?),
        Node::Exact(s) => out.push_str(s),
        Node::Text(s) => out.push_str(&serde_json::to_string(s)?),
        Node::Null => out.push_str("null"),
        Node::List(items) => {
            out.push('[');
            for (i, x) in items.iter().enumerate() {
                separate(i, depth, out);
                write(x, depth.map(|d| d + 1), out)?;
            }
            close(items.is_empty(), depth, ']', out);
        }
        Node::Object(members) => {
            out.push('{');
            for (i, (k, x)) in members.iter().enumerate() {
                separate(i, depth, out);
                out.push_str(&serde_json::to_string(k)?);
                out.push_str(if depth.is_some() { ": " } else { ":" });
                write(x, depth.map(|d| d + 1), out)?;
            }
            close(members.is_empty(), depth, '}', out);
        }
    }
    Ok(())
}

/// Before the `i`-th member: a comma after the first, and when pretty a
/// new line indented one level below `depth`.
fn separate(i: usize, depth: Option<usize>, out: &mut String) {
    if i > 0 {
        out.push(',');
    }
    if let Some(d) = depth {
        out.push('\n');
        out.push_str(&"  ".repeat(d + 1));
    }
}

/// The closing bracket, on its own line at `depth` when pretty and not empty.
fn close(empty: bool, depth: Option<usize>, bracket: char, out: &mut String) {
    if let (Some(d), false) = (depth, empty) {
        out.push('\n');
        out.push_str(&"  ".repeat(d));
    }
    out.push(bracket);
}

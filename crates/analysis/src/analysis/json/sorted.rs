//! The serialiser that sorts: JSON text with every object's keys in sorted
//! order, whatever the order in which a struct declares its fields. It writes
//! each value with serde_json (numbers, strings and escapes are serde_json's
//! own) and only decides the order and the layout, so its output is the
//! bytes serde_json writes for a sorted map, in compact or pretty form
//! (two-space indent, `"key": value`, `[]` and `{}` when empty).
//!
//! Why not `serde_json::to_value` then print: that builds an untyped tree of
//! the whole result first. Here each object buffers only its own members'
//! text, sorted as they arrive (a `BTreeMap`; a repeated key keeps its last
//! value, as a map does).

use serde::ser::{self, Error as _, Serialize};
use std::collections::BTreeMap;

type Error = serde_json::Error;

/// Serialises `t` as sorted JSON: compact, or pretty when `pretty`.
pub(super) fn to_string<T: Serialize + ?Sized>(t: &T, pretty: bool) -> Result<String, Error> {
    t.serialize(Writer { depth: pretty.then_some(0) })
}

/// Where a value is written: `depth` is its indent level when pretty, None
/// when compact.
#[derive(Clone, Copy)]
struct Writer {
    depth: Option<usize>,
}

impl Writer {
    fn child(self) -> Writer {
        Writer { depth: self.depth.map(|d| d + 1) }
    }

    /// `open items close`, laid out as serde_json lays out arrays and objects.
    fn join(self, open: char, items: impl ExactSizeIterator<Item = String>, close: char) -> String {
        let mut s = String::from(open);
        let n = items.len();
        for (i, item) in items.enumerate() {
            if let Some(d) = self.depth {
                s.push('\n');
                s.push_str(&"  ".repeat(d + 1));
            }
            s.push_str(&item);
            if i + 1 < n {
                s.push(',');
            }
        }
        if let (Some(d), true) = (self.depth, n > 0) {
            s.push('\n');
            s.push_str(&"  ".repeat(d));
        }
        s.push(close);
        s
    }

    fn object(self, members: BTreeMap<String, String>) -> Result<String, Error> {
        let sep = if self.depth.is_some() { ": " } else { ":" };
        let mut items = Vec::with_capacity(members.len());
        for (k, v) in members {
            items.push(format!("{}{sep}{v}", serde_json::to_string(&k)?));
        }
        Ok(self.join('{', items.into_iter(), '}'))
    }

    /// `{"variant": value}`: how serde_json writes a non-unit enum variant.
    fn tagged(self, variant: &str, value: String) -> Result<String, Error> {
        self.object(BTreeMap::from([(variant.to_string(), value)]))
    }
}

/// A scalar as serde_json writes it.
fn scalar<T: Serialize + ?Sized>(v: &T) -> Result<String, Error> {
    serde_json::to_string(v)
}

impl ser::Serializer for Writer {
    type Ok = String;
    type Error = Error;
    type SerializeSeq = Seq;
    type SerializeTuple = Seq;
    type SerializeTupleStruct = Seq;
    type SerializeTupleVariant = Seq;
    type SerializeMap = Map;
    type SerializeStruct = Map;
    type SerializeStructVariant = Map;

    fn serialize_bool(self, v: bool) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_i8(self, v: i8) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_i16(self, v: i16) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_i32(self, v: i32) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_i64(self, v: i64) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_u8(self, v: u8) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_u16(self, v: u16) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_u32(self, v: u32) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_u64(self, v: u64) -> Result<String, Error> {
        scalar(&v)
    }
    /// As an f64, the way a `serde_json::Value` holds an f32.
    fn serialize_f32(self, v: f32) -> Result<String, Error> {
        scalar(&f64::from(v))
    }
    /// serde_json's shortest round-trip form; null when not finite.
    fn serialize_f64(self, v: f64) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_char(self, v: char) -> Result<String, Error> {
        scalar(&v)
    }
    fn serialize_str(self, v: &str) -> Result<String, Error> {
        scalar(v)
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<String, Error> {
        Ok(self.join('[', v.iter().map(u8::to_string), ']'))
    }
    fn serialize_none(self) -> Result<String, Error> {
        Ok("null".into())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<String, Error> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<String, Error> {
        Ok("null".into())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<String, Error> {
        Ok("null".into())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> Result<String, Error> {
        scalar(variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> Result<String, Error> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(self, _: &'static str, _: u32, variant: &'static str, v: &T) -> Result<String, Error> {
        let value = v.serialize(self.child())?;
        self.tagged(variant, value)
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Seq, Error> {
        Ok(Seq { at: self, items: Vec::with_capacity(len.unwrap_or(0)), variant: None })
    }
    fn serialize_tuple(self, len: usize) -> Result<Seq, Error> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<Seq, Error> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(self, _: &'static str, _: u32, variant: &'static str, len: usize) -> Result<Seq, Error> {
        // The array sits one level down, inside `{"variant": [...]}`.
        Ok(Seq { at: self.child(), items: Vec::with_capacity(len), variant: Some((self, variant)) })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Map, Error> {
        Ok(Map { at: self, members: BTreeMap::new(), key: None, variant: None })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Map, Error> {
        self.serialize_map(None)
    }
    fn serialize_struct_variant(self, _: &'static str, _: u32, variant: &'static str, _: usize) -> Result<Map, Error> {
        Ok(Map { at: self.child(), members: BTreeMap::new(), key: None, variant: Some((self, variant)) })
    }
}

/// An array being written; `variant` is the enclosing `{"variant": ...}`.
struct Seq {
    at: Writer,
    items: Vec<String>,
    variant: Option<(Writer, &'static str)>,
}

impl Seq {
    fn push<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.items.push(v.serialize(self.at.child())?);
        Ok(())
    }
    fn finish(self) -> Result<String, Error> {
        let array = self.at.join('[', self.items.into_iter(), ']');
        match self.variant {
            Some((outer, name)) => outer.tagged(name, array),
            None => Ok(array),
        }
    }
}

impl ser::SerializeSeq for Seq {
    type Ok = String;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

impl ser::SerializeTuple for Seq {
    type Ok = String;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

impl ser::SerializeTupleStruct for Seq {
    type Ok = String;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

impl ser::SerializeTupleVariant for Seq {
    type Ok = String;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.push(v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

/// An object being written, its members sorted by key.
struct Map {
    at: Writer,
    members: BTreeMap<String, String>,
    key: Option<String>,
    variant: Option<(Writer, &'static str)>,
}

impl Map {
    fn insert<T: Serialize + ?Sized>(&mut self, key: String, v: &T) -> Result<(), Error> {
        let value = v.serialize(self.at.child())?;
        self.members.insert(key, value);
        Ok(())
    }
    fn finish(self) -> Result<String, Error> {
        let object = self.at.object(self.members)?;
        match self.variant {
            Some((outer, name)) => outer.tagged(name, object),
            None => Ok(object),
        }
    }
}

/// A map key as the text of a JSON object key: a string as it is, a number
/// or a bool as its JSON text (what serde_json does with such keys).
fn key_text<T: Serialize + ?Sized>(key: &T) -> Result<String, Error> {
    let text = scalar(key)?;
    if text.starts_with('"') {
        serde_json::from_str(&text)
    } else if text.starts_with(['[', '{']) || text == "null" {
        Err(Error::custom("an object key must be a string, a number or a bool"))
    } else {
        Ok(text)
    }
}

impl ser::SerializeMap for Map {
    type Ok = String;
    type Error = Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Error> {
        self.key = Some(key_text(key)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        let key = self.key.take().ok_or_else(|| Error::custom("a map value came before its key"))?;
        self.insert(key, v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

impl ser::SerializeStruct for Map {
    type Ok = String;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Result<(), Error> {
        self.insert(key.to_string(), v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

impl ser::SerializeStructVariant for Map {
    type Ok = String;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, v: &T) -> Result<(), Error> {
        self.insert(key.to_string(), v)
    }
    fn end(self) -> Result<String, Error> {
        self.finish()
    }
}

//! A result as a tree of JSON values with every object's members sorted
//! by key: what a serde `Serialize` type gives, read by the two writers
//! that need an object's members together, [`super::to_string_pretty_sorted`]
//! (sorted keys whatever the order of a struct's fields) and REPORT.md's
//! tables (a value shown beside its error sibling). It is made from a typed
//! result, never read from a file, so a renamed field is still a compile
//! error where a result is built.

use serde::Serialize;
use serde::ser::{self, Error as _};
use std::collections::BTreeMap;

type Error = serde_json::Error;

/// One JSON value of a result.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// A finite number written as a float.
    Float(f64),
    /// An integer, or a bool, as its JSON text.
    Exact(String),
    Text(String),
    /// null: absent, or a number that is not finite.
    Null,
    List(Vec<Node>),
    Object(BTreeMap<String, Node>),
}

impl Node {
    /// `t` as a tree.
    pub fn of<T: Serialize + ?Sized>(t: &T) -> Result<Node, Error> {
        t.serialize(Cells)
    }

    pub fn is_object(&self) -> bool {
        matches!(self, Node::Object(_))
    }

    /// An object or a list.
    pub fn is_nested(&self) -> bool {
        matches!(self, Node::Object(_) | Node::List(_))
    }
}

/// The serialiser into [`Node`]s.
struct Cells;

/// An object's key: a string, or a number or bool as its text.
fn key_of<T: Serialize + ?Sized>(key: &T) -> Result<String, Error> {
    match key.serialize(Cells)? {
        Node::Text(s) | Node::Exact(s) => Ok(s),
        Node::Float(x) => serde_json::to_string(&x),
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

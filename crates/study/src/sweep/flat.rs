//! Flatten any `Serialize` struct (a `RunReport`) into ordered `(column, text)` pairs, floats
//! written deterministically (shortest text that reads back as the same f64).
//!
//! Nested structs become dotted names (`ledger.pump_j`), `None` an empty cell, unit enum variants
//! their serde name (`early-unlock`). A sequence (the report's `warnings`) becomes one cell: its
//! elements joined by `; `, each element's fields as `name=value` separated by spaces, leaving
//! out fields named `text` (prose that the element's `check` name already identifies).

use serde::ser::{self, Impossible, Serialize};
use std::fmt;

/// Text of a float: shortest round-trip form; exponent form outside [1e-5, 1e16).
pub fn fmt_f64(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else if v == 0.0 || (v.abs() >= 1e-5 && v.abs() < 1e16) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Flatten `value` into `(name, text)` pairs in field order.
pub fn flatten<T: ?Sized + Serialize>(value: &T) -> Result<Vec<(String, String)>, FlatError> {
    let mut out = Vec::new();
    value.serialize(Flat { prefix: String::new(), out: &mut out })?;
    Ok(out)
}

/// A value that cannot be flattened (sequences, maps, data-carrying enums).
#[derive(Debug)]
pub struct FlatError(String);

impl fmt::Display for FlatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for FlatError {}
impl ser::Error for FlatError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        FlatError(msg.to_string())
    }
}

struct Flat<'a> {
    prefix: String,
    out: &'a mut Vec<(String, String)>,
}

impl Flat<'_> {
    fn push(self, s: String) -> Result<(), FlatError> {
        self.out.push((self.prefix, s));
        Ok(())
    }
    fn unsupported(&self, what: &str) -> FlatError {
        FlatError(format!("cannot flatten {what} at `{}`", self.prefix))
    }
}

/// Struct fields of a flattened struct.
struct Fields<'a> {
    prefix: String,
    out: &'a mut Vec<(String, String)>,
}

impl ser::SerializeStruct for Fields<'_> {
    type Ok = ();
    type Error = FlatError;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, key: &'static str, value: &T) -> Result<(), FlatError> {
        let prefix = if self.prefix.is_empty() { key.to_string() } else { format!("{}.{key}", self.prefix) };
        value.serialize(Flat { prefix, out: self.out })
    }
    fn end(self) -> Result<(), FlatError> {
        Ok(())
    }
}

/// The elements of a sequence, gathered into one cell.
struct Elements<'a> {
    cell: Flat<'a>,
    items: Vec<String>,
}

impl ser::SerializeSeq for Elements<'_> {
    type Ok = ();
    type Error = FlatError;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), FlatError> {
        let pairs = flatten(value)?;
        let text: Vec<String> = pairs
            .into_iter()
            .filter(|(k, _)| k != "text")
            .map(|(k, v)| if k.is_empty() { v } else { format!("{k}={v}") })
            .collect();
        self.items.push(text.join(" "));
        Ok(())
    }
    fn end(self) -> Result<(), FlatError> {
        self.cell.push(self.items.join("; "))
    }
}

macro_rules! via_display {
    ($($m:ident: $t:ty),*) => { $( fn $m(self, v: $t) -> Result<(), FlatError> { self.push(v.to_string()) } )* };
}

impl<'a> ser::Serializer for Flat<'a> {
    type Ok = ();
    type Error = FlatError;
    type SerializeSeq = Elements<'a>;
    type SerializeTuple = Impossible<(), FlatError>;
    type SerializeTupleStruct = Impossible<(), FlatError>;
    type SerializeTupleVariant = Impossible<(), FlatError>;
    type SerializeMap = Impossible<(), FlatError>;
    type SerializeStruct = Fields<'a>;
    type SerializeStructVariant = Impossible<(), FlatError>;

    via_display!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32, serialize_i64: i64,
        serialize_u8: u8, serialize_u16: u16, serialize_u32: u32, serialize_u64: u64, serialize_char: char,
        serialize_str: &str);

    fn serialize_f32(self, v: f32) -> Result<(), FlatError> {
        self.push(fmt_f64(v as f64))
    }
    fn serialize_f64(self, v: f64) -> Result<(), FlatError> {
        self.push(fmt_f64(v))
    }
    fn serialize_bytes(self, _v: &[u8]) -> Result<(), FlatError> {
        Err(self.unsupported("bytes"))
    }
    fn serialize_none(self) -> Result<(), FlatError> {
        self.push(String::new())
    }
    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> Result<(), FlatError> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), FlatError> {
        self.push(String::new())
    }
    fn serialize_unit_struct(self, _name: &'static str) -> Result<(), FlatError> {
        self.push(String::new())
    }
    fn serialize_unit_variant(self, _n: &'static str, _i: u32, variant: &'static str) -> Result<(), FlatError> {
        self.push(variant.to_string())
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _n: &'static str, value: &T) -> Result<(), FlatError> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _n: &'static str,
        _i: u32,
        _v: &'static str,
        _value: &T,
    ) -> Result<(), FlatError> {
        Err(self.unsupported("a newtype variant"))
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<Self::SerializeSeq, FlatError> {
        Ok(Elements { cell: Flat { prefix: self.prefix, out: self.out }, items: Vec::new() })
    }
    fn serialize_tuple(self, _len: usize) -> Result<Self::SerializeTuple, FlatError> {
        Err(self.unsupported("a tuple"))
    }
    fn serialize_tuple_struct(self, _n: &'static str, _len: usize) -> Result<Self::SerializeTupleStruct, FlatError> {
        Err(self.unsupported("a tuple struct"))
    }
    fn serialize_tuple_variant(
        self,
        _n: &'static str,
        _i: u32,
        _v: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleVariant, FlatError> {
        Err(self.unsupported("a tuple variant"))
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<Self::SerializeMap, FlatError> {
        Err(self.unsupported("a map"))
    }
    fn serialize_struct(self, _n: &'static str, _len: usize) -> Result<Self::SerializeStruct, FlatError> {
        Ok(Fields { prefix: self.prefix, out: self.out })
    }
    fn serialize_struct_variant(
        self,
        _n: &'static str,
        _i: u32,
        _v: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStructVariant, FlatError> {
        Err(self.unsupported("a struct variant"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        a: f64,
        b: Option<f64>,
    }
    #[derive(serde::Serialize)]
    struct Outer {
        x: u32,
        inner: Inner,
        flag: bool,
    }

    #[test]
    fn flattens_in_field_order_with_dotted_names() {
        let v = Outer { x: 3, inner: Inner { a: 0.1, b: None }, flag: true };
        let f = flatten(&v).unwrap();
        let names: Vec<&str> = f.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(names, ["x", "inner.a", "inner.b", "flag"]);
        assert_eq!(f[1].1, "0.1");
        assert_eq!(f[2].1, "");
    }

    #[derive(serde::Serialize)]
    struct Note {
        check: &'static str,
        value: f64,
        text: &'static str,
    }
    #[derive(serde::Serialize)]
    struct WithList {
        notes: Vec<Note>,
        after: u8,
    }

    #[test]
    fn a_sequence_is_one_cell_of_name_value_elements() {
        let v = WithList {
            notes: vec![Note { check: "a-b", value: 0.5, text: "prose" }, Note { check: "c", value: 2.0, text: "x" }],
            after: 1,
        };
        let f = flatten(&v).unwrap();
        assert_eq!(f[0], ("notes".to_string(), "check=a-b value=0.5; check=c value=2".to_string()));
        assert_eq!(f[1].0, "after");
        let empty = flatten(&WithList { notes: vec![], after: 0 }).unwrap();
        assert_eq!(empty[0].1, "");
    }

    #[test]
    fn floats_round_trip() {
        for v in [0.1, 1.0 / 3.0, 1e-12, 6.02e23, -2.5e-7, 123456.789, 0.0, -0.0] {
            let s = fmt_f64(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }
}

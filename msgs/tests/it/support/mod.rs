//! A serde serializer that records the field names and ROS 2 primitive types of a message, in
//! declaration order — the order CDR writes them — so tests can compare structs with the IDL.

use serde::ser::{self, Impossible, Serialize};

/// What a value serialised as: a ROS 2 primitive type name or a nested struct's fields.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A primitive, named as in .msg files (`float64`, `uint16`, ...).
    Primitive(&'static str),
    /// A nested struct: its Rust name and fields.
    Struct(&'static str, Vec<(&'static str, Shape)>),
    /// A fixed-size array (a Rust `[T; N]`, a .msg `type[N]`): its element and length.
    Array(Box<Shape>, usize),
}

/// Error type of the recorder (only unsupported shapes produce one).
#[derive(Debug)]
pub struct Unsupported(String);

impl std::fmt::Display for Unsupported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "unsupported in fixed-size messages: {}", self.0)
    }
}
impl std::error::Error for Unsupported {}
impl ser::Error for Unsupported {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Unsupported(msg.to_string())
    }
}

/// Records the shape of `value`.
pub fn shape_of<T: Serialize>(value: &T) -> Result<Shape, Unsupported> {
    value.serialize(Recorder)
}

struct Recorder;

/// Collects the fields of one struct.
pub struct FieldsRecorder {
    name: &'static str,
    fields: Vec<(&'static str, Shape)>,
}

impl ser::SerializeStruct for FieldsRecorder {
    type Ok = Shape;
    type Error = Unsupported;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Unsupported> {
        self.fields.push((key, value.serialize(Recorder)?));
        Ok(())
    }
    fn end(self) -> Result<Shape, Unsupported> {
        Ok(Shape::Struct(self.name, self.fields))
    }
}

/// Collects the elements of a fixed-size array (serde writes `[T; N]` as a tuple).
pub struct ElementsRecorder {
    elements: Vec<Shape>,
}

impl ser::SerializeTuple for ElementsRecorder {
    type Ok = Shape;
    type Error = Unsupported;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, value: &T) -> Result<(), Unsupported> {
        self.elements.push(value.serialize(Recorder)?);
        Ok(())
    }
    fn end(self) -> Result<Shape, Unsupported> {
        let n = self.elements.len();
        let mut elements = self.elements.into_iter();
        let first = elements.next().ok_or_else(|| unsupported("empty array"))?;
        if elements.any(|e| e != first) {
            return Err(unsupported("tuple of mixed types"));
        }
        Ok(Shape::Array(Box::new(first), n))
    }
}

fn unsupported(what: &str) -> Unsupported {
    Unsupported(what.to_string())
}

impl ser::Serializer for Recorder {
    type Ok = Shape;
    type Error = Unsupported;
    type SerializeSeq = Impossible<Shape, Unsupported>;
    type SerializeTuple = ElementsRecorder;
    type SerializeTupleStruct = Impossible<Shape, Unsupported>;
    type SerializeTupleVariant = Impossible<Shape, Unsupported>;
    type SerializeMap = Impossible<Shape, Unsupported>;
    type SerializeStruct = FieldsRecorder;
    type SerializeStructVariant = Impossible<Shape, Unsupported>;

    fn serialize_bool(self, _: bool) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("bool"))
    }
    fn serialize_i8(self, _: i8) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("int8"))
    }
    fn serialize_i16(self, _: i16) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("int16"))
    }
    fn serialize_i32(self, _: i32) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("int32"))
    }
    fn serialize_i64(self, _: i64) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("int64"))
    }
    fn serialize_u8(self, _: u8) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("uint8"))
    }
    fn serialize_u16(self, _: u16) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("uint16"))
    }
    fn serialize_u32(self, _: u32) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("uint32"))
    }
    fn serialize_u64(self, _: u64) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("uint64"))
    }
    fn serialize_f32(self, _: f32) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("float32"))
    }
    fn serialize_f64(self, _: f64) -> Result<Shape, Unsupported> {
        Ok(Shape::Primitive("float64"))
    }
    fn serialize_char(self, _: char) -> Result<Shape, Unsupported> {
        Err(unsupported("char"))
    }
    fn serialize_str(self, _: &str) -> Result<Shape, Unsupported> {
        Err(unsupported("string"))
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<Shape, Unsupported> {
        Err(unsupported("bytes"))
    }
    fn serialize_none(self) -> Result<Shape, Unsupported> {
        Err(unsupported("option"))
    }
    fn serialize_some<T: ?Sized + Serialize>(self, _: &T) -> Result<Shape, Unsupported> {
        Err(unsupported("option"))
    }
    fn serialize_unit(self) -> Result<Shape, Unsupported> {
        Err(unsupported("unit"))
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<Shape, Unsupported> {
        Err(unsupported(name))
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<Shape, Unsupported> {
        Err(unsupported(name))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<Shape, Unsupported> {
        v.serialize(Recorder)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<Shape, Unsupported> {
        Err(unsupported(name))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, Unsupported> {
        Err(unsupported("sequence"))
    }
    fn serialize_tuple(self, len: usize) -> Result<Self::SerializeTuple, Unsupported> {
        Ok(ElementsRecorder { elements: Vec::with_capacity(len) })
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Unsupported> {
        Err(unsupported(name))
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Unsupported> {
        Err(unsupported(name))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Unsupported> {
        Err(unsupported("map"))
    }
    fn serialize_struct(self, name: &'static str, len: usize) -> Result<FieldsRecorder, Unsupported> {
        Ok(FieldsRecorder { name, fields: Vec::with_capacity(len) })
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Unsupported> {
        Err(unsupported(name))
    }
}

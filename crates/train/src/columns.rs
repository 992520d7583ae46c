//! A log row's CSV header from its struct: the leaf field names in order, a nested struct's
//! fields in its place (`PpoRow` holds `ppo::UpdateStats`, whose fields are columns). csv's
//! own header writer refuses nested structs; its record writer writes them flat, so the
//! two agree.

use serde::Serialize;
use serde::ser::{self, Impossible};

/// Why a row has no header (it holds something other than scalars and structs).
#[derive(Debug)]
pub(crate) struct NamesError(String);

impl std::fmt::Display for NamesError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NamesError {}

impl ser::Error for NamesError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

/// Collects the leaf field names of the value serialised into it. `Ok(true)` means the
/// value was a struct (its fields are named already), `Ok(false)` a scalar.
pub(crate) struct Names<'a>(pub(crate) &'a mut Vec<&'static str>);

type R = Result<bool, NamesError>;

macro_rules! scalars {
    ($($method:ident($t:ty)),* $(,)?) => {
        $(fn $method(self, _: $t) -> R {
            Ok(false)
        })*
    };
}

impl<'a> ser::Serializer for Names<'a> {
    type Ok = bool;
    type Error = NamesError;
    type SerializeSeq = Impossible<bool, NamesError>;
    type SerializeTuple = Impossible<bool, NamesError>;
    type SerializeTupleStruct = Impossible<bool, NamesError>;
    type SerializeTupleVariant = Impossible<bool, NamesError>;
    type SerializeMap = Impossible<bool, NamesError>;
    type SerializeStruct = Self;
    type SerializeStructVariant = Impossible<bool, NamesError>;

    scalars!(
        serialize_bool(bool),
        serialize_i8(i8),
        serialize_i16(i16),
        serialize_i32(i32),
        serialize_i64(i64),
        serialize_u8(u8),
        serialize_u16(u16),
        serialize_u32(u32),
        serialize_u64(u64),
        serialize_f32(f32),
        serialize_f64(f64),
        serialize_char(char),
        serialize_str(&str),
        serialize_bytes(&[u8]),
        serialize_unit_struct(&'static str),
    );

    fn serialize_none(self) -> R {
        Ok(false)
    }

    fn serialize_some<T: ?Sized + Serialize>(self, value: &T) -> R {
        value.serialize(self)
    }

    fn serialize_unit(self) -> R {
        Ok(false)
    }

    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> R {
        Ok(false)
    }

    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, value: &T) -> R {
        value.serialize(self)
    }

    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> R {
        Err(ser::Error::custom(
            "a log row cannot hold an enum with data",
        ))
    }

    fn serialize_seq(self, _: Option<usize>) -> Result<Self::SerializeSeq, NamesError> {
        Err(ser::Error::custom("a log row cannot hold a sequence"))
    }

    fn serialize_tuple(self, _: usize) -> Result<Self::SerializeTuple, NamesError> {
        Err(ser::Error::custom("a log row cannot hold a tuple"))
    }

    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, NamesError> {
        Err(ser::Error::custom("a log row cannot hold a tuple struct"))
    }

    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, NamesError> {
        Err(ser::Error::custom(
            "a log row cannot hold an enum with data",
        ))
    }

    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, NamesError> {
        Err(ser::Error::custom("a log row cannot hold a map"))
    }

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, NamesError> {
        Ok(self)
    }

    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, NamesError> {
        Err(ser::Error::custom(
            "a log row cannot hold an enum with data",
        ))
    }
}

impl ser::SerializeStruct for Names<'_> {
    type Ok = bool;
    type Error = NamesError;

    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), NamesError> {
        if !value.serialize(Names(&mut *self.0))? {
            self.0.push(key);
        }
        Ok(())
    }

    fn end(self) -> R {
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default, Serialize)]
    struct Inner {
        b: f64,
        c: Option<f64>,
    }

    #[derive(Default, Serialize)]
    struct Row {
        a: u64,
        inner: Inner,
        d: String,
    }

    #[test]
    fn nested_fields_stand_in_their_place_and_match_the_records() {
        let mut names = Vec::new();
        Row::default().serialize(Names(&mut names)).unwrap();
        assert_eq!(names, ["a", "b", "c", "d"]);
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        w.serialize(Row {
            a: 1,
            inner: Inner { b: 2.5, c: None },
            d: "x".into(),
        })
        .unwrap();
        let line = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(line.trim_end().split(',').count(), names.len());
    }
}

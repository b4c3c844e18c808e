//! A strict deserializer over a TOML value tree: a struct (a table of named fields) must be
//! given as a table.
//!
//! serde's derived struct deserialisation also accepts a sequence and assigns its elements to
//! the fields by position, and `toml::Value`'s deserializer offers an array to it, so
//! `plant = [0.0, 0.0]` would set `plant.baumgarte_kp` and `plant.baumgarte_kd`, and
//! `kernels = []` would turn the kernels on with every field defaulted. [`Strict`] is the one
//! deserializer the scenario loader decodes with ([`crate::decode::at`]): it hands a struct
//! only a table, for every section and sub-table at once. Everything else is as with
//! `toml::Value`: arrays for sequences and fixed-size arrays (`[f64; 3]`), tables for maps and
//! internally tagged enums, strings for unit variants.
use serde::de::{self, DeserializeSeed, IntoDeserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;
use toml::Value;

/// The error of a [`Strict`] decode: serde's message.
#[derive(Debug, Clone, PartialEq)]
pub struct Error(String);

impl Error {
    /// The message.
    pub fn message(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

/// A TOML value to deserialise from (see the module doc).
pub struct Strict(pub Value);

/// What a TOML value is called in messages ("an array", "a string", …).
pub fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

impl<'de> de::Deserializer<'de> for Strict {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self.0 {
            Value::String(s) => visitor.visit_string(s),
            Value::Integer(i) => visitor.visit_i64(i),
            Value::Float(x) => visitor.visit_f64(x),
            Value::Boolean(b) => visitor.visit_bool(b),
            // No scenario field is a datetime.
            Value::Datetime(d) => Err(de::Error::invalid_type(
                de::Unexpected::Other(&format!("datetime {d}")),
                &visitor,
            )),
            Value::Array(a) => {
                let len = a.len();
                let mut seq = Seq(a.into_iter());
                let v = visitor.visit_seq(&mut seq)?;
                match seq.0.len() {
                    0 => Ok(v),
                    rest => Err(Error(format!(
                        "expected an array of {} elements, got {len}",
                        len - rest
                    ))),
                }
            }
            Value::Table(t) => visitor.visit_map(Map {
                iter: t.into_iter(),
                value: None,
            }),
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self.0 {
            t @ Value::Table(_) => Strict(t).deserialize_any(visitor),
            other => Err(Error(format!(
                "expected a table of named fields (`{{ key = value, … }}` or a `[section]`), got {}",
                kind_of(&other)
            ))),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        // TOML has no null: a present key is `Some`.
        visitor.visit_some(self)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self.0 {
            // A unit variant by name (`elbow = "up"`).
            Value::String(s) => visitor.visit_enum(s.into_deserializer()),
            // An externally tagged variant with content (`{ name = … }`).
            Value::Table(t) if t.len() == 1 => {
                let (k, v) = t.into_iter().next().expect("one entry");
                visitor.visit_enum(Enum(k, v))
            }
            other => Err(Error(format!(
                "expected a variant name (a string), got {}",
                kind_of(&other)
            ))),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map identifier
    }
}

struct Seq(std::vec::IntoIter<Value>);

impl<'de> SeqAccess<'de> for Seq {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        match self.0.next() {
            Some(v) => seed.deserialize(Strict(v)).map(Some),
            None => Ok(None),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

struct Map {
    iter: toml::map::IntoIter,
    value: Option<Value>,
}

impl<'de> MapAccess<'de> for Map {
    type Error = Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(Strict(Value::String(k))).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Error> {
        match self.value.take() {
            Some(v) => seed.deserialize(Strict(v)),
            None => Err(Error("a map value was read before its key".into())),
        }
    }
}

struct Enum(String, Value);

impl<'de> de::EnumAccess<'de> for Enum {
    type Error = Error;
    type Variant = Variant;

    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, Variant), Error> {
        let v = seed.deserialize(Strict(Value::String(self.0)))?;
        Ok((v, Variant(self.1)))
    }
}

struct Variant(Value);

impl<'de> de::VariantAccess<'de> for Variant {
    type Error = Error;

    fn unit_variant(self) -> Result<(), Error> {
        Err(Error(format!(
            "expected a variant name (a string), got a table holding {}",
            kind_of(&self.0)
        )))
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, Error> {
        seed.deserialize(Strict(self.0))
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> Result<V::Value, Error> {
        de::Deserializer::deserialize_seq(Strict(self.0), visitor)
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        de::Deserializer::deserialize_struct(Strict(self.0), "", fields, visitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq, Default)]
    #[serde(deny_unknown_fields, default)]
    struct Inner {
        a: f64,
        b: f64,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        #[serde(default)]
        inner: Inner,
        #[serde(default)]
        opt: Option<Inner>,
        #[serde(default)]
        list: Vec<Inner>,
        #[serde(default)]
        xyz: [f64; 3],
    }

    fn de<T: serde::de::DeserializeOwned>(s: &str) -> Result<T, String> {
        let v: Value = toml::from_str(s).unwrap();
        T::deserialize(Strict(v)).map_err(|e| e.to_string())
    }

    #[test]
    fn a_struct_must_be_a_table() {
        for s in [
            "inner = [1.0, 2.0]",
            "inner = []",
            "opt = [1.0]",
            "opt = []",
            "list = [[1.0, 2.0]]",
            "inner = 1.0",
        ] {
            let e = de::<Outer>(s).unwrap_err();
            assert!(e.contains("expected a table"), "{s}: {e}");
        }
        // …while a toml::Value deserializer assigns the array by position.
        let v: Value = toml::from_str("inner = [1.0, 2.0]").unwrap();
        assert_eq!(
            Outer::deserialize(v).unwrap().inner,
            Inner { a: 1.0, b: 2.0 }
        );
    }

    #[test]
    fn everything_else_decodes_as_before() {
        let o: Outer =
            de("inner = { a = 1, b = 2.5 }\nopt = {}\nlist = [{ a = 3.0 }]\nxyz = [1, 2, 3]")
                .unwrap();
        assert_eq!(o.inner, Inner { a: 1.0, b: 2.5 });
        assert_eq!(o.opt, Some(Inner::default()));
        assert_eq!(o.list, vec![Inner { a: 3.0, b: 0.0 }]);
        assert_eq!(o.xyz, [1.0, 2.0, 3.0]);
        assert!(de::<Outer>("xyz = [1, 2]").is_err());
        assert!(de::<Outer>("xyz = [1, 2, 3, 4]").is_err());
        assert!(de::<Outer>("inner = { c = 1 }")
            .unwrap_err()
            .contains("unknown field"));
        let t: toml::Table = de("a = 1\nb = [\"x\"]\nc = { d = true }").unwrap();
        assert_eq!(t["c"]["d"].as_bool(), Some(true));
    }
}

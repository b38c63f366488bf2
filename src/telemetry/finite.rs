//! Whether a value holds only finite numbers, by walking its `Serialize` form.
//!
//! JSON has no NaN or infinity: `serde_json` writes them as `null`, which a number field cannot
//! read back. [`all_finite`] visits every number a value would serialise without writing any of
//! them, so a writer can tell a line that certainly reads back (no non-finite number anywhere)
//! from one that needs checking, at a fraction of the cost of parsing the line again.

use serde::ser::{self, Serialize};

/// True when every `f32` and `f64` that `value` serialises is finite (an `Option` holding a
/// non-finite number counts too: it would be written as `null`, and read back as `None`).
pub fn all_finite<T: Serialize + ?Sized>(value: &T) -> bool {
    value.serialize(&mut Walker).is_ok()
}

/// Serialises nothing; fails at the first non-finite number.
struct Walker;

/// The walk met a non-finite number (or a value that failed to serialise on its own).
#[derive(Debug)]
struct NonFinite;

impl std::fmt::Display for NonFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a non-finite number")
    }
}

impl std::error::Error for NonFinite {}

impl ser::Error for NonFinite {
    fn custom<M: std::fmt::Display>(_: M) -> Self {
        NonFinite
    }
}

type Done = Result<(), NonFinite>;

fn finite(x: f64) -> Done {
    if x.is_finite() {
        Ok(())
    } else {
        Err(NonFinite)
    }
}

/// Serialiser methods of values that hold no number: nothing to check.
macro_rules! ignore_scalars {
    ($($method:ident: $ty:ty),*) => {$(
        fn $method(self, _: $ty) -> Done {
            Ok(())
        }
    )*};
}

/// Serialiser methods that open a compound value: the walker visits its parts itself.
macro_rules! open_compounds {
    ($($method:ident($($arg:ty),*)),*) => {$(
        fn $method(self, $(_: $arg),*) -> Result<Self, NonFinite> {
            Ok(self)
        }
    )*};
}

impl ser::Serializer for &mut Walker {
    type Ok = ();
    type Error = NonFinite;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn serialize_f32(self, v: f32) -> Done {
        finite(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Done {
        finite(v)
    }
    ignore_scalars!(
        serialize_bool: bool,
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
        serialize_char: char,
        serialize_str: &str,
        serialize_bytes: &[u8]
    );
    fn serialize_none(self) -> Done {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Done {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Done {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Done {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Done {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> Done {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        v: &T,
    ) -> Done {
        v.serialize(self)
    }
    open_compounds!(
        serialize_seq(Option<usize>),
        serialize_tuple(usize),
        serialize_tuple_struct(&'static str, usize),
        serialize_tuple_variant(&'static str, u32, &'static str, usize),
        serialize_map(Option<usize>),
        serialize_struct(&'static str, usize),
        serialize_struct_variant(&'static str, u32, &'static str, usize)
    );
}

/// Every compound form visits its elements (and a map its keys) with the same walker.
macro_rules! visit_elements {
    ($($trait:ident :: $method:ident),*) => {$(
        impl ser::$trait for &mut Walker {
            type Ok = ();
            type Error = NonFinite;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Done {
                value.serialize(&mut **self)
            }
            fn end(self) -> Done {
                Ok(())
            }
        }
    )*};
}

visit_elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for &mut Walker {
    type Ok = ();
    type Error = NonFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Done {
        key.serialize(&mut **self)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Done {
        value.serialize(&mut **self)
    }
    fn end(self) -> Done {
        Ok(())
    }
}

/// Structs visit their fields' values (the names are not numbers).
macro_rules! visit_fields {
    ($($trait:ident),*) => {$(
        impl ser::$trait for &mut Walker {
            type Ok = ();
            type Error = NonFinite;
            fn serialize_field<T: Serialize + ?Sized>(&mut self, _: &'static str, value: &T) -> Done {
                value.serialize(&mut **self)
            }
            fn end(self) -> Done {
                Ok(())
            }
        }
    )*};
}

visit_fields!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Inner {
        x: Option<f64>,
        v: Vec<[f32; 2]>,
    }

    #[derive(serde::Serialize)]
    enum Kind {
        Pair(f64, f64),
        Named { inner: Inner },
    }

    #[test]
    fn a_non_finite_number_anywhere_is_found() {
        let ok = |x: Option<f64>, v: f32, pair: f64| {
            let inner = Inner {
                x,
                v: vec![[0.0, 1.0], [v, 2.0]],
            };
            let map: std::collections::BTreeMap<&str, Kind> =
                [("a", Kind::Pair(1.0, pair)), ("b", Kind::Named { inner })].into();
            all_finite(&map)
        };
        assert!(ok(Some(1.0), 3.0, 4.0));
        assert!(ok(None, 3.0, 4.0));
        assert!(!ok(Some(f64::NAN), 3.0, 4.0));
        assert!(!ok(Some(1.0), f32::INFINITY, 4.0));
        assert!(!ok(Some(1.0), 3.0, f64::NEG_INFINITY));
    }
}

//! The browser's decoders of internally tagged enums (`{"kind": "variant", …fields}`), for a
//! smaller `.wasm`; the JSON is the same.
//!
//! serde's derived decoder of an internally tagged enum buffers the whole object in serde's
//! private `Content` tree and decodes the variant a second time from that buffer, so every type
//! a variant holds, and everything inside it, gets a second decoder in the binary. Here the
//! object's text is kept as it is ([`RawValue`]), the tag is read from it, and the variant is
//! decoded from the same text by the JSON decoders every other answer uses already. With the
//! `lean-decode` feature (the front end's) [`tagged_enum!`] gives the enums these decoders; the
//! server keeps serde's derived ones, and both sides serialise with serde's derived encoder.
//!
//! The variant's own fields are decoded by a serde-derived mirror of the enum that is
//! externally tagged (`#[serde(remote = …)]`): the tag is handed to it as the variant's name and
//! the object as the variant's content, where the tag is one more key it ignores (or, for an
//! enum that refuses unknown keys, `deny_unknown_fields`, a key hidden from it). So the same
//! objects decode to the same values, wherever the tag stands among the keys, and the same ones
//! are refused: `shared/tests/json_contract.rs` and shared's own tests pass with either decoder.
//!
//! A type decoded this way cannot be decoded from serde's Content buffer (the raw text is not
//! there), so under the feature no derived internally tagged or flattened type may hold one:
//! every internally tagged enum of this crate is a [`tagged_enum!`], and the two flattened
//! structs (`ElementComparison`, `CommandRequest`) have decoders of the same kind.

#[cfg(feature = "lean-decode")]
pub use decoders::*;

#[cfg(feature = "lean-decode")]
mod decoders {
    use std::fmt;
    use std::marker::PhantomData;

    use serde::de::{
        self, DeserializeSeed, Deserializer, EnumAccess, IgnoredAny, IntoDeserializer, MapAccess,
        SeqAccess, VariantAccess, Visitor,
    };
    use serde_json::value::RawValue;

    /// Decodes `T` from JSON text as the browser does: serde_json's decoder, through
    /// [`ObjectsOnly`], with the tagged enums' decoders of this module.
    pub fn from_str<T: de::DeserializeOwned>(text: &str) -> serde_json::Result<T> {
        let mut reader = serde_json::Deserializer::from_str(text);
        let value = T::deserialize(ObjectsOnly(&mut reader))?;
        reader.end()?;
        Ok(value)
    }

    /// A decoder (and everything it hands on: visitors, maps, sequences, seeds, enums) that
    /// reads a struct only as a JSON object, as every encoder writes one.
    ///
    /// serde_json also reads a struct from an array of its fields, so each derived struct
    /// decoder had a second, array path in the `.wasm`, the values of every field decoded a
    /// second time (≈ 80 KB over the browser's types); asked for a map instead, it never
    /// takes that path, and the array path is never instantiated. Anything else is handed on
    /// unchanged.
    pub struct ObjectsOnly<T>(pub T);

    macro_rules! forward_deserialize {
        ($($method:ident($($arg:ident: $ty:ty),*)),* $(,)?) => {
            $(
                fn $method<V: Visitor<'de>>(self, $($arg: $ty,)* visitor: V) -> Result<V::Value, D::Error> {
                    self.0.$method($($arg,)* ObjectsOnly(visitor))
                }
            )*
        };
    }

    impl<'de, D: Deserializer<'de>> Deserializer<'de> for ObjectsOnly<D> {
        type Error = D::Error;

        forward_deserialize! {
            deserialize_any(), deserialize_bool(), deserialize_i8(), deserialize_i16(),
            deserialize_i32(), deserialize_i64(), deserialize_i128(), deserialize_u8(),
            deserialize_u16(), deserialize_u32(), deserialize_u64(), deserialize_u128(),
            deserialize_f32(), deserialize_f64(), deserialize_char(), deserialize_str(),
            deserialize_string(), deserialize_bytes(), deserialize_byte_buf(),
            deserialize_option(), deserialize_unit(), deserialize_unit_struct(name: &'static str),
            deserialize_newtype_struct(name: &'static str), deserialize_seq(),
            deserialize_tuple(len: usize),
            deserialize_tuple_struct(name: &'static str, len: usize), deserialize_map(),
            deserialize_enum(name: &'static str, variants: &'static [&'static str]),
            deserialize_identifier(), deserialize_ignored_any(),
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            _fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, D::Error> {
            self.0.deserialize_map(ObjectsOnly(visitor))
        }

        fn is_human_readable(&self) -> bool {
            self.0.is_human_readable()
        }
    }

    macro_rules! forward_visit {
        ($($method:ident($ty:ty)),* $(,)?) => {
            $(
                fn $method<E: de::Error>(self, v: $ty) -> Result<V::Value, E> {
                    self.0.$method(v)
                }
            )*
        };
    }

    impl<'de, V: Visitor<'de>> Visitor<'de> for ObjectsOnly<V> {
        type Value = V::Value;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            self.0.expecting(f)
        }

        forward_visit! {
            visit_bool(bool), visit_i8(i8), visit_i16(i16), visit_i32(i32), visit_i64(i64),
            visit_i128(i128), visit_u8(u8), visit_u16(u16), visit_u32(u32), visit_u64(u64),
            visit_u128(u128), visit_f32(f32), visit_f64(f64), visit_char(char),
            visit_str(&str), visit_borrowed_str(&'de str), visit_string(String),
            visit_bytes(&[u8]), visit_borrowed_bytes(&'de [u8]), visit_byte_buf(Vec<u8>),
        }

        fn visit_none<E: de::Error>(self) -> Result<V::Value, E> {
            self.0.visit_none()
        }

        fn visit_unit<E: de::Error>(self) -> Result<V::Value, E> {
            self.0.visit_unit()
        }

        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
            self.0.visit_some(ObjectsOnly(d))
        }

        fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<V::Value, D::Error> {
            self.0.visit_newtype_struct(ObjectsOnly(d))
        }

        fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<V::Value, A::Error> {
            self.0.visit_seq(ObjectsOnly(seq))
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
            self.0.visit_map(ObjectsOnly(map))
        }

        fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<V::Value, A::Error> {
            self.0.visit_enum(ObjectsOnly(data))
        }
    }

    impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for ObjectsOnly<S> {
        type Value = S::Value;

        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<S::Value, D::Error> {
            self.0.deserialize(ObjectsOnly(d))
        }
    }

    impl<'de, A: SeqAccess<'de>> SeqAccess<'de> for ObjectsOnly<A> {
        type Error = A::Error;

        fn next_element_seed<S: DeserializeSeed<'de>>(
            &mut self,
            seed: S,
        ) -> Result<Option<S::Value>, A::Error> {
            self.0.next_element_seed(ObjectsOnly(seed))
        }

        fn size_hint(&self) -> Option<usize> {
            self.0.size_hint()
        }
    }

    /// Keys are handed on as they are: they are names, not structs.
    impl<'de, A: MapAccess<'de>> MapAccess<'de> for ObjectsOnly<A> {
        type Error = A::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, A::Error> {
            self.0.next_key_seed(seed)
        }

        fn next_value_seed<S: DeserializeSeed<'de>>(
            &mut self,
            seed: S,
        ) -> Result<S::Value, A::Error> {
            self.0.next_value_seed(ObjectsOnly(seed))
        }

        fn size_hint(&self) -> Option<usize> {
            self.0.size_hint()
        }
    }

    impl<'de, A: EnumAccess<'de>> EnumAccess<'de> for ObjectsOnly<A> {
        type Error = A::Error;
        type Variant = ObjectsOnly<A::Variant>;

        fn variant_seed<S: DeserializeSeed<'de>>(
            self,
            seed: S,
        ) -> Result<(S::Value, Self::Variant), A::Error> {
            let (value, variant) = self.0.variant_seed(seed)?;
            Ok((value, ObjectsOnly(variant)))
        }
    }

    impl<'de, A: VariantAccess<'de>> VariantAccess<'de> for ObjectsOnly<A> {
        type Error = A::Error;

        fn unit_variant(self) -> Result<(), A::Error> {
            self.0.unit_variant()
        }

        fn newtype_variant_seed<S: DeserializeSeed<'de>>(
            self,
            seed: S,
        ) -> Result<S::Value, A::Error> {
            self.0.newtype_variant_seed(ObjectsOnly(seed))
        }

        fn tuple_variant<V: Visitor<'de>>(
            self,
            len: usize,
            visitor: V,
        ) -> Result<V::Value, A::Error> {
            self.0.tuple_variant(len, ObjectsOnly(visitor))
        }

        fn struct_variant<V: Visitor<'de>>(
            self,
            fields: &'static [&'static str],
            visitor: V,
        ) -> Result<V::Value, A::Error> {
            self.0.struct_variant(fields, ObjectsOnly(visitor))
        }
    }

    /// Decodes an internally tagged enum with the tag `tag` through `decode` (the mirror's
    /// decoder, given a [`Tagged`] object).
    pub fn tagged<'de, D, T, M: Fields>(
        deserializer: D,
        tag: &'static str,
        decode: fn(Tagged<'_, M>) -> serde_json::Result<T>,
    ) -> Result<T, D::Error>
    where
        D: Deserializer<'de>,
    {
        let raw = <Box<RawValue> as de::Deserialize>::deserialize(deserializer)?;
        let text = raw.get();
        let variant = TagOf(tag)
            .deserialize(&mut serde_json::Deserializer::from_str(text))
            .map_err(de::Error::custom)?;
        decode(Tagged {
            variant: &variant,
            text,
            tag,
            fields: PhantomData,
        })
        .map_err(de::Error::custom)
    }

    /// Reads the string under the key `.0` of a JSON object, skipping every other value.
    struct TagOf(&'static str);

    impl<'de> DeserializeSeed<'de> for TagOf {
        type Value = String;

        fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<String, D::Error> {
            deserializer.deserialize_map(self)
        }
    }

    impl<'de> Visitor<'de> for TagOf {
        type Value = String;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            write!(f, "an object tagged by `{}`", self.0)
        }

        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<String, A::Error> {
            let mut found = None;
            while let Some(is_tag) = map.next_key_seed(IsKey(self.0))? {
                if !is_tag {
                    map.next_value::<IgnoredAny>()?;
                } else if found.is_some() {
                    return Err(de::Error::duplicate_field(self.0));
                } else {
                    found = Some(map.next_value::<String>()?);
                }
            }
            found.ok_or_else(|| de::Error::missing_field(self.0))
        }
    }

    /// Whether a key is `.0`.
    struct IsKey(&'static str);

    impl<'de> DeserializeSeed<'de> for IsKey {
        type Value = bool;

        fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<bool, D::Error> {
            deserializer.deserialize_str(self)
        }
    }

    impl<'de> Visitor<'de> for IsKey {
        type Value = bool;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a key")
        }

        fn visit_str<E: de::Error>(self, key: &str) -> Result<bool, E> {
            Ok(key == self.0)
        }
    }

    /// How a struct variant's fields are read from the tagged object.
    pub trait Fields {
        fn decode<'de, V: Visitor<'de>>(
            text: &'de str,
            tag: &'static str,
            fields: &'static [&'static str],
            visitor: V,
        ) -> serde_json::Result<V::Value>;
    }

    /// The tag is one more key, which the variant ignores like any unknown one.
    pub enum Lenient {}

    impl Fields for Lenient {
        fn decode<'de, V: Visitor<'de>>(
            text: &'de str,
            _tag: &'static str,
            fields: &'static [&'static str],
            visitor: V,
        ) -> serde_json::Result<V::Value> {
            let mut reader = serde_json::Deserializer::from_str(text);
            ObjectsOnly(&mut reader).deserialize_struct("", fields, visitor)
        }
    }

    /// The tag is hidden from the variant, which refuses unknown keys
    /// (`deny_unknown_fields`).
    pub enum Strict {}

    impl Fields for Strict {
        fn decode<'de, V: Visitor<'de>>(
            text: &'de str,
            tag: &'static str,
            _fields: &'static [&'static str],
            visitor: V,
        ) -> serde_json::Result<V::Value> {
            let mut reader = serde_json::Deserializer::from_str(text);
            de::Deserializer::deserialize_map(
                &mut reader,
                WithoutKey {
                    key: tag,
                    inner: visitor,
                },
            )
        }
    }

    /// A visitor, or a map, without the entry under `key`.
    struct WithoutKey<T> {
        key: &'static str,
        inner: T,
    }

    impl<'de, V: Visitor<'de>> Visitor<'de> for WithoutKey<V> {
        type Value = V::Value;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            self.inner.expecting(f)
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
            self.inner.visit_map(WithoutKey {
                key: self.key,
                inner: map,
            })
        }
    }

    impl<'de, A: MapAccess<'de>> MapAccess<'de> for WithoutKey<A> {
        type Error = A::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, A::Error> {
            while let Some(key) = self.inner.next_key::<String>()? {
                if key != self.key {
                    return seed.deserialize(key.into_deserializer()).map(Some);
                }
                self.inner.next_value::<IgnoredAny>()?;
            }
            Ok(None)
        }

        fn next_value_seed<S: DeserializeSeed<'de>>(
            &mut self,
            seed: S,
        ) -> Result<S::Value, A::Error> {
            self.inner.next_value_seed(seed)
        }
    }

    /// One tagged object, as an externally tagged enum value for a serde-derived decoder: the
    /// tag is the variant's name, the whole object its content.
    pub struct Tagged<'a, M> {
        variant: &'a str,
        text: &'a str,
        tag: &'static str,
        fields: PhantomData<M>,
    }

    impl<'de, M: Fields> Deserializer<'de> for Tagged<'de, M> {
        type Error = serde_json::Error;

        fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> serde_json::Result<V::Value> {
            visitor.visit_enum(self)
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
            identifier ignored_any
        }
    }

    impl<'de, M: Fields> EnumAccess<'de> for Tagged<'de, M> {
        type Error = serde_json::Error;
        type Variant = Self;

        fn variant_seed<S: DeserializeSeed<'de>>(
            self,
            seed: S,
        ) -> serde_json::Result<(S::Value, Self)> {
            let name: de::value::StrDeserializer<'_, serde_json::Error> =
                self.variant.into_deserializer();
            Ok((seed.deserialize(name)?, self))
        }
    }

    impl<'de, M: Fields> VariantAccess<'de> for Tagged<'de, M> {
        type Error = serde_json::Error;

        /// The tag alone says it all; the other keys are ignored, as serde's derived decoder
        /// does.
        fn unit_variant(self) -> serde_json::Result<()> {
            Ok(())
        }

        /// The object is the value's (a struct: the tag is an unknown key to it).
        fn newtype_variant_seed<S: DeserializeSeed<'de>>(
            self,
            seed: S,
        ) -> serde_json::Result<S::Value> {
            seed.deserialize(ObjectsOnly(&mut serde_json::Deserializer::from_str(
                self.text,
            )))
        }

        fn tuple_variant<V: Visitor<'de>>(
            self,
            _len: usize,
            _visitor: V,
        ) -> serde_json::Result<V::Value> {
            Err(de::Error::custom(
                "an internally tagged enum has no tuple variants",
            ))
        }

        fn struct_variant<V: Visitor<'de>>(
            self,
            fields: &'static [&'static str],
            visitor: V,
        ) -> serde_json::Result<V::Value> {
            M::decode(self.text, self.tag, fields, visitor)
        }
    }
}

/// An internally tagged enum: the definition as written, with serde's derived `Serialize`
/// (among the derives written) and `Deserialize` (added here), except with the `lean-decode`
/// feature, where `Deserialize` is `tagged` through a serde-derived, externally tagged mirror
/// of the enum. `shared/tests/json_contract.rs` checks both (`make test` runs it with the
/// feature too).
///
/// The doc comment, the derives (without `Deserialize`) and the serde attribute come first, in
/// this order, the serde attribute only in this form; the variants' and fields' attributes are
/// the mirror's too.
macro_rules! tagged_enum {
    (@fields) => { $crate::lean_de::Lenient };
    (@fields deny_unknown_fields) => { $crate::lean_de::Strict };
    (
        $(#[doc = $doc:expr])*
        #[derive($($derive:path),* $(,)?)]
        #[serde(tag = $tag:literal, rename_all = "snake_case" $(, $deny:ident)?)]
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $(
                $(#[$vmeta:meta])*
                $variant:ident
                $( { $( $(#[$fmeta:meta])* $field:ident : $fty:ty ),* $(,)? } )?
                $( ( $tty:ty ) )?
            ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[derive($($derive),*)]
        #[cfg_attr(not(feature = "lean-decode"), derive(serde::Deserialize))]
        #[serde(tag = $tag, rename_all = "snake_case" $(, $deny)?)]
        $(#[$meta])*
        $vis enum $name {
            $(
                $(#[$vmeta])*
                $variant
                $( { $( $(#[$fmeta])* $field : $fty ),* } )?
                $( ( $tty ) )?
            ),*
        }

        #[cfg(feature = "lean-decode")]
        const _: () = {
            type Remote = $name;

            /// The enum externally tagged, decoding into it.
            #[derive(serde::Deserialize)]
            #[serde(remote = "Remote", rename_all = "snake_case" $(, $deny)?)]
            #[allow(dead_code)]
            enum Mirror {
                $(
                    $(#[$vmeta])*
                    $variant
                    $( { $( $(#[$fmeta])* $field : $fty ),* } )?
                    $( ( $tty ) )?
                ),*
            }

            impl<'de> serde::Deserialize<'de> for $name {
                fn deserialize<D: serde::Deserializer<'de>>(
                    deserializer: D,
                ) -> Result<$name, D::Error> {
                    $crate::lean_de::tagged::<D, $name, tagged_enum!(@fields $($deny)?)>(
                        deserializer,
                        $tag,
                        |t| Mirror::deserialize(t),
                    )
                }
            }
        };
    };
}

pub(crate) use tagged_enum;

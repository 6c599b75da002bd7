//! The spellings of enum values in reports and messages: serde's names, so
//! each value is spelled in one place (its type's serde attributes).

use serde::Serialize;

/// The name serde gives a unit-variant value (`Opposition::Palm` -> `palm`).
pub(crate) fn name_of<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        other => panic!("name_of: not a unit variant: {other:?}"),
    }
}

/// `Display` as the serde name, for enums written in messages.
macro_rules! display_by_serde_name {
    ($($t:ty),+ $(,)?) => {$(
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(&$crate::names::name_of(self))
            }
        }
    )+};
}
pub(crate) use display_by_serde_name;

/// Serde `with` module: an enum value written as its name string (in RON
/// too, where an enum value would otherwise be a bare identifier) and read
/// back from it.
pub(crate) mod as_name {
    use serde::de::{DeserializeOwned, IntoDeserializer};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<T: Serialize, S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&super::name_of(value))
    }

    pub(crate) fn deserialize<'de, T: DeserializeOwned, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        parse(&String::deserialize(d)?)
    }

    /// The value named `name`.
    pub(crate) fn parse<T: DeserializeOwned, E: serde::de::Error>(name: &str) -> Result<T, E> {
        T::deserialize(IntoDeserializer::<E>::into_deserializer(name))
    }
}

/// Serde `with` module: an optional enum value written as its name, or as
/// the empty string when there is none.
pub(crate) mod as_name_or_empty {
    use serde::de::DeserializeOwned;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<T: Serialize, S: Serializer>(value: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&value.as_ref().map(super::name_of).unwrap_or_default())
    }

    pub(crate) fn deserialize<'de, T: DeserializeOwned, D: Deserializer<'de>>(d: D) -> Result<Option<T>, D::Error> {
        let name = String::deserialize(d)?;
        (!name.is_empty()).then(|| super::as_name::parse(&name)).transpose()
    }
}

/// Serde `with` module: an optional enum value written as an optional name.
pub(crate) mod as_optional_name {
    use serde::de::DeserializeOwned;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(crate) fn serialize<T: Serialize, S: Serializer>(value: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        value.as_ref().map(super::name_of).serialize(s)
    }

    pub(crate) fn deserialize<'de, T: DeserializeOwned, D: Deserializer<'de>>(d: D) -> Result<Option<T>, D::Error> {
        Option::<String>::deserialize(d)?
            .map(|name| super::as_name::parse(&name))
            .transpose()
    }
}

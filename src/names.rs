//! The spellings of enum values in reports and messages: serde's names, so
//! each value is spelled in one place (its type's serde attributes).

use serde::Serialize;

/// The name serde gives a unit-variant value (`Opposition::Palm` -> `palm`).
pub fn name_of<T: Serialize>(value: &T) -> String {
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

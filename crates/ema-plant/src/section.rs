//! The `section!` macro that generates a parameter section and its TOML form.
//!
//! A leaf of its own, so that the schema (`params`) and the sensors, which
//! both use it and of which the schema holds the sensors, do not import
//! each other.

/// Generates a parameter section and its optional TOML form.
///
/// The config struct's `apply` returns the base parameters with every field
/// that is set in the config replaced.
macro_rules! section {
    (
        $(#[$pm:meta])* $params:ident,
        $(#[$cm:meta])* $config:ident {
            $( $(#[$fm:meta])* $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$pm])*
        #[derive(Debug, Clone, Copy, PartialEq, Serialize)]
        pub struct $params {
            $( $(#[$fm])* pub $field: $ty, )*
        }

        $(#[$cm])*
        #[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $config {
            $( $(#[$fm])* pub $field: Option<$ty>, )*
        }

        impl $config {
            /// `base` with every field set in this config replaced.
            pub fn apply(&self, base: &$params) -> $params {
                $params { $( $field: self.$field.unwrap_or(base.$field), )* }
            }
        }
    };
}
pub(crate) use section;

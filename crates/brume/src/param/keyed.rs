//! Errors about one key inside a table that serde reports at the table (tagged enums buffer
//! their content and lose the inner key): the message carries the key's name, so
//! `crate::scene::parse_toml` can point at it, and shows the rest.

/// The error for key `key` with text `shown`.
pub fn message(key: &str, shown: &str) -> String {
    format!("key `{key}`: {shown}")
}

/// A [`message`] taken apart: the key's name and the text to show.
pub fn parse_message(m: &str) -> Option<(&str, &str)> {
    m.strip_prefix("key `")?.split_once("`: ")
}

//! Source locations for values deserialized from environment files.
//!
//! RON's deserializer reports where a syntax or type error happened but keeps
//! no location for values that parsed fine. Values that later checks must point
//! at (a plugin `kind`, an `id`, an include path, a plugin's `params`) are read
//! through [`Spanned`] and [`RawParams`], which borrow the value's raw text from
//! the source and so know its byte range. The loader tells them which source is
//! being read through a thread-local set by `SourceGuard`.

use ron::value::RawValue;
use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer};
use std::cell::{Cell, RefCell};
use std::ops::Range;

/// Index of a file in the loader's source map.
pub type FileId = usize;

/// Where a value stands: a file and a byte range in it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub file: FileId,
    /// Byte range in the file's text.
    pub range: Range<usize>,
}

/// A detailed error raised inside a [`Spanned`] value, kept until the loader
/// combines it with the outer field path.
#[derive(Clone, Debug)]
#[doc(hidden)]
pub struct InnerError {
    pub path: String,
    pub message: String,
    pub location: Option<Location>,
}

thread_local! {
    static SOURCE: Cell<(usize, usize, FileId)> = const { Cell::new((0, 0, 0)) };
    static INNER_ERROR: RefCell<Option<InnerError>> = const { RefCell::new(None) };
}

/// While alive, values deserialized from `text` locate themselves in file `file`.
#[doc(hidden)]
pub struct SourceGuard {
    previous: (usize, usize, FileId),
}

impl SourceGuard {
    #[doc(hidden)]
    pub fn enter(text: &str, file: FileId) -> Self {
        INNER_ERROR.with(|e| e.borrow_mut().take());
        let previous = SOURCE.with(|s| s.replace((text.as_ptr() as usize, text.len(), file)));
        SourceGuard { previous }
    }
}

impl Drop for SourceGuard {
    fn drop(&mut self) {
        SOURCE.with(|s| s.set(self.previous));
    }
}

/// The location of `sub` if it is a slice of the current source.
fn locate(sub: &str) -> Option<Location> {
    let (base, len, file) = SOURCE.with(|s| s.get());
    let start = (sub.as_ptr() as usize).checked_sub(base)?;
    (start + sub.len() <= len).then(|| Location {
        file,
        range: start..start + sub.len(),
    })
}

#[doc(hidden)]
pub fn take_inner_error() -> Option<InnerError> {
    INNER_ERROR.with(|e| e.borrow_mut().take())
}

/// A value together with where it was written.
#[derive(Clone, Debug)]
pub struct Spanned<T> {
    /// The value.
    pub value: T,
    /// Where it was written, when read from a file.
    pub location: Option<Location>,
}

/// The schema of the value: where it was written is not written.
impl<T: schemars::JsonSchema> schemars::JsonSchema for Spanned<T> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        T::schema_name()
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        T::json_schema(generator)
    }
    fn inline_schema() -> bool {
        T::inline_schema()
    }
}

impl<T> Spanned<T> {
    /// A value with no location.
    pub fn unlocated(value: T) -> Self {
        Spanned {
            value,
            location: None,
        }
    }
}

/// Two spanned values are equal when their values are: where a value was
/// written does not change what it means.
impl<T: PartialEq> PartialEq for Spanned<T> {
    fn eq(&self, other: &Self) -> bool {
        self.value == other.value
    }
}

impl<T: serde::Serialize> serde::Serialize for Spanned<T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.value.serialize(s)
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Spanned<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let raw: &'de RawValue = Deserialize::deserialize(deserializer)?;
        let text = raw.get_ron();
        let location = locate(text);
        match parse_located::<T>(text, location.as_ref().map_or(0, |l| l.range.start)) {
            Ok(value) => Ok(Spanned { value, location }),
            Err(mut inner) => {
                if let (Some(loc), Some(own)) = (inner.location.as_mut(), location.as_ref()) {
                    loc.file = own.file;
                }
                let message = inner.message.clone();
                INNER_ERROR.with(|e| *e.borrow_mut() = Some(inner));
                Err(D::Error::custom(message))
            }
        }
    }
}

/// Any struct: its fields are the plugin kind's (`mmt plugins --json`).
impl schemars::JsonSchema for RawParams {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "PluginParams".into()
    }
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": "object",
            "description": "The plugin kind's parameters, each optional (its default otherwise); `mmt plugins` lists them with their units, ranges and defaults."
        })
    }
}

/// The raw RON text of a plugin's `params`, to be deserialized later by the
/// plugin's own config type once the registry knows which type that is.
#[derive(Clone, Debug)]
pub struct RawParams {
    /// The RON text, e.g. `(mu0: 0.4)`.
    pub text: String,
    /// Where it was written.
    pub location: Option<Location>,
}

impl<'de> Deserialize<'de> for RawParams {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let raw: &'de RawValue = Deserialize::deserialize(deserializer)?;
        Ok(RawParams {
            text: raw.get_ron().to_string(),
            location: locate(raw.get_ron()),
        })
    }
}

/// The fields of a RON struct fragment, `(a: 1, b: Some(2))`, each with
/// its value's text as written: how a later file's `params` are laid over an
/// earlier file's, field by field. Err when the fragment is not a struct.
pub fn raw_fields(text: &str) -> Result<Vec<(String, String)>, String> {
    struct Fields(Vec<(String, String)>);
    impl<'de> Deserialize<'de> for Fields {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct Each;
            impl<'de> serde::de::Visitor<'de> for Each {
                type Value = Fields;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("a struct of parameters")
                }
                fn visit_unit<E>(self) -> Result<Fields, E> {
                    Ok(Fields(Vec::new()))
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(
                    self,
                    mut m: A,
                ) -> Result<Fields, A::Error> {
                    let mut fields = Vec::new();
                    while let Some((k, v)) = m.next_entry::<String, &'de RawValue>()? {
                        fields.push((k, v.get_ron().trim().to_string()));
                    }
                    Ok(Fields(fields))
                }
            }
            d.deserialize_any(Each)
        }
    }
    super::ron_options()
        .from_str::<Fields>(text)
        .map(|f| f.0)
        .map_err(|e| e.to_string())
}

/// A RON error inside a text fragment, located relative to the fragment.
#[derive(Clone, Debug, PartialEq)]
pub struct FragmentError {
    /// Field path inside the fragment (`""` for the fragment itself).
    pub path: String,
    /// What is wrong.
    pub message: String,
    /// Byte range inside the fragment.
    pub range: Range<usize>,
}

/// Deserializes `T` from a RON fragment with the environment options,
/// tracking the field path of any error.
pub fn parse_fragment<T: DeserializeOwned>(text: &str) -> Result<T, FragmentError> {
    let options = super::ron_options();
    let mut de = match ron::Deserializer::from_str_with_options(text, &options) {
        Ok(de) => de,
        Err(e) => return Err(fragment_error(text, String::new(), e)),
    };
    let result: Result<T, _> = serde_path_to_error::deserialize(&mut de);
    match result {
        Ok(value) => match de.end() {
            Ok(()) => Ok(value),
            Err(code) => Err(fragment_error(text, String::new(), de.span_error(code))),
        },
        Err(err) => {
            let path = clean_path(&err.path().to_string());
            let spanned = de.span_error(err.into_inner());
            Err(fragment_error(text, path, spanned))
        }
    }
}

fn parse_located<T: DeserializeOwned>(text: &str, base: usize) -> Result<T, InnerError> {
    parse_fragment(text).map_err(|e| InnerError {
        path: e.path,
        message: e.message,
        location: Some(Location {
            file: 0,
            range: base + e.range.start..base + e.range.end,
        }),
    })
}

/// `serde_path_to_error` prints the empty path as `.`.
#[doc(hidden)]
pub fn clean_path(path: &str) -> String {
    if path == "." {
        String::new()
    } else {
        path.to_string()
    }
}

fn fragment_error(text: &str, path: String, e: ron::error::SpannedError) -> FragmentError {
    FragmentError {
        path,
        message: e.code.to_string(),
        range: error_range(text, &e.span),
    }
}

/// The byte range of a RON error span, moved past leading white space and at
/// least one character wide so that a snippet can underline it.
pub fn error_range(text: &str, span: &ron::error::Span) -> Range<usize> {
    let mut start = offset_of(text, span.start.line, span.start.col);
    let end = offset_of(text, span.end.line, span.end.col).max(start);
    while start < end && text[start..].starts_with(char::is_whitespace) {
        start += text[start..].chars().next().map_or(1, char::len_utf8);
    }
    // RON's span of a value read through `deserialize_any` starts one
    // character in, after a sign or an opening quote: take it back.
    if start > 0
        && matches!(text.as_bytes()[start - 1], b'-' | b'+' | b'"')
        && text[start..].starts_with(|c: char| c.is_alphanumeric() || c == '.')
    {
        start -= 1;
    }
    let end = if end > start {
        end
    } else {
        let width = text[start..].chars().next().map_or(0, char::len_utf8);
        start + width
    };
    start..end
}

/// Byte offset of a 1-based (line, column-in-chars) position; clamped to the text.
pub fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset
                + l.char_indices()
                    .nth(col.saturating_sub(1))
                    .map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    text.len()
}

/// 1-based (line, column) of a byte offset, columns in characters.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_and_line_columns_agree() {
        let text = "ab\ncdé\nf";
        assert_eq!(offset_of(text, 2, 3), 5);
        assert_eq!(line_col(text, 5), (2, 3));
        assert_eq!(offset_of(text, 3, 1), 8);
        assert_eq!(line_col(text, 8), (3, 1));
        assert_eq!(offset_of(text, 9, 1), text.len());
    }

    #[test]
    fn fragment_errors_carry_path_and_range() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct P {
            a: f64,
        }
        let err = parse_fragment::<P>("(a: \"x\")").unwrap_err();
        assert_eq!(err.path, "a");
        assert!(err.range.start >= 4, "{err:?}");
        let err = parse_fragment::<P>("(b: 1.0)").unwrap_err();
        assert!(err.message.contains('b'), "{err:?}");
    }
}

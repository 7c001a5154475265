//! Configuration diagnostics: what is wrong, in which file, at which line and
//! column, under which field path, with a source snippet (rendered by miette).

use miette::{
    Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceCode,
};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Whether an error is the user's input or a fault of mmt itself; the CLI maps
/// these to exit codes 2 and 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Invalid input: a malformed file, an unknown kind, a bad plugin library.
    Invalid,
    /// An internal error (for example two built-ins registering one kind).
    Internal,
}

/// A configuration error with everything needed to find and fix it; its
/// details are boxed so that `Result`s carrying it stay small.
#[derive(Debug, Clone)]
pub struct ConfigError(Box<ErrorDetails>);

/// The contents of a [`ConfigError`].
#[derive(Debug, Clone)]
pub struct ErrorDetails {
    /// What is wrong.
    pub message: String,
    /// Field path, e.g. `system.estimator.params.lambda`.
    pub field: Option<String>,
    /// The file, as the user named it (or as an include resolved it).
    pub file: Option<PathBuf>,
    /// 1-based line and column (characters) of the error.
    pub position: Option<(usize, usize)>,
    /// How to fix it.
    pub help: Option<String>,
    /// Input or internal error.
    pub kind: ErrorKind,
    label: String,
    snippet: Option<(NamedSource<String>, Range<usize>)>,
}

/// `text` with every control character but tab and line ends shown as
/// `?`, byte for byte (an escape sequence in a quoted excerpt would drive
/// the terminal; a one-byte stand-in keeps the spans' offsets).
fn printable(text: &str) -> String {
    text.chars()
        .flat_map(|c| {
            let keep = !c.is_control() || matches!(c, '\t' | '\n' | '\r');
            let n = if keep { 0 } else { c.len_utf8() };
            (keep.then_some(c).into_iter()).chain(std::iter::repeat_n('?', n))
        })
        .collect()
}

impl ConfigError {
    /// An invalid-input error with no location yet.
    pub fn new(message: impl Into<String>) -> Self {
        ConfigError(Box::new(ErrorDetails {
            message: message.into(),
            field: None,
            file: None,
            position: None,
            help: None,
            kind: ErrorKind::Invalid,
            label: "here".into(),
            snippet: None,
        }))
    }

    /// An internal error.
    pub fn internal(message: impl Into<String>) -> Self {
        let mut e = ConfigError::new(message);
        e.0.kind = ErrorKind::Internal;
        e
    }

    /// Locates the error at `range` of `text`, the contents of `file`.
    pub fn at(mut self, file: &Path, text: &str, range: Range<usize>) -> Self {
        let start = range.start.min(text.len());
        let end = range.end.clamp(start, text.len());
        self.0.position = Some(crate::params::span::line_col(text, start));
        self.0.file = Some(file.to_path_buf());
        let name = file.display().to_string();
        self.0.snippet = Some((NamedSource::new(name, printable(text)), start..end));
        self
    }

    /// Names the file without a position (e.g. a file that cannot be read).
    pub fn in_file(mut self, file: &Path) -> Self {
        self.0.file = Some(file.to_path_buf());
        self
    }

    /// Sets the field path.
    pub fn field(mut self, path: impl Into<String>) -> Self {
        let p = path.into();
        self.0.field = (!p.is_empty()).then_some(p);
        self
    }

    /// Sets the help text.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.0.help = Some(help.into());
        self
    }

    /// Sets the text of the label under the snippet.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.0.label = label.into();
        self
    }

    /// `file:line:col`, or what of it is known.
    pub fn location(&self) -> Option<String> {
        let file = self.file.as_ref()?.display().to_string();
        Some(match self.position {
            Some((l, c)) => format!("{file}:{l}:{c}"),
            None => file,
        })
    }

    /// One line: `file:line:col: field `path`: message`.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        if let Some(loc) = self.location() {
            s.push_str(&loc);
            s.push_str(": ");
        }
        if let Some(f) = &self.field {
            s.push_str(&format!("field `{f}`: "));
        }
        s.push_str(&self.message);
        s
    }

    /// The full diagnostic with a source snippet, without colour, wrapped at 100 columns.
    pub fn render(&self) -> String {
        self.render_with_width(100)
    }

    /// Like [`ConfigError::render`], wrapped at `width` columns.
    pub fn render_with_width(&self, width: usize) -> String {
        let mut out = String::new();
        let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
            .with_width(width)
            .with_links(false);
        if handler.render_report(&mut out, self).is_err() {
            return self.summary();
        }
        out
    }
}

impl std::ops::Deref for ConfigError {
    type Target = ErrorDetails;
    fn deref(&self) -> &ErrorDetails {
        &self.0
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(loc) = self.location() {
            write!(f, "{loc}: ")?;
        }
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for ConfigError {}

impl Diagnostic for ConfigError {
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.snippet.as_ref().map(|(s, _)| s as &dyn SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let (_, range) = self.snippet.as_ref()?;
        let span = LabeledSpan::new(Some(self.label.clone()), range.start, range.len());
        Some(Box::new(std::iter::once(span)))
    }
}

//! # fieldcheck: the one way the project's input files are read
//!
//! Every input file (scenario, damper, terrain section, sweep, CI suite, tuning spec) is read the
//! same way: its TOML text into a `Raw…` struct with serde ([`from_toml`], unknown keys refused
//! by `#[serde(deny_unknown_fields)]`), then one `validate` that turns the raw struct into the
//! checked type with the range checks of [`check`] through a [`Fields`] context. Every problem is
//! one [`FieldError`] line: `file: field `key`: message`.
//!
//! Range checks reject NaN along with the out-of-range values: they are written `!(lo <= x)`
//! rather than `x < lo`.
#![warn(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::fmt;
use std::path::Path;

use serde::de::DeserializeOwned;

pub mod check;

/// One problem with one input file, as one line: `file: field `key`: message`, or
/// `file: message` when it is about the file as a whole.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct FieldError {
    /// The file, as the user named it.
    pub file: String,
    /// The dotted key (`excitation.terrain.section[0].length_m`), empty for the whole file.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: field `{}`: {}", self.file, self.field, self.message)
        }
    }
}

impl FieldError {
    /// An error about `field` of `file`.
    pub fn new(
        file: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self { file: file.into(), field: field.into(), message: message.into() }
    }

    /// An error about `file` as a whole.
    pub fn whole(file: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(file, "", message)
    }
}

/// A file's text, or a one-line error naming it.
pub fn read_text(path: &Path) -> Result<String, FieldError> {
    std::fs::read_to_string(path)
        .map_err(|e| FieldError::whole(path.display().to_string(), format!("cannot read: {e}")))
}

/// `text` (the contents of `file`) deserialized into `T`: a syntax error, an unknown key, a
/// missing key or a value of the wrong type is one line with the TOML line number, and the key
/// of that line when the error points at a value.
/// Text that is not TOML at all says so ("not valid TOML").
pub fn from_toml<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, FieldError> {
    toml::from_str(text).map_err(|e| {
        // Only a failed text is parsed again, to tell bad syntax from a bad value.
        if let Err(syntax) = text.parse::<toml::Table>() {
            let mut err = toml_error(file, text, &syntax);
            err.message = format!("not valid TOML: {}", err.message);
            err
        } else {
            toml_error(file, text, &e)
        }
    })
}

/// `err` without the `line N: ` that [`toml_error`] puts before its message: for a text that
/// is not the user's as it stands (a file rebuilt with keys set from outside it), whose line
/// numbers would point at lines the user never wrote.
pub fn without_line(mut err: FieldError) -> FieldError {
    let rest = err
        .message
        .strip_prefix("line ")
        .and_then(|r| r.split_once(": "))
        .filter(|(n, _)| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()))
        .map(|(_, rest)| rest.to_string());
    if let Some(rest) = rest {
        err.message = rest;
    }
    err
}

/// A TOML error as a [`FieldError`]: `line N: message`, the field being the key written on that
/// line when the error's span starts at its value.
pub fn toml_error(file: &str, text: &str, e: &toml::de::Error) -> FieldError {
    let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    let Some(span) = e.span() else {
        return FieldError::whole(file, msg);
    };
    let start = span.start.min(text.len());
    let line_no = text[..start].matches('\n').count() + 1;
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line = &text[line_start..line_end];
    // `key = value` with the span at the value: name the key.
    let field = line
        .split_once('=')
        .filter(|(k, _)| line_start + k.len() < start)
        .map(|(k, _)| k.trim().trim_matches('"').to_string())
        .filter(|k| !k.is_empty() && !k.contains(char::is_whitespace))
        .unwrap_or_default();
    let mut err = message_error(file, &msg);
    if !field.is_empty() {
        err.field = field;
    }
    let header_name =
        |l: &str| l.trim_start_matches('[').split(']').next().unwrap_or("").trim().to_string();
    let table = if line.trim_start().starts_with('[') {
        // The error's line is a table's own header (`[a.b]` where `b` is unknown): the key under
        // the header's parent, not under the table before it.
        let name = header_name(line.trim_start());
        let parent = name.rsplit_once('.').map_or("", |(p, _)| p).to_string();
        Some(parent)
    } else {
        // Inside a `[table]` or `[[array]]`: the key under that table's dotted name.
        text[..line_start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(header_name)
    };
    if let Some(t) = table.filter(|t| !t.is_empty() && !err.field.is_empty()) {
        err.field = format!("{t}.{}", err.field);
    }
    err.message = format!("line {line_no}: {}", err.message);
    err
}

/// A serde message without a place (`unknown field `x`, expected ...`, `missing field `x``) as
/// a [`FieldError`] whose field is the key the message names.
pub fn message_error(file: &str, message: &str) -> FieldError {
    let field = ["unknown field `", "missing field `", "duplicate field `"]
        .iter()
        .find_map(|p| message.strip_prefix(p))
        .and_then(|rest| rest.split_once('`'))
        .map(|(k, _)| k.to_string())
        .unwrap_or_default();
    FieldError::new(file, field, short_numbers(message))
}

/// `message` with every number longer than 20 characters (serde writes a float it refuses in
/// full: 301 digits for `1e300`) in [`check::Num`]'s short form.
fn short_numbers(message: &str) -> String {
    let is_part = |c: char| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E');
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit() || c == '-') {
        let len = rest[start..].find(|c: char| !is_part(c)).unwrap_or(rest.len() - start);
        let token = &rest[start..start + len];
        out.push_str(&rest[..start]);
        match token.parse::<f64>() {
            Ok(v) if len > 20 => out.push_str(&check::num(v).to_string()),
            _ => out.push_str(token),
        }
        rest = &rest[start + len..];
    }
    out.push_str(rest);
    out
}

/// Where a validator is: the file and the dotted prefix of the table being checked. Its methods
/// are [`check`]'s, with the key put in the error.
#[derive(Clone, Debug)]
pub struct Fields<'a> {
    file: &'a str,
    prefix: String,
}

impl<'a> Fields<'a> {
    /// The top level of `file`.
    pub fn new(file: &'a str) -> Self {
        Self { file, prefix: String::new() }
    }

    /// The file these fields are in.
    pub fn file(&self) -> &'a str {
        self.file
    }

    /// The table `name` inside this one (`section[2]`, `excitation.terrain`).
    pub fn table(&self, name: &str) -> Fields<'a> {
        Fields { file: self.file, prefix: self.key(name) }
    }

    /// The full dotted key of `key` here.
    pub fn key(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_string()
        } else if key.is_empty() {
            self.prefix.clone()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// An error about `key` here.
    pub fn err(&self, key: &str, message: impl Into<String>) -> FieldError {
        FieldError::new(self.file, self.key(key), message)
    }

    /// A check's result with the key put in.
    pub fn at<T>(&self, key: &str, r: Result<T, String>) -> Result<T, FieldError> {
        r.map_err(|m| self.err(key, m))
    }

    /// A value that must be given.
    pub fn required<T>(&self, key: &str, v: Option<T>) -> Result<T, FieldError> {
        v.ok_or_else(|| self.err(key, "missing"))
    }

    /// [`check::finite`] of `v`.
    pub fn finite(&self, key: &str, v: f64) -> Result<f64, FieldError> {
        self.at(key, check::finite(v))
    }

    /// [`check::positive`] of `v`.
    pub fn positive(&self, key: &str, v: f64) -> Result<f64, FieldError> {
        self.at(key, check::positive(v))
    }

    /// [`check::non_negative`] of `v`.
    pub fn non_negative(&self, key: &str, v: f64) -> Result<f64, FieldError> {
        self.at(key, check::non_negative(v))
    }

    /// [`check::within`] of `v`.
    pub fn within(
        &self,
        key: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<f64, FieldError> {
        self.at(key, check::within(v, lo, hi, unit))
    }

    /// [`check::at_most`] of `v`.
    pub fn at_most(&self, key: &str, v: f64, max: f64, why: &str) -> Result<f64, FieldError> {
        self.at(key, check::at_most(v, max, why))
    }

    /// [`check::increasing`] of `values`, the error at the offending element `key[i]`.
    pub fn increasing(&self, key: &str, values: &[f64]) -> Result<(), FieldError> {
        check::increasing(values).map_err(|(i, m)| self.err(&format!("{key}[{i}]"), m))
    }

    /// [`check::one_of`]: the index of `name` in `known`.
    pub fn one_of(
        &self,
        key: &str,
        what: &str,
        name: &str,
        known: &[&str],
    ) -> Result<usize, FieldError> {
        self.at(key, check::one_of(what, name, known))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Raw {
        name: String,
        c_nspm: f64,
    }

    /// A file with a key and a table.
    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        dt_s: f64,
        dampers: Raw,
    }

    #[test]
    fn a_value_of_the_wrong_type_names_its_line_and_key() {
        let text = "name = \"a\"\nc_nspm = \"fast\"\n";
        let e = from_toml::<Raw>("d.toml", text).unwrap_err();
        assert_eq!(e.field, "c_nspm", "{e}");
        assert!(e.to_string().starts_with("d.toml: field `c_nspm`: line 2: "), "{e}");
    }

    /// The line taken off, the key and the message kept; a message that only starts with
    /// `line` is left as it is.
    #[test]
    fn an_error_without_its_line_keeps_its_key_and_message() {
        let text = "name = \"a\"\nc_nspm = \"fast\"\n";
        let with = from_toml::<Raw>("d.toml", text).unwrap_err();
        let e = without_line(with.clone());
        assert_eq!(e.field, "c_nspm", "{e}");
        assert_eq!(format!("line 2: {}", e.message), with.message, "{with} / {e}");
        let kept = without_line(FieldError::new("d.toml", "x", "line up: the posts"));
        assert_eq!(kept.message, "line up: the posts");
    }

    #[test]
    fn an_unknown_key_and_a_missing_one_are_named_in_the_message() {
        let e = from_toml::<Raw>("d.toml", "name = \"a\"\nc_nspm = 1\nspring = 2\n").unwrap_err();
        assert!(e.to_string().contains("`spring`"), "{e}");
        let e = from_toml::<Raw>("d.toml", "name = \"a\"\n").unwrap_err();
        assert!(e.to_string().contains("`c_nspm`"), "{e}");
        let e = from_toml::<Raw>("d.toml", "name = [").unwrap_err();
        assert!(e.to_string().starts_with("d.toml: field `name`: not valid TOML: line 1: "), "{e}");
        let e = from_toml::<Raw>("d.toml", "[[[").unwrap_err();
        assert!(e.to_string().starts_with("d.toml: not valid TOML: line 1: "), "{e}");
    }

    #[test]
    fn a_key_inside_a_table_is_named_with_the_table() {
        let text = "dt_s = 0.001\n[dampers]\nname = \"a\"\nc_nspm = 1\ncolour = 3\n";
        let e = from_toml::<Outer>("s.toml", text).unwrap_err();
        assert_eq!(e.field, "dampers.colour", "{e}");
        assert!(e.message.starts_with("line 5: unknown field `colour`"), "{e}");
    }

    /// A float where an integer belongs is refused in a short line: serde writes `1e300` out in
    /// full, 301 digits.
    #[test]
    fn a_huge_float_of_the_wrong_type_stays_on_a_short_line() {
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct Seeded {
            seed: u64,
        }
        let e = from_toml::<Seeded>("s.toml", "seed = -1e300\n").unwrap_err();
        assert_eq!(e.field, "seed", "{e}");
        assert!(e.message.contains("`-1e300`"), "{e}");
        assert!(e.to_string().len() < 100, "{} characters: {e}", e.to_string().len());
        assert_eq!(short_numbers("at 2026-12-15, 12.5 m"), "at 2026-12-15, 12.5 m");
    }

    /// An unknown table is named from its own header, not under the table before it.
    #[test]
    fn an_unknown_table_is_named_by_its_header() {
        let text = "dt_s = 0.001\n[dampers]\nname = \"a\"\nc_nspm = 1\n[noise]\nsigma = 3\n";
        let e = from_toml::<Outer>("s.toml", text).unwrap_err();
        assert_eq!(e.field, "noise", "{e}");
        assert!(e.message.contains("unknown field `noise`"), "{e}");
    }

    #[test]
    fn nested_tables_give_dotted_keys() {
        let f = Fields::new("s.toml").table("excitation").table("section[1]");
        let e = f.positive("length_m", -1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml: field `excitation.section[1].length_m`: must be a positive number, found -1"
        );
    }
}

//! From text to a validated [`Case`]: TOML syntax, schema (serde), section use, validation.

use std::ops::Range;

use serde::Deserialize;
use toml::de::{DeTable, DeValue, ValueDeserializer};

use super::error::{CaseError, CaseErrorKind, CaseIssue};
use super::geometry::{
    DamBreakGeometry, EllipticalDropGeometry, Geometry, GridPoissonGeometry, JetGeometry,
    TankGeometry, UnitSquareGeometry,
};
use super::physics::{ConstantGravity, ExponentialGravity, SinusoidalGravity};
use super::schema::Case;
use super::source_map::{location_in, SourceMap};
use super::validate::{self, FieldProblem};

/// Parses `text`, then validates it; `file` names the file in messages.
pub fn parse_and_validate(text: &str, file: &str) -> Result<Case, CaseError> {
    let map = SourceMap::parse(text).map_err(|error| syntax_error(text, file, &error))?;
    let mut case: Case = toml::from_str(text).map_err(|error| {
        let error = refine_tagged_table_error(text, &map, error);
        schema_error(&map, file, &error)
    })?;
    let mut problems = unused_section_problems(&map, &case);
    problems.extend(validate::problems(&case));
    if !problems.is_empty() {
        let issues = problems
            .into_iter()
            .map(|problem| CaseIssue {
                file: file.to_string(),
                location: map.location_of(&problem.field),
                field: Some(problem.field),
                reason: problem.reason,
            })
            .collect();
        return Err(CaseError::new(CaseErrorKind::Invalid, issues));
    }
    if let Geometry::UnitSquare(square) = &case.geometry {
        case.particles.d0 = Some(square.spacing());
    }
    Ok(case)
}

fn syntax_error(text: &str, file: &str, error: &toml::de::Error) -> CaseError {
    let span = error.span();
    let duplicate = span
        .as_ref()
        .filter(|_| error.message() == "duplicate key")
        .and_then(|span| duplicate_key_detail(text, span));
    let (field, reason) = match duplicate {
        // toml's own message names neither the key nor where it was first set
        Some((path, first)) => {
            let first = first.map_or(String::new(), |line| format!(", first set on line {line}"));
            (Some(path), format!("invalid TOML: duplicate key{first}"))
        }
        None => (None, format!("invalid TOML: {}", error.message())),
    };
    let issue = CaseIssue {
        file: file.to_string(),
        location: span.map(|span| location_in(text, span.start)),
        field,
        reason,
    };
    CaseError::new(CaseErrorKind::Syntax, vec![issue])
}

/// The path of the key that toml reports as a duplicate at `span`, and the line that first
/// set it. toml works the path out itself: the duplicate (the key as written at `span`, or a
/// table header's name) is renamed to a key no case file uses, the text parsed again, and the
/// path that toml gives the new key read back with the written name in its place; the first
/// setting is that path's place in the renamed text. So headers with comments or spaces, keys
/// in `[[probes]]` elements, dotted and quoted keys and inline tables over several lines come
/// out as toml reads them. `None` where the renamed text does not parse either (a second
/// error) or does not hold the new key.
fn duplicate_key_detail(text: &str, span: &Range<usize>) -> Option<(String, Option<usize>)> {
    const RENAMED: &str = "chlmps-duplicate-key";
    let written: String = text
        .get(span.clone())?
        .chars()
        .filter(|c| !(c.is_whitespace() || *c == '"' || *c == '\''))
        .collect();
    if written.is_empty() || written.contains(RENAMED) {
        return None;
    }
    let renamed = format!("{}{RENAMED}{}", &text[..span.start], &text[span.end..]);
    let map = SourceMap::parse(&renamed).ok()?;
    let path = map.paths().find_map(|path| {
        let end = path.find(RENAMED)? + RENAMED.len();
        Some(path[..end].replacen(RENAMED, &written, 1))
    })?;
    let first = map
        .contains(&path)
        .then(|| map.location_of(&path))
        .flatten()
        .map(|location| location.line);
    Some((path, first))
}

/// A serde error, with the field path worked out from the error's span.
fn schema_error(map: &SourceMap, file: &str, error: &toml::de::Error) -> CaseError {
    let span = error.span().unwrap_or(0..0);
    let table_path = map.path_at(&span).unwrap_or_default();
    let message = error.message();
    let (field, reason) = if let Some(name) = quoted_after(message, "missing field ") {
        (
            join(&table_path, name),
            "required field is missing".to_string(),
        )
    } else if let Some(name) = quoted_after(message, "unknown field ") {
        // "unknown field `x`, expected ..." -> "unknown field, expected ...".
        let rest = message
            .split_once(&format!("`{name}`"))
            .map_or("", |(_, rest)| rest);
        // The span is the key itself, or (unrefined) the table that holds it.
        let names_the_key = table_path.rsplit(['.', ']']).next() == Some(name);
        let field = if names_the_key {
            table_path.clone()
        } else {
            join(&table_path, name)
        };
        (field, format!("unknown field{rest}"))
    } else if message.starts_with("invalid type:") && message.contains("internally tagged enum") {
        // e.g. `gravity = "none"` for `gravity = { kind = "none" }`: serde names its enum
        let reason = format!(
            "must be a table with its kind, e.g. {{ kind = \"...\", ... }} (README \"Case \
             files\"); serde: {message}"
        );
        (table_path, reason)
    } else {
        (table_path, message.to_string())
    };
    let issue = CaseIssue {
        file: file.to_string(),
        location: Some(map.location_at(span.start)),
        field: (!field.is_empty()).then_some(field),
        reason,
    };
    CaseError::new(CaseErrorKind::Schema, vec![issue])
}

/// `name` in ``missing field `name` `` after `prefix` at the start of `message`.
fn quoted_after<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    rest.split_once('`').map(|(name, _)| name)
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Paths of the internally tagged tables; serde buffers them, which loses the inner spans.
const TAGGED_TABLES: [&str; 2] = ["geometry", "physics.gravity"];

/// Serde reports an error inside an internally tagged table at the table itself. When it
/// does, deserialize that table again into its variant's struct straight from the
/// span-carrying document, which puts the error on the offending key or value.
fn refine_tagged_table_error(
    text: &str,
    map: &SourceMap,
    error: toml::de::Error,
) -> toml::de::Error {
    let Some(span) = error.span() else {
        return error;
    };
    let Some(path) = TAGGED_TABLES
        .iter()
        .find(|path| map.is_value_span_of(path, &span))
    else {
        return error;
    };
    let Ok(document) = DeTable::parse(text) else {
        return error;
    };
    let Some((mut table, table_span)) = take_table(document.into_inner(), path) else {
        return error;
    };
    let Some(kind) = table.remove("kind") else {
        return error;
    };
    let Some(kind) = kind.get_ref().as_str().map(str::to_string) else {
        return error;
    };
    let value = toml::Spanned::new(table_span, DeValue::Table(table));
    let deserializer = ValueDeserializer::from(value);
    let refined = match (*path, kind.as_str()) {
        ("geometry", "tank") => TankGeometry::deserialize(deserializer).err(),
        ("geometry", "jet") => JetGeometry::deserialize(deserializer).err(),
        ("geometry", "dam-break") => DamBreakGeometry::deserialize(deserializer).err(),
        ("geometry", "elliptical-drop") => EllipticalDropGeometry::deserialize(deserializer).err(),
        ("geometry", "unit-square") => UnitSquareGeometry::deserialize(deserializer).err(),
        ("geometry", "grid-poisson") => GridPoissonGeometry::deserialize(deserializer).err(),
        (_, "constant") => ConstantGravity::deserialize(deserializer).err(),
        (_, "sinusoidal") => SinusoidalGravity::deserialize(deserializer).err(),
        (_, "exponential") => ExponentialGravity::deserialize(deserializer).err(),
        (_, "none") => NoFields::deserialize(deserializer).err(),
        _ => None,
    };
    match refined {
        Some(refined) if refined.span().is_some() => refined,
        _ => error,
    }
}

/// What `kind = "none"` may hold besides its tag: nothing.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoFields {}

/// The table at dotted `path` (no array indexes), with its value span.
fn take_table<'i>(mut table: DeTable<'i>, path: &str) -> Option<(DeTable<'i>, Range<usize>)> {
    let mut keys = path.split('.').peekable();
    loop {
        let key = keys.next()?;
        let value = table.remove(key)?;
        let span = value.span();
        let DeValue::Table(inner) = value.into_inner() else {
            return None;
        };
        if keys.peek().is_none() {
            return Some((inner, span));
        }
        table = inner;
    }
}

/// Sections the file writes that its geometry does not use.
fn unused_section_problems(map: &SourceMap, case: &Case) -> Vec<FieldProblem> {
    let kind = case.geometry.kind_name();
    case.geometry
        .unused_sections()
        .iter()
        .filter(|section| map.contains(section))
        .map(|section| FieldProblem {
            field: section.to_string(),
            reason: format!(
                "section [{section}] is not used by geometry kind \"{kind}\"; remove it"
            ),
        })
        .collect()
}

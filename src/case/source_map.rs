//! Maps field paths of a TOML document to their places in the text, and back.
//!
//! Built from toml's span-carrying `DeTable`. Paths are written as in messages:
//! `particles.d0`, `probes[2].position`, `probes[2].position[0]`.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

use super::error::Location;

/// One key (or array element) of the document.
#[derive(Clone, Debug)]
struct Entry {
    path: String,
    depth: usize,
    key_span: Option<Range<usize>>,
    value_span: Range<usize>,
}

/// Every key and array element of a document, with its spans.
#[derive(Clone, Debug)]
pub struct SourceMap {
    text: String,
    entries: Vec<Entry>,
}

impl SourceMap {
    /// Parses `text` as TOML; a syntax error comes back as toml's error.
    pub fn parse(text: &str) -> Result<SourceMap, toml::de::Error> {
        let document = DeTable::parse(text)?;
        let mut entries = Vec::new();
        collect_table(document.get_ref(), "", 0, &mut entries);
        Ok(SourceMap {
            text: text.to_string(),
            entries,
        })
    }

    /// Every path the document writes, in the order of its entries.
    pub fn paths(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|entry| entry.path.as_str())
    }

    /// Whether the document writes this path (a key or a table header).
    pub fn contains(&self, path: &str) -> bool {
        self.entries.iter().any(|entry| entry.path == path)
    }

    /// The value span of `path`, or of its nearest ancestor that the document writes.
    pub fn span_of(&self, path: &str) -> Option<Range<usize>> {
        let mut current = path;
        loop {
            if let Some(entry) = self.entries.iter().find(|entry| entry.path == current) {
                return Some(entry.value_span.clone());
            }
            current = parent_path(current)?;
        }
    }

    /// Line and column of the value at `path` (or of its nearest written ancestor).
    pub fn location_of(&self, path: &str) -> Option<Location> {
        self.span_of(path).map(|span| self.location_at(span.start))
    }

    /// The deepest path whose key or value holds the start of `span`; `None` for the
    /// document itself (toml gives errors on the root table an empty span).
    pub fn path_at(&self, span: &Range<usize>) -> Option<String> {
        if span.is_empty() {
            return None;
        }
        let holds = |range: &Range<usize>| range.start <= span.start && span.start < range.end;
        self.entries
            .iter()
            .filter(|entry| holds(&entry.value_span) || entry.key_span.as_ref().is_some_and(holds))
            .max_by_key(|entry| entry.depth)
            .map(|entry| entry.path.clone())
    }

    /// Whether `span` is exactly the value span of `path`.
    pub fn is_value_span_of(&self, path: &str, span: &Range<usize>) -> bool {
        self.entries
            .iter()
            .any(|entry| entry.path == path && entry.value_span == *span)
    }

    /// 1-based line and column of a byte offset (clamped to the text).
    pub fn location_at(&self, offset: usize) -> Location {
        location_in(&self.text, offset)
    }
}

/// 1-based line and column of a byte offset in `text` (clamped to the text); columns count
/// characters.
pub fn location_in(text: &str, offset: usize) -> Location {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |newline| newline + 1);
    let column = before[line_start..].chars().count() + 1;
    Location { line, column }
}

/// `a.b` -> `a`, `a[2]` -> `a`, `a` -> `None`.
pub fn parent_path(path: &str) -> Option<&str> {
    let cut = path.rfind(['.', '['])?;
    Some(&path[..cut])
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn collect_table(table: &DeTable<'_>, prefix: &str, depth: usize, entries: &mut Vec<Entry>) {
    for (key, value) in table.iter() {
        let path = join(prefix, key.get_ref());
        entries.push(Entry {
            path: path.clone(),
            depth: depth + 1,
            key_span: Some(key.span()),
            value_span: value.span(),
        });
        collect_value(value.get_ref(), &path, depth + 1, entries);
    }
}

fn collect_value(value: &DeValue<'_>, path: &str, depth: usize, entries: &mut Vec<Entry>) {
    if let Some(table) = value.as_table() {
        collect_table(table, path, depth, entries);
    } else if let Some(array) = value.as_array() {
        for (index, element) in array.iter().enumerate() {
            let element_path = format!("{path}[{index}]");
            entries.push(Entry {
                path: element_path.clone(),
                depth: depth + 1,
                key_span: None,
                value_span: element.span(),
            });
            collect_value(element.get_ref(), &element_path, depth + 1, entries);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "a = 1\n[b]\nc = [1, 2]\n[[p]]\nx = 1\n[[p]]\nx = 2\ny = { z = 3 }\n";

    #[test]
    fn finds_paths_and_locations() {
        let map = SourceMap::parse(TEXT).unwrap();
        assert_eq!(map.location_of("a"), Some(Location { line: 1, column: 5 }));
        assert_eq!(
            map.location_of("b.c[1]"),
            Some(Location { line: 3, column: 9 })
        );
        assert_eq!(
            map.location_of("p[1].x"),
            Some(Location { line: 7, column: 5 })
        );
        assert_eq!(
            map.location_of("p[1].y.z"),
            Some(Location {
                line: 8,
                column: 11
            })
        );
        // A path the document does not write falls back to its nearest written ancestor.
        assert_eq!(
            map.location_of("p[1].w"),
            Some(Location { line: 6, column: 1 })
        );
        assert_eq!(map.location_of("nothing"), None);
        let z_value = map.span_of("p[1].y.z").unwrap();
        assert_eq!(map.path_at(&z_value).as_deref(), Some("p[1].y.z"));
        let second_header = map.span_of("p[1]").unwrap();
        assert_eq!(map.path_at(&second_header).as_deref(), Some("p[1]"));
    }

    #[test]
    fn parent_paths() {
        assert_eq!(parent_path("probes[2].position"), Some("probes[2]"));
        assert_eq!(parent_path("probes[2]"), Some("probes"));
        assert_eq!(parent_path("probes"), None);
    }
}

//! Scene text → [`SceneFile`]: TOML syntax and schema errors, each with its key path.

use std::ops::Range;

use super::error::{SceneError, SceneErrorKind};
use super::schema::SceneFile;

/// 1-based (line, column) of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end && outer.start < outer.end
}

/// The key path of the deepest key or value whose span contains `span`. The whole tree is
/// searched: a table opened by a `[header]` has a span that does not cover its body.
fn key_path(table: &toml::de::DeTable<'_>, span: &Range<usize>) -> String {
    fn in_table(t: &toml::de::DeTable<'_>, span: &Range<usize>, path: &str) -> Option<String> {
        for (k, v) in t {
            let here = if path.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{path}.{}", k.get_ref())
            };
            if contains(&k.span(), span) {
                return Some(here);
            }
            if let Some(p) = in_value(v, span, &here) {
                return Some(p);
            }
        }
        None
    }
    fn in_value(
        v: &toml::Spanned<toml::de::DeValue<'_>>,
        span: &Range<usize>,
        path: &str,
    ) -> Option<String> {
        let deeper = match v.get_ref() {
            toml::de::DeValue::Table(t) => in_table(t, span, path),
            toml::de::DeValue::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, e)| in_value(e, span, &format!("{path}[{i}]"))),
            _ => None,
        };
        deeper.or_else(|| contains(&v.span(), span).then(|| path.to_string()))
    }
    in_table(table, span, "").unwrap_or_default()
}

/// Parses and schema-checks a scene (types, unknown and missing keys; values are checked by
/// [`SceneFile::resolve`]).
///
/// # Errors
/// [`SceneErrorKind::Syntax`] with line and column, [`SceneErrorKind::UnknownKey`] or
/// [`SceneErrorKind::Invalid`] with the key path.
pub fn parse_scene(text: &str) -> Result<SceneFile, SceneError> {
    let doc = toml::de::DeTable::parse(text).map_err(|e| {
        let message = match e.span().map(|s| line_col(text, s.start)) {
            Some((l, c)) => format!("invalid TOML at line {l}, column {c}: {}", e.message()),
            None => format!("invalid TOML: {}", e.message()),
        };
        SceneError::new(SceneErrorKind::Syntax, "", message)
    })?;
    toml::from_str::<SceneFile>(text).map_err(|e| {
        let mut span = e.span();
        let mut path = span
            .as_ref()
            .map(|s| key_path(doc.get_ref(), s))
            .unwrap_or_default();
        // An internally tagged table (`[[loads]]`, `[[colliders]]`: the `kind` picks the
        // variant) is buffered before it is checked, and serde then reports its unknown key at
        // the array's first element: find the element that has the key.
        if let Some(rest) = e.message().trim().strip_prefix("unknown field `") {
            let (key, expected) = rest.split_once('`').unwrap_or((rest, ""));
            // serde lists the failing variant's keys: `expected one of `a`, `b``.
            let allowed: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            if let Some((p, s)) = element_with_key(doc.get_ref(), &path, key, &allowed) {
                path = p;
                span = Some(s);
            }
        }
        let at = span
            .map(|s| {
                let (l, c) = line_col(text, s.start);
                format!(" (line {l}, column {c})")
            })
            .unwrap_or_default();
        schema_error(path, e.message().trim(), &at)
    })
}

/// For a key path `name[i]` (an element of a top-level array of tables): the path `name[j]`
/// and the span of key `key` in the first element j that has that key and whose other keys
/// (but `kind`) are all in `allowed`, the failing variant's keys (when serde listed none: the
/// first element that has the key). So a key valid in one kind of load and not in another is
/// reported where it is not valid.
fn element_with_key(
    table: &toml::de::DeTable<'_>,
    path: &str,
    key: &str,
    allowed: &[&str],
) -> Option<(String, Range<usize>)> {
    let (name, _) = path.strip_suffix(']')?.split_once('[')?;
    let (_, array) = table.iter().find(|(k, _)| *k.get_ref() == name)?;
    let toml::de::DeValue::Array(elements) = array.get_ref() else {
        return None;
    };
    elements.iter().enumerate().find_map(|(j, e)| {
        let toml::de::DeValue::Table(t) = e.get_ref() else {
            return None;
        };
        let fits = t.iter().all(|(k, _)| {
            let k = k.get_ref();
            *k == key || *k == "kind" || allowed.is_empty() || allowed.contains(&k.as_ref())
        });
        t.iter()
            .find(|(k, _)| *k.get_ref() == key)
            .filter(|_| fits)
            .map(|(k, _)| (format!("{name}[{j}]"), k.span()))
    })
}

/// A serde error `msg` at key `path` (`at` is its " (line, column)"). serde's unknown- and
/// missing-field errors are about a key of the table at `path`: they are reported at that key.
fn schema_error(mut path: String, msg: &str, at: &str) -> SceneError {
    let field = |prefix: &str| {
        let rest = msg.strip_prefix(prefix)?;
        let (key, rest) = rest.split_once('`')?;
        Some((key.to_string(), rest.trim_start_matches(", ").to_string()))
    };
    let mut at_key = |key: &str| {
        if !path.ends_with(key) {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(key);
        }
        std::mem::take(&mut path)
    };
    if let Some((key, rest)) = field("unknown field `") {
        let expected = rest.strip_prefix("expected ").unwrap_or_default();
        let message = format!("unknown key `{key}`{at}; expected {expected}");
        SceneError::new(SceneErrorKind::UnknownKey, at_key(&key), message)
    } else if let Some((key, rest)) = field("missing field `") {
        let why = if rest.is_empty() { "required" } else { &rest };
        SceneError::new(SceneErrorKind::Invalid, at_key(&key), format!("{why}{at}"))
    } else {
        SceneError::new(SceneErrorKind::Invalid, path, format!("{msg}{at}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_reach_nested_values() {
        let text = "[mesh]\ngenerator = \"grid\"\n[[pins]]\nselect = \"edge\"\nedge = \"top\"\n[[pins]]\nselect = \"edge\"\nedge = \"middle\"\n";
        let e = parse_scene(text).unwrap_err();
        assert_eq!(e.path, "pins[1].edge", "{e}");
        // An unknown key of the second load, a tagged table: reported at that load and line.
        let text = "[mesh]\ngenerator = \"grid\"\n[[loads]]\nkind = \"gravity\"\n[[loads]]\nkind = \"air\"\ndrag = 0.3\n";
        let e = parse_scene(text).unwrap_err();
        assert_eq!(e.path, "loads[1].drag", "{e}");
        assert!(e.to_string().contains("(line 7, column 1)"), "{e}");
        // A key that the first load (a wind) has as its own, unknown to the second (a region):
        // reported at the second.
        let text = "[mesh]\ngenerator = \"grid\"\n[[loads]]\nkind = \"wind\"\nvelocity = [1.0, 0.0, 0.0]\ndrag = 0.1\n[[loads]]\nkind = \"region\"\nradius = 0.1\nforce = [0.0, 0.0, 1.0]\nvelocity = [1.0, 0.0, 0.0]\n";
        let e = parse_scene(text).unwrap_err();
        assert_eq!(e.path, "loads[1].velocity", "{e}");
        assert!(e.to_string().contains("(line 11, column 1)"), "{e}");
        let e = parse_scene("[mesh]\ngenerator = \"grid\"\nsegmnts = 3\n").unwrap_err();
        assert_eq!(
            (e.kind, e.path.as_str()),
            (SceneErrorKind::UnknownKey, "mesh.segmnts")
        );
    }
}

//! Reading a scene from TOML 1.0 text (`[scene.format]`, `[scene.ranges]`): every key's value
//! through its [`FieldValue`], every problem reported with its key, line, column and range.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::fields::{Parser, name_of};
use super::{Board, Chalk, Fracture, Hand, Motion, Output, Run, SECTIONS, Scene, SceneErrors, Start, ValidScene, fields};

impl Parser<'_> {
    /// Unknown sections and keys, and sections that are not tables (`[[start]]`, an array of
    /// tables, only in a batch).
    fn unknown(&mut self, doc: &DeTable<'_>, batch: bool) {
        for (sk, sv) in doc.iter() {
            let sname = sk.get_ref().as_ref();
            if !SECTIONS.contains(&sname) {
                self.err(sname, Some(sk.span()), format!("unknown section; allowed sections are {}", SECTIONS.join(", ")));
                continue;
            }
            match (sv.get_ref(), batch && sname == Start::SECTION) {
                (DeValue::Table(t), _) => self.unknown_keys(sname, t),
                (DeValue::Array(a), true) => {
                    for e in a {
                        match e.get_ref() {
                            DeValue::Table(t) => self.unknown_keys(sname, t),
                            _ => self.err(sname, Some(e.span()), "each [[start]] must be a table".to_string()),
                        }
                    }
                }
                (DeValue::Array(_), false) if sname == Start::SECTION => self.err(
                    sname,
                    Some(sv.span()),
                    "an array of [[start]] tables is a batch ([conformance.batch]): only `chalk trace` and `chalk validate` read one"
                        .to_string(),
                ),
                _ => self.err(sname, Some(sv.span()), "must be a table".to_string()),
            }
        }
    }

    fn unknown_keys(&mut self, sname: &str, t: &DeTable<'_>) {
        let known = fields();
        for (k, _) in t.iter() {
            let full = format!("{sname}.{}", k.get_ref());
            if !known.iter().any(|f| f.key == full) {
                let allowed: Vec<&str> = known.iter().filter_map(|f| f.key.strip_prefix(sname).and_then(|r| r.strip_prefix('.'))).collect();
                self.err(&full, Some(k.span()), format!("unknown key; allowed keys in [{sname}] are {}", allowed.join(", ")));
            }
        }
    }

    fn failed(mut self) -> SceneErrors {
        // file order: by line and column, problems without a place last
        self.errors.sort_by_key(|e| (e.line.is_none(), e.line, e.column));
        SceneErrors(self.errors)
    }
}

fn section<'a, 'i>(doc: &'a DeTable<'i>, name: &str) -> Option<&'a DeTable<'i>> {
    match doc.get(name).map(Spanned::get_ref) {
        Some(DeValue::Table(t)) => Some(t),
        _ => None,
    }
}

impl Scene {
    /// Parse and validate a scene from TOML text (`[scene.format]`, `[scene.ranges]`).
    /// Every problem found is returned, each naming its key, line, column and allowed range.
    pub fn from_toml_str(src: &str) -> Result<ValidScene, SceneErrors> {
        parse(src)
    }

    /// `[conformance.batch]` parse and validate a batch: a scene file whose `[[start]]` tables
    /// each give a state to resume from. One scene per start, in the file's order; an ordinary
    /// scene file gives one scene.
    pub fn batch_from_toml_str(src: &str) -> Result<Vec<ValidScene>, SceneErrors> {
        parse_batch(src)
    }

    /// `[scene.ranges]` where `key` (`section.name`) is written in the scene text `src`: its
    /// 1-based line and column (in characters), so an error found after parsing (the run's mass
    /// check, a `[start]` that does not fit the field) can name its place; the `start`-th
    /// `[[start]]` table (0-based) of a batch for a `start.` key. None when the key is not in the
    /// text (it took its default) or the text is not TOML.
    pub fn key_position(src: &str, key: &str, start: Option<usize>) -> Option<(usize, usize)> {
        let doc = DeTable::parse(src).ok()?;
        let (sname, name) = key.split_once('.')?;
        let table = match (doc.get_ref().get(sname).map(Spanned::get_ref), start) {
            (Some(DeValue::Table(t)), _) => t,
            (Some(DeValue::Array(a)), Some(k)) => match a.get(k).map(Spanned::get_ref) {
                Some(DeValue::Table(t)) => t,
                _ => return None,
            },
            _ => return None,
        };
        let span = table.get(name)?.span();
        Some(fields::line_col(src, span.start))
    }
}

/// Parse and validate a scene (`Scene::from_toml_str`).
pub(crate) fn parse(src: &str) -> Result<ValidScene, SceneErrors> {
    parse_doc(src, false).map(|mut v| v.remove(0))
}

/// `[conformance.batch]` parse and validate a batch: a scene whose `[[start]]` tables each give
/// a state to resume from; one scene per start, in order (one scene for an ordinary file).
pub(crate) fn parse_batch(src: &str) -> Result<Vec<ValidScene>, SceneErrors> {
    parse_doc(src, true)
}

fn parse_doc(src: &str, batch: bool) -> Result<Vec<ValidScene>, SceneErrors> {
    let mut p = Parser { src, errors: Vec::new() };
    if let Some((at, what)) = super::toml10::first_toml11(src) {
        p.err(&key_at(src, at), Some(at..at + 1), format!("not TOML 1.0: {what} is TOML 1.1 syntax, which a scene may not use"));
        return Err(p.failed());
    }
    let doc = match DeTable::parse(src) {
        Ok(d) => d,
        Err(e) => {
            let span = e.span();
            let key = span.as_ref().map_or_else(|| "scene".to_string(), |s| key_at(src, s.start));
            p.err(&key, span, format!("not valid TOML: {}", e.message().trim()));
            return Err(p.failed());
        }
    };
    let doc = doc.get_ref();
    p.unknown(doc, batch);
    let scene = Scene {
        chalk: Chalk::parse(&mut p, section(doc, Chalk::SECTION)),
        board: Board::parse(&mut p, section(doc, Board::SECTION)),
        motion: Motion::parse(&mut p, section(doc, Motion::SECTION)),
        hand: section(doc, Hand::SECTION).map(|t| Hand::parse(&mut p, Some(t))),
        fracture: section(doc, Fracture::SECTION).map(|t| Fracture::parse(&mut p, Some(t))),
        run: Run::parse(&mut p, section(doc, Run::SECTION)),
        output: Output::parse(&mut p, section(doc, Output::SECTION)),
        start: section(doc, Start::SECTION).map(|t| Start::parse(&mut p, Some(t))),
    };
    let batch_starts: Vec<Start> = match doc.get(Start::SECTION).map(Spanned::get_ref) {
        Some(DeValue::Array(a)) if batch => {
            a.iter().filter_map(|e| if let DeValue::Table(t) = e.get_ref() { Some(Start::parse(&mut p, Some(t))) } else { None }).collect()
        }
        _ => Vec::new(),
    };
    if scene.hand.is_some()
        && let Some(v) = section(doc, Motion::SECTION).and_then(|t| t.get("applied_force"))
    {
        p.err(
            "motion.applied_force",
            Some(v.span()),
            "the scene has a [hand], which drives the stick ([hand.coupling]); give [hand] or motion.applied_force, not both".to_string(),
        );
    }
    // [conformance.batch] changes are since a previous [[start]]: the first, or a lone [start],
    // carries its whole state
    let first = batch_starts.first().or(if batch_starts.is_empty() { scene.start.as_ref() } else { None });
    if first.is_some_and(|st| st.receded_new.is_some()) {
        let span =
            if batch_starts.is_empty() { section(doc, Start::SECTION).and_then(|t| t.get("receded_new")).map(Spanned::span) } else { None };
        p.err(
            "start.receded_new",
            span,
            "only a [[start]] after the first of a batch file may carry its changes since the previous one ([conformance.batch]); this one must give its whole state in start.receded".to_string(),
        );
    }
    if !p.errors.is_empty() {
        return Err(p.failed());
    }
    let scenes: Vec<Scene> = if batch_starts.is_empty() {
        vec![scene]
    } else {
        batch_starts.into_iter().map(|st| Scene { start: Some(st), ..scene.clone() }).collect()
    };
    for (k, s) in scenes.iter().enumerate() {
        for (key, message) in s.contradictions() {
            let span = section(doc, key.split('.').next().unwrap_or(key)).and_then(|t| t.get(name_of(key))).map(Spanned::span);
            let message = if scenes.len() > 1 && key.starts_with("start.") { format!("[[start]] {}: {message}", k + 1) } else { message };
            p.err(key, span, message);
        }
    }
    if p.errors.is_empty() { Ok(scenes.into_iter().map(ValidScene).collect()) } else { Err(p.failed()) }
}

/// Best guess at the `section.key` written on the line holding `offset`, for TOML syntax errors.
fn key_at(src: &str, offset: usize) -> String {
    let offset = offset.min(src.len());
    // the line starts after the last newline before the offset (the text's start without one)
    let before = &src[..offset];
    let line_start = before.len() - before.rsplit('\n').next().unwrap_or_default().len();
    let line_end = src[offset..].find('\n').map_or(src.len(), |i| offset + i);
    let line = &src[line_start..line_end];
    let mut section = String::new();
    for l in src[..line_start].lines() {
        // (a comment may follow a section header)
        let t = l.split('#').next().unwrap_or_default().trim();
        if t.starts_with('[') && t.ends_with(']') {
            section = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
    }
    match line.split_once('=') {
        Some((k, _)) if !section.is_empty() => format!("{section}.{}", k.trim()),
        Some((k, _)) => k.trim().to_string(),
        None => "scene".to_string(),
    }
}

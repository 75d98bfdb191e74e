//! The canonical TOML of a scene: every section, every present key, in file order, floats as
//! shortest round-trip decimals (`{:?}`), so the text parses back to an equal scene.

use super::{Scene, Start};

/// `Scene::to_toml`.
pub(super) fn to_toml(s: &Scene) -> String {
    let mut out = String::new();
    let mut section = |name: &str, emit: &dyn Fn(&mut String)| {
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str(&format!("[{name}]\n"));
        emit(&mut out);
    };
    section(super::Chalk::SECTION, &|o| s.chalk.emit(o));
    section(super::Board::SECTION, &|o| s.board.emit(o));
    section(super::Motion::SECTION, &|o| {
        let mut m = String::new();
        s.motion.emit(&mut m);
        // a hand drives the stick instead of the keyframes ([hand.coupling]): they are not written
        let keep = |l: &&str| s.hand.is_none() || !l.starts_with("applied_force = ");
        for l in m.lines().filter(keep) {
            o.push_str(l);
            o.push('\n');
        }
    });
    if let Some(h) = &s.hand {
        section(super::Hand::SECTION, &|o| h.emit(o));
    }
    if let Some(f) = &s.fracture {
        section(super::Fracture::SECTION, &|o| f.emit(o));
    }
    section(super::Run::SECTION, &|o| s.run.emit(o));
    section(super::Output::SECTION, &|o| s.output.emit(o));
    if let Some(st) = &s.start {
        section(Start::SECTION, &|o| st.emit(o));
    }
    out
}

/// `Scene::batch_to_toml`.
pub(super) fn batch_to_toml(s: &Scene, starts: &[Start]) -> String {
    let mut out = to_toml(&Scene { start: None, ..s.clone() });
    for st in starts {
        out.push_str(&format!("\n[[{}]]\n", Start::SECTION));
        st.emit(&mut out);
    }
    out
}

impl Scene {
    /// The scene as TOML 1.0 text that parses back to an equal scene: every key written out.
    pub fn to_toml(&self) -> String {
        to_toml(self)
    }

    /// `[conformance.batch]` the scene without its `[start]`, then one `[[start]]` table per
    /// state of `starts`, in order: the file [`Scene::batch_from_toml_str`] reads back.
    pub fn batch_to_toml(&self, starts: &[Start]) -> String {
        batch_to_toml(self, starts)
    }
}

//! Helpers shared by the integration tests.

use chalk::Scene;
use chalk::model::Stick;

/// Parse a scene or panic with the errors (test helper).
pub fn scene(toml: &str) -> chalk::model::ValidScene {
    Scene::from_toml_str(toml).unwrap_or_else(|e| panic!("test scene invalid:\n{e}\n---\n{toml}"))
}

/// The same scene in the other reading.
pub fn with_reading(toml: &str, reading: &str) -> chalk::model::ValidScene {
    let line = format!("reading = \"{reading}\"\n");
    let text =
        if toml.contains("[run]\n") { toml.replacen("[run]\n", &format!("[run]\n{line}"), 1) } else { format!("{toml}\n[run]\n{line}") };
    scene(&text)
}

/// A stick built from a scene.
pub fn stick(s: &Scene) -> Stick {
    let field = chalk::model::generate(&s.chalk, s.run.reading, s.run.seed);
    Stick::new(s, &field)
}

/// Signed distances of all active particles from the board, computed from world positions
/// (independently of the stick's cached heights).
pub fn distances(s: &Scene, st: &Stick) -> Vec<f64> {
    let n = s.board.normal.vec3();
    let b = nalgebra::Vector3::from(s.board.point_m);
    st.world_positions().iter().zip(st.active()).filter(|(_, a)| **a).map(|(p, _)| (p - b).dot(&n)).collect()
}

/// A fresh directory for one test under the system's temporary directory, removed when the
/// test passes and kept when it fails (to look at), so a run of the tests leaves nothing behind.
pub struct TempDir(std::path::PathBuf);

impl TempDir {
    /// `chalk-{prefix}-{pid}-{name}`, emptied if it is there.
    pub fn new(prefix: &str, name: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("chalk-{prefix}-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
}

impl std::ops::Deref for TempDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for TempDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

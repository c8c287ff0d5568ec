//! Shared helpers for the headless ltc examples (`render`, `make_default_scene`) and the egui
//! demo (the `ltc-demo` package, which depends on this crate for them).

use std::path::PathBuf;

/// The shipped default scene, `assets/scenes/default.gltf`.
#[must_use]
pub fn default_scene_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/default.gltf")
}

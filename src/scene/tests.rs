//! Scenes: the built-ins parse, bad files are refused with the key's path.

use super::*;

#[test]
fn built_in_scenes_parse() {
    for (name, _, text) in BUILT_IN {
        let scene = Scene::parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(scene.name.as_deref(), Some(name));
    }
}

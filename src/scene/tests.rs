//! Scenes: the built-ins parse, bad files are refused with the key's path.

use super::*;

#[test]
fn built_in_scenes_parse() {
    for &(name, _, text) in BUILT_IN {
        let label = if is_gas_scene(text) {
            GasScene::parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}")).name
        } else {
            Scene::parse(text, name).unwrap_or_else(|e| panic!("{name}: {e}")).name
        };
        assert_eq!(label.as_deref(), Some(name));
    }
    assert_eq!(BUILT_IN.iter().filter(|b| is_gas_scene(b.2)).count(), 8, "the eight gas scenes");
}

/// A gas scene is refused by the liquid loader with what to do, and the
/// other way round.
#[test]
fn gas_and_liquid_scenes_are_told_apart() {
    let e = Scene::load("sod-1d").unwrap_err().to_string();
    assert!(e.contains("gas scene") && e.contains("sph run"), "{e}");
    let (_, text, _) = BUILT_IN.iter().find(|b| b.0 == "dam-break-2d").unwrap();
    assert!(!is_gas_scene(text));
    let e = GasScene::parse(text, "dam-break-2d").unwrap_err().to_string();
    assert!(e.contains("dam-break-2d"), "{e}");
}

/// Out-of-range values and misplaced initial conditions are refused with
/// the key and the allowed range.
#[test]
fn bad_gas_scenes_are_refused_with_the_key() {
    let cases: [(&str, &[&str], &[&str]); 12] = [
        ("sod-1d", &["gas.gamma=1.0"], &["gas.gamma", "(1, 10]"]),
        ("sod-1d", &["particles.hfact=0.1"], &["particles.hfact", "[0.8, 4]"]),
        ("sod-1d", &["particles.spacing=0.5"], &["particles.spacing", "quarter"]),
        ("sod-1d", &["dimension=2"], &["domain.min"]),
        ("sod-1d", &["initial.left.pressure=-1"], &["initial.left.pressure", "> 0"]),
        ("sedov-2d", &["gas.alpha_min=2"], &["gas.alpha_min", "alpha_max"]),
        ("sedov-2d", &["initial.centre=[5.0, 0.0]"], &["initial.centre", "outside"]),
        ("gresho-2d", &["domain.periodic=[true, false]"], &["initial.type", "periodic"]),
        ("kh-2d", &["domain.max=[1.0, 2.0]"], &["initial.type", "unit box"]),
        ("noh-2d", &["particles.spacing=1e-7"], &["particles.spacing"]),
        ("kh-2d", &["gas.entropy=true"], &["gas.formulation", "entropy"]),
        ("sod-1d", &["gas.formulation=\"pressure\""], &["formulation", "pressure-energy"]),
    ];
    for (name, set, words) in cases {
        let overrides: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let e = GasScene::load_with(name, &overrides).unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{name} {set:?}: `{e}` lacks `{w}`");
        }
    }
    let e = GasScene::load_with("sod-1d", &["gas.flux=3".to_string()]).unwrap_err().to_string();
    assert!(e.contains("flux"), "an unknown key is named: {e}");
}

/// `--set` reaches an entry of an array of tables by its index, and names
/// the count when the index is past it.
#[test]
fn overrides_reach_array_tables_by_index() {
    let set =
        |items: &[&str]| Scene::load_with("floating-box-2d", &items.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    let (scene, _) = set(&["wall[0].floating.density=200.0"]).unwrap();
    assert_eq!(scene.wall[0].floating.as_ref().unwrap().density, Some(200.0));
    let cases: [(&str, &[&str]); 3] = [
        ("wall[1].name=x", &["wall[1]", "1 `[[wall]]`", "from 0"]),
        ("wall[a].name=x", &["wall[a]", "whole number"]),
        ("inlet[0].name=x", &["inlet[0]", "no `[[inlet]]`"]),
    ];
    for (item, words) in cases {
        let e = set(&[item]).unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{item}: `{e}` lacks `{w}`");
        }
    }
}

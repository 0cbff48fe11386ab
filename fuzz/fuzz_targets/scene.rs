//! The scene parser, validator and memory estimate. A valid scene's canonical TOML
//! parses back to the same scene.
#![no_main]

use activeforce_fuzz::{init, one_line};
use libfuzzer_sys::fuzz_target;
use shared::Scene;

fuzz_target!(|data: &[u8]| {
    init();
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Scene::from_toml_str(text, "fuzz.toml") {
        Err(e) => one_line(&e),
        Ok(scene) => {
            if let Err(e) = shared::budget::check_scene(&scene, "fuzz.toml") {
                one_line(&e);
            }
            let again = Scene::from_toml_str(&scene.to_toml(), "canonical.toml")
                .expect("the canonical TOML of a valid scene parses");
            assert_eq!(again.hash(), scene.hash(), "canonical TOML changes the scene");
        }
    }
});

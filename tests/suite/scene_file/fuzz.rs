//! The loader under arbitrary and mutated input (proptest): it returns a scene or an
//! error and never panics; a file it accepts saves and loads back equal, compiles or is
//! refused with an error, and renders without a NaN.

use proptest::prelude::*;
use sdfmarch::compile::Tape;
use sdfmarch::scene::{RenderSettings, SceneFile};

use super::repo_path;

/// The shipped scenes small enough to mutate many times over.
fn source(which: usize) -> String {
    let name = ["primitives.json", "showcase.json"][which];
    std::fs::read_to_string(repo_path(&format!("examples/scenes/{name}"))).unwrap()
}

/// What JSON is made of, so that most mutations stay close to a valid file.
const ALPHABET: &[u8] = b"0123456789-+.eE,:[]{}\" tfnrulase";

/// The loader's answer to `text`, and what an accepted file must then do.
fn check(text: &str) {
    let Ok(file) = SceneFile::from_json(text) else { return };
    let again = SceneFile::from_json(&file.to_json()).expect("a saved scene loads");
    assert_eq!(again, file, "a saved scene loads back equal");
    let Ok(tape) = Tape::compile(&file.scene) else { return };
    let settings = RenderSettings { width: 4, height: 4, ..file.settings };
    let Ok(frame) = sdfmarch::cpu::render::<f32>(&tape, &file.camera, &file.lighting, &settings) else { return };
    assert!(frame.depth.iter().all(|d| !d.is_nan()), "a NaN depth");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Arbitrary bytes, read as UTF-8 where they are (lossily elsewhere).
    #[test]
    fn arbitrary_bytes_are_a_scene_or_an_error(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        check(&String::from_utf8_lossy(&bytes));
    }

    /// A shipped scene with up to seven edits, each a byte replaced, inserted or removed
    /// (3 in 16) or a digit of a number replaced by a digit, a sign, an exponent or a
    /// point (13 in 16), which mostly keeps the file valid JSON with odd values.
    #[test]
    fn mutated_scenes_are_a_scene_or_an_error(
        which in 0..2usize,
        edits in proptest::collection::vec((any::<usize>(), proptest::sample::select(ALPHABET), 0..16u8), 1..8),
    ) {
        let mut bytes = source(which).into_bytes();
        for (at, byte, op) in edits {
            let i = at % (bytes.len() + 1);
            match op {
                0 if i < bytes.len() => bytes[i] = byte,
                1 => bytes.insert(i, byte),
                2 if i < bytes.len() => {
                    bytes.remove(i);
                }
                3.. => {
                    let digits: Vec<usize> = (0..bytes.len()).filter(|&k| bytes[k].is_ascii_digit()).collect();
                    let numeric = b"0123456789-e.";
                    bytes[digits[at % digits.len()]] = numeric[usize::from(byte) % numeric.len()];
                }
                _ => {}
            }
        }
        check(&String::from_utf8_lossy(&bytes));
    }
}

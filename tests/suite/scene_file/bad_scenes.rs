//! The corpus of bad scene files, `tests/bad-scenes/`: one file for each kind of error the
//! loader or the compiler reports, each refused with its message in full, at the stage
//! that should refuse it.

use std::collections::BTreeSet;
use std::path::Path;

use sdfmarch::compile::Tape;
use sdfmarch::scene::SceneFile;

use super::repo_path;

/// Where a file is refused: by `SceneFile::load`, or by `Tape::compile` once it loaded.
#[derive(Debug, PartialEq)]
enum Stage {
    Load,
    Compile,
}
use Stage::{Compile, Load};

/// Every file of the corpus, by name, with the stage that refuses it and its message
/// (`{path}` stands for the file's path).
const CASES: &[(&str, Stage, &str)] = &[
    ("albedo-out-of-range", Load, "materials[1].albedo.g: must be in [0, 1], not 1.5"),
    ("angle-over-pi", Load, "nodes[0].primitive.half_angle: 4 exceeds pi (3.1415927)"),
    (
        "blend-k-too-large-in-world-units",
        Compile,
        "node 2: `k` is 1.0000000043476265e38 in world units under its ancestors' scales, above the 4.2535293e37 that the f32 kernels allow",
    ),
    ("blend-without-operand", Load, "nodes[2]: a blend needs `b`"),
    (
        "composed-scale-out-of-range",
        Compile,
        "node 11: `transform.scale` composes with its ancestors' scales to 1.0000000267028641e-20, outside the 1.0842021724855044e-19 to 9.223372036854776e18 that the f32 path represents",
    ),
    ("duplicate-key", Load, "line 45, column 7, at `nodes[0].primitive`: duplicate field `radius`"),
    ("eye-on-target", Load, "camera.target: must differ from eye"),
    ("forward-reference", Load, "nodes[2].a: refers to node 3, which is not listed before node 2"),
    ("fov-out-of-range", Load, "camera.projection.fov_y_degrees: must be in (0, 180) degrees, not 180"),
    ("hard-blend-with-k", Load, "nodes[2].blend.k: is only for smooth operations, not `union`"),
    ("hard-blend-with-kernel", Load, "nodes[2].blend.kernel: is only for smooth operations, not `xor`"),
    ("huge-blend-k", Load, "nodes[2].blend.k: must be at most 4.2535293e37, where the f32 kernels overflow, not 1e38"),
    ("eye-beyond-f32", Load, "camera.eye.x: must be finite, within f32's range of ±3.4028235e38, not inf"),
    (
        "size-beyond-f32",
        Load,
        "nodes[0].primitive.radius: must be finite, within f32's range of ±3.4028235e38, not inf",
    ),
    (
        "translation-beyond-f32",
        Load,
        "nodes[1].transform.translation.x: must be finite, within f32's range of ±3.4028235e38, not inf",
    ),
    (
        "vector-component-beyond-f32",
        Load,
        "nodes[3].primitive.normal.y: must be finite, within f32's range of ±3.4028235e38, not inf",
    ),
    ("material-on-blend", Load, "nodes[2].material: is only for primitives, but this node is a blend"),
    ("material-out-of-range", Load, "nodes[3].material: refers to material 2, but there are 2"),
    (
        "max-distance-too-far",
        Load,
        "settings.max_distance: must be at most 1e18, which keeps f32 squares of distances finite with room to spare, not 1e30",
    ),
    ("missing-camera", Load, "line 74, column 1: missing field `camera`"),
    ("missing-parameter", Load, "line 43, column 7, at `nodes[0].primitive`: missing field `radius`"),
    ("negative-ambient", Load, "lighting.ambient.g: must be finite and not negative, not -0.3"),
    ("negative-ao-reach", Load, "lighting.ao_reach: must be positive and finite, not -0.5"),
    ("negative-blend-k", Load, "nodes[2].blend.k: must not be negative, not -0.1"),
    ("negative-index", Load, "line 45, column 20, at `nodes[0].material`: invalid value: integer `-1`, expected u32"),
    ("negative-light-color", Load, "lighting.lights[1].color.g: must be finite and not negative, not -1"),
    ("negative-size", Load, "nodes[0].primitive.radius: must not be negative, not -1"),
    ("negative-vector-component", Load, "nodes[1].primitive.half_extents.y: must not be negative, not -0.7"),
    ("no-roots", Load, "roots: must name at least one node"),
    ("node-of-no-kind", Load, "nodes[0]: needs exactly one of `primitive`, `blend` and `modifier`"),
    ("modifier-without-child", Load, "nodes[1]: a modifier needs `child`"),
    ("negative-modifier-radius", Load, "nodes[1].modifier.radius: must not be negative, not -0.1"),
    (
        "huge-modifier-radius",
        Load,
        "nodes[1].modifier.radius: must be at most 4.2535293e37, where f32 overflows, not 1e38",
    ),
    ("child-on-primitive", Load, "nodes[0].child: is only for modifiers, but this node is a primitive"),
    (
        "unknown-modifier",
        Load,
        "line 49, column 23, at `nodes[1].modifier.type`: unknown variant `twirl`, expected one of `round`, `onion`, `twist`, `bend`, `displace`, `mirror`, `repeat`, `polar`, `elongate`",
    ),
    (
        "modifier-thickness-too-large-in-world-units",
        Compile,
        "node 1: `thickness` is 1.0000000043476265e38 in world units under its ancestors' scales, above the 4.2535293e37 that the f32 kernels allow",
    ),
    ("mirror-without-axes", Load, "nodes[1].modifier.axes: must set at least one axis"),
    (
        "repeat-zero-spacing",
        Load,
        "nodes[1].modifier.spacing.x: must be positive where its count is not 1 (where the axis repeats)",
    ),
    ("repeat-too-many-copies", Load, "nodes[1].modifier.counts.x: must be 0 (without end) to 65536, not 70000"),
    ("polar-without-copies", Load, "nodes[1].modifier.count: must be 1 to 65536, not 0"),
    ("elongate-negative-extent", Load, "nodes[1].modifier.extent.y: must not be negative, not -0.1"),
    ("epsilon-too-large", Load, "settings.epsilon: must be in (0, 16], not 17"),
    (
        "repeat-without-bounds",
        Compile,
        "node 1: `spacing` repeats a child without bounds: 324 copies could be nearest at a point, above the 64 evaluated",
    ),
    (
        "repeat-endless-without-bounds",
        Compile,
        "node 1: `counts` repeats a child without bounds without end: every copy could be nearest at a point",
    ),
    (
        "twist-too-stiff",
        Compile,
        "node 1: `rate` stretches its child's field by up to 35.5 over its bounds, above the 16 within which a pixel's cone finds its surface",
    ),
    (
        "repeat-spacing-below-child",
        Compile,
        "node 1: `spacing` is below the child's size: 1600 copies could be nearest at a point, above the 64 evaluated",
    ),
    ("modifier-child-after-it", Load, "nodes[1].child: refers to node 2, which is not listed before node 1"),
    (
        "not-an-object",
        Load,
        "line 1, column 31: invalid type: string \"examples/scenes/showcase.json\", expected a scene: an object with `camera`, `materials`, `nodes` and `roots`",
    ),
    ("not-utf8", Load, "{path}: stream did not contain valid UTF-8"),
    ("number-beyond-f64", Load, "line 43, column 23, at `nodes[0].primitive.radius`: number out of range"),
    ("omega-out-of-range", Load, "settings.omega: must be in [1, 2), not 2"),
    ("operand-on-primitive", Load, "nodes[0].b: is only for blends, but this node is a primitive"),
    ("primitive-without-material", Load, "nodes[0]: a primitive needs a `material`"),
    ("root-out-of-range", Load, "roots[1]: refers to node 4, but there are 4"),
    ("roughness-out-of-range", Load, "materials[0].roughness: must be in [0, 1], not -0.1"),
    ("rounding-over-size", Load, "nodes[0].primitive.radius: 0.6 exceeds the smallest half extent (0.5)"),
    (
        "shared-nodes-past-the-tape",
        Compile,
        "the tape needs at least 4194305 instructions, more than the limit of 4194304",
    ),
    (
        "subnormal-size",
        Load,
        "nodes[0].primitive.radius: must be 0 or at least 1.1754944e-38, the smallest normal f32, not 1e-40",
    ),
    ("syntax-comment", Load, "line 39, column 3: key must be a string"),
    ("syntax-empty", Load, "line 1, column 0: EOF while parsing a value"),
    ("syntax-missing-comma", Load, "line 13, column 5, at `camera`: expected `,` or `}`"),
    ("syntax-trailing-comma", Load, "line 89, column 3, at `roots`: trailing comma"),
    ("trailing-content", Load, "line 90, column 3: trailing characters"),
    ("syntax-truncated", Load, "line 48, column 6, at `nodes[1]`: EOF while parsing an object"),
    ("too-many-ao-samples", Load, "settings.ao_samples: must be at most 64, not 65"),
    ("too-many-lights", Load, "lighting.lights: has 5 lights, more than the 4 a scene may have"),
    (
        "too-many-pixels",
        Load,
        "settings.width: and height make 16384 x 16384 = 268435456 pixels, more than the 67108864 a frame may have",
    ),
    ("too-many-shadow-steps", Load, "settings.shadow_steps: must be at most 65536, not 1000000"),
    (
        "unknown-blend-op",
        Load,
        "line 67, column 26, at `nodes[2].blend.op`: unknown variant `smooth_xor`, expected one of `union`, `intersection`, `subtraction`, `xor`, `smooth_union`, `smooth_intersection`, `smooth_subtraction`",
    ),
    (
        "unknown-kernel",
        Load,
        "line 69, column 27, at `nodes[2].blend.kernel`: unknown variant `quartic`, expected one of `quadratic`, `cubic`, `exponential`",
    ),
    (
        "unknown-primitive-field",
        Load,
        "line 44, column 7, at `nodes[0].primitive`: unknown field `radus`, expected `radius`",
    ),
    (
        "unknown-primitive-type",
        Load,
        "line 42, column 26, at `nodes[0].primitive.type`: unknown variant `spheroid`, expected one of `sphere`, `box`, `round_box`, `box_frame`, `torus`, `capped_torus`, `capsule`, `vertical_capsule`, `cylinder`, `rounded_cylinder`, `ellipsoid`, `hex_prism`, `tri_prism`, `cone`, `capped_cone`, `plane`",
    ),
    (
        "unknown-projection",
        Load,
        "line 14, column 23, at `camera.projection.type`: unknown variant `fisheye`, expected `perspective` or `orthographic`",
    ),
    (
        "unknown-top-level-field",
        Load,
        "line 90, column 9, at `extra`: unknown field `extra`, expected one of `camera`, `lighting`, `settings`, `materials`, `nodes`, `roots`",
    ),
    ("up-along-view", Load, "camera.up: must not be parallel to the view direction"),
    (
        "wrong-type",
        Load,
        "line 36, column 26, at `materials[1].roughness`: invalid type: string \"rough\", expected f32",
    ),
    (
        "wrong-vector-length",
        Load,
        "line 67, column 9, at `nodes[1].transform.rotation`: invalid length 3, expected a sequence of 4 f32 values",
    ),
    ("zero-cone-height", Load, "nodes[0].primitive.height: must be positive, not 0"),
    ("zero-epsilon", Load, "settings.epsilon: must be in (0, 16], not 0"),
    ("zero-light-direction", Load, "lighting.lights[0].direction: must not be zero"),
    ("zero-max-steps", Load, "settings.max_steps: must be in 1..=65536, not 0"),
    ("zero-orthographic-height", Load, "camera.projection.height: must be positive and finite, not 0"),
    ("zero-plane-normal", Load, "nodes[3].primitive.normal: must have a non-zero length"),
    ("zero-quaternion", Load, "nodes[1].transform.rotation: has zero length"),
    ("zero-scale", Load, "nodes[1].transform.scale: must be positive, not 0"),
    ("zero-shadow-hardness", Load, "lighting.shadow_hardness: must be positive and finite, not 0"),
    ("zero-up", Load, "camera.up: must not be zero"),
    ("zero-width", Load, "settings.width: must be in 1..=65536, not 0"),
];

/// The stage that refused the file at `path` and its message, or `None` where it loaded
/// and compiled.
fn refusal(path: &Path) -> Option<(Stage, String)> {
    match SceneFile::load(path) {
        Err(e) => Some((Load, e.to_string())),
        Ok(file) => Tape::compile(&file.scene).err().map(|e| (Compile, e.to_string())),
    }
}

/// Each file of the corpus is refused at its stage, with its message word for word.
#[test]
fn each_bad_scene_is_refused_with_its_message() {
    let dir = repo_path("tests/bad-scenes");
    let mut wrong = Vec::new();
    for (name, stage, message) in CASES {
        let path = dir.join(format!("{name}.json"));
        let expected = message.replace("{path}", &path.display().to_string());
        match refusal(&path) {
            Some((s, m)) if (&s, m.as_str()) == (stage, expected.as_str()) => {}
            got => wrong.push(format!("{name}: expected {stage:?} `{expected}`, got {got:?}")),
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The corpus is the table: no file without its message, no message without its file,
/// and no two files that give one message.
#[test]
fn the_corpus_and_the_table_agree() {
    let files: BTreeSet<String> = std::fs::read_dir(repo_path("tests/bad-scenes"))
        .expect("the corpus")
        .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
        .collect();
    let named: BTreeSet<String> = CASES.iter().map(|(name, ..)| format!("{name}.json")).collect();
    assert_eq!(files, named, "the files of tests/bad-scenes/ against the table");
    let messages: BTreeSet<&str> = CASES.iter().map(|(.., message)| *message).collect();
    assert_eq!(messages.len(), CASES.len(), "two files give one message");
}

//! The compiler's own tests: its instruction budget and its table of transforms.

use glam::Vec3;

use super::*;
use crate::scene::{Material, Primitive};

/// A chain of `n` spheres blended by `blend`, each new one as operand `a` (so that, as
/// written, the blends wait on the stack until the last sphere), and `roots` spheres
/// more as roots of their own.
fn chain(n: usize, blend: Blend, roots: usize) -> Scene {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let sphere = |scene: &mut Scene| scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let mut top = sphere(&mut scene);
    for _ in 1..n {
        let s = sphere(&mut scene);
        top = scene.add_blend(blend, s, top).unwrap();
    }
    scene.add_root(top).unwrap();
    for _ in 0..roots {
        let s = sphere(&mut scene);
        scene.add_root(s).unwrap();
    }
    scene
}

/// The instruction budget is exact, in either order and for objects as well as blends
/// (as written, the chain's blends wait on the stack, with a prune each): a tape of
/// the budget compiles, and with one instruction less it is refused, needing more than
/// the limit and no more than the tape's length.
#[test]
fn the_instruction_budget_is_exact() {
    for (blend, roots) in [(Blend::smooth_union(0.1), 0), (Blend::union(), 0), (Blend::smooth_union(0.1), 7)] {
        for shallow in [true, false] {
            let scene = chain(30, blend, roots);
            let len = Tape::compile_ordered(&scene, shallow, Tape::MAX_INSTRUCTIONS).unwrap().len();
            assert!(len >= 2 * (30 + roots) - 1, "{blend:?}, shallow {shallow}: {len}");
            assert_eq!(Tape::compile_ordered(&scene, shallow, len).unwrap().len(), len);
            match Tape::compile_ordered(&scene, shallow, len - 1) {
                Err(crate::Error::Scene(SceneError::TapeTooLarge { needed, limit, .. })) => {
                    assert!(needed > limit && needed <= len as u64, "{blend:?}, shallow {shallow}: {needed}")
                }
                other => panic!("{blend:?}, shallow {shallow}: {:?}", other.map(|t| t.len())),
            }
        }
    }
}

/// Equal world transforms are stored once, and different ones each: three spheres
/// at one place and a fourth elsewhere, each a root, keep two transforms.
#[test]
fn equal_transforms_are_stored_once() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    for x in [1.0, 1.0, 1.0, 2.0] {
        let s = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
        scene.set_transform(s, crate::scene::Transform::from_translation(Vec3::new(x, 0.0, 0.0))).unwrap();
        scene.add_root(s).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    assert_eq!(tape.transforms.len(), 2);
    let of = |k: usize| match tape.instrs[tape.objects[k].start as usize] {
        Instr::Primitive { transform, .. } => transform,
        other => panic!("{other:?}"),
    };
    assert_eq!([of(0), of(1), of(2), of(3)], [Some(0), Some(0), Some(0), Some(1)]);
}

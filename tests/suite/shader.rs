//! The assembled kernel, inspected as a naga module without a device: it validates for
//! every stack size and unroll, every opcode has its case in the generated dispatch, and
//! each specialisation leaves out what its scene does not use.

use crate::common;

use common::scenes::{blob, tree};
use glam::Vec3;
use sdfmarch::compile::{Opcode, Tape};
use sdfmarch::gpu::{Kernel, KernelKey, KernelKind, Pass};
use sdfmarch::naga;
use sdfmarch::scene::{Blend, Material, Primitive, PrimitiveKind, Scene, SceneFile, Transform};

fn function_names(module: &naga::Module) -> Vec<String> {
    module.functions.iter().filter_map(|(_, f)| f.name.clone()).collect()
}

fn has(names: &[String], f: &str) -> bool {
    names.iter().any(|n| n == f)
}

fn expression_count(module: &naga::Module) -> usize {
    module.functions.iter().map(|(_, f)| f.expressions.len()).sum::<usize>()
        + module.entry_points.iter().map(|e| e.function.expressions.len()).sum::<usize>()
}

/// The length of the array local `stack` of `function`.
fn stack_array_size(module: &naga::Module, function: &str) -> Option<u32> {
    let (_, f) = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(function))?;
    f.local_variables.iter().find_map(|(_, v)| match module.types[v.ty].inner {
        naga::TypeInner::Array { size: naga::ArraySize::Constant(n), .. } if v.name.as_deref() == Some("stack") => {
            Some(n.get())
        }
        _ => None,
    })
}

fn specialised(tape: &Tape, kind: KernelKind) -> naga::Module {
    let key = KernelKey::for_tape(tape, kind, 1).unwrap();
    Kernel::assemble_for(key, tape).unwrap().specialised_module().unwrap()
}

/// A scene needing depth N gets a distance stack of exactly N (N = 1, 2, 7); the kernel
/// for N = 64 assembles and validates too (no tree of fewer than 2^63 leaves needs it).
#[test]
fn stack_is_sized_to_the_scene() {
    for (leaves, depth) in [(1usize, 1u32), (2, 2), (64, 7)] {
        let tape = Tape::compile(&tree(leaves, true)).unwrap();
        assert_eq!(tape.max_depth(), depth);
        let module = Kernel::assemble(KernelKey::generic(depth, 1)).validate().unwrap();
        assert_eq!(stack_array_size(&module, "eval_distance_range"), Some(depth));
    }
    let module = Kernel::assemble(KernelKey::generic(64, 1)).validate().unwrap();
    assert_eq!(stack_array_size(&module, "eval_distance_range"), Some(64));
}

/// The assembled WGSL validates with naga for every shipped scene's stack size and for
/// random ones, at every unroll.
#[test]
fn assembled_wgsl_validates() {
    let mut sizes = vec![];
    for name in ["showcase", "primitives", "spheres-1024", "modifiers"] {
        let f = SceneFile::load(format!("examples/scenes/{name}.json")).unwrap();
        sizes.push(Tape::compile(&f.scene).unwrap().max_depth());
    }
    let mut rng = common::Rng::new(5);
    sizes.extend((0..8).map(|_| 1 + rng.below(200) as u32));
    for size in sizes {
        for unroll in [1, 4, 16] {
            Kernel::assemble(KernelKey::generic(size, unroll)).validate().unwrap();
        }
    }
}

/// The switch statement's cases of `function`: each case's value and the function its
/// body calls.
fn switch_cases(module: &naga::Module, function: &str) -> Vec<(u32, String)> {
    let (_, f) = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(function)).unwrap();
    let mut out = Vec::new();
    for statement in f.body.iter() {
        if let naga::Statement::Switch { cases, .. } = statement {
            for case in cases {
                let naga::SwitchValue::U32(value) = case.value else { continue };
                let called = case.body.iter().find_map(|s| match s {
                    naga::Statement::Call { function, .. } => module.functions[*function].name.clone(),
                    _ => None,
                });
                out.push((value, called.unwrap_or_default()));
            }
        }
    }
    out
}

/// Every primitive, blend and modifier opcode has its case in the generic kernel's
/// dispatch, on its Rust code, calling the WGSL function of its name (`sd_<name>`,
/// `blend_<name>`, `modify_<name>`); and the prelude defines each opcode's constant with
/// its Rust code.
#[test]
fn every_opcode_has_a_shader_case() {
    let module = Kernel::assemble(KernelKey::generic(2, 1)).validate().unwrap();
    let cases =
        [switch_cases(&module, "primitive_distance"), switch_cases(&module, "blend"), switch_cases(&module, "modify")]
            .concat();
    for op in Opcode::all() {
        let constant = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(op.wgsl_name().as_str()));
        let (_, constant) = constant.unwrap_or_else(|| panic!("no WGSL constant {}", op.wgsl_name()));
        assert!(
            matches!(module.global_expressions[constant.init], naga::Expression::Literal(naga::Literal::U32(v)) if v == op.code()),
            "{} is not {}",
            op.wgsl_name(),
            op.code()
        );
        let function = match op {
            Opcode::Primitive(_) => format!("sd_{}", op.name()),
            Opcode::Blend(_) => format!("blend_{}", op.name()),
            Opcode::Modifier(_) => format!("modify_{}", op.name()),
            Opcode::Prune => continue,
        };
        assert!(cases.contains(&(op.code(), function.clone())), "no case {} calling {function}", op.code());
    }
    assert_eq!(cases.len(), Opcode::all().count() - 1, "cases for opcodes Rust does not have: {cases:?}");
}

/// The specialised kernel of a sphere-only scene holds no function of another primitive,
/// of an unused blend, of any modifier or of any point move, and fewer expressions than
/// the generic kernel.
#[test]
fn specialised_kernel_drops_unused_code() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let a = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let b = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    scene.set_transform(b, Transform::from_translation(Vec3::X)).unwrap();
    let u = scene.add_blend(Blend::union(), a, b).unwrap();
    scene.add_root(u).unwrap();
    let tape = Tape::compile(&scene).unwrap();
    let special = specialised(&tape, KernelKind::Specialised);
    let generic = Kernel::assemble(KernelKey::generic(tape.max_depth(), 1)).specialised_module().unwrap();
    let names = function_names(&special);
    let sd: Vec<_> = names.iter().filter(|n| n.starts_with("sd_")).collect();
    assert_eq!(sd, ["sd_sphere"], "primitive functions in a sphere-only kernel");
    let blends: Vec<_> = names.iter().filter(|n| n.starts_with("blend_")).collect();
    assert_eq!(blends, ["blend_union"], "blend functions in a union-only kernel");
    // The dispatch `modify` stays, a switch of no case behind `HAS_MODIFIERS`, as false.
    let modifiers: Vec<_> = names.iter().filter(|n| n.starts_with("modify_")).collect();
    assert!(modifiers.is_empty(), "modifier functions in a kernel without modifiers: {modifiers:?}");
    // And no walk along a chain of steps: `moved_point` returns the point.
    let moves: Vec<_> = names.iter().filter(|n| n.starts_with("unfold_")).collect();
    assert!(moves.is_empty(), "point moves in a kernel without modifiers that move points: {moves:?}");
    assert!(has(&function_names(&generic), "unfold_chain"), "the generic kernel walks chains of steps");
    let generic_sd = function_names(&generic).iter().filter(|n| n.starts_with("sd_")).count();
    assert_eq!(generic_sd, PrimitiveKind::ALL.len());
    // Everything the generic kernel holds beyond the specialised one is at least the
    // bodies of the dropped primitive and blend functions.
    let dropped: usize = generic
        .functions
        .iter()
        .filter(|(_, f)| f.name.as_deref().is_some_and(|n| !has(&names, n)))
        .map(|(_, f)| f.expressions.len())
        .sum();
    let (s, g) = (expression_count(&special), expression_count(&generic));
    assert!(dropped > 0 && s + dropped <= g, "specialised {s} + dropped {dropped} expressions > generic {g}");
}

/// The generated kernel of a two-sphere scene holds a function per object and no
/// distance interpreter; the material interpreter stays for a scene of two materials.
/// The specialised kernel of the same scene holds the distance interpreter.
#[test]
fn generated_kernel_has_no_distance_interpreter() {
    let mut scene = Scene::new();
    for (i, x) in [-0.6f32, 0.6].into_iter().enumerate() {
        let m = scene.add_material(Material::new(Vec3::new(0.8, 0.3 * i as f32, 0.2))).unwrap();
        let s = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
        scene.set_transform(s, Transform::from_translation(Vec3::new(x, 0.0, 0.0))).unwrap();
        scene.add_root(s).unwrap();
    }
    let tape = Tape::compile(&scene).unwrap();
    assert_eq!(tape.objects().len(), 2);
    let generated = function_names(&specialised(&tape, KernelKind::Generated));
    let special = function_names(&specialised(&tape, KernelKind::Specialised));
    for f in ["object_0", "object_1", "generated_all", "eval_sample_range"] {
        assert!(has(&generated, f), "the generated kernel lacks {f}");
    }
    for f in ["eval_distance_range", "exec_distance"] {
        assert!(!has(&generated, f), "the generated kernel holds {f}");
        assert!(has(&special, f), "the specialised kernel lacks {f}");
    }
    assert!(!has(&special, "object_0"));
}

/// Only a kernel unrolled for llvmpipe holds the unrolled copies of the interpreter;
/// every other kernel runs one instruction per iteration, with nothing else compiled in.
#[test]
fn only_an_unrolled_kernel_holds_the_unrolled_copies() {
    for unroll in [1, 4, 16] {
        let names = function_names(&Kernel::assemble(KernelKey::generic(3, unroll)).specialised_module().unwrap());
        for f in ["exec_distance4", "exec_sample4"] {
            assert_eq!(has(&names, f), unroll > 1, "unroll {unroll}: {f}");
        }
        assert!(has(&names, "eval_distance_range") && has(&names, "eval_sample_range"), "unroll {unroll}");
    }
}

/// A depth-only kernel holds no normal, material, shadow or shading code.
#[test]
fn depth_only_kernel_drops_shading() {
    let f = SceneFile::load("examples/scenes/showcase.json").unwrap();
    let tape = Tape::compile(&f.scene).unwrap();
    let key = KernelKey::for_tape(&tape, KernelKind::Specialised, 1).unwrap();
    let shaded = function_names(&Kernel::assemble(key).specialised_module().unwrap());
    let depth_only =
        function_names(&Kernel::assemble(KernelKey { shading: false, ..key }).specialised_module().unwrap());
    for f in ["shade_surface", "surface_normal", "soft_shadow", "shade", "eval_sample_objects"] {
        assert!(has(&shaded, f), "a shaded kernel lacks {f}");
        assert!(!has(&depth_only, f), "a depth-only kernel holds {f}");
    }
}

/// A scene of one material gets a kernel without the material stack; a scene of two
/// keeps it.
#[test]
fn one_material_kernel_has_no_material_stack() {
    for materials in [1, 2] {
        let scene = blob(materials);
        let names = function_names(&specialised(&Tape::compile(&scene).unwrap(), KernelKind::Specialised));
        for f in ["eval_sample_range", "eval_sample_objects", "exec_sample"] {
            assert_eq!(has(&names, f), materials == 2, "{materials} materials: {f}");
        }
    }
}

/// The fragment pass's kernel validates and has the vertex and fragment entry points and
/// no compute one, binds no storage texture, and keeps the tracer; the compute kernel has
/// only its compute entry point.
#[test]
fn each_pass_has_its_entry_points() {
    let entry_points = |m: &naga::Module| {
        let mut e: Vec<_> = m.entry_points.iter().map(|e| (e.name.clone(), e.stage)).collect();
        e.sort_by(|a, b| a.0.cmp(&b.0));
        e
    };
    let storage_textures = |m: &naga::Module| {
        m.global_variables
            .iter()
            .filter(|(_, g)| {
                matches!(m.types[g.ty].inner, naga::TypeInner::Image { class: naga::ImageClass::Storage { .. }, .. })
            })
            .count()
    };
    let key = KernelKey::generic(4, 1);
    let compute = Kernel::assemble(key).specialised_module().unwrap();
    let fragment = Kernel::assemble(KernelKey { pass: Pass::Fragment, ..key }).specialised_module().unwrap();
    assert_eq!(entry_points(&compute), [("main".to_string(), naga::ShaderStage::Compute)]);
    assert_eq!(
        entry_points(&fragment),
        [
            ("fragment_main".to_string(), naga::ShaderStage::Fragment),
            ("vertex_main".to_string(), naga::ShaderStage::Vertex)
        ]
    );
    // The surface plane is bound only by the kernel for targets that have one.
    let surfaced = Kernel::assemble(KernelKey { surface: true, ..key }).specialised_module().unwrap();
    assert_eq!((storage_textures(&compute), storage_textures(&surfaced), storage_textures(&fragment)), (3, 4, 0));
    // The counters (binding 4) are in the format `RenderTargets` makes them in (naga and
    // wgpu name the formats alike).
    let counts_format = |m: &naga::Module| {
        let (_, counts) =
            m.global_variables.iter().find(|(_, g)| g.binding.as_ref().is_some_and(|b| b.binding == 4)).unwrap();
        match m.types[counts.ty].inner {
            naga::TypeInner::Image { class: naga::ImageClass::Storage { format, .. }, .. } => format,
            ref other => panic!("binding 4 is {other:?}"),
        }
    };
    assert_eq!(format!("{:?}", counts_format(&compute)), format!("{:?}", sdfmarch::gpu::COUNTS_FORMAT));
    assert!(has(&function_names(&fragment), "trace_pixel") && has(&function_names(&fragment), "march"));
}

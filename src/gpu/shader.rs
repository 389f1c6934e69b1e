//! Assembles the kernel's WGSL from the files in `shaders/`, specialised to what a scene
//! uses, and validates it with naga.

use super::generate::{GENERATED_MAX_INSTRUCTIONS, generated_objects, structure_hash};
use crate::compile::{FeatureSet, Opcode, Tape};
use crate::scene::{BlendOp, PrimitiveKind};
use crate::{Error, Result};

/// The WGSL sources, in assembly order, with their paths for error messages.
pub const SOURCES: &[(&str, &str)] = &[
    ("shaders/opcodes.wgsl", include_str!("../../shaders/opcodes.wgsl")),
    ("shaders/primitives.wgsl", include_str!("../../shaders/primitives.wgsl")),
    ("shaders/blends.wgsl", include_str!("../../shaders/blends.wgsl")),
    ("shaders/eval.wgsl", include_str!("../../shaders/eval.wgsl")),
    ("shaders/trace.wgsl", include_str!("../../shaders/trace.wgsl")),
    ("shaders/compute.wgsl", include_str!("../../shaders/compute.wgsl")),
];

/// Which kernel to build for a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum KernelKind {
    /// Only the primitives and blends the scene uses. The default.
    #[default]
    Specialised,
    /// Every primitive and blend, whatever the scene: for comparison.
    Generic,
    /// Straight-line code generated from the tape, one function per object, with no
    /// interpreter loop and no stack (`gpu::generate`); parameters are still read from
    /// the buffer. Tapes longer than [`GENERATED_MAX_INSTRUCTIONS`] fall back to
    /// [`KernelKind::Specialised`].
    Generated,
}

impl KernelKind {
    /// The name used on the command line and in statistics.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Specialised => "specialised",
            KernelKind::Generic => "generic",
            KernelKind::Generated => "generated",
        }
    }
}

/// What a pipeline is specialised on: a different key is a different pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct KernelKey {
    /// Size of the private evaluation stacks: the tape's maximum depth.
    pub stack_size: u32,
    /// The `UNROLL` pipeline constant (see `shaders/eval.wgsl`): instructions per
    /// interpreter iteration, 1, 4 or 16.
    pub unroll: u32,
    /// Bit `k` set: primitive opcode `k` is compiled in.
    pub primitives: u32,
    /// Bit `k` set: blend opcode `32 + k` is compiled in.
    pub blends: u32,
    /// Whether prune instructions are compiled in.
    pub prunes: bool,
    /// Whether the material evaluation is compiled in; without it, every hit has the
    /// material of the tape's first primitive (a scene of one material).
    pub materials: bool,
    /// Whether hits are shaded; without it, a depth-only kernel with no normals,
    /// materials, shadows or shading.
    pub shading: bool,
    /// For a generated kernel, the tape's [`structure_hash`]; 0 for the interpreters.
    pub structure: u64,
}

impl KernelKey {
    /// The key of `kind` for a tape. A generated kernel for a tape past
    /// [`GENERATED_MAX_INSTRUCTIONS`] is the specialised one.
    pub fn for_tape(tape: &Tape, kind: KernelKind, unroll: u32) -> Result<KernelKey> {
        Ok(match kind {
            KernelKind::Specialised => KernelKey::specialised(&tape.features, tape.max_depth, unroll),
            KernelKind::Generic => KernelKey::generic(tape.max_depth, unroll),
            KernelKind::Generated if tape.len() > GENERATED_MAX_INSTRUCTIONS => {
                KernelKey::specialised(&tape.features, tape.max_depth, unroll)
            }
            KernelKind::Generated => KernelKey {
                structure: structure_hash(tape)?,
                ..KernelKey::specialised(&tape.features, tape.max_depth, unroll)
            },
        })
    }

    /// Whether this key builds a generated kernel.
    pub fn is_generated(&self) -> bool {
        self.structure != 0
    }

    /// Everything compiled in.
    pub fn generic(stack_size: u32, unroll: u32) -> KernelKey {
        let primitives = PrimitiveKind::ALL.iter().fold(0, |m, &k| m | 1 << k as u32);
        let blends = BlendOp::ALL.iter().fold(0, |m, &b| m | 1 << (b as u32 - 32));
        KernelKey { stack_size, unroll, primitives, blends, prunes: true, materials: true, shading: true, structure: 0 }
    }

    /// Only what `features` lists.
    pub fn specialised(features: &FeatureSet, stack_size: u32, unroll: u32) -> KernelKey {
        let primitives = features.primitives.iter().fold(0, |m, &k| m | 1 << k as u32);
        let blends = features.blends.iter().fold(0, |m, &b| m | 1 << (b as u32 - 32));
        KernelKey {
            stack_size,
            unroll,
            primitives,
            blends,
            prunes: features.prunes,
            materials: features.materials_differ,
            shading: true,
            structure: 0,
        }
    }

    fn opcodes(&self) -> impl Iterator<Item = Opcode> + '_ {
        Opcode::all().filter(|op| match op {
            Opcode::Primitive(k) => self.primitives & (1 << *k as u32) != 0,
            Opcode::Blend(b) => self.blends & (1 << (*b as u32 - 32)) != 0,
            Opcode::Prune => false,
        })
    }
}

/// Assembled WGSL with a map back to the source files.
#[derive(Clone, Debug)]
pub struct Kernel {
    /// The whole module's source, before specialisation drops what is unused.
    pub source: String,
    /// `(first line, file)` of each part, in order.
    parts: Vec<(usize, &'static str)>,
}

/// The interpreters' part in place of the generated code: `object_distance` runs the
/// tape's instructions for the object, and the generated kernel's hooks do nothing.
const INTERPRETED_OBJECTS: &str = "fn object_distance(o: u32, p: vec3f) -> f32 {
    let range = object_range(o);
    return eval_range(range.x, range.y, p);
}

fn generated_list() {}

fn generated_all(p: vec3f) {}
";

/// `eval_sample` for scenes of several materials: the material stack over the objects.
const SAMPLE_MATERIALS: &str = "fn eval_sample(p: vec3f) -> Sample {
    return eval_sample_objects(p);
}
";

/// `eval_sample` for a scene of one material: the distance, and that material.
const SAMPLE_ONE_MATERIAL: &str = "fn eval_sample(p: vec3f) -> Sample {
    let m = tape[HEADER_WORDS].w;
    let a = param(m);
    return Sample(eval_distance(p), a.xyz, a.w, param(m + 1u).x, (m - tape[0].w) / 2u);
}
";

/// `surface` for shaded renders.
const SURFACE_SHADED: &str = "fn surface(ray: Ray, t: f32) -> Surface {
    return shade_surface(ray, t);
}
";

/// `surface` for depth-only renders: the background, and no normal or material.
const SURFACE_DEPTH_ONLY: &str = "fn surface(ray: Ray, t: f32) -> Surface {
    return Surface(frame.background.xyz, vec3f(0.0), 0xffffffffu);
}
";

/// The generated prelude: the stack size and the dispatch over the compiled-in opcodes.
fn prelude(key: KernelKey) -> String {
    let mut prims = String::new();
    let mut blends = String::new();
    for op in key.opcodes() {
        match op {
            Opcode::Primitive(k) => {
                prims += &format!("        case {}: {{ return sd_{}(p, w); }}\n", op.wgsl_name(), k.name());
            }
            Opcode::Blend(b) => {
                blends +=
                    &format!("        case {}: {{ return blend_{}(a, b, k, kernel); }}\n", op.wgsl_name(), b.name());
            }
            Opcode::Prune => {}
        }
    }
    format!(
        "const STACK_SIZE: u32 = {}u;\n\
         const HAS_PRUNES: bool = {};\n\
         const GENERATED: bool = {};\n\
         const REFINE_STEPS: u32 = {}u;\n\
         const RELAX_SAFETY: f32 = {:?};\n\
         const LATTICE: f32 = {:?};\n\
         \n\
         fn primitive_distance(op: u32, p: vec3f, w: u32) -> f32 {{\n    switch op {{\n{prims}        default: {{ return 0.0; }}\n    }}\n}}\n\
         \n\
         fn blend(op: u32, kernel: u32, k: f32, a: f32, b: f32) -> vec2f {{\n    switch op {{\n{blends}        default: {{ return vec2f(min(a, b), 1.0); }}\n    }}\n}}\n",
        key.stack_size.max(1),
        key.prunes,
        key.is_generated(),
        crate::cpu::REFINE_STEPS,
        crate::cpu::RELAX_SAFETY,
        crate::cpu::LATTICE as f32
    )
}

impl Kernel {
    /// Assembles an interpreter kernel for `key`.
    pub fn assemble(key: KernelKey) -> Kernel {
        Kernel::with_objects(key, INTERPRETED_OBJECTS)
    }

    /// Assembles the kernel for `key` and the tape it was made for: for a generated key,
    /// with the tape's straight-line code in place of the interpreter's distance.
    pub fn assemble_for(key: KernelKey, tape: &Tape) -> Result<Kernel> {
        if !key.is_generated() {
            return Ok(Kernel::assemble(key));
        }
        Ok(Kernel::with_objects(key, &generated_objects(tape)?))
    }

    fn with_objects(key: KernelKey, objects: &str) -> Kernel {
        let mut source = prelude(key);
        let mut parts = vec![(1, "<generated>")];
        for (path, text) in SOURCES {
            parts.push((source.lines().count() + 1, *path));
            source.push_str(text);
            if !text.ends_with('\n') {
                source.push('\n');
            }
        }
        parts.push((source.lines().count() + 1, "<generated objects>"));
        source.push_str(if key.materials { SAMPLE_MATERIALS } else { SAMPLE_ONE_MATERIAL });
        source.push_str(if key.shading { SURFACE_SHADED } else { SURFACE_DEPTH_ONLY });
        source.push_str(objects);
        Kernel { source, parts }
    }

    /// Parses and validates the assembled source with naga, without a device.
    pub fn validate(&self) -> Result<naga::Module> {
        let module = naga::front::wgsl::parse_str(&self.source).map_err(|e| {
            let at = e.location(&self.source);
            self.error(at, e.emit_to_string(&self.source))
        })?;
        self.check(&module)?;
        Ok(module)
    }

    fn check(&self, module: &naga::Module) -> Result<naga::valid::ModuleInfo> {
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
            .validate(module)
            .map_err(|e| {
                let at = e.location(&self.source);
                self.error(at, e.emit_to_string(&self.source))
            })
    }

    /// The validated module with everything the entry point cannot reach removed: the
    /// functions of primitives and blends that are not compiled in are gone. The pipeline
    /// is built from this module directly.
    pub fn specialised_module(&self) -> Result<naga::Module> {
        let mut module = self.validate()?;
        naga::compact::compact(&mut module, naga::compact::KeepUnused::No);
        self.check(&module)?;
        Ok(module)
    }

    fn error(&self, at: Option<naga::SourceLocation>, message: String) -> Error {
        let (line, column) = at.map_or((0, 0), |l| (l.line_number as usize, l.line_position as usize));
        let (start, file) =
            self.parts.iter().rev().find(|(start, _)| *start <= line.max(1)).copied().unwrap_or((1, "<generated>"));
        Error::Shader { file: file.to_string(), line: line + 1 - start.min(line.max(1)), column, message }
    }
}

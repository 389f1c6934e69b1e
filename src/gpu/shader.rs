//! Assembles the kernel's WGSL from the files in `shaders/`, specialised to what a scene
//! uses, and validates it with naga.

use super::bindings::Binding;
use super::generate::generated_objects;
use super::kernel::{KernelKey, Pass};
use crate::compile::{DomainOp, Opcode, Tape, wgsl_constants};
use crate::march::{F32_RESOLUTION, Kept, LATTICE, LATTICE_RANGE, REFINE_STEPS, RELAX_SAFETY, SHADOW_CLEAR};
use crate::scene::{Stage, Stages};
use crate::{Error, GpuError, Result};

/// A WGSL file of the crate: its path, for error messages, and its text.
macro_rules! wgsl {
    ($path:literal) => {
        ($path, include_str!(concat!("../../", $path)))
    };
}

/// The WGSL sources every kernel holds, in assembly order, with their paths for error
/// messages. `shaders/eval.wgsl`, `shaders/variants/` and the entry points are assembled
/// apart.
const SOURCES: &[(&str, &str)] = &[
    wgsl!("shaders/pack.wgsl"),
    wgsl!("shaders/config.wgsl"),
    wgsl!("shaders/primitives.wgsl"),
    wgsl!("shaders/blends.wgsl"),
    wgsl!("shaders/modifiers.wgsl"),
    wgsl!("shaders/domains.wgsl"),
    wgsl!("shaders/value.wgsl"),
    wgsl!("shaders/objects.wgsl"),
    wgsl!("shaders/folds.wgsl"),
    wgsl!("shaders/step.wgsl"),
    wgsl!("shaders/refine.wgsl"),
    wgsl!("shaders/clip.wgsl"),
    wgsl!("shaders/march.wgsl"),
    wgsl!("shaders/shade.wgsl"),
    wgsl!("shaders/pixel.wgsl"),
];

/// Assembled WGSL with a map back to the source files.
#[derive(Clone, Debug)]
pub struct Kernel {
    /// The whole module's source, before specialisation drops what is unused.
    pub source: String,
    /// `(first line, file, the file's line there)` of each part, in order.
    parts: Vec<(usize, &'static str, usize)>,
}

/// The interpreter, assembled once per value type of `shaders/value.wgsl`.
const EVAL: (&str, &str) = wgsl!("shaders/eval.wgsl");

/// The line of `shaders/eval.wgsl` after which it is written over a value type.
const PER_VALUE: &str = "// Per value type.\n";

/// The value types the interpreter is assembled for.
const VALUES: [&str; 2] = ["distance", "sample"];

/// Each choice between two parts of the kernel, by what the kernel key says: the
/// interpreter's loop, plain or unrolled; the interpreters' object distance, unless a
/// generated kernel brings its own; the material evaluation of several materials or of
/// one; shading, or depth only; the surface plane stored, or not.
const RANGE_PLAIN: (&str, &str) = wgsl!("shaders/variants/range_plain.wgsl");
const RANGE_UNROLLED: (&str, &str) = wgsl!("shaders/variants/range_unrolled.wgsl");
const INTERPRETED_OBJECTS: (&str, &str) = wgsl!("shaders/variants/objects_interpreted.wgsl");
const SAMPLE_MATERIALS: (&str, &str) = wgsl!("shaders/variants/sample_materials.wgsl");
const SAMPLE_ONE_MATERIAL: (&str, &str) = wgsl!("shaders/variants/sample_one_material.wgsl");
const SURFACE_SHADED: (&str, &str) = wgsl!("shaders/variants/surface_shaded.wgsl");
const SURFACE_DEPTH_ONLY: (&str, &str) = wgsl!("shaders/variants/surface_depth_only.wgsl");
const STORE_SURFACE: (&str, &str) = wgsl!("shaders/variants/store_surface.wgsl");
const STORE_NO_SURFACE: (&str, &str) = wgsl!("shaders/variants/store_no_surface.wgsl");

/// The entry points, one per [`Pass`].
const COMPUTE: (&str, &str) = wgsl!("shaders/compute.wgsl");
const FRAGMENT: (&str, &str) = wgsl!("shaders/fragment.wgsl");

/// The generated prelude: the stack size, the switches, every constant the WGSL shares
/// with Rust (the encoding's, the culling stages' bits, the march's and the
/// refinement's), and the dispatch over
/// the compiled-in opcodes.
fn prelude(key: KernelKey) -> String {
    let mut out = format!(
        "const STACK_SIZE: u32 = {}u;\nconst HAS_PRUNES: bool = {};\nconst HAS_MODIFIERS: bool = {};\nconst HAS_WARPS: bool = {};\nconst HAS_FOLDS: bool = {};\nconst HAS_HIERARCHY: bool = {};\nconst GENERATED: bool = {};\nconst UNROLL: u32 = {}u;\nconst INDEXED_CODE: bool = {};\n",
        key.stack_size.max(1),
        key.prunes,
        key.modifiers != 0,
        key.has_warps(),
        key.domain_ops().any(|op| matches!(op, DomainOp::Repeat | DomainOp::Reflect)),
        key.hierarchy,
        key.is_generated(),
        key.unroll,
        key.indexed_code,
    );
    for (name, value) in wgsl_constants() {
        out += &format!("const {name}: u32 = {value}u;\n");
    }
    for stage in Stage::ALL {
        out += &format!(
            "const STAGE_{}: u32 = {}u;\n",
            stage.name().to_uppercase(),
            Stages::NONE.with(stage, true).bits()
        );
    }
    for (binding, name) in Binding::ALL {
        out += &format!("const BINDING_{name}: u32 = {}u;\n", binding.index());
    }
    for (kept, name) in Kept::ALL {
        out += &format!("const {name}: u32 = {}u;\n", kept as u32);
    }
    out += &format!(
        "const REFINE_STEPS: u32 = {REFINE_STEPS}u;\nconst RELAX_SAFETY: f32 = {RELAX_SAFETY:?};\nconst LATTICE: f32 = {:?};\nconst LATTICE_RANGE: f32 = {:?};\nconst F32_RESOLUTION: f32 = {:?};\nconst SHADOW_CLEAR: f32 = {:?};\n\n",
        LATTICE as f32, LATTICE_RANGE as f32, F32_RESOLUTION as f32, SHADOW_CLEAR as f32
    );
    let (mut prims, mut blends, mut modifiers, mut warps) =
        (String::new(), String::new(), String::new(), String::new());
    // A kernel without point moves calls no chain's walk, so that it drops it.
    let moved = match key.domains {
        0 => "    return p;\n",
        _ => "    if (chain == NO_DOMAIN) {\n        return p;\n    }\n    return unfold_chain(p, chain);\n",
    };
    let mut domains = String::new();
    for op in key.domain_ops() {
        let name = op.name();
        domains += &format!("        case DOMAIN_{}: {{ return unfold_{name}(p, w); }}\n", name.to_uppercase());
    }
    for op in key.opcodes() {
        let (case, arms) = match op {
            Opcode::Primitive(_) => (format!("sd_{}(p, w)", op.name()), &mut prims),
            Opcode::Modifier(kind) if kind.is_warp() => {
                warps += &format!(" || op == {}", op.wgsl_name());
                (format!("modify_{}(d, w, q)", op.name()), &mut modifiers)
            }
            Opcode::Modifier(_) => (format!("modify_{}(d, w)", op.name()), &mut modifiers),
            _ => (format!("blend_{}(a, b, k, kernel)", op.name()), &mut blends),
        };
        *arms += &format!("        case {}: {{ return {case}; }}\n", op.wgsl_name());
    }
    out += &format!(
        "fn primitive_distance(op: u32, p: vec3f, w: u32) -> f32 {{\n    switch op {{\n{prims}        default: {{ return 0.0; }}\n    }}\n}}\n\n\
         fn blend(op: u32, kernel: u32, k: f32, a: f32, b: f32) -> vec2f {{\n    switch op {{\n{blends}        default: {{ return vec2f(min(a, b), 1.0); }}\n    }}\n}}\n\n\
         fn modify(op: u32, d: f32, w: u32, q: vec4f) -> f32 {{\n    switch op {{\n{modifiers}        default: {{ return d; }}\n    }}\n}}\n\n\
         fn is_warp(op: u32) -> bool {{\n    return false{warps};\n}}\n\n\
         fn unfold_step(op: u32, p: vec3f, w: u32) -> vec3f {{\n    switch op {{\n{domains}        default: {{ return p; }}\n    }}\n}}\n\n\
         fn moved_point(p: vec3f, chain: u32) -> vec3f {{\n{moved}}}\n"
    );
    out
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
        Ok(Kernel::with_objects(key, ("<generated objects>", &generated_objects(tape)?)))
    }

    /// Assembles the kernel for `key` with `objects` as its object distance: the
    /// interpreters' part, or a generated kernel's code.
    fn with_objects(key: KernelKey, objects: (&'static str, &str)) -> Kernel {
        let mut kernel = Kernel { source: String::new(), parts: Vec::new() };
        kernel.push("<generated prelude>", 1, &prelude(key));
        for (path, text) in SOURCES {
            kernel.push(path, 1, text);
        }
        let (eval_path, eval) = EVAL;
        #[expect(
            clippy::expect_used,
            reason = "eval.wgsl is compiled in, and tests/suite/shader.rs assembles every kernel"
        )]
        let (shared, per_value) = eval.split_once(PER_VALUE).expect("eval.wgsl marks its per-value part");
        kernel.push(eval_path, 1, shared);
        let (range_path, range) = if key.unroll > 1 { RANGE_UNROLLED } else { RANGE_PLAIN };
        for value in VALUES {
            kernel.push(eval_path, shared.lines().count() + 2, &per_value.replace("VALUE", value));
            kernel.push(range_path, 1, &range.replace("VALUE", value));
        }
        for (path, text) in [
            if key.materials { SAMPLE_MATERIALS } else { SAMPLE_ONE_MATERIAL },
            if key.shading { SURFACE_SHADED } else { SURFACE_DEPTH_ONLY },
            if key.surface { STORE_SURFACE } else { STORE_NO_SURFACE },
            objects,
        ] {
            kernel.push(path, 1, text);
        }
        let (path, text) = match key.pass {
            Pass::Compute => COMPUTE,
            Pass::Fragment => FRAGMENT,
        };
        kernel.push(path, 1, text);
        kernel
    }

    /// Appends `text`, which is `file` from its line `first_line` on.
    fn push(&mut self, file: &'static str, first_line: usize, text: &str) {
        self.parts.push((self.source.lines().count() + 1, file, first_line));
        self.source.push_str(text);
        if !text.ends_with('\n') {
            self.source.push('\n');
        }
    }

    /// Parses and validates the assembled source with naga, without a device.
    pub fn validate(&self) -> Result<wgpu::naga::Module> {
        let module = wgpu::naga::front::wgsl::parse_str(&self.source).map_err(|e| {
            let at = e.location(&self.source);
            self.error(at, e.emit_to_string(&self.source))
        })?;
        self.check(&module)?;
        Ok(module)
    }

    fn check(&self, module: &wgpu::naga::Module) -> Result<wgpu::naga::valid::ModuleInfo> {
        wgpu::naga::valid::Validator::new(
            wgpu::naga::valid::ValidationFlags::all(),
            wgpu::naga::valid::Capabilities::default(),
        )
        .validate(module)
        .map_err(|e| {
            let at = e.location(&self.source);
            self.error(at, e.emit_to_string(&self.source))
        })
    }

    /// The validated module with everything its entry points cannot reach removed: the
    /// functions of primitives and blends that are not compiled in are gone. The pipeline
    /// is built from this module directly.
    pub fn specialised_module(&self) -> Result<wgpu::naga::Module> {
        let mut module = self.validate()?;
        wgpu::naga::compact::compact(&mut module, wgpu::naga::compact::KeepUnused::No);
        self.check(&module)?;
        Ok(module)
    }

    fn error(&self, at: Option<wgpu::naga::SourceLocation>, message: String) -> Error {
        let (line, column) = at.map_or((0, 0), |l| (l.line_number as usize, l.line_position as usize));
        let (start, file, first) =
            self.parts.iter().rev().find(|(start, ..)| *start <= line.max(1)).copied().unwrap_or((
                1,
                "<generated prelude>",
                1,
            ));
        GpuError::Shader { file: file.to_string(), line: line.max(1) - start + first, column, message }.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1-based number of the first line of `text` that contains `needle`.
    fn line_of(text: &str, needle: &str) -> usize {
        text.lines().position(|l| l.contains(needle)).expect("the line exists") + 1
    }

    /// An error in each copy of the per-value interpreter, and in a plain file, names the
    /// file and the line there.
    #[test]
    fn errors_name_their_file_and_line() {
        let template = line_of(EVAL.1, "fn exec_VALUE(");
        let march = line_of(wgsl!("shaders/march.wgsl").1, "fn march(");
        for (needle, file, line) in [
            ("fn exec_distance(", "shaders/eval.wgsl", template),
            ("fn exec_sample(", "shaders/eval.wgsl", template),
            ("fn march(", "shaders/march.wgsl", march),
        ] {
            let mut kernel = Kernel::assemble(KernelKey::generic(2, 1));
            kernel.source = kernel.source.replacen(needle, &format!("{needle}!"), 1);
            match kernel.validate() {
                Err(crate::Error::Gpu(GpuError::Shader { file: f, line: l, .. })) => {
                    assert_eq!((f.as_str(), l), (file, line), "{needle}")
                }
                other => panic!("{needle}: expected a shader error, got {other:?}"),
            }
        }
    }
}

//! The generated kernel's distance: straight-line WGSL emitted from a tape, one function
//! per object, with no interpreter loop and no stack. Parameters are still read from the
//! storage buffer by word index, so editing one rewrites the buffer and reuses the
//! pipeline; only a change of structure (opcodes, their order, the buffer layout)
//! generates new code.

use std::collections::HashMap;
use std::collections::hash_map::DefaultHasher;
use std::fmt::Write;
use std::hash::{Hash, Hasher};

use crate::Result;
use crate::compile::{GpuInstr, HEADER_WORDS, Instr, NO_TRANSFORM, PackedTape, Tape, kernel_code};
use crate::scene::ValueForm;

/// Past this many instructions the generated kernel falls back to the specialised
/// interpreter, because its compile time grows faster than the tape
/// (`docs/performance.md`, "Where generation loses").
pub const GENERATED_MAX_INSTRUCTIONS: usize = 80;

/// A hash of everything the generated code depends on: the instruction words (opcodes,
/// flags and buffer word indices) and the object ranges, but no parameter value.
pub(crate) fn structure_hash(tape: &Tape) -> Result<u64> {
    let packed = PackedTape::pack(tape)?;
    let mut h = DefaultHasher::new();
    bytemuck::cast_slice::<GpuInstr, u32>(instructions(&packed, tape)).hash(&mut h);
    for o in &tape.objects {
        (o.start, o.end).hash(&mut h);
    }
    Ok(h.finish())
}

/// The packed instruction words, whose word indices the generated code names.
fn instructions<'a>(packed: &'a PackedTape, tape: &Tape) -> &'a [GpuInstr] {
    let start = HEADER_WORDS * 16;
    bytemuck::cast_slice(&packed.bytes[start..start + tape.len() * 16])
}

/// The WGSL of the generated distance for `tape`: `generated_all(p)` runs the
/// straight-line code of every object in the current list once and keeps each value and
/// instruction count, and `object_distance(o, p, rival)` returns object `o`'s, so that the
/// object loop in `eval_distance` (its order, bounds skipping and counts) is the
/// interpreters'. Running the objects at once, not dispatching by object, is the design
/// `docs/architecture.md` explains. `generated_list` marks the objects of the list that
/// `set_list` made current. Without culling, `eval_distance` takes the minimum over every
/// object, as the union chain over the roots does (`GENERATED` in the prelude). The
/// distance interpreter is then unreachable, and compaction drops it.
pub(crate) fn generated_objects(tape: &Tape) -> Result<String> {
    let packed = PackedTape::pack(tape)?;
    let words = instructions(&packed, tape);
    let n = tape.objects.len().max(1);
    let masks = n.div_ceil(32);
    let mut out = format!(
        "var<private> generated_values: array<f32, {n}>;\n\
         var<private> generated_counts: array<u32, {n}>;\n\
         var<private> generated_listed: array<u32, {masks}>;\n\n\
         fn generated_list() {{\n    \
             let all = select(0u, 0xffffffffu, list_count == 0u);\n    \
             for (var w = 0u; w < {masks}u; w++) {{\n        generated_listed[w] = all;\n    }}\n    \
             for (var k = 0u; k < list_count; k++) {{\n        \
                 let o = tiles.words[list_start + k];\n        \
                 generated_listed[o / 32u] |= 1u << (o % 32u);\n    }}\n}}\n\n"
    );
    let mut all = String::new();
    for (k, o) in tape.objects.iter().enumerate() {
        let mut g = Emitter { tape, words, next: 0 };
        let mut stack = Vec::new();
        let body = g.block(o.start as usize, o.end as usize, &mut stack, 1, &HashMap::new());
        #[expect(clippy::expect_used, reason = "an object's instructions are a balanced postorder program")]
        let top = stack.pop().expect("an object computes one value");
        let _ = write!(
            out,
            "fn object_{k}(p: vec3f) {{\n    var n = 0u;\n{body}    generated_values[{k}] = {top};\n    generated_counts[{k}] = n;\n}}\n\n"
        );
        let _ = writeln!(
            all,
            "    if ((generated_listed[{}] & {}u) != 0u) {{\n        object_{k}(p);\n    }}",
            k / 32,
            1u32 << (k % 32)
        );
    }
    let _ = write!(
        out,
        "fn generated_all(p: vec3f) {{\n{all}}}\n\n\
         fn object_distance(o: u32, p: vec3f, rival: f32) -> vec2f {{\n    node_evals += generated_counts[o];\n    return vec2f(generated_values[o]);\n}}\n"
    );
    Ok(out)
}

struct Emitter<'a> {
    tape: &'a Tape,
    words: &'a [GpuInstr],
    next: usize,
}

impl Emitter<'_> {
    fn fresh(&mut self) -> String {
        self.next += 1;
        format!("v{}", self.next)
    }

    /// The code of instructions `start..end` at `depth` levels of indentation, on a stack
    /// of value names; it begins by adding the nodes it runs to `n`, as the interpreter
    /// counts them.
    /// `outer` names the points already moved into a transform's frame by the enclosing
    /// blocks, so that primitives sharing a transform share one `to_local`.
    fn block(
        &mut self,
        start: usize,
        end: usize,
        stack: &mut Vec<String>,
        depth: usize,
        outer: &HashMap<u32, String>,
    ) -> String {
        let pad = "    ".repeat(depth);
        let mut local = outer.clone();
        let mut code = String::new();
        let mut nodes = 0;
        let mut pc = start;
        while pc < end {
            let (ins, w) = (self.tape.instrs[pc], self.words[pc]);
            pc += 1;
            match ins {
                Instr::Primitive { kind, .. } => {
                    nodes += 1;
                    let v = self.fresh();
                    if w.operand == NO_TRANSFORM {
                        let _ = writeln!(code, "{pad}let {v} = sd_{}(p, {}u);", kind.name(), w.param);
                    } else {
                        let q = local.entry(w.operand).or_insert_with(|| {
                            let _ = writeln!(code, "{pad}let q{v} = to_local(p, {}u);", w.operand);
                            format!("q{v}")
                        });
                        let _ = writeln!(code, "{pad}let {v} = sd_{}({q}.xyz, {}u) * {q}.w;", kind.name(), w.param);
                    }
                    stack.push(v);
                }
                Instr::Blend { op, kernel, swapped, .. } => {
                    nodes += 1;
                    #[expect(clippy::expect_used, reason = "a blend follows its two operands in a compiled tape")]
                    let (top, second) = (stack.pop().expect("balanced"), stack.pop().expect("balanced"));
                    let (a, b) = if swapped { (top, second) } else { (second, top) };
                    let v = self.fresh();
                    let k = format!("param({}u).x", w.param);
                    let kernel = kernel_code(kernel);
                    let _ = writeln!(code, "{pad}let {v} = blend_{}({a}, {b}, {k}, {kernel}u).x;", op.name());
                    stack.push(v);
                }
                Instr::Modifier { kind, .. } => {
                    nodes += 1;
                    #[expect(clippy::expect_used, reason = "a modifier follows its operand in a compiled tape")]
                    let d = stack.pop().expect("balanced");
                    let v = self.fresh();
                    let at = match kind.value_form() {
                        Some(ValueForm::Warp) => {
                            let q = local.entry(w.operand).or_insert_with(|| {
                                let _ = writeln!(code, "{pad}let q{v} = to_local(p, {}u);", w.operand);
                                format!("q{v}")
                            });
                            format!(", {q}")
                        }
                        _ => String::new(),
                    };
                    let _ = writeln!(code, "{pad}let {v} = modify_{}({d}, {}u{at});", kind.name(), w.param);
                    stack.push(v);
                }
                Instr::Prune { skip, .. } => {
                    // The operand and its blend, unless the proxy proves them unchanged.
                    #[expect(clippy::expect_used, reason = "compile emits a prune after its blend's first operand")]
                    let top = stack.last().expect("a prune follows its first operand").clone();
                    let v = self.fresh();
                    let skip = skip as usize;
                    let inner = self.block(pc, pc + skip, stack, depth + 1, &local);
                    // The blend consumed `top` and left its value.
                    #[expect(clippy::expect_used, reason = "a prune's block ends with its blend, which pushes a value")]
                    let result = stack.pop().expect("the blend leaves its value");
                    let _ = writeln!(code, "{pad}var {v} = {top};");
                    let _ = writeln!(code, "{pad}if (stage_on(STAGE_PRUNES)) {{\n{pad}    n += 1u;\n{pad}}}");
                    let fires = format!("prune_fires({}u, p, {top})", w.param);
                    let _ = writeln!(code, "{pad}if (!stage_on(STAGE_PRUNES) || !{fires}) {{");
                    code += &inner;
                    let _ = writeln!(code, "{pad}    {v} = {result};\n{pad}}}");
                    stack.push(v);
                    pc += skip;
                }
            }
        }
        format!("{pad}n += {nodes}u;\n{code}")
    }
}

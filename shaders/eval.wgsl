// The tape interpreter: a translation of `src/cpu/eval.rs`. It reads only the tape and
// the culling stages (`objects.wgsl`), so any entry point that binds the tape can call it.
// The part after the line `// Per value type.` is written once, over a value type
// `VALUE`, and assembled once per type of `value.wgsl`: the assembler replaces `VALUE`
// with `distance` and with `sample`. The loop over an instruction range,
// `eval_VALUE_range`, is assembled with it from `variants/range_plain.wgsl` or, where
// llvmpipe needs it, `variants/range_unrolled.wgsl`.

// Tape instructions run by this invocation, for the statistics.
var<private> node_evals: u32;

// Whether a prune with parameters at word `w` fires at `p` over the value `top` on the
// stack (`Prune` in `src/compile/prune.rs`): the operand's bounding sphere proves that
// the blend equals `top`.
fn prune_fires(w: u32, p: vec3f, top: f32) -> bool {
    let a = param(w);
    let b = param(w + 1u);
    // The eight lanes (`PruneLane`), read from the two words once.
    let q = array<f32, 8>(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w);
    let c = vec3f(q[PRUNE_CENTER], q[PRUNE_CENTER + 1u], q[PRUNE_CENTER + 2u]);
    let outside = length(p - c) - q[PRUNE_RADIUS];
    return outside > 0.0 && outside * q[PRUNE_INV_STRETCH] > q[PRUNE_SIGN] * top + q[PRUNE_MARGIN];
}

// Per value type.

// Executes the instruction at `*pc` on the stack of `sp` entries and advances `*pc`;
// returns the new `sp`. Past `end` it does nothing.
fn exec_VALUE(pc: ptr<function, u32>, end: u32, p: vec3f, stack: ptr<function, VALUE_stack>, sp: u32) -> u32 {
    if (*pc >= end) {
        return sp;
    }
    let ins = instr(*pc);
    *pc += 1u;
    let op = instr_op(ins);
    if (!HAS_WARPS && op < OP_UNION) {
        node_evals++;
        let q = to_local(p, instr_transform(ins));
        VALUE_leaf(stack, sp, ins, primitive_distance(op, q.xyz, ins.param) * q.w);
        return sp + 1u;
    }
    // A primitive and a warp read the point in their frame, the others none: one
    // transform for all, chosen by data rather than by a branch, which the compiler would
    // split into a copy of the transform for each (where no warp is compiled in, the
    // primitives took theirs above, and this one is left unused).
    let q = to_local(p, select(NO_TRANSFORM, instr_transform(ins), op < OP_UNION || is_warp(op)));
    if (op < OP_UNION) {
        node_evals++;
        VALUE_leaf(stack, sp, ins, primitive_distance(op, q.xyz, ins.param) * q.w);
        return sp + 1u;
    }
    if (HAS_PRUNES && op == OP_PRUNE) {
        if (stage_on(STAGE_PRUNES)) {
            node_evals++;
            if (prune_fires(ins.param, p, VALUE_top(stack, sp))) {
                *pc += instr_skip(ins);
            }
        }
        return sp;
    }
    if (HAS_MODIFIERS && op >= OP_MODIFIERS) {
        node_evals++;
        VALUE_modify(stack, sp, ins, q);
        return sp;
    }
    node_evals++;
    VALUE_blend(stack, sp, ins);
    return sp - 1u;
}

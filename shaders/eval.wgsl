// The tape interpreter: a translation of `src/cpu/eval.rs`. It reads only the tape and
// the culling switch (`objects.wgsl`), so any entry point that binds the tape can call it.
// The part after the line `// Per value type.` is written once, over a value type
// `VALUE`, and assembled once per type of `value.wgsl`: the assembler replaces `VALUE`
// with `distance` and with `sample`.

// Instructions the interpreter loop runs per iteration: 1, 4 or 16. The renderer raises
// it on CPU adapters: llvmpipe, the software driver CI uses, ends every loop of an
// invocation once their iterations add up to 65535, which a long tape reaches within a
// pixel. Elsewhere it stays 1, and the driver drops the unrolled copies.
override UNROLL: u32 = 1u;

// Tape instructions run by this invocation, for the statistics.
var<private> node_evals: u32;

// The distance of primitive instruction `ins` at `p`.
fn leaf_distance(ins: Instr, p: vec3f) -> f32 {
    let q = to_local(p, instr_transform(ins));
    return primitive_distance(instr_op(ins), q.xyz, ins.param) * q.w;
}

// Whether a prune with parameters at word `w` fires at `p` over the value `top` on the
// stack (`Prune` in `src/compile/prune.rs`): the operand's bounding sphere proves that
// the blend equals `top`.
fn prune_fires(w: u32, p: vec3f, top: f32) -> bool {
    let sphere = param(w);
    let rest = param(w + 1u);
    let outside = length(p - sphere.xyz) - sphere.w;
    return outside > 0.0 && outside * rest.x > rest.z * top + rest.y;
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
    if (op < OP_UNION) {
        node_evals++;
        VALUE_leaf(stack, sp, ins, leaf_distance(ins, p));
        return sp + 1u;
    }
    if (HAS_PRUNES && op == OP_PRUNE) {
        if (culling) {
            node_evals++;
            if (prune_fires(ins.param, p, VALUE_top(stack, sp))) {
                *pc += instr_skip(ins);
            }
        }
        return sp;
    }
    node_evals++;
    VALUE_blend(stack, sp, ins);
    return sp - 1u;
}

// Four `exec_VALUE` calls, for the unrolled loop.
fn exec_VALUE4(pc: ptr<function, u32>, end: u32, p: vec3f, stack: ptr<function, VALUE_stack>, sp: u32) -> u32 {
    var s = exec_VALUE(pc, end, p, stack, sp);
    s = exec_VALUE(pc, end, p, stack, s);
    s = exec_VALUE(pc, end, p, stack, s);
    return exec_VALUE(pc, end, p, stack, s);
}

// The value computed by instructions `start..end`.
fn eval_VALUE_range(start: u32, end: u32, p: vec3f) -> VALUE_value {
    var stack: VALUE_stack;
    var sp = 0u;
    var pc = start;
    loop {
        // Calls, not a loop: llvmpipe counts the iterations of every loop.
        if (UNROLL >= 16u && pc + 16u <= end) {
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            continue;
        }
        if (UNROLL >= 4u && pc + 4u <= end) {
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            continue;
        }
        if (pc >= end) {
            break;
        }
        sp = exec_VALUE(&pc, end, p, &stack, sp);
    }
    return VALUE_result(&stack);
}

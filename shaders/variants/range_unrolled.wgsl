// The value computed by instructions `start..end`, `UNROLL` (4 or 16) instructions per
// iteration where that many are left (see `eval.wgsl`, whose `VALUE` this shares). The
// renderer picks it on CPU adapters: llvmpipe, the software driver CI uses, ends every
// loop of an invocation once their iterations add up to 65535, which a long tape reaches
// within a pixel (`src/gpu/llvmpipe.rs`). The copies are calls, not a loop: llvmpipe
// counts the iterations of every loop.

// Four `exec_VALUE` calls.
fn exec_VALUE4(pc: ptr<function, u32>, end: u32, p: vec3f, stack: ptr<function, VALUE_stack>, sp: u32) -> u32 {
    var s = exec_VALUE(pc, end, p, stack, sp);
    s = exec_VALUE(pc, end, p, stack, s);
    s = exec_VALUE(pc, end, p, stack, s);
    return exec_VALUE(pc, end, p, stack, s);
}

fn eval_VALUE_range(start: u32, end: u32, p: vec3f) -> VALUE_value {
    var stack: VALUE_stack;
    var sp = 0u;
    var pc = start;
    loop {
        if (UNROLL >= 16u && pc + 16u <= end) {
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            sp = exec_VALUE4(&pc, end, p, &stack, sp);
            continue;
        }
        if (pc + 4u <= end) {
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

// The value computed by instructions `start..end`, one instruction per iteration (see
// `eval.wgsl`, whose `VALUE` this shares).

fn eval_VALUE_range(start: u32, end: u32, p: vec3f) -> VALUE_value {
    var stack: VALUE_stack;
    var sp = 0u;
    var pc = start;
    loop {
        if (pc >= end) {
            break;
        }
        sp = exec_VALUE(&pc, end, p, &stack, sp);
    }
    return VALUE_result(&stack);
}

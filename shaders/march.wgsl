// The sphere tracer's march: a translation of `Tracer::march` in `src/cpu/march.rs`, step
// for step, with the algorithm of `src/march/mod.rs`: plain steps to the end of the
// point's cone and at least to the next lattice point, over-relaxed steps with their
// fallback, and a contact settled by `refine_step`. All in one loop, so that the
// evaluator has one call site here.

struct March {
    t: f32,
    hit: bool,
    steps: u32,
}

// Sphere-traces from t0 until a hit, the ray leaves [t0, t1], or the step budget runs out.
fn march(o: vec3f, d: vec3f, t0: f32, t1: f32) -> March {
    var omega = config.omega;
    set_lattice(d);
    let lip = 1.0 + ray_lattice_cone;
    var t = t0;
    var t_prev = t0;
    var d_prev = 0.0;
    var steps = 0u;
    var refining = false;
    // Whether the step to this point went past the plain one; whether the step from it
    // must be plain.
    var relaxed = false;
    var plain = false;
    var r = Refine(vec2f(0.0), vec2f(0.0), vec2f(0.0), 0u, KEPT_NONE, 0.0);
    // The point kept before t_prev, with its g, and how many points were kept.
    var before = vec2f(t0, 0.0);
    var kept = 0u;
    set_ray(d, ray_lattice_cone);
    loop {
        if (steps >= config.max_steps) {
            break;
        }
        let tol = hit_tolerance(t);
        // A bound above the tolerance decides this step as the exact value would;
        // settling a contact needs the exact value.
        set_floor(select(tol, NO_FLOOR, refining));
        let dist = eval_distance(o + d * t);
        steps++;
        let tiny = 1e-6 * t;
        if (refining) {
            let settled = refine_step(&r, t, dist, tiny);
            if (settled.hit) {
                return March(settled.depth, true, steps);
            }
            t = refine_next(r, t1);
            continue;
        }
        if (dist == 0.0 && steps == 1u) {
            // The ray starts on a surface, where d and the tolerance are both 0: step off
            // it, without over-relaxation (whose fallback would step back), and see which
            // side the ray is on.
            omega = 1.0;
            t = t + 1e-6 * (1.0 + t);
            continue;
        }
        let g = dist - tol;
        let g_prev = d_prev - hit_tolerance(t_prev);
        if (relaxed && (g < 0.0 || g + g_prev < lip * (t - t_prev))) {
            t = lattice_plain_step(t_prev, g_prev);
            relaxed = false;
            plain = true;
            continue;
        }
        if (g < 0.0) {
            // Starting inside a solid, already on the surface, or asked for the contact
            // alone: the hit is here.
            let inside = dist <= 0.0 && (d_prev <= 0.0 || t <= t_prev);
            if (inside || (dist >= 0.0 && dist <= tiny) || config.refine == 0u) {
                return March(t, true, steps);
            }
            r = refine_start(vec2f(t_prev, d_prev), vec2f(t, dist));
            refining = true;
            t = refine_next(r, t1);
            continue;
        }
        // None is left where the cone clears t1, or no lattice point is. A cell bound's
        // step reaches past the point's cone, to where its ball ends.
        let plain_step = lattice_plain_step(t, max(g, step_reach - tol));
        if (plain_step >= t1) {
            return March(t, false, steps);
        }
        // The first step, and the one after a fallback, are plain.
        var w = 1.0;
        if (!plain && t > t_prev) {
            w = relaxation(omega, (d_prev - dist) / (t - t_prev));
        }
        var to = plain_step;
        if (w > 1.0) {
            to = max(plain_step, min(t + w * g / lip, t1));
        }
        relaxed = to > plain_step;
        plain = false;
        before = vec2f(t_prev, g_prev);
        kept++;
        t_prev = t;
        d_prev = dist;
        t = to;
    }
    // Out of steps while settling: still a hit.
    if (refining) {
        return March(refine_depth(r), true, steps);
    }
    // Else a hit where the line through the last two points' g crosses 0 within the span,
    // at the depth where the line through their d does, where d falls too (else it
    // crosses behind them), else where g's does.
    let gb = d_prev - hit_tolerance(t_prev);
    let contact = t_prev + gb * (t_prev - before.x) / (before.y - gb);
    if (kept < 2u || before.y <= gb || contact > t1) {
        return March(t, false, steps);
    }
    let da = before.y + hit_tolerance(before.x);
    if (da <= d_prev) {
        return March(contact, true, steps);
    }
    return March(min(t_prev + d_prev * (t_prev - before.x) / (da - d_prev), t1), true, steps);
}

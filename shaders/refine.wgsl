// Settling a contact: the first lattice point where the pixel cone touches a surface,
// refined to the surface near it. A translation of `src/march/refine.rs`.

// `Refine`: points a before b and the point of smallest |d| so far, as vec2f(t, d); the
// evaluations left; which end of the bracket the last step replaced (`KEPT_*`); and the
// contact's depth.
struct Refine {
    a: vec2f,
    b: vec2f,
    best: vec2f,
    left: u32,
    kept: u32,
    contact: f32,
}

// From the contact b and the march's point a before it.
fn refine_start(a: vec2f, b: vec2f) -> Refine {
    return Refine(select(b, a, b.y < 0.0), b, b, REFINE_STEPS, KEPT_NONE, b.x);
}

fn bracketed(r: Refine) -> bool {
    return r.a.y > 0.0 && r.b.y < 0.0;
}

// Regula falsi inside a bracket, else the forward secant through a and b, at most to t1
// (a sphere step where they give no slope).
fn refine_next(r: Refine, t1: f32) -> f32 {
    if (bracketed(r)) {
        return r.a.x + r.a.y * (r.b.x - r.a.x) / (r.a.y - r.b.y);
    }
    if (r.a.y > r.b.y && r.b.x > r.a.x) {
        return r.b.x + min(r.b.y * (r.b.x - r.a.x) / (r.a.y - r.b.y), t1 - r.b.x);
    }
    return r.b.x + r.b.y;
}

// The depth of the hit so far: the bracket's estimate where one is open and the point
// of smallest |d| is inside, else that point.
fn refine_depth(r: Refine) -> f32 {
    if (r.best.y < 0.0 && bracketed(r)) {
        return refine_next(r, 3.0e38);
    }
    return r.best.x;
}

// What a refinement step decided (`Settled`): a hit at `depth`, or not yet.
struct Settled {
    hit: bool,
    depth: f32,
}

// Takes the distance d at t, the point `refine_next` gave; `tiny` is the distance that
// counts as on the surface.
fn refine_step(r: ptr<function, Refine>, t: f32, d: f32, tiny: f32) -> Settled {
    if (abs(d) < abs((*r).best.y)) {
        (*r).best = vec2f(t, d);
    }
    if (bracketed(*r)) {
        // Illinois: an end kept twice in a row has its value halved, so that both ends
        // close in on the crossing.
        let side = select(KEPT_B, KEPT_A, d > 0.0);
        if (side == (*r).kept) {
            if (side == KEPT_A) {
                (*r).b.y = (*r).b.y * 0.5;
            } else {
                (*r).a.y = (*r).a.y * 0.5;
            }
        }
        (*r).kept = side;
        if (side == KEPT_A) {
            (*r).a = vec2f(t, d);
        } else {
            (*r).b = vec2f(t, d);
        }
    } else {
        (*r).a = (*r).b;
        (*r).b = vec2f(t, d);
    }
    (*r).left -= 1u;
    if (abs(d) <= tiny || ((*r).left == 0u && bracketed(*r))) {
        return Settled(true, refine_depth(*r));
    }
    if ((*r).left == 0u) {
        return Settled(true, (*r).contact);
    }
    return Settled(false, 0.0);
}

// How far a step goes: the lattice of points where the march looks for hits, the plain
// step to the first lattice point past a point's cone, and the over-relaxation factor of
// a long step. A translation of `src/march/step.rs`.

// The ray's pixel cone and lattice step (`FrameSetup::ray_lattice`): the frame's cone
// times cos^2 of the ray's angle to the view's axis, at least F32_RESOLUTION.
var<private> ray_lattice_cone: f32;
var<private> ray_lattice_step: f32;
fn set_lattice(dir: vec3f) {
    ray_lattice_cone = 0.0;
    ray_lattice_step = config.lattice_step;
    if (config.cone > 0.0) {
        let c = dot(dir, config.forward);
        ray_lattice_cone = max(config.cone * c * c, F32_RESOLUTION);
        ray_lattice_step = log2(1.0 + LATTICE * ray_lattice_cone);
    }
}

// The hit tolerance at distance t (`Lattice::tolerance`).
fn hit_tolerance(t: f32) -> f32 {
    return ray_lattice_cone * t + config.flat;
}

// Lattice point i (`Lattice::at`).
fn lattice_at(i: i32) -> f32 {
    let cone = ray_lattice_cone;
    if (cone > 0.0) {
        return exp2(f32(i) * ray_lattice_step) - config.flat / cone;
    }
    return f32(i) * ray_lattice_step;
}

// The plain step from t, where d less the tolerance is g (`Lattice::plain_step`): to the
// first lattice point after the end of the point's cone.
fn lattice_plain_step(t: f32, g: f32) -> f32 {
    return lattice_next(t + g / (1.0 + ray_lattice_cone));
}

// The first lattice point after t (`Lattice::next`).
fn lattice_next(t: f32) -> f32 {
    let cone = ray_lattice_cone;
    var x = t / ray_lattice_step;
    if (cone > 0.0) {
        x = log2(max(t + config.flat / cone, 1e-30)) / ray_lattice_step;
    }
    // Past LATTICE_RANGE points, where the index after next would leave an i32, and where
    // x is not a number, the point itself.
    if (!(abs(x) < LATTICE_RANGE)) {
        return t;
    }
    let i = i32(floor(x));
    let before = lattice_at(i);
    let after = lattice_at(i + 1);
    if (after <= t) {
        return lattice_at(i + 2);
    }
    return select(after, before, before > t);
}

// The over-relaxation factor of the next step from the slope of d along the ray, at most
// omega (`relaxation`).
fn relaxation(omega: f32, slope: f32) -> f32 {
    let planar = (1.0 - slope) / (1.0 + max(slope, -0.5));
    return clamp(1.0 + RELAX_SAFETY * planar, 1.0, omega);
}

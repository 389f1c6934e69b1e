// How far a step goes: the lattice of points where the march looks for hits, the plain
// step to the first lattice point past a point's cone, and the over-relaxation factor of
// a long step. A translation of `src/march/step.rs`.

// The hit tolerance at distance t (`Lattice::tolerance`).
fn hit_tolerance(t: f32) -> f32 {
    return config.cone * t + config.flat;
}

// Lattice point i (`Lattice::at`).
fn lattice_at(i: i32) -> f32 {
    let cone = config.cone;
    if (cone > 0.0) {
        return exp2(f32(i) * config.lattice_step) - config.flat / cone;
    }
    return f32(i) * config.lattice_step;
}

// The plain step from t, where d less the tolerance is g (`Lattice::plain_step`): to the
// first lattice point after the end of the point's cone.
fn lattice_plain_step(t: f32, g: f32) -> f32 {
    return lattice_next(t + g / (1.0 + config.cone));
}

// The first lattice point after t (`Lattice::next`).
fn lattice_next(t: f32) -> f32 {
    let cone = config.cone;
    var x = t / config.lattice_step;
    if (cone > 0.0) {
        x = log2(max(t + config.flat / cone, 1e-30)) / config.lattice_step;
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

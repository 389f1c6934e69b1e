// Clipping a ray to the bounds it can meet: the scene's sphere, and the spheres of a
// tile's objects, each grown by the hit tolerance. A translation of `src/cpu/clip.rs`.
// An interval vec2f(t0, t1) is empty when t0 > t1.

// The interval where the unit ray is inside the sphere (c, r), the half chord from the
// closest approach h = |oc - b d| as (r - h)(r + h), which does not cancel far away.
fn ray_sphere(o: vec3f, d: vec3f, c: vec3f, r: f32) -> vec2f {
    let oc = o - c;
    let b = dot(oc, d);
    let h = length(oc - d * b);
    let disc = (r - h) * (r + h);
    if (disc < 0.0) {
        return vec2f(1.0, 0.0);
    }
    let s = sqrt(disc);
    return vec2f(-b - s, -b + s);
}

// The radius r of a bounding sphere at c grown by the hit tolerance at its far side from
// o: a ray hits where its pixel cone touches a surface, which may lie that much outside
// the sphere.
fn reach(o: vec3f, c: vec3f, r: f32) -> f32 {
    return r + config.cone * (length(c - o) + r) + config.flat;
}

// The interval of the ray inside the scene's bounds, grown by the hit tolerance, and
// within the distance limit.
fn clip_ray(o: vec3f, d: vec3f) -> vec2f {
    let bounds = tape.header.bounds;
    var t = vec2f(0.0, config.max_distance);
    if (bounds.w < -1.5) {
        return vec2f(1.0, 0.0);
    }
    if (bounds.w >= 0.0) {
        t = ray_sphere(o, d, bounds.xyz, reach(o, bounds.xyz, bounds.w));
        if (t.x > t.y) {
            return t;
        }
    }
    return vec2f(max(t.x, 0.0), min(t.y, config.max_distance));
}

// The interval of `clip_ray`, narrowed to where the ray is inside the bounds of some
// object of the current list.
fn clip_listed(o: vec3f, d: vec3f) -> vec2f {
    let t = clip_ray(o, d);
    var lo = 3.0e38;
    var hi = -3.0e38;
    for (var k = 0u; k < list_count; k++) {
        let sphere = object_sphere(listed_object(k));
        if (sphere.w < 0.0) {
            return t;
        }
        let s = ray_sphere(o, d, sphere.xyz, reach(o, sphere.xyz, sphere.w));
        if (s.x <= s.y) {
            lo = min(lo, s.x);
            hi = max(hi, s.y);
        }
    }
    if (lo > hi) {
        return vec2f(1.0, 0.0);
    }
    // The march starts a little before the first sphere: a shape whose sphere is its own
    // surface would otherwise start on it, rounded to either side.
    return vec2f(max(t.x, lo - 1e-4 * abs(lo)), min(t.y, hi));
}

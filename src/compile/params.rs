//! The parameter blocks of primitives: the layout that `shaders/primitives.wgsl` and
//! `cpu::primitive` read, with derived values (sines, normalised normals) computed once
//! here rather than per sample.

use crate::scene::Primitive;

/// The packed parameters the tape stores for `shape`. The layout per kind is the contract
/// with `shaders/primitives.wgsl`; the length is always a multiple of four, so that each
/// primitive starts on a `vec4`.
pub fn primitive_params(shape: &Primitive) -> Vec<f64> {
    let f = |v: f32| v as f64;
    let mut p = match *shape {
        Primitive::Sphere { radius } => vec![f(radius)],
        Primitive::Box { half_extents: h } => vec![f(h.x), f(h.y), f(h.z)],
        Primitive::RoundBox { half_extents: h, radius } => vec![f(h.x), f(h.y), f(h.z), f(radius)],
        Primitive::BoxFrame { half_extents: h, thickness } => vec![f(h.x), f(h.y), f(h.z), f(thickness)],
        Primitive::Torus { major_radius, minor_radius } => vec![f(major_radius), f(minor_radius)],
        Primitive::CappedTorus { major_radius, minor_radius, half_angle } => {
            let a = f(half_angle);
            vec![f(major_radius), f(minor_radius), a.sin(), a.cos()]
        }
        Primitive::Capsule { a, b, radius } => {
            let (a, ba) = (a.as_dvec3(), b.as_dvec3() - a.as_dvec3());
            let len = ba.length();
            let u = if len > 0.0 { ba / len } else { ba };
            vec![a.x, a.y, a.z, f(radius), u.x, u.y, u.z, len]
        }
        Primitive::VerticalCapsule { half_height, radius } | Primitive::Cylinder { half_height, radius } => {
            vec![f(half_height), f(radius)]
        }
        Primitive::RoundedCylinder { half_height, radius, rounding } => {
            vec![f(half_height), f(radius), f(rounding)]
        }
        Primitive::Ellipsoid { radii: r } => {
            let m = f(r.min_element());
            vec![m / f(r.x), m / f(r.y), m / f(r.z), m]
        }
        Primitive::HexPrism { apothem, half_length } => vec![f(apothem), f(half_length)],
        Primitive::TriPrism { radius, half_length } => vec![f(radius), f(half_length)],
        Primitive::Cone { radius, height } => vec![f(radius), f(height)],
        Primitive::CappedCone { half_height, bottom_radius, top_radius } => {
            vec![f(half_height), f(bottom_radius), f(top_radius)]
        }
        Primitive::Plane { normal, offset } => {
            let n = normal.as_dvec3();
            let len = n.length();
            vec![n.x / len, n.y / len, n.z / len, f(offset)]
        }
    };
    p.resize(p.len().div_ceil(4) * 4, 0.0);
    p
}

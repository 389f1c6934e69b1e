//! Signed distances of every primitive, derived here independently of the crate's
//! formulas: closed forms, 2D polygon distances of cross-sections, and (for the ellipsoid)
//! a numerically solved closest point.

use glam::{DVec3, Vec3};
use sdfmarch::scene::Primitive;

/// A point, as three `f64`.
pub type P3 = [f64; 3];
/// A 2D point.
pub type P2 = [f64; 2];

pub fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn len(a: P3) -> f64 {
    dot(a, a).sqrt()
}
pub fn len2(x: f64, y: f64) -> f64 {
    x.hypot(y)
}
pub fn f(v: f32) -> f64 {
    v as f64
}
pub fn fv(v: Vec3) -> P3 {
    [v.x as f64, v.y as f64, v.z as f64]
}

/// Signed distance to an axis-aligned box of half extents `h` centred on `c`: the distance
/// to the clamped (closest) point outside, minus the distance to the nearest face inside.
pub fn box_ref(p: P3, c: P3, h: P3) -> f64 {
    let q = sub(p, c);
    let inside = (0..3).all(|i| q[i].abs() <= h[i]);
    if inside {
        -(0..3).map(|i| h[i] - q[i].abs()).fold(f64::INFINITY, f64::min)
    } else {
        let cl = [q[0].clamp(-h[0], h[0]), q[1].clamp(-h[1], h[1]), q[2].clamp(-h[2], h[2])];
        len(sub(q, cl))
    }
}

/// Distance from `p` to the segment `ab`.
pub fn segment_dist(p: P3, a: P3, b: P3) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if l2 == 0.0 {
        return len(sub(p, a));
    }
    let t = (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0);
    len(sub(p, [a[0] + ab[0] * t, a[1] + ab[1] * t, a[2] + ab[2] * t]))
}

/// Signed distance to a simple polygon: the nearest edge, negated inside (even-odd rule).
pub fn polygon_sd(p: P2, v: &[P2]) -> f64 {
    let mut best = f64::INFINITY;
    let mut inside = false;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let w = [p[0] - a[0], p[1] - a[1]];
        let ee = e[0] * e[0] + e[1] * e[1];
        let t = if ee > 0.0 { ((w[0] * e[0] + w[1] * e[1]) / ee).clamp(0.0, 1.0) } else { 0.0 };
        best = best.min(len2(w[0] - e[0] * t, w[1] - e[1] * t));
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * e[0] / e[1];
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    if inside { -best } else { best }
}

/// A solid of revolution about y whose meridian section (mirrored about the axis, so that
/// the axis is interior) is `section`: its 3D distance is the 2D distance at `(rho, y)`.
pub fn revolved_sd(p: P3, section: &[P2]) -> f64 {
    polygon_sd([len2(p[0], p[2]), p[1]], section)
}

/// The exact distance to `region x [-half, half]` from the region's 2D distance `d2`.
pub fn extruded_sd(d2: f64, z: f64, half: f64) -> f64 {
    let dz = z.abs() - half;
    d2.max(dz).min(0.0) + len2(d2.max(0.0), dz.max(0.0))
}

/// The twelve square bars of a box frame (outer half extents `h`, bar half-width `e`), as
/// (centre, half extents) boxes.
pub fn frame_bars(h: P3, e: f64) -> Vec<(P3, P3)> {
    let mut bars = Vec::new();
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for su in [-1.0, 1.0] {
            for sv in [-1.0, 1.0] {
                let mut c = [0.0; 3];
                c[u] = su * (h[u] - e);
                c[v] = sv * (h[v] - e);
                let mut half = [e; 3];
                half[axis] = h[axis];
                bars.push((c, half));
            }
        }
    }
    bars
}

/// The closest point of the ellipsoid surface with semi-axes `r` to `p`, found by solving
/// for the Lagrange multiplier `t` in `x_i = r_i^2 p_i / (r_i^2 + t)` by bisection.
pub fn ellipsoid_true_sd(p: P3, r: P3) -> f64 {
    let g = |t: f64| (0..3).map(|i| (r[i] * p[i] / (t + r[i] * r[i])).powi(2)).sum::<f64>() - 1.0;
    let inside = (0..3).map(|i| (p[i] / r[i]).powi(2)).sum::<f64>() < 1.0;
    let rmin2 = r.iter().fold(f64::INFINITY, |a, &b| a.min(b * b));
    let rmax = r.iter().fold(0.0f64, |a, &b| a.max(b));
    // g decreases on (-rmin^2, inf); outside the root is in [0, rmax |p|], inside it is in
    // (-rmin^2, 0].
    let (mut lo, mut hi) = if inside { (-rmin2, 0.0) } else { (0.0, rmax * len(p) + 1.0) };
    for _ in 0..300 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let t = 0.5 * (lo + hi);
    let x = [0, 1, 2].map(|i| r[i] * r[i] * p[i] / (t + r[i] * r[i]));
    let d = len(sub(p, x));
    if inside { -d } else { d }
}

/// The reference signed distance for every primitive, derived here.
pub fn reference(shape: &Primitive, p: P3) -> f64 {
    match *shape {
        Primitive::Sphere { radius } => len(p) - f(radius),
        Primitive::Box { half_extents } => box_ref(p, [0.0; 3], fv(half_extents)),
        Primitive::RoundBox { half_extents, radius } => {
            // Minkowski sum of the inner box and a ball: exact for a convex inner shape.
            let r = f(radius);
            let h = fv(half_extents).map(|v| v - r);
            box_ref(p, [0.0; 3], h) - r
        }
        Primitive::BoxFrame { half_extents, thickness } => frame_bars(fv(half_extents), f(thickness))
            .into_iter()
            .map(|(c, h)| box_ref(p, c, h))
            .fold(f64::INFINITY, f64::min),
        Primitive::Torus { major_radius, minor_radius } => {
            // Distance to the nearest point of the core circle, minus the tube radius.
            let (ra, rho) = (f(major_radius), len2(p[0], p[2]));
            let c = if rho > 0.0 { [ra * p[0] / rho, 0.0, ra * p[2] / rho] } else { [ra, 0.0, 0.0] };
            len(sub(p, c)) - f(minor_radius)
        }
        Primitive::CappedTorus { major_radius, minor_radius, half_angle } => {
            // The core is the arc of radius ra in the xy plane at angles phi in
            // [-half_angle, half_angle] from +y: x = ra sin(phi), y = ra cos(phi). The nearest
            // arc point of the mirrored point (|x|, y, z) is at its clamped angle.
            let ra = f(major_radius);
            let q = [p[0].abs(), p[1], p[2]];
            let phi = q[0].atan2(q[1]).clamp(0.0, f(half_angle));
            len(sub(q, [ra * phi.sin(), ra * phi.cos(), 0.0])) - f(minor_radius)
        }
        Primitive::Capsule { a, b, radius } => segment_dist(p, fv(a), fv(b)) - f(radius),
        Primitive::VerticalCapsule { half_height, radius } => {
            let h = f(half_height);
            segment_dist(p, [0.0, -h, 0.0], [0.0, h, 0.0]) - f(radius)
        }
        Primitive::Cylinder { half_height, radius } => {
            let (h, r) = (f(half_height), f(radius));
            revolved_sd(p, &[[-r, -h], [r, -h], [r, h], [-r, h]])
        }
        Primitive::RoundedCylinder { half_height, radius, rounding } => {
            let (rb, h, r) = (f(rounding), f(half_height), f(radius));
            let (h, r) = (h - rb, r - rb);
            revolved_sd(p, &[[-r, -h], [r, -h], [r, h], [-r, h]]) - rb
        }
        Primitive::Ellipsoid { radii } => ellipsoid_true_sd(p, fv(radii)),
        Primitive::HexPrism { apothem, half_length } => {
            // A regular hexagon with apothem a has circumradius 2a/sqrt(3); its corners are at
            // 0, 60, ... degrees so that one side is flat at y = a.
            let r = f(apothem) * 2.0 / 3f64.sqrt();
            let hex: Vec<P2> = (0..6)
                .map(|k| {
                    let a = std::f64::consts::FRAC_PI_3 * k as f64;
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            extruded_sd(polygon_sd([p[0], p[1]], &hex), p[2], f(half_length))
        }
        Primitive::TriPrism { radius, half_length } => {
            // Equilateral, circumradius r, apex at +y.
            let r = f(radius);
            let s = 3f64.sqrt() / 2.0;
            let tri = [[0.0, r], [-r * s, -r * 0.5], [r * s, -r * 0.5]];
            extruded_sd(polygon_sd([p[0], p[1]], &tri), p[2], f(half_length))
        }
        Primitive::Cone { radius, height } => {
            let (r, h) = (f(radius), f(height));
            revolved_sd(p, &[[0.0, 0.0], [-r, -h], [r, -h]])
        }
        Primitive::CappedCone { half_height, bottom_radius, top_radius } => {
            let (h, r1, r2) = (f(half_height), f(bottom_radius), f(top_radius));
            revolved_sd(p, &[[-r1, -h], [r1, -h], [r2, h], [-r2, h]])
        }
        Primitive::Plane { normal, offset } => {
            let n = fv(normal);
            dot(p, n) / len(n) + f(offset)
        }
        other => unimplemented!("no reference distance for {other:?}"),
    }
}

/// [`reference`] at a `DVec3`.
pub fn reference_at(shape: &Primitive, p: DVec3) -> f64 {
    reference(shape, [p.x, p.y, p.z])
}

//! Every primitive, evaluated through a one-primitive tape in f64, against distances
//! written fresh here: closed forms, 2D polygon distances of cross-sections, and (for the
//! ellipsoid) a numerically solved closest point.

mod common;
use common::Rng;

use glam::{Quat, Vec3};
use sdfmarch::Error;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{distance, v3};
use sdfmarch::scene::{Material, Node, NodeKind, Primitive, PrimitiveKind, Scene, Transform};

// ---------------------------------------------------------------------------------------
// Small deterministic tools.

type P3 = [f64; 3];
type P2 = [f64; 2];

fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn len(a: P3) -> f64 {
    dot(a, a).sqrt()
}
fn len2(x: f64, y: f64) -> f64 {
    x.hypot(y)
}
fn f(v: f32) -> f64 {
    v as f64
}
fn fv(v: Vec3) -> P3 {
    [v.x as f64, v.y as f64, v.z as f64]
}

fn tape_of(shape: Primitive) -> Tape {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let n = scene.add_primitive(shape, m).unwrap();
    scene.add_root(n).unwrap();
    Tape::compile(&scene).unwrap()
}

fn eval(tape: &Tape, p: P3) -> f64 {
    distance::<f64>(tape, v3(p[0], p[1], p[2]))
}

// ---------------------------------------------------------------------------------------
// Reference geometry, derived independently of the crate's formulas.

/// Signed distance to an axis-aligned box of half extents `h` centred on `c`: the distance
/// to the clamped (closest) point outside, minus the distance to the nearest face inside.
fn box_ref(p: P3, c: P3, h: P3) -> f64 {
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
fn segment_dist(p: P3, a: P3, b: P3) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if l2 == 0.0 {
        return len(sub(p, a));
    }
    let t = (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0);
    len(sub(p, [a[0] + ab[0] * t, a[1] + ab[1] * t, a[2] + ab[2] * t]))
}

/// Signed distance to a simple polygon: the nearest edge, negated inside (even-odd rule).
fn polygon_sd(p: P2, v: &[P2]) -> f64 {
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
fn revolved_sd(p: P3, section: &[P2]) -> f64 {
    polygon_sd([len2(p[0], p[2]), p[1]], section)
}

/// The exact distance to `region x [-half, half]` from the region's 2D distance `d2`.
fn extruded_sd(d2: f64, z: f64, half: f64) -> f64 {
    let dz = z.abs() - half;
    d2.max(dz).min(0.0) + len2(d2.max(0.0), dz.max(0.0))
}

/// The twelve square bars of a box frame (outer half extents `h`, bar half-width `e`), as
/// (centre, half extents) boxes.
fn frame_bars(h: P3, e: f64) -> Vec<(P3, P3)> {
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
fn ellipsoid_true_sd(p: P3, r: P3) -> f64 {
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
fn reference(shape: &Primitive, p: P3) -> f64 {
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
    }
}

/// Parameter sets per kind, including the edge cases that validation allows.
fn cases(kind: PrimitiveKind) -> Vec<Primitive> {
    use std::f32::consts::PI;
    let v = Vec3::new;
    match kind {
        PrimitiveKind::Sphere => vec![Primitive::Sphere { radius: 1.25 }, Primitive::Sphere { radius: 0.0 }],
        PrimitiveKind::Box => {
            vec![Primitive::Box { half_extents: v(1.0, 0.5, 0.75) }, Primitive::Box { half_extents: v(0.3, 1.7, 0.0) }]
        }
        PrimitiveKind::RoundBox => vec![
            Primitive::RoundBox { half_extents: v(1.0, 0.5, 0.75), radius: 0.2 },
            Primitive::RoundBox { half_extents: v(0.6, 0.6, 1.1), radius: 0.6 },
        ],
        PrimitiveKind::BoxFrame => vec![
            Primitive::BoxFrame { half_extents: v(1.0, 0.75, 0.5), thickness: 0.1 },
            Primitive::BoxFrame { half_extents: v(0.8, 1.2, 0.6), thickness: 0.35 },
        ],
        PrimitiveKind::Torus => vec![
            Primitive::Torus { major_radius: 1.0, minor_radius: 0.3 },
            Primitive::Torus { major_radius: 0.4, minor_radius: 0.6 },
        ],
        PrimitiveKind::CappedTorus => vec![
            Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.25, half_angle: 1.0 },
            Primitive::CappedTorus { major_radius: 0.8, minor_radius: 0.2, half_angle: 2.5 },
            Primitive::CappedTorus { major_radius: 1.2, minor_radius: 0.1, half_angle: 0.3 },
            Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.3, half_angle: PI },
        ],
        PrimitiveKind::Capsule => vec![
            Primitive::Capsule { a: v(-0.5, -0.25, 0.3), b: v(0.75, 0.5, -0.2), radius: 0.4 },
            Primitive::Capsule { a: v(0.2, 0.1, 0.0), b: v(0.2, 0.1, 0.0), radius: 0.5 },
        ],
        PrimitiveKind::VerticalCapsule => vec![
            Primitive::VerticalCapsule { half_height: 0.75, radius: 0.4 },
            Primitive::VerticalCapsule { half_height: 0.0, radius: 0.5 },
        ],
        PrimitiveKind::Cylinder => vec![
            Primitive::Cylinder { half_height: 0.75, radius: 0.5 },
            Primitive::Cylinder { half_height: 0.2, radius: 1.3 },
        ],
        PrimitiveKind::RoundedCylinder => vec![
            Primitive::RoundedCylinder { half_height: 0.75, radius: 0.5, rounding: 0.1 },
            Primitive::RoundedCylinder { half_height: 0.4, radius: 1.0, rounding: 0.4 },
        ],
        PrimitiveKind::Ellipsoid => {
            vec![Primitive::Ellipsoid { radii: v(1.0, 0.5, 0.75) }, Primitive::Ellipsoid { radii: v(0.3, 1.5, 0.9) }]
        }
        PrimitiveKind::HexPrism => vec![
            Primitive::HexPrism { apothem: 0.6, half_length: 0.4 },
            Primitive::HexPrism { apothem: 0.3, half_length: 1.2 },
        ],
        PrimitiveKind::TriPrism => vec![
            Primitive::TriPrism { radius: 0.8, half_length: 0.4 },
            Primitive::TriPrism { radius: 0.5, half_length: 1.1 },
        ],
        PrimitiveKind::Cone => {
            vec![Primitive::Cone { radius: 0.5, height: 1.2 }, Primitive::Cone { radius: 1.5, height: 0.6 }]
        }
        PrimitiveKind::CappedCone => vec![
            Primitive::CappedCone { half_height: 0.6, bottom_radius: 0.8, top_radius: 0.3 },
            Primitive::CappedCone { half_height: 0.5, bottom_radius: 0.2, top_radius: 0.9 },
            Primitive::CappedCone { half_height: 0.7, bottom_radius: 0.0, top_radius: 0.6 },
            Primitive::CappedCone { half_height: 0.7, bottom_radius: 0.5, top_radius: 0.5 },
        ],
        PrimitiveKind::Plane => vec![
            Primitive::Plane { normal: v(0.0, 1.0, 0.0), offset: 0.5 },
            Primitive::Plane { normal: v(1.0, -2.0, 0.5), offset: -0.3 },
        ],
    }
}

/// Whether the shape encloses any volume (a zero radius or extent leaves a surface only).
fn has_volume(shape: &Primitive) -> bool {
    match *shape {
        Primitive::Sphere { radius } => radius > 0.0,
        Primitive::Box { half_extents } => half_extents.min_element() > 0.0,
        _ => true,
    }
}

/// Random points around a shape: a third spread over a box 1.4 times its bounds, a third
/// closer in, and a third within 0.12 of the bounds radius of the surface (rejection
/// sampled on the reference), so that thin shapes get points on both sides.
fn sample_points(shape: &Primitive, n: usize, rng: &mut Rng) -> Vec<P3> {
    let (c, r) = shape.local_bounds();
    let r = if r.is_finite() { r.max(0.5) } else { 2.0 };
    let c = [c.x, c.y, c.z];
    let mut out: Vec<P3> = (0..2 * n / 3).map(|i| rng.point(c, if i % 2 == 0 { 1.4 * r } else { 0.8 * r })).collect();
    let mut tries = 0;
    while out.len() < n && tries < 1000 * n {
        tries += 1;
        let p = rng.point(c, 1.1 * r);
        if reference(shape, p).abs() < 0.12 * r {
            out.push(p);
        }
    }
    assert_eq!(out.len(), n, "{shape:?}: too few points near the surface");
    out
}

/// f64 agreement of two evaluations of the same distance: a few ulps of the sizes involved
/// (the points and shapes are all within a few units of the origin).
const TOL: f64 = 1e-12;

fn check_kind(kind: PrimitiveKind) {
    let shapes = cases(kind);
    assert!(!shapes.is_empty());
    let mut rng = Rng::new(kind as u64 + 17);
    for shape in shapes {
        assert_eq!(shape.kind(), kind);
        let tape = tape_of(shape);
        let (mut inside, mut outside) = (0, 0);
        for p in sample_points(&shape, 4500, &mut rng) {
            let d = eval(&tape, p);
            let r = reference(&shape, p);
            assert!(d.is_finite(), "{shape:?} at {p:?}: {d}");
            if r < 0.0 {
                inside += 1;
            } else {
                outside += 1;
            }
            let at = || format!("{shape:?} at {p:?}: tape {d}, reference {r}");
            match kind {
                // Bounds. Outside, both are at most the true distance, and at least the true
                // distance over the shape's stated stretch.
                PrimitiveKind::TriPrism | PrimitiveKind::Ellipsoid if r >= 0.0 => {
                    assert!(d >= 0.0 && d <= r + TOL, "{}", at());
                    assert!(r <= d * shape.bound_stretch() + TOL, "{} (stretch {})", at(), shape.bound_stretch());
                }
                // Inside a convex polytope the largest face-plane distance is exact.
                PrimitiveKind::TriPrism => assert!((d - r).abs() <= TOL, "{}", at()),
                // Inside the ellipsoid the estimate is negative, and no deeper than the
                // surface point on the ray from the centre through p (at p / |p / radii|).
                PrimitiveKind::Ellipsoid => {
                    let Primitive::Ellipsoid { radii } = shape else { unreachable!() };
                    let k0 = len([p[0] / f(radii.x), p[1] / f(radii.y), p[2] / f(radii.z)]);
                    let radial = len(p) * (1.0 - 1.0 / k0).abs();
                    assert!(d <= 0.0 && -d <= radial + TOL, "{} (radial {radial})", at());
                }
                _ => {
                    assert!(kind.is_exact() && shape.bound_stretch() == 1.0);
                    assert!((d - r).abs() <= TOL, "{}", at());
                }
            }
        }
        // The local bounding sphere holds every interior point.
        let (c, radius) = shape.local_bounds();
        for p in sample_points(&shape, 1500, &mut rng) {
            if eval(&tape, p) <= 0.0 {
                assert!(len(sub(p, [c.x, c.y, c.z])) <= radius + TOL, "{shape:?}: {p:?} outside its bounds");
            }
        }
        // The samples must exercise both sides of the surface.
        assert!(outside >= 100, "{shape:?}: {outside} outside");
        if has_volume(&shape) {
            assert!(inside >= 100, "{shape:?}: {inside} inside");
        }
    }
}

/// Sphere against `|p| - r`.
#[test]
fn sphere_matches_closed_form() {
    check_kind(PrimitiveKind::Sphere);
}

/// Box against the clamped-closest-point distance (nearest face inside).
#[test]
fn box_matches_closed_form() {
    check_kind(PrimitiveKind::Box);
}

/// Round box against the inner box's clamped-point distance minus the radius.
#[test]
fn round_box_matches_closed_form() {
    check_kind(PrimitiveKind::RoundBox);
}

/// Box frame against the minimum over its twelve bars as boxes.
#[test]
fn box_frame_matches_twelve_bars() {
    check_kind(PrimitiveKind::BoxFrame);
}

/// Torus against the distance to the nearest point of its core circle.
#[test]
fn torus_matches_closed_form() {
    check_kind(PrimitiveKind::Torus);
}

/// Capped torus against the distance to the nearest point of its core arc (clamped angle).
#[test]
fn capped_torus_matches_arc_distance() {
    check_kind(PrimitiveKind::CappedTorus);
}

/// Capsule against the distance to its segment.
#[test]
fn capsule_matches_segment_distance() {
    check_kind(PrimitiveKind::Capsule);
}

/// Vertical capsule against the distance to its y-axis segment.
#[test]
fn vertical_capsule_matches_segment_distance() {
    check_kind(PrimitiveKind::VerticalCapsule);
}

/// Cylinder against the 2D distance to its meridian rectangle.
#[test]
fn cylinder_matches_section_distance() {
    check_kind(PrimitiveKind::Cylinder);
}

/// Rounded cylinder against the inner meridian rectangle's distance minus the rounding.
#[test]
fn rounded_cylinder_matches_section_distance() {
    check_kind(PrimitiveKind::RoundedCylinder);
}

/// Ellipsoid: outside at most the true distance (numerically solved closest point); inside, no deeper than the radial surface point.
#[test]
fn ellipsoid_is_a_bound_of_true_distance() {
    check_kind(PrimitiveKind::Ellipsoid);
}

/// Hex prism against the extruded 2D distance to a regular hexagon.
#[test]
fn hex_prism_matches_extruded_hexagon() {
    check_kind(PrimitiveKind::HexPrism);
}

/// Tri prism: exact inside and at most the true distance outside (extruded 2D triangle).
#[test]
fn tri_prism_is_a_bound_of_true_distance() {
    check_kind(PrimitiveKind::TriPrism);
}

/// Cone against the 2D distance to its meridian triangle.
#[test]
fn cone_matches_section_distance() {
    check_kind(PrimitiveKind::Cone);
}

/// Capped cone against the 2D distance to its meridian trapezoid.
#[test]
fn capped_cone_matches_section_distance() {
    check_kind(PrimitiveKind::CappedCone);
}

/// Plane against `dot(p, n / |n|) + offset`.
#[test]
fn plane_matches_closed_form() {
    check_kind(PrimitiveKind::Plane);
}

/// The case table covers every kind of `PrimitiveKind::ALL` (16, distinct names and opcodes).
#[test]
fn every_kind_has_cases() {
    assert_eq!(PrimitiveKind::ALL.len(), 16);
    let mut names: Vec<&str> = PrimitiveKind::ALL.iter().map(|k| k.name()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 16);
    let codes: Vec<u32> = PrimitiveKind::ALL.iter().map(|&k| k as u32).collect();
    assert_eq!(codes, (0..16).collect::<Vec<u32>>(), "opcodes in order");
    for &kind in PrimitiveKind::ALL {
        assert!(cases(kind).iter().all(|s| s.kind() == kind && s.validate().is_ok()), "{kind:?}");
    }
    let bounds_only: Vec<_> = PrimitiveKind::ALL.iter().filter(|k| !k.is_exact()).copied().collect();
    assert_eq!(bounds_only, [PrimitiveKind::Ellipsoid, PrimitiveKind::TriPrism]);
}

/// Exact primitives (and the tri prism, a max of planes) are 1-Lipschitz: `|d(p) - d(q)| <= |p - q|`.
#[test]
fn exact_primitives_are_lipschitz() {
    let mut rng = Rng::new(99);
    for &kind in PrimitiveKind::ALL {
        if !kind.is_exact() && kind != PrimitiveKind::TriPrism {
            continue;
        }
        for shape in cases(kind) {
            let tape = tape_of(shape);
            for p in sample_points(&shape, 3000, &mut rng) {
                // Steps from 1e-4 to 1 in a random direction.
                let dir = loop {
                    let v = rng.point([0.0; 3], 1.0);
                    let l = len(v);
                    if l > 0.1 && l <= 1.0 {
                        break v.map(|c| c / l);
                    }
                };
                let step = 10f64.powf(rng.range(-4.0, 0.0));
                let q = [p[0] + dir[0] * step, p[1] + dir[1] * step, p[2] + dir[2] * step];
                let (dp, dq) = (eval(&tape, p), eval(&tape, q));
                let dist = len(sub(p, q));
                assert!((dp - dq).abs() <= dist + 1e-12, "{shape:?}: |{dp} - {dq}| > |{p:?} - {q:?}| = {dist}");
            }
        }
    }
}

/// Bound primitives locate their surface exactly along the axes (hand-computed vertex and face points).
#[test]
fn bound_primitives_surface_along_axes() {
    let (rx, ry, rz) = (1.0f32, 0.5f32, 0.75f32);
    let tape = tape_of(Primitive::Ellipsoid { radii: Vec3::new(rx, ry, rz) });
    for (axis, r) in [(0, f(rx)), (1, f(ry)), (2, f(rz))] {
        for s in [-1.0, 1.0] {
            for t in [0.25, 0.5, 1.0, 1.5, 3.0] {
                let mut p = [0.0; 3];
                p[axis] = s * t * r;
                let d = eval(&tape, p);
                // Outside, the vertex is the nearest point; inside, the estimate is negative.
                if t >= 1.0 {
                    assert!((d - (t - 1.0) * r).abs() <= 1e-15, "axis {axis} t {t}: {d}");
                } else {
                    assert!(d < 0.0, "axis {axis} t {t}: {d}");
                }
            }
        }
    }
    assert!(eval(&tape, [0.0; 3]) < 0.0);

    let (r, l) = (0.8f32, 0.4f32);
    let tape = tape_of(Primitive::TriPrism { radius: r, half_length: l });
    let (r, l) = (f(r), f(l));
    // Apex, the middle of the bottom side, a bottom corner, and the end caps.
    let s3 = 3f64.sqrt() / 2.0;
    for p in [[0.0, r, 0.0], [0.0, -r / 2.0, 0.0], [r * s3, -r / 2.0, 0.1], [0.0, 0.0, l], [0.1, 0.1, -l]] {
        assert!(eval(&tape, p).abs() <= 1e-15, "{p:?}: {}", eval(&tape, p));
    }
    // The centre is the inradius r/2 from each side, and l from each cap.
    assert!((eval(&tape, [0.0; 3]) + (r / 2.0).min(l)).abs() <= 1e-15);
    assert!((eval(&tape, [0.0, r + 0.5, 0.0]) - 0.25).abs() <= 1e-15, "above the apex the bound is half the distance");
}

fn invalid_field(result: sdfmarch::Result<sdfmarch::scene::NodeId>) -> (usize, String) {
    match result {
        Err(Error::InvalidNode { node, field, .. }) => (node.index(), field),
        other => panic!("expected an InvalidNode error, got {other:?}"),
    }
}

/// Bad primitive parameters are rejected with `InvalidNode` naming the field (hand-written table).
#[test]
fn validation_names_the_primitive_field() {
    let v = Vec3::new;
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let bad: &[(Primitive, &str)] = &[
        (Primitive::Sphere { radius: -1.0 }, "radius"),
        (Primitive::Sphere { radius: nan }, "radius"),
        (Primitive::Sphere { radius: inf }, "radius"),
        (Primitive::Box { half_extents: v(1.0, -0.5, 1.0) }, "half_extents"),
        (Primitive::Box { half_extents: v(1.0, nan, 1.0) }, "half_extents"),
        (Primitive::RoundBox { half_extents: v(1.0, 1.0, 1.0), radius: -0.1 }, "radius"),
        (Primitive::RoundBox { half_extents: v(1.0, 0.5, 1.0), radius: 0.6 }, "radius"),
        (Primitive::BoxFrame { half_extents: v(1.0, 0.5, 1.0), thickness: 0.6 }, "thickness"),
        (Primitive::BoxFrame { half_extents: v(1.0, 0.5, 1.0), thickness: nan }, "thickness"),
        (Primitive::Torus { major_radius: -1.0, minor_radius: 0.2 }, "major_radius"),
        (Primitive::Torus { major_radius: 1.0, minor_radius: nan }, "minor_radius"),
        (Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.2, half_angle: 3.5 }, "half_angle"),
        (Primitive::CappedTorus { major_radius: 1.0, minor_radius: 0.2, half_angle: -0.1 }, "half_angle"),
        (Primitive::Capsule { a: v(nan, 0.0, 0.0), b: Vec3::ONE, radius: 0.1 }, "a"),
        (Primitive::Capsule { a: Vec3::ZERO, b: v(0.0, inf, 0.0), radius: 0.1 }, "b"),
        (Primitive::Capsule { a: Vec3::ZERO, b: Vec3::ONE, radius: -0.1 }, "radius"),
        (Primitive::VerticalCapsule { half_height: -1.0, radius: 0.1 }, "half_height"),
        (Primitive::Cylinder { half_height: 1.0, radius: -0.1 }, "radius"),
        (Primitive::RoundedCylinder { half_height: 1.0, radius: 0.5, rounding: 0.6 }, "rounding"),
        (Primitive::Ellipsoid { radii: v(1.0, 0.0, 1.0) }, "radii.y"),
        (Primitive::Ellipsoid { radii: v(1.0, 1.0, -2.0) }, "radii.z"),
        (Primitive::HexPrism { apothem: -0.5, half_length: 1.0 }, "apothem"),
        (Primitive::HexPrism { apothem: 0.5, half_length: nan }, "half_length"),
        (Primitive::TriPrism { radius: -0.5, half_length: 1.0 }, "radius"),
        (Primitive::Cone { radius: 0.0, height: 1.0 }, "radius"),
        (Primitive::Cone { radius: 1.0, height: 0.0 }, "height"),
        (Primitive::CappedCone { half_height: 0.0, bottom_radius: 1.0, top_radius: 0.5 }, "half_height"),
        (Primitive::CappedCone { half_height: 1.0, bottom_radius: -1.0, top_radius: 0.5 }, "bottom_radius"),
        (Primitive::CappedCone { half_height: 1.0, bottom_radius: 1.0, top_radius: nan }, "top_radius"),
        (Primitive::Plane { normal: Vec3::ZERO, offset: 0.0 }, "normal"),
        (Primitive::Plane { normal: v(0.0, nan, 0.0), offset: 0.0 }, "normal"),
        (Primitive::Plane { normal: Vec3::Y, offset: inf }, "offset"),
    ];
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let ok = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    for (shape, field) in bad {
        assert_eq!(invalid_field(scene.add_primitive(*shape, m)), (1, field.to_string()), "{shape:?}");
        // The same check guards parameter edits, and leaves the node as it was.
        assert_eq!(invalid_field(scene.set_shape(ok, *shape).map(|_| ok)), (0, field.to_string()), "{shape:?}");
    }
    assert_eq!(scene.nodes().len(), 1, "rejected nodes are not added");
    assert_eq!(scene.nodes()[0].kind, NodeKind::Primitive { shape: Primitive::Sphere { radius: 1.0 }, material: m });
}

/// Bad transforms are rejected naming `transform.*` (zero or NaN quaternion, non-positive scale).
#[test]
fn validation_names_the_transform_field() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
    let shape = Primitive::Sphere { radius: 1.0 };
    let node = |transform| Node { kind: NodeKind::Primitive { shape, material: m }, transform };
    let bad = [
        (Transform { rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), ..Transform::IDENTITY }, "transform.rotation"),
        (Transform { rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), ..Transform::IDENTITY }, "transform.rotation"),
        (Transform::from_scale(0.0), "transform.scale"),
        (Transform::from_scale(-2.0), "transform.scale"),
        (Transform::from_scale(f32::NAN), "transform.scale"),
        (Transform::from_scale(f32::INFINITY), "transform.scale"),
        (Transform::from_translation(Vec3::new(0.0, f32::INFINITY, 0.0)), "transform.translation"),
    ];
    let ok = scene.push(node(Transform::IDENTITY)).unwrap();
    for (t, field) in bad {
        assert_eq!(invalid_field(scene.push(node(t))), (1, field.to_string()), "{t:?}");
        assert_eq!(invalid_field(scene.set_transform(ok, t).map(|_| ok)), (0, field.to_string()), "{t:?}");
    }
    // Any non-zero quaternion length is accepted.
    scene.push(node(Transform::from_rotation(Quat::from_xyzw(0.0, 0.0, 0.0, 3.0)))).unwrap();
    assert_eq!(scene.nodes().len(), 2);
    assert!(scene.nodes()[0].transform.is_identity());
}

/// Bad material fields are rejected with `InvalidMaterial` naming the field.
#[test]
fn validation_names_the_material_field() {
    let mut scene = Scene::new();
    let cases = [
        (Material::new(Vec3::new(1.5, 0.0, 0.0)), "albedo.r"),
        (Material::new(Vec3::new(0.0, f32::NAN, 0.0)), "albedo.g"),
        (Material::new(Vec3::new(0.0, 0.0, -0.1)), "albedo.b"),
        (Material { roughness: 2.0, ..Material::new(Vec3::ONE) }, "roughness"),
        (Material { metalness: -1.0, ..Material::new(Vec3::ONE) }, "metalness"),
    ];
    for (mat, field) in cases {
        match scene.add_material(mat) {
            Err(Error::InvalidMaterial { material, field: got, .. }) => {
                assert_eq!((material.index(), got.as_str()), (0, field));
            }
            other => panic!("{mat:?}: expected InvalidMaterial, got {other:?}"),
        }
    }
    assert!(scene.materials().is_empty());
}

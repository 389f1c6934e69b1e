//! Every primitive, evaluated through a one-primitive tape in f64, against distances
//! written fresh in `common::reference`: closed forms, 2D polygon distances of
//! cross-sections, and (for the ellipsoid) a numerically solved closest point.

use crate::common;
use common::Rng;
use common::reference::{P3, f, len, reference, sub};
use common::scenes::primitive_cases;

use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{distance, v3};
use sdfmarch::scene::{Material, Primitive, PrimitiveKind, Scene};

// ---------------------------------------------------------------------------------------
// The tape under test.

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
    let shapes = primitive_cases(kind);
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
                // Inside the ellipsoid the estimate is at least as deep as the surface's
                // nearest point, and no deeper than the surface point on the ray from the
                // centre through p (at p / |p / radii|).
                PrimitiveKind::Ellipsoid => {
                    let Primitive::Ellipsoid { radii } = shape else { unreachable!() };
                    let k0 = len([p[0] / f(radii.x), p[1] / f(radii.y), p[2] / f(radii.z)]);
                    let radial = len(p) * (1.0 - 1.0 / k0).abs();
                    assert!(d <= r + TOL && -d <= radial + TOL, "{} (radial {radial})", at());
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
        assert!(primitive_cases(kind).iter().all(|s| s.kind() == kind && s.validate().is_ok()), "{kind:?}");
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
        for shape in primitive_cases(kind) {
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

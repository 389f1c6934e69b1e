//! Modifiers at the edges of f32: shells of shells down to the f32 resolution of their
//! coordinates, roundings from none to past the child's size, elongations from none to
//! 1e4, and copies closer than their size.

use glam::{DQuat, DVec3, Vec3};
use sdfmarch::scene::{Blend, Camera, Material, Modifier, Primitive, Scene, Transform};

use super::harness::{assert_closed_form, assert_match_f64, case, render_views};
use crate::common::agree::ROUNDING;
use crate::common::rays::Rays;
use crate::common::settings;
use crate::common::shapes::Shape;

/// A unit sphere's onion of onions, nine deep, each shell a third as thick as the last,
/// from 0.1 down to 1.5e-5 (a hundred units in the last place of an `f32` coordinate
/// there), cut open by a box so that rays meet every shell's rim. No NaN, every texel
/// written (the harness's sanity checks), no holes: every path hits where the f64
/// reference does, to rounding's 0.1% of pixels; and every hit is a contact of its
/// pixel's cone, the f64 field at its depth within the hit tolerance there. Where 512
/// surfaces lie within 0.15 of the sphere, the paths settle a contact on different ones
/// near the shells' rims (0.5% of the pixels here, up to 0.25 apart along the ray, as
/// one refinement's forward secant finds a surface behind the one the cone touched),
/// which the hit band does not bound.
#[test]
fn shells_of_shells_down_to_f32_resolution_have_no_holes() {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.8, 0.5, 0.2))).unwrap();
    let mut top = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
    let mut thickness = 0.1;
    for _ in 0..9 {
        top = scene.add_modifier(Modifier::Onion { thickness }, top).unwrap();
        thickness /= 3.0;
    }
    let cut = scene.add_primitive(Primitive::Box { half_extents: Vec3::splat(1.5) }, m).unwrap();
    scene.set_transform(cut, Transform::from_translation(Vec3::new(1.5, 1.5, 1.5))).unwrap();
    let open = scene.add_blend(Blend::subtraction(), top, cut).unwrap();
    scene.add_root(open).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(2.2, 1.9, 3.0), Vec3::ZERO, 45.0);
    let c = case("shells of shells", &scene, camera, settings(64));
    let v = render_views(&c);
    let rays = Rays::new(&camera, 64, 64);
    for (path, f) in v.approximations() {
        let holes = f.depth.iter().zip(&v.f64.depth).filter(|(a, b)| a.is_finite() != b.is_finite()).count();
        assert!(holes * 1000 <= f.depth.len(), "{path}: {holes} pixels hit where f64 misses, or miss where it hits");
    }
    for (path, f) in v.all() {
        for (k, &depth) in f.depth.iter().enumerate().filter(|(_, d)| d.is_finite()) {
            let (i, j) = (k as u32 % 64, k as u32 / 64);
            let (o, d) = rays.ray(i, j);
            let t = depth as f64;
            let field: f64 = sdfmarch::cpu::distance(&c.tape, o + d * t);
            // The hit tolerance, and the f32 storage of the depth along the ray.
            let allowed = rays.tol(c.settings.epsilon as f64, t, d) + 1e-6 * t;
            assert!(
                field.abs() <= allowed,
                "{path}: pixel ({i}, {j}) at {t}: the field is {field:e}, over {allowed:e}"
            );
        }
    }
}

/// A box rounded by radii from none to ten times its size: each is the closed-form rounded
/// box (three grown boxes and twelve edge capsules), on every path, and the f32 and GPU
/// pictures are the f64 one's to rounding.
#[test]
fn roundings_from_none_to_past_the_size_are_exact() {
    let h = Vec3::new(0.4, 0.25, 0.3);
    for r in [0.0f32, 1e-6, 0.05, 4.0] {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::new(0.3, 0.6, 0.8))).unwrap();
        let block = scene.add_primitive(Primitive::Box { half_extents: h }, m).unwrap();
        let rounded = scene.add_modifier(Modifier::Round { radius: r }, block).unwrap();
        scene.add_root(rounded).unwrap();
        // Far enough back to see the largest whole.
        let eye = Vec3::new(1.2, 1.0, 2.0) * (1.0 + 2.0 * r);
        let camera = Camera::perspective_degrees(eye, Vec3::ZERO, 45.0);
        let c = case(format!("box rounded by {r}"), &scene, camera, settings(64));
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
        let shape = Shape::RoundedBox { c: DVec3::ZERO, q: DQuat::IDENTITY, h: h.as_dvec3(), r: r as f64 };
        for (path, f) in v.all() {
            assert_closed_form(&c, path, f, &[shape]);
        }
    }
}

/// A sphere of radius 0.5 elongated along x by none to 1e4, a capsule up to 2e4 long:
/// the closed-form capsule on every path, and the f32 and GPU pictures the f64 one's to
/// rounding, seen across its middle and, at 1e4, at its far cap, 1e4 units from the
/// modifier's frame's origin, where the moved point is the difference of two numbers
/// that large.
#[test]
fn elongations_from_none_to_1e4_are_exact() {
    for e in [0.0f32, 1e-6, 0.5, 1e4] {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::new(0.5, 0.7, 0.3))).unwrap();
        let ball = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
        let long = scene.add_modifier(Modifier::Elongate { extent: Vec3::new(e, 0.0, 0.0) }, ball).unwrap();
        scene.add_root(long).unwrap();
        let shape = Shape::Capsule { a: DVec3::new(-e as f64, 0.0, 0.0), u: DVec3::X, len: 2.0 * e as f64, r: 0.5 };
        let ends = if e > 1.0 { vec![0.0, e] } else { vec![0.0] };
        for at in ends {
            let target = Vec3::new(at, 0.0, 0.0);
            let camera = Camera::perspective_degrees(target + Vec3::new(1.0, 1.2, 2.5), target, 45.0);
            let c = case(format!("sphere elongated by {e}, seen at x = {at}"), &scene, camera, settings(64));
            let v = render_views(&c);
            assert_match_f64(&c, &v, ROUNDING);
            for (path, f) in v.all() {
                assert_closed_form(&c, path, f, &[shape]);
            }
        }
    }
}

/// Copies closer than the child's size: a 7 x 7 repeat of spheres of radius 0.5, 0.6
/// apart, each moved off its cell's centre by 0.35 and 0.2 (so that each overlaps its
/// neighbours, and the nearest copy is often not the point's own nor the one on its
/// side: four candidates an axis are evaluated), and a polar repeat of sixteen spheres
/// overlapping their neighbours, above it. On every path: the closed-form hits of every
/// copy (a union of spheres), the f32 and GPU pictures the f64 one's to rounding, and no
/// pixel out of steps.
#[test]
fn copies_closer_than_their_size_are_exact() {
    assert_copies_exact(Vec3::ZERO);
}

/// The same copies moved 1e5 and 1e6 units from the origin, the camera following: the
/// renderers draw the tape rebased to the eye, which moves the first step of each chain
/// of steps (`Tape::rebased`), and the pictures are those at the origin.
#[test]
fn copies_far_from_the_origin_are_exact() {
    for offset in [Vec3::new(1e5, 0.0, -1e5), Vec3::new(-1e6, 1e6, 0.0)] {
        assert_copies_exact(offset);
    }
}

/// [`copies_closer_than_their_size_are_exact`]'s scene and checks, every node and the
/// camera moved by `offset`.
fn assert_copies_exact(offset: Vec3) {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::new(0.7, 0.6, 0.3))).unwrap();
    let ball = scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    let off = Vec3::new(0.35, 0.0, 0.2);
    scene.set_transform(ball, Transform::from_translation(off)).unwrap();
    let grid = scene.add_modifier(Modifier::Repeat { spacing: Vec3::splat(0.6), counts: [7, 1, 7] }, ball).unwrap();
    scene.set_transform(grid, Transform::from_translation(offset)).unwrap();
    scene.add_root(grid).unwrap();
    let small = scene.add_primitive(Primitive::Sphere { radius: 0.3 }, m).unwrap();
    scene.set_transform(small, Transform::from_translation(Vec3::new(0.6, 0.0, 0.0))).unwrap();
    let ring = scene.add_modifier(Modifier::Polar { count: 16 }, small).unwrap();
    scene.set_transform(ring, Transform::from_translation(offset + Vec3::new(0.0, 1.2, 0.0))).unwrap();
    scene.add_root(ring).unwrap();
    let o = offset.as_dvec3();
    let mut shapes = Vec::new();
    for i in 0..7 {
        for k in 0..7 {
            let c = DVec3::new(i as f64 - 3.0, 0.0, k as f64 - 3.0) * 0.6f32 as f64 + off.as_dvec3();
            shapes.push(Shape::Sphere { c: o + c, r: 0.5 });
        }
    }
    let ring_at = (offset + Vec3::new(0.0, 1.2, 0.0)).as_dvec3();
    for k in 0..16 {
        let a = std::f64::consts::TAU * k as f64 / 16.0;
        let c = DVec3::new(a.cos(), 0.0, a.sin()) * 0.6f32 as f64;
        shapes.push(Shape::Sphere { c: ring_at + c, r: 0.3f32 as f64 });
    }
    let camera =
        Camera::perspective_degrees(offset + Vec3::new(2.0, 4.5, 5.0), offset + Vec3::new(0.0, 0.3, 0.0), 40.0);
    let c = case(format!("copies closer than their size, at {offset}"), &scene, camera, settings(64));
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    for (path, f) in v.all() {
        assert_closed_form(&c, path, f, &shapes);
        assert_eq!(f.stats.out_of_steps, 0, "{path}: pixels out of steps ({})", f.stats);
    }
}

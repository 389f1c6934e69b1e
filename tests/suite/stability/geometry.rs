//! Geometry at the edges of f32: extreme scales, far from the origin, grazing rays, the
//! camera inside a solid or on a surface, thin and degenerate shapes, coincident surfaces.

use glam::{DQuat, DVec3, Vec3};
use sdfmarch::scene::{Blend, Camera, Material, Primitive, RenderSettings, Scene, Transform};

use super::harness::{
    Case, assert_closed_form, assert_match_f64, at, case, decided_only, expected, hit_band, render_views, scene_of,
    unscaled,
};
use crate::common::agree::{ROUNDING, assert_agree};
use crate::common::rays::Rays;
use crate::common::settings;
use crate::common::shapes::Shape;

/// A sphere, a box and a ground plane, scaled by `s`, as one union whose root is moved by
/// `offset` (transforms compose in f64, so an f32 offset of 1e7 keeps sub-unit detail),
/// with the camera (and `max_distance`) following; and the analytic shapes.
fn framed(s: f32, offset: Vec3) -> (Case, Vec<Shape>) {
    let sphere = (Vec3::new(-0.4, 0.0, 0.0), 0.7);
    let cube = (Vec3::new(0.8, -0.2, -0.5), Vec3::new(0.4, 0.5, 0.3));
    let ground = -0.7;
    let mut scene = Scene::new();
    let mut add = |p: Primitive, t: Transform, albedo: Vec3| {
        let m = scene.add_material(Material::new(albedo)).unwrap();
        let id = scene.add_primitive(p, m).unwrap();
        scene.set_transform(id, t).unwrap();
        id
    };
    let a = add(Primitive::Sphere { radius: sphere.1 * s }, at(sphere.0 * s), Vec3::new(0.8, 0.3, 0.2));
    let b = add(Primitive::Box { half_extents: cube.1 * s }, at(cube.0 * s), Vec3::new(0.2, 0.5, 0.8));
    let g = add(Primitive::Plane { normal: Vec3::Y, offset: -ground * s }, Transform::IDENTITY, Vec3::splat(0.6));
    let ab = scene.add_blend(Blend::union(), a, b).unwrap();
    let all = scene.add_blend(Blend::union(), ab, g).unwrap();
    scene.set_transform(all, at(offset)).unwrap();
    scene.add_root(all).unwrap();
    // Integer offsets, so that the f32 eye is exact at 1e7 too.
    let camera = Camera::perspective_degrees(offset + Vec3::new(1.0, 2.0, 4.0) * s, offset, 45.0);
    let settings = RenderSettings { max_distance: 20.0 * s, ..settings(64) };
    let (o, s) = (offset.as_dvec3(), s as f64);
    let shapes = vec![
        Shape::Sphere { c: o + sphere.0.as_dvec3() * s, r: sphere.1 as f64 * s },
        Shape::Box { c: o + cube.0.as_dvec3() * s, q: DQuat::IDENTITY, h: cube.1.as_dvec3() * s },
        Shape::Plane { n: DVec3::Y, offset: -(o.y + ground as f64 * s) },
    ];
    (case(format!("scale {s:e} at {offset}"), &scene, camera, settings), shapes)
}

/// Objects of size 1e-4 and 1e4 give the size-1 picture (depths scaled): ROUNDING, since
/// every tolerance of the tracer is relative to the pixel footprint, and the closed-form
/// hits hold at every scale. Against f64 at the same scale they agree to the hit band
/// (`harness::hit_band`): there the f32 lattice points, powers of `1 + cone` in f32,
/// round apart from the f64 ones, and a contact left unsettled (0.5% of the pixels, on
/// grazing rays) takes its lattice point's depth. The comparison leaves out the pixels the closed form calls
/// ambiguous (`harness::Expect`): the march's lattice points are powers of `1 + cone`,
/// which the scales are not, so the two lattices are offset by a fraction of a spacing,
/// and a ray that passes a surface within its cone settles its contact up to a spacing
/// apart, or touches at one scale and passes at the other.
#[test]
fn extreme_scales_give_the_same_picture() {
    let (unit, shapes) = framed(1.0, Vec3::ZERO);
    let reference = render_views(&unit);
    let unit_expect = expected(&unit, &shapes);
    assert_closed_form(&unit, "cpu-f64", &reference.f64, &shapes);
    for s in [1e-4f32, 1e4] {
        let (c, shapes) = framed(s, Vec3::ZERO);
        let v = render_views(&c);
        assert_match_f64(&c, &v, hit_band(&c));
        for ((path, a), (_, b)) in v.all().into_iter().zip(reference.all()) {
            let decided = decided_only(&unscaled(a, s as f64), b, &unit_expect);
            assert_agree(&format!("{} [{path} vs scale 1]", c.name), &decided, b, ROUNDING);
            assert_closed_form(&c, path, a, &shapes);
        }
    }
}

/// The scene moved 1e5 and 1e7 units from the origin, the camera following, gives the
/// picture at the origin (ROUNDING) and the closed-form hits.
#[test]
fn far_from_the_origin_gives_the_same_picture() {
    let (home, _) = framed(1.0, Vec3::ZERO);
    let reference = render_views(&home);
    for offset in [Vec3::new(1e5, 0.0, -1e5), Vec3::new(1e7, 1e7, 0.0), Vec3::new(-1e7, 0.0, 1e7)] {
        let (c, shapes) = framed(1.0, offset);
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
        for ((path, a), (_, b)) in v.all().into_iter().zip(reference.all()) {
            assert_agree(&format!("{} [{path} vs at the origin]", c.name), a, b, ROUNDING);
            assert_closed_form(&c, path, a, &shapes);
        }
    }
}

/// A sphere seen from far away through a narrow view (issue 17): its silhouette in closed
/// form on every path. The clips to bounding spheres computed `b^2 - (|oc|^2 - r^2)`, which
/// cancels in f32 once `|oc|` is large against `r`; they must not.
#[test]
fn distant_objects_keep_their_silhouettes() {
    for (radius, distance, fov) in [(10.0f32, 1e5f32, 0.02f32), (1.0, 1100.0, 0.15)] {
        let scene = scene_of(&[(Primitive::Sphere { radius }, Transform::IDENTITY)]);
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, distance), Vec3::ZERO, fov);
        let s = RenderSettings { max_distance: 2.0 * distance, ..settings(64) };
        let c = case(format!("r {radius} from {distance}"), &scene, camera, s);
        let shapes = [Shape::Sphere { c: DVec3::ZERO, r: radius as f64 }];
        for (path, f) in render_views(&c).all() {
            assert_closed_form(&c, path, f, &shapes);
        }
    }
}

/// Rays parallel to a ground plane and to a box's top and side faces, running in their
/// planes (odd image sizes put the centre row and column exactly on them): ROUNDING
/// against f64, and the closed-form hits.
#[test]
fn grazing_rays_are_stable() {
    let scene = scene_of(&[
        (Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, Transform::IDENTITY),
        (Primitive::Box { half_extents: Vec3::new(1.0, 0.5, 1.0) }, at(Vec3::new(0.0, 0.5, 0.0))),
    ]);
    let shapes = [
        Shape::Plane { n: DVec3::Y, offset: 0.0 },
        Shape::Box { c: DVec3::new(0.0, 0.5, 0.0), q: DQuat::IDENTITY, h: DVec3::new(1.0, 0.5, 1.0) },
    ];
    // The eye at the height of the top face and on the plane of the side face x = 1.
    let camera = Camera::perspective_degrees(Vec3::new(1.0, 1.0, 6.0), Vec3::new(1.0, 1.0, 0.0), 50.0);
    let c = case("grazing", &scene, camera, settings(49));
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    for (path, f) in v.all() {
        assert_closed_form(&c, path, f, &shapes);
    }
}

/// The camera inside a sphere and inside a box: every ray starts in the solid, so every
/// pixel has depth exactly 0 on every path (the first distance is negative), with
/// finite shading.
#[test]
fn camera_inside_a_solid_sees_depth_zero() {
    for (name, shape) in [
        ("inside a sphere", Primitive::Sphere { radius: 2.0 }),
        ("inside a box", Primitive::Box { half_extents: Vec3::new(2.0, 1.0, 1.5) }),
    ] {
        let scene = scene_of(&[(shape, Transform::IDENTITY)]);
        let camera = Camera::perspective_degrees(Vec3::new(0.3, 0.2, 0.1), Vec3::new(1.0, 0.0, 0.0), 60.0);
        let c = case(name, &scene, camera, settings(32));
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
        for (path, f) in v.all() {
            assert!(f.depth.iter().all(|&d| d == 0.0), "{name} [{path}]: a pixel's depth is not 0");
        }
    }
}

/// The eye exactly on a ground plane, looking slightly down, with a sphere ahead and
/// above. Closed form: a ray going down enters the solid at once (depth 0, within the
/// tolerance of the first step); a ray going up leaves the surface and sees the sphere or
/// nothing.
#[test]
fn camera_on_a_surface_sees_past_it() {
    let scene = scene_of(&[
        (Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, Transform::IDENTITY),
        (Primitive::Sphere { radius: 0.6 }, at(Vec3::new(0.0, 0.9, 0.0))),
    ]);
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 4.0), Vec3::new(0.0, -0.3, 0.0), 50.0);
    let c = case("on a surface", &scene, camera, settings(48));
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    let sphere = Shape::Sphere { c: DVec3::new(0.0, 0.9, 0.0), r: 0.6 };
    let s = &c.settings;
    let rays = Rays::new(&c.camera, s.width, s.height);
    for (path, f) in v.all() {
        for j in 0..s.height {
            for i in 0..s.width {
                let (o, d) = rays.ray(i, j);
                let tol = |t: f64| rays.tol(s.epsilon as f64, t, d);
                let ambiguous = |t: f64| 2.0 * tol(t);
                let depth = f.depth[(j * s.width + i) as usize] as f64;
                let what = format!("on a surface [{path}]: pixel ({i}, {j})");
                if d.y < -1e-3 {
                    assert!(depth <= tol(1e-3), "{what} goes down, but its depth is {depth}");
                } else if d.y > 1e-3 {
                    match sphere.hit(o, d) {
                        Some((t, n)) => {
                            let bound = tol(t) / -n.dot(d) + 2e-5 * t;
                            assert!((t - depth).abs() <= bound, "{what}: depth {depth}, the sphere is at {t}");
                        }
                        None if sphere.min_clearance(o, d, s.max_distance as f64, &ambiguous) > 0.0 => {
                            assert_eq!(depth, f64::INFINITY, "{what} should miss");
                        }
                        None => {}
                    }
                }
            }
        }
    }
}

/// A slab of thickness 1e-5 (the scene is 2 across) at default settings: over-relaxed
/// steps must not tunnel through it. The closed-form slab hits, and ROUNDING against f64.
#[test]
fn thin_slab_is_not_tunnelled() {
    let h = DVec3::new(1.0, 0.5e-5, 1.0);
    let scene = scene_of(&[(Primitive::Box { half_extents: h.as_vec3() }, Transform::IDENTITY)]);
    let shapes = [Shape::Box { c: DVec3::ZERO, q: DQuat::IDENTITY, h }];
    for (name, eye) in [("thin slab", Vec3::new(0.5, 1.5, 3.0)), ("thin slab, oblique", Vec3::new(0.4, 0.25, 3.5))] {
        let c = case(name, &scene, Camera::perspective_degrees(eye, Vec3::ZERO, 45.0), settings(64));
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
        for (path, f) in v.all() {
            assert_closed_form(&c, path, f, &shapes);
        }
    }
}

/// A zero-radius sphere, a zero-size box and a zero-height cylinder (a disc) beside a
/// sphere, over an infinite plane, in one union: the closed-form hits (the point-like
/// shapes only make the pixels near them ambiguous), and ROUNDING against f64.
#[test]
fn degenerate_primitives_are_stable() {
    let scene = scene_of(&[
        (Primitive::Sphere { radius: 0.5 }, Transform::IDENTITY),
        (Primitive::Sphere { radius: 0.0 }, at(Vec3::new(0.9, 0.3, 0.0))),
        (Primitive::Box { half_extents: Vec3::ZERO }, at(Vec3::new(-0.9, 0.3, 0.0))),
        (Primitive::Cylinder { half_height: 0.0, radius: 0.4 }, at(Vec3::new(0.2, 0.8, -0.6))),
        (Primitive::Plane { normal: Vec3::Y, offset: 0.6 }, Transform::IDENTITY),
    ]);
    let shapes = [
        Shape::Sphere { c: DVec3::ZERO, r: 0.5 },
        Shape::Sphere { c: DVec3::new(0.9, 0.3, 0.0), r: 0.0 },
        Shape::Box { c: DVec3::new(-0.9, 0.3, 0.0), q: DQuat::IDENTITY, h: DVec3::ZERO },
        Shape::Disc { c: DVec3::new(0.2, 0.8, -0.6), r: 0.4 },
        Shape::Plane { n: DVec3::Y, offset: 0.6 },
    ];
    let camera = Camera::perspective_degrees(Vec3::new(0.5, 2.0, 3.0), Vec3::new(0.0, 0.1, 0.0), 50.0);
    let c = Case {
        settings: RenderSettings { max_distance: 12.0, ..settings(64) },
        ..case("degenerate", &scene, camera, settings(64))
    };
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    for (path, f) in v.all() {
        assert_closed_form(&c, path, f, &shapes);
    }
}

/// Two coincident spheres in a union, of one material and of two: on every path, the
/// picture is bit-identical to the first sphere alone (`min(a, a) = a`, and ties keep
/// `a`'s material), so the surface cannot sparkle.
#[test]
fn coincident_surfaces_do_not_sparkle() {
    let camera = Camera::perspective_degrees(Vec3::new(0.4, 1.0, 3.0), Vec3::ZERO, 45.0);
    let mut one = Scene::new();
    let red = one.add_material(Material::new(Vec3::new(0.8, 0.2, 0.2))).unwrap();
    let blue = one.add_material(Material::new(Vec3::new(0.2, 0.3, 0.9))).unwrap();
    let mut two = [one.clone(), one.clone()];
    let a = one.add_primitive(Primitive::Sphere { radius: 0.8 }, red).unwrap();
    one.add_root(a).unwrap();
    let alone = render_views(&case("alone", &one, camera, settings(48)));
    for (scene, second) in two.iter_mut().zip([red, blue]) {
        let a = scene.add_primitive(Primitive::Sphere { radius: 0.8 }, red).unwrap();
        let b = scene.add_primitive(Primitive::Sphere { radius: 0.8 }, second).unwrap();
        let u = scene.add_blend(Blend::union(), a, b).unwrap();
        scene.add_root(u).unwrap();
        let name = format!("coincident, second material {}", second.index());
        let v = render_views(&case(&name, scene, camera, settings(48)));
        for ((path, f), (_, g)) in v.all().into_iter().zip(alone.all()) {
            assert_eq!(f.color, g.color, "{name} [{path}]: colour differs from one sphere");
            let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&f.depth), bits(&g.depth), "{name} [{path}]: depth differs from one sphere");
        }
    }
}

/// A sphere minus itself, hard and smooth, is empty: every pixel is the background.
#[test]
fn shape_minus_itself_is_empty() {
    let camera = Camera::perspective_degrees(Vec3::new(0.4, 1.0, 3.0), Vec3::ZERO, 45.0);
    for blend in [Blend::subtraction(), Blend::smooth_subtraction(0.1)] {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::new(0.8, 0.2, 0.2))).unwrap();
        let a = s.add_primitive(Primitive::Sphere { radius: 0.8 }, m).unwrap();
        let b = s.add_primitive(Primitive::Sphere { radius: 0.8 }, m).unwrap();
        let u = s.add_blend(blend, a, b).unwrap();
        s.add_root(u).unwrap();
        let name = format!("sphere {} itself", blend.op.name());
        let v = render_views(&case(&name, &s, camera, settings(48)));
        for (path, f) in v.all() {
            let hits = f.depth.iter().filter(|d| d.is_finite()).count();
            assert_eq!(hits, 0, "{name} [{path}]: {hits} pixels hit");
        }
    }
}

/// Telephoto views (issue 17): a sphere filling a view whose pixels subtend 4.3e-7 rad,
/// from 5e4 away, and one seen with epsilon 1e-7. The hit tolerance then falls below
/// what `f32` resolves at that distance, and the march must keep it resolvable: the
/// hits in closed form on every path.
#[test]
fn telephoto_views_keep_their_hits() {
    let scene = scene_of(&[(Primitive::Sphere { radius: 1.0 }, Transform::IDENTITY)]);
    let fov = (4.3e-7f64 * 64.0).to_degrees() as f32;
    for (distance, fov, epsilon) in [(5e4f32, fov, 1.0f32), (20.0, 8.0, 1e-7)] {
        let camera = Camera::perspective_degrees(Vec3::new(0.3, 0.2, distance), Vec3::ZERO, fov);
        let s = RenderSettings { max_distance: 2.0 * distance, epsilon, ..settings(64) };
        let c = case(format!("telephoto from {distance}, epsilon {epsilon}"), &scene, camera, s);
        let shapes = [Shape::Sphere { c: DVec3::ZERO, r: 1.0 }];
        for (path, f) in render_views(&c).all() {
            assert_closed_form(&c, path, f, &shapes);
        }
    }
}

/// Orthographic views a ten-thousandth and a hundred-millionth of a unit tall, from 41
/// away: a pixel's hit tolerance is then far below what `f32` resolves there, and the
/// march must keep it resolvable (`docs/march.md`: at least `4 * 2^-24` of the farthest a
/// contact lies along its ray or from the origin). Every pixel hits the sphere in closed form on every
/// path, none out of steps. Without that floor, 384 of the 1024 pixels of the first view
/// ran out of steps and missed, whatever `max_steps`, and the second view hit nothing.
#[test]
fn tiny_orthographic_views_keep_their_hits() {
    let scene = scene_of(&[(Primitive::Sphere { radius: 1.0 }, Transform::IDENTITY)]);
    for height in [1e-4f32, 1e-8] {
        let camera = Camera::orthographic(Vec3::new(0.0, 10.0, 40.0), Vec3::ZERO, height);
        let c = case(format!("orthographic, {height:e} tall"), &scene, camera, settings(32));
        let shapes = [Shape::Sphere { c: DVec3::ZERO, r: 1.0 }];
        for (path, f) in render_views(&c).all() {
            assert_closed_form(&c, path, f, &shapes);
            assert_eq!(f.stats.out_of_steps, 0, "{} [{path}]: rays out of steps", c.name);
        }
    }
}

/// A far grazing view of a ground plane (issue 17): from a tenth of a unit above it,
/// looking level, rays cross the plane at down to 1/1000 of a radian, and their steps
/// shrink with their height, so hundreds run out of `max_steps` first. Those extrapolate
/// their contact from their last two steps, which over a plane is the contact: the
/// closed-form hits and misses on every path.
#[test]
fn grazing_views_of_a_plane_hit_where_it_is() {
    let scene = scene_of(&[(Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, Transform::IDENTITY)]);
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.1, 0.0), Vec3::new(0.0, 0.1, -1.0), 4.0);
    let c = case("a grazing view of a plane", &scene, camera, settings(48));
    let shapes = [Shape::Plane { n: DVec3::Y, offset: 0.0 }];
    for (path, f) in render_views(&c).all() {
        let what = format!("{} [{path}]", c.name);
        assert!(f.stats.out_of_steps > 200, "{what}: only {} rays ran out of steps", f.stats.out_of_steps);
        assert_closed_form(&c, path, f, &shapes);
    }
}

/// A view a hundredth of a unit over a plane, tilted up so that every ray rises, with a
/// hit tolerance of three pixels: the lowest rows rise more slowly than their cones
/// widen, so each cone's edge reaches the plane at a contact that the ray's steps,
/// shrinking towards it, run out of `max_steps` before. Such a ray's `d` rises while its
/// `g` falls: extrapolating its depth along `d` put the surface behind the eye (at
/// -2.5), where the line through `g` puts the contact in front. Every depth on every
/// path lies ahead of the eye (`assert_sane`), and the closed form holds where it decides.
#[test]
fn rays_rising_from_a_plane_within_their_cones_end_in_front_of_the_eye() {
    let scene = scene_of(&[(Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, Transform::IDENTITY)]);
    let up = 2.1f32.to_radians().tan();
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.01, 0.0), Vec3::new(0.0, 0.01 + up, -1.0), 4.0);
    let c = case("a view rising over a plane", &scene, camera, RenderSettings { epsilon: 3.0, ..settings(48) });
    let shapes = [Shape::Plane { n: DVec3::Y, offset: 0.0 }];
    for (path, f) in render_views(&c).all() {
        let what = format!("{} [{path}]", c.name);
        assert!(f.stats.out_of_steps > 0, "{what}: no ray ran out of steps");
        assert_closed_form(&c, path, f, &shapes);
    }
}

/// A plane whose own frame is far away (issue 31): normal +y, offset `T`, under a
/// translation `[0, T, 0]`, is the plane y = 0 for every `T`, and the eye at (0, 1, 6) is
/// near the world origin, so no rebase folds it. The compile folds the plane's frame in
/// f64: the closed-form hits on every path at T = 1e5, 1e7 and 1e9.
#[test]
fn planes_whose_frame_is_far_away_stay_put() {
    for t in [0f32, 1e5, 1e7, 1e9] {
        let plane = Primitive::Plane { normal: Vec3::Y, offset: t };
        let scene = scene_of(&[(plane, at(Vec3::new(0.0, t, 0.0)))]);
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 6.0), Vec3::ZERO, 50.0);
        let c = case(format!("a plane framed {t:e} away"), &scene, camera, settings(64));
        let shapes = [Shape::Plane { n: DVec3::Y, offset: 0.0 }];
        for (path, f) in render_views(&c).all() {
            assert_closed_form(&c, path, f, &shapes);
        }
    }
}

/// Shapes whose f32 formulas could leave f32's range (issue 31): ellipsoids 1e-20 and
/// 2e-38 thick (`1 / r^2` overflows), seen face-on, and a capsule 2e19 long (its squared
/// length overflows), seen from near one end. The closed-form hits on every path: a disc
/// for the ellipsoids (their faces are within 1e-20 of it) and the capsule's own.
#[test]
fn thin_ellipsoids_and_long_capsules_keep_their_hits() {
    let above = Camera::perspective_degrees(Vec3::new(0.3, 4.0, 0.2), Vec3::ZERO, 40.0);
    let disc = Shape::Disc { c: DVec3::ZERO, r: 1.0 };
    let mut cases = vec![];
    for thickness in [1e-20f32, 2e-38] {
        let shape = Primitive::Ellipsoid { radii: Vec3::new(1.0, thickness, 1.0) };
        cases.push((format!("an ellipsoid {thickness:e} thick"), shape, above, disc));
    }
    let long = Primitive::Capsule { a: Vec3::ZERO, b: Vec3::new(2e19, 0.0, 0.0), radius: 1.0 };
    let beside = Camera::perspective_degrees(Vec3::new(-2.0, 1.5, 6.0), Vec3::new(1.0, 0.0, 0.0), 50.0);
    cases.push((
        "a capsule 2e19 long".into(),
        long,
        beside,
        Shape::Capsule { a: DVec3::ZERO, u: DVec3::X, len: 2e19, r: 1.0 },
    ));
    for (name, shape, camera, oracle) in cases {
        let c = case(name, &scene_of(&[(shape, Transform::IDENTITY)]), camera, settings(64));
        for (path, f) in render_views(&c).all() {
            let what = format!("{} [{path}]", c.name);
            // The shape fills more than an eighth of the view: hundreds of hits checked.
            assert!(f.stats.hits > 64 * 64 / 8, "{what}: only {} hits", f.stats.hits);
            assert_closed_form(&c, path, f, &[oracle]);
        }
    }
}

/// Fields of view near 180° (issue 31): a unit sphere seen from (0, 1, 5) through 179.9°
/// at 32x32 and 179.7° at 64x64, where a pixel at the view's centre spans tens of units
/// per unit distance and one at its edge a millionth of that. Each ray's tolerance is
/// its own pixel's size: the closed-form hits and misses on every path (no pixel's ray
/// comes near the sphere, 11° wide in a view of 180°).
#[test]
fn fields_of_view_near_180_degrees_keep_to_the_closed_form() {
    let scene = scene_of(&[(Primitive::Sphere { radius: 1.0 }, Transform::IDENTITY)]);
    for (fov, size) in [(179.9f32, 32u32), (179.7, 64)] {
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 5.0), Vec3::ZERO, fov);
        let c = case(format!("fov {fov}° at {size}x{size}"), &scene, camera, settings(size));
        let shapes = [Shape::Sphere { c: DVec3::ZERO, r: 1.0 }];
        for (path, f) in render_views(&c).all() {
            assert_closed_form(&c, path, f, &shapes);
        }
    }
}

/// A grazing view whose rays run out of steps (issue 31): the plane y = 0 from (0, 1, 0),
/// looking at (0, 0, -1000) through 1°, so that the lower rows cross the plane 100 to 1e4
/// away at slopes down to 1e-4, and the upper ones never. A ray out of steps extrapolates
/// its depth from its last two steps, and over a plane that is the surface: the
/// closed-form depth on every crossing pixel within the extrapolation's arithmetic, not
/// within the tolerance over the incidence cosine that `assert_closed_form` allows a
/// contact; the others miss. In f64, 1e-6. In f32 the line's slope comes from two
/// distances rounded to 6e-8 of the eye's height and about 1e-3 apart at the last steps,
/// good to 1e-4 of itself, which the line carries over up to a few times the span between
/// them: 3e-4.
#[test]
fn rays_out_of_steps_over_a_plane_settle_on_it() {
    let scene = scene_of(&[(Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, Transform::IDENTITY)]);
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, -1000.0), 1.0);
    let s = RenderSettings { max_distance: 1e4, ..settings(32) };
    let c = case("a plane grazed through 1°", &scene, camera, s);
    let plane = Shape::Plane { n: DVec3::Y, offset: 0.0 };
    let rays = Rays::new(&c.camera, 32, 32);
    for (path, f) in render_views(&c).all() {
        let what = format!("{} [{path}]", c.name);
        assert_eq!(f.stats.out_of_steps, 32 * 32, "{what}: every ray runs out of steps");
        let slack = if path == "cpu-f64" { 1e-6 } else { 3e-4 };
        for j in 0..32 {
            for i in 0..32 {
                let (o, d) = rays.ray(i, j);
                let depth = f.depth[(j * 32 + i) as usize] as f64;
                match plane.hit(o, d) {
                    Some((t, _)) => {
                        let what = format!("{what}: pixel ({i}, {j}) has depth {depth}, the plane is at {t}");
                        assert!((depth - t).abs() <= slack * t, "{what}");
                    }
                    None => assert_eq!(depth, f64::INFINITY, "{what}: pixel ({i}, {j}) should miss"),
                }
            }
        }
    }
}

//! Shading against a closed form: every tracer's colour, pixel by pixel, against the
//! lighting model of `docs/architecture.md` ("Conventions", Shading), evaluated here in f64
//! on analytic geometry: rays from the conventions (`common::rays`), hits and normals
//! from ray-sphere and ray-plane intersections, the soft shadow from its definition,
//! minimised along the shadow ray over the analytic distance, and the sRGB transfer from
//! its formula. Nothing here calls the crate's shading, rays or normals.
//!
//! Which pixels are decided. A pixel is left out where its ray passes within twice its hit
//! tolerance of a silhouette or of a surface before its hit (the march may stop on either),
//! and where a light's shadow there is a penumbra: the march estimates the least
//! `hardness * d / t` from its steps, at least `sqrt(3) / 2` times the continuous least
//! (`docs/architecture.md`, Soft shadows), so it agrees with it only where that is past
//! `2 / sqrt(3)` (lit: `S = 1` on every path; [`LIT`]) or where the shadow ray meets a
//! surface (shadowed: `S <= smoothstep(0.01)`, 3e-4). Each case asserts that most pixels
//! are decided and that some are shadowed. A penumbra is held to the continuous one
//! apart, on a scene made for it ([`penumbra`]).
//!
//! Tolerance: one 8-bit step in each channel. The tracers' arithmetic moves a colour by
//! about 1e-6 (f32) and its normal by the taps' rounding, `eps32 |p| / h`, 1e-5 rad here,
//! far under a step, but a value within that of a rounding boundary lands on either side
//! of it; a shadowed light leaves at most 3e-4 of itself (0.1 of a step at the darkest).

mod common;

use common::gpu::shared;
use common::rays::Rays;
use common::shapes::Shape;
use glam::{DVec3, Vec3};
use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::render;
use sdfmarch::gpu::{KernelKind, Pass};
use sdfmarch::scene::{Blend, Camera, DirectionalLight, Lighting, Material, RenderSettings, Scene, Transform};

/// A shape of the scene with its material, in f64.
struct Body {
    shape: Shape,
    albedo: DVec3,
    roughness: f64,
    metalness: f64,
}

/// A red sphere and a small gold one, smoothly united (k = 0.05, farther apart than the
/// blend reaches, 4k, so each keeps its own surface and material), over a grey ground
/// plane: the crate's scene and its analytic twin.
fn scene() -> (Scene, Vec<Body>) {
    let mut scene = Scene::new();
    let mut bodies = Vec::new();
    let mut material = |scene: &mut Scene, albedo: Vec3, roughness: f32, metalness: f32, shape: Shape| {
        bodies.push(Body {
            shape,
            albedo: albedo.as_dvec3(),
            roughness: roughness as f64,
            metalness: metalness as f64,
        });
        scene.add_material(Material { albedo, roughness, metalness }).unwrap()
    };
    let (red_at, gold_at) = (Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.7, 0.5, 0.6));
    let red = material(&mut scene, Vec3::new(0.8, 0.3, 0.2), 0.35, 0.0, Shape::Sphere { c: red_at.as_dvec3(), r: 1.0 });
    let gold =
        material(&mut scene, Vec3::new(0.9, 0.75, 0.4), 0.3, 1.0, Shape::Sphere { c: gold_at.as_dvec3(), r: 0.5 });
    let grey = material(&mut scene, Vec3::new(0.5, 0.5, 0.45), 0.9, 0.0, Shape::Plane { n: DVec3::Y, offset: 0.0 });
    let a = scene.add_primitive(sdfmarch::scene::Primitive::Sphere { radius: 1.0 }, red).unwrap();
    scene.set_transform(a, Transform::from_translation(red_at)).unwrap();
    let b = scene.add_primitive(sdfmarch::scene::Primitive::Sphere { radius: 0.5 }, gold).unwrap();
    scene.set_transform(b, Transform::from_translation(gold_at)).unwrap();
    let spheres = scene.add_blend(Blend::smooth_union(0.05), a, b).unwrap();
    let ground = scene.add_primitive(sdfmarch::scene::Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, grey).unwrap();
    scene.add_root(spheres).unwrap();
    scene.add_root(ground).unwrap();
    (scene, bodies)
}

/// One light, then a second from the other side, both casting shadows.
fn lightings() -> [Lighting; 2] {
    let key =
        DirectionalLight { direction: Vec3::new(0.6, 0.8, 0.4), color: Vec3::new(1.3, 1.25, 1.15), shadows: true };
    let fill =
        DirectionalLight { direction: Vec3::new(-0.7, 0.5, 0.3), color: Vec3::new(0.4, 0.45, 0.6), shadows: true };
    let one = Lighting { lights: vec![key], ..Lighting::default() };
    [one.clone(), Lighting { lights: vec![key, fill], ..one }]
}

fn camera() -> Camera {
    Camera::perspective_degrees(Vec3::new(0.8, 3.0, 4.5), Vec3::new(0.5, 0.6, 0.0), 45.0)
}

const SIZE: u32 = 64;

/// The sRGB code of a linear value, from the transfer function's formula.
fn srgb(linear: f64) -> f64 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5).floor()
}

/// The signed distance of the scene at `p`.
fn dist(bodies: &[Body], p: DVec3) -> f64 {
    bodies.iter().map(|b| b.shape.sd(p)).fold(f64::INFINITY, f64::min)
}

/// The least `hardness * dist(o + l t) / t` over `t` in `[t0, t1]`: a dense geometric
/// grid, then a golden-section search about its least point.
fn least_ratio(bodies: &[Body], o: DVec3, l: DVec3, t0: f64, t1: f64, hardness: f64) -> f64 {
    let f = |t: f64| hardness * dist(bodies, o + l * t) / t;
    let n = 2000;
    let at = |k: usize| t0 * (t1 / t0).powf(k as f64 / n as f64);
    let best = (0..=n).min_by(|&a, &b| f(at(a)).total_cmp(&f(at(b)))).unwrap();
    let (mut a, mut b) = (at(best.saturating_sub(1)), at((best + 1).min(n)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if f(x1) < f(x2) { b = x2 } else { a = x1 }
    }
    f(0.5 * (a + b)).min(f(at(best)))
}

/// The continuous least ratio past which every path leaves a light unshadowed: `2 /
/// sqrt(3)` (`docs/architecture.md`, Soft shadows), and 2% for the ratios' `f32` rounding.
const LIT: f64 = 1.155 * 1.02;

/// What the model says of a pixel: its sRGB colour where it is decided, and whether a
/// light is shadowed there.
enum Oracle {
    Undecided,
    Colour([f64; 3], bool),
}

/// The model's sRGB colour of a hit on `body` at `t` along the ray `(o, d)`, whose hit
/// tolerance there is `tol`, and whether a light is shadowed there; `None` in a penumbra,
/// unless `continuous`, where a penumbra's light is the smoothstep of the least ratio.
#[allow(clippy::too_many_arguments)]
fn shade(
    bodies: &[Body],
    body: &Body,
    o: DVec3,
    d: DVec3,
    t: f64,
    tol: f64,
    lighting: &Lighting,
    s: &RenderSettings,
    continuous: bool,
) -> Option<([f64; 3], bool)> {
    let max_d = s.max_distance as f64;
    let p = o + d * t;
    // The scene is unbounded (the plane): its length scale is `max_distance`.
    let h = tol.max(1e-6 * p.length()).max(sdfmarch::march::TAP_FLOOR * max_d);
    // The tetrahedral taps of the analytic field: their mixed second derivatives make the
    // normal first-order in `h` (2e-3 rad here, on the unit sphere), which is the model's.
    let q = p - d * h;
    let taps = [DVec3::new(1.0, -1.0, -1.0), DVec3::new(-1.0, -1.0, 1.0), DVec3::new(-1.0, 1.0, -1.0), DVec3::ONE];
    let n = taps.iter().map(|&k| k * dist(bodies, q + k * h)).sum::<DVec3>().normalize();
    let (a, mu) = (body.albedo, body.metalness);
    let rough = body.roughness.max(0.02);
    let shininess = 2.0 / rough.powi(4) - 2.0;
    let f0 = DVec3::splat(0.04) + (a - DVec3::splat(0.04)) * mu;
    let v = |c: Vec3| c.as_dvec3();
    // The sky: diffuse about `n`, and specular about the reflection blurred towards `n`,
    // with Schlick's Fresnel at the roughness.
    let r = d - n * (2.0 * d.dot(n));
    let blurred = (r + (n - r) * rough).normalize_or_zero();
    let grazing = (1.0 - n.dot(-d).max(0.0)).powi(5);
    let fresnel = f0 + (DVec3::splat(1.0 - rough).max(f0) - f0) * grazing;
    let mut c = v(lighting.ambient) * (a * (1.0 - mu) * (0.5 + 0.5 * n.y) + fresnel * (0.5 + 0.5 * blurred.y));
    let mut shadowed = false;
    for light in &lighting.lights {
        let l = light.direction.as_dvec3().normalize();
        if n.dot(l) <= 0.0 {
            continue;
        }
        let origin = p + n * (2.0 * h);
        let shadow = if bodies.iter().any(|b| b.shape.hit(origin, l).is_some_and(|(t, _)| t >= h)) {
            shadowed = true;
            0.0
        } else {
            match least_ratio(bodies, origin, l, h, max_d, lighting.shadow_hardness as f64) {
                least if least >= LIT => 1.0,
                least if continuous => {
                    let r = least.clamp(0.0, 1.0);
                    r * r * (3.0 - 2.0 * r)
                }
                _ => return None,
            }
        };
        let eta = (l - d).normalize();
        let spec = f0 * ((shininess + 8.0) / 8.0 * n.dot(eta).max(0.0).powf(shininess));
        c += v(light.color) * (a * (1.0 - mu) + spec) * (n.dot(l) * shadow);
    }
    Some(([srgb(c.x), srgb(c.y), srgb(c.z)], shadowed))
}

/// The model of `docs/architecture.md` at every pixel. A hit's depth lies between the
/// surface `t*` and `tol(t*) / cos` short of it, where the march settles a contact that
/// a grazing ray reaches before it crosses (`tests/conformance.rs`), so a pixel is decided
/// where the model gives one colour at both ends of that span.
fn oracle(bodies: &[Body], lighting: &Lighting, settings: &RenderSettings) -> Vec<Oracle> {
    let rays = Rays::new(&camera(), SIZE, SIZE);
    let (eps, max_d) = (settings.epsilon as f64, settings.max_distance as f64);
    let mut out = Vec::new();
    for j in 0..SIZE {
        for i in 0..SIZE {
            let (o, d) = rays.ray(i, j);
            let ambiguous = |t: f64| 2.0 * rays.tol(eps, t, d);
            let nearest = bodies
                .iter()
                .enumerate()
                .filter_map(|(k, b)| b.shape.hit(o, d).map(|(t, n)| (t, n, k)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((t, n, k)) = nearest else {
                out.push(Oracle::Undecided);
                continue;
            };
            let clear =
                bodies.iter().enumerate().all(|(m, b)| m == k || b.shape.min_clearance(o, d, t, &ambiguous) > 0.0);
            if !clear || t > 0.5 * max_d {
                out.push(Oracle::Undecided);
                continue;
            }
            let short = t - rays.tol(eps, t, d) / -n.dot(d);
            let far = shade(bodies, &bodies[k], o, d, t, rays.tol(eps, t, d), lighting, settings, false);
            let near = shade(bodies, &bodies[k], o, d, short, rays.tol(eps, short, d), lighting, settings, false);
            out.push(match (far, near) {
                (Some((a, dark)), Some((b, _))) if a == b => Oracle::Colour(a, dark),
                _ => Oracle::Undecided,
            });
        }
    }
    out
}

/// Holds `frame` to the model: one 8-bit step per channel on every decided pixel.
fn assert_shaded(what: &str, frame: &Frame, expect: &[Oracle]) {
    let (mut decided, mut shadowed) = (0, 0);
    for (px, e) in expect.iter().enumerate() {
        let Oracle::Colour(want, dark) = e else { continue };
        let got = frame.color.as_raw()[4 * px..4 * px + 3].iter().map(|&c| c as f64).collect::<Vec<_>>();
        let (i, j) = (px as u32 % SIZE, px as u32 / SIZE);
        assert!(frame.depth[px].is_finite(), "{what}: pixel ({i}, {j}) misses");
        for ch in 0..3 {
            assert!((got[ch] - want[ch]).abs() <= 1.0, "{what}: pixel ({i}, {j}) is {got:?}, the model says {want:?}");
        }
        decided += 1;
        shadowed += *dark as usize;
    }
    let total = expect.len();
    assert!(decided * 10 >= total * 7, "{what}: only {decided} of {total} pixels decided");
    assert!(shadowed * 20 >= total, "{what}: only {shadowed} decided pixels shadowed");
}

/// The CPU paths, f32 and f64, against the model, with one light and with two.
#[test]
fn the_cpu_shades_as_the_model_says() {
    let (scene, bodies) = scene();
    let tape = Tape::compile(&scene).unwrap();
    let settings = RenderSettings { width: SIZE, height: SIZE, ..RenderSettings::default() };
    for (n, lighting) in lightings().iter().enumerate() {
        let expect = oracle(&bodies, lighting, &settings);
        let f32 = render::<f32>(&tape, &camera(), lighting, &settings).unwrap();
        assert_shaded(&format!("{} lights [cpu-f32]", n + 1), &f32, &expect);
        let f64 = render::<f64>(&tape, &camera(), lighting, &settings).unwrap();
        assert_shaded(&format!("{} lights [cpu-f64]", n + 1), &f64, &expect);
    }
}

/// Each GPU kernel, and the fragment pass, against the model, with one light and with
/// two.
#[test]
fn the_gpu_shades_as_the_model_says() {
    let Some(mut r) = shared() else { return };
    let (scene, bodies) = scene();
    r.upload(&Tape::compile(&scene).unwrap()).unwrap();
    let settings = RenderSettings { width: SIZE, height: SIZE, ..RenderSettings::default() };
    for (n, lighting) in lightings().iter().enumerate() {
        let expect = oracle(&bodies, lighting, &settings);
        for (kind, pass) in [
            (KernelKind::Specialised, Pass::Compute),
            (KernelKind::Generic, Pass::Compute),
            (KernelKind::Generated, Pass::Compute),
            (KernelKind::Specialised, Pass::Fragment),
        ] {
            r.set_kernel(kind);
            r.set_pass(pass);
            let frame = r.render(&camera(), lighting, &settings).unwrap();
            r.set_pass(Pass::Compute);
            assert_shaded(&format!("{} lights [gpu {} {}]", n + 1, kind.name(), pass.name()), &frame, &expect);
        }
        r.set_kernel(KernelKind::default());
    }
}

/// A cube of side 1 one unit before a wall (the plane `z = 0`), lit at 45 degrees along
/// +x (hardness 16), seen head-on through an orthographic camera that frames the far edge
/// of its shadow, cast by the cube's edge at `x = -0.5, z = 1.5`: the wall's pixels from
/// `x = -2.3` (lit) to -1.9 (in the shadow, which starts at -2). The shadow ray from
/// `(x, y, 0)` passes that edge at a distance that grows with `-x`, so the continuous soft
/// shadow, and the wall's brightness, fall monotonically from left to right along each row.
/// Past an edge, a field grows as the distance from a line does, about as fast as the
/// steps that sample it, so sampling the least ratio at the steps alone misses it by a
/// share that jumps wherever a step moves past the edge: bands.
fn penumbra() -> (Scene, Vec<Body>, Camera, Lighting) {
    let mut scene = Scene::new();
    let albedo = Vec3::splat(0.6);
    let grey = scene.add_material(Material::new(albedo)).unwrap();
    let at = Vec3::new(0.0, 0.0, 1.0);
    let cube = scene.add_primitive(sdfmarch::scene::Primitive::Box { half_extents: Vec3::splat(0.5) }, grey).unwrap();
    scene.set_transform(cube, Transform::from_translation(at)).unwrap();
    let wall = scene.add_primitive(sdfmarch::scene::Primitive::Plane { normal: Vec3::Z, offset: 0.0 }, grey).unwrap();
    scene.add_root(cube).unwrap();
    scene.add_root(wall).unwrap();
    let body = |shape| Body { shape, albedo: albedo.as_dvec3(), roughness: 0.5, metalness: 0.0 };
    let bodies = vec![
        body(Shape::Box { c: at.as_dvec3(), q: glam::DQuat::IDENTITY, h: DVec3::splat(0.5) }),
        body(Shape::Plane { n: DVec3::Z, offset: 0.0 }),
    ];
    let light = DirectionalLight { direction: Vec3::new(1.0, 0.0, 1.0), color: Vec3::ONE, shadows: true };
    let lighting = Lighting { lights: vec![light], ..Lighting::default() };
    let camera = Camera::orthographic(Vec3::new(-2.1, 0.0, 5.0), Vec3::new(-2.1, 0.0, 0.0), 0.4);
    (scene, bodies, camera, lighting)
}

/// The penumbra frame's side in pixels: the penumbra spans about 50 of them.
const PENUMBRA_SIZE: u32 = 96;

/// Holds the wall's brightness across the penumbra (the green channel's code) to the
/// model's, the smoothstep of the continuous least ratio, within [`PENUMBRA_CODES`] on
/// every pixel, and to never rise from the lit side (the left) to the shadowed one on any
/// row: no bands. It falls by at least 100 codes across the frame (the penumbra is in it).
fn assert_smooth_penumbra(what: &str, frame: &Frame, bodies: &[Body], camera: &Camera, lighting: &Lighting) {
    let settings = RenderSettings { width: PENUMBRA_SIZE, height: PENUMBRA_SIZE, ..RenderSettings::default() };
    let rays = Rays::new(camera, PENUMBRA_SIZE, PENUMBRA_SIZE);
    let g = |i: u32, j: u32| frame.color.as_raw()[4 * (j * PENUMBRA_SIZE + i) as usize + 1];
    let mut worst = 0.0f64;
    for j in 0..PENUMBRA_SIZE {
        for i in 0..PENUMBRA_SIZE {
            let (o, d) = rays.ray(i, j);
            let t = -o.z / d.z;
            let tol = rays.tol(settings.epsilon as f64, t, d);
            let Some((want, _)) = shade(bodies, &bodies[1], o, d, t, tol, lighting, &settings, true) else {
                unreachable!("a continuous shade is always decided")
            };
            worst = worst.max((g(i, j) as f64 - want[1]).abs());
            if i > 0 {
                assert!(
                    g(i, j) <= g(i - 1, j),
                    "{what}: row {j} brightens from {} to {} at column {i}",
                    g(i - 1, j),
                    g(i, j)
                );
            }
        }
        let (lit, dark) = (g(0, j), g(PENUMBRA_SIZE - 1, j));
        assert!(lit - dark >= 100, "{what}: row {j} falls from {lit} to {dark}");
    }
    assert!(worst <= PENUMBRA_CODES, "{what}: a pixel lies {worst} codes from the continuous penumbra");
}

/// How far, in codes, the penumbra may lie from the continuous one: the estimate's own
/// error, which measures 1 code on this scene (the steps' samples alone miss it by 9,
/// in bands), and a code either way for the rounding of each.
const PENUMBRA_CODES: f64 = 3.0;

/// The soft shadow across a penumbra, on the CPU paths: near the continuous one, without
/// bands.
#[test]
fn a_penumbra_darkens_smoothly_on_the_cpu() {
    let (scene, bodies, camera, lighting) = penumbra();
    let tape = Tape::compile(&scene).unwrap();
    let settings = RenderSettings { width: PENUMBRA_SIZE, height: PENUMBRA_SIZE, ..RenderSettings::default() };
    let f32 = render::<f32>(&tape, &camera, &lighting, &settings).unwrap();
    assert_smooth_penumbra("cpu-f32", &f32, &bodies, &camera, &lighting);
    let f64 = render::<f64>(&tape, &camera, &lighting, &settings).unwrap();
    assert_smooth_penumbra("cpu-f64", &f64, &bodies, &camera, &lighting);
}

/// The soft shadow across a penumbra, on each GPU kernel: near the continuous one,
/// without bands.
#[test]
fn a_penumbra_darkens_smoothly_on_the_gpu() {
    let Some(mut r) = shared() else { return };
    let (scene, bodies, camera, lighting) = penumbra();
    r.upload(&Tape::compile(&scene).unwrap()).unwrap();
    let settings = RenderSettings { width: PENUMBRA_SIZE, height: PENUMBRA_SIZE, ..RenderSettings::default() };
    for kind in [KernelKind::Specialised, KernelKind::Generated] {
        r.set_kernel(kind);
        let frame = r.render(&camera, &lighting, &settings).unwrap();
        assert_smooth_penumbra(&format!("gpu {}", kind.name()), &frame, &bodies, &camera, &lighting);
    }
    r.set_kernel(KernelKind::default());
}

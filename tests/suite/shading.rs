//! Shading against a closed form: every tracer's colour, pixel by pixel, against the
//! lighting model of `docs/architecture.md` ("Conventions", Shading), evaluated here in f64
//! on analytic geometry: rays from the conventions (`common::rays`), hits and normals
//! from ray-sphere and ray-plane intersections, the soft shadow from its definition,
//! minimised along the shadow ray over the analytic distance, the ambient occlusion from
//! its samples of the analytic distance, and the sRGB transfer from its formula. Nothing here calls the crate's shading, rays or normals.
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

use crate::common;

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
    /// The `k` of the quadratic smooth union that joins it to the bodies before it; 0 for
    /// the hard union of separate roots.
    joined: f64,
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
    let k = 0.05;
    let mut material = |scene: &mut Scene, albedo: Vec3, roughness: f32, metalness: f32, shape: Shape, joined| {
        bodies.push(Body {
            shape,
            joined,
            albedo: albedo.as_dvec3(),
            roughness: roughness as f64,
            metalness: metalness as f64,
        });
        scene.add_material(Material { albedo, roughness, metalness }).unwrap()
    };
    let (red_at, gold_at) = (Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.7, 0.5, 0.6));
    let red =
        material(&mut scene, Vec3::new(0.8, 0.3, 0.2), 0.35, 0.0, Shape::Sphere { c: red_at.as_dvec3(), r: 1.0 }, 0.0);
    let gold =
        material(&mut scene, Vec3::new(0.9, 0.75, 0.4), 0.3, 1.0, Shape::Sphere { c: gold_at.as_dvec3(), r: 0.5 }, k);
    let plane = Shape::Plane { n: DVec3::Y, offset: 0.0 };
    let grey = material(&mut scene, Vec3::new(0.5, 0.5, 0.45), 0.9, 0.0, plane, 0.0);
    let a = scene.add_primitive(sdfmarch::scene::Primitive::Sphere { radius: 1.0 }, red).unwrap();
    scene.set_transform(a, Transform::from_translation(red_at)).unwrap();
    let b = scene.add_primitive(sdfmarch::scene::Primitive::Sphere { radius: 0.5 }, gold).unwrap();
    scene.set_transform(b, Transform::from_translation(gold_at)).unwrap();
    let spheres = scene.add_blend(Blend::smooth_union(k as f32), a, b).unwrap();
    let ground = scene.add_primitive(sdfmarch::scene::Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, grey).unwrap();
    scene.add_root(spheres).unwrap();
    scene.add_root(ground).unwrap();
    (scene, bodies)
}

/// The settings of lighting `n` of [`lightings`] at `SIZE`: the second takes ambient
/// occlusion, of eight samples to [`lightings`]' reach, half the red sphere's radius.
fn settings(n: usize) -> RenderSettings {
    RenderSettings { width: SIZE, height: SIZE, ao_samples: if n == 1 { 8 } else { 0 }, ..RenderSettings::default() }
}

/// One light, then a second from the other side, both casting shadows.
fn lightings() -> [Lighting; 2] {
    let key =
        DirectionalLight { direction: Vec3::new(0.6, 0.8, 0.4), color: Vec3::new(1.3, 1.25, 1.15), shadows: true };
    let fill =
        DirectionalLight { direction: Vec3::new(-0.7, 0.5, 0.3), color: Vec3::new(0.4, 0.45, 0.6), shadows: true };
    let one = Lighting { lights: vec![key], ..Lighting::default() };
    [one.clone(), Lighting { lights: vec![key, fill], ao_reach: 0.5, ..one }]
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

/// The signed distance of the scene at `p`: each body joined to those before it, by the
/// quadratic smooth union of support `4k` where it is `joined` by `k` (Quilez:
/// `min - k h^2`, `h = max(4k - |a - b|, 0) / 4k`), else by the hard one.
fn dist(bodies: &[Body], p: DVec3) -> f64 {
    bodies.iter().fold(f64::INFINITY, |a, body| {
        let (b, k) = (body.shape.sd(p), body.joined);
        let h = if k > 0.0 { (4.0 * k - (a - b).abs()).max(0.0) / (4.0 * k) } else { 0.0 };
        a.min(b) - k * h * h
    })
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
    // The sky's share that reaches `p`: one less the mean shortfall of the field's value
    // at heights along the normal, relative to the height.
    let samples = s.ao_samples as f64;
    let occluded = (1..=s.ao_samples)
        .map(|i| lighting.ao_reach as f64 * i as f64 / samples)
        .map(|h| (1.0 - dist(bodies, p + n * h) / h).clamp(0.0, 1.0))
        .sum::<f64>();
    let ao = if s.ao_samples == 0 { 1.0 } else { 1.0 - occluded / samples };
    let sky = a * (1.0 - mu) * (0.5 + 0.5 * n.y) + fresnel * (0.5 + 0.5 * blurred.y);
    let mut c = v(lighting.ambient) * sky * ao;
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
/// a grazing ray reaches before it crosses (`tests/suite/conformance.rs`), so a pixel is decided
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

/// The CPU paths, f32 and f64, against the model, with one light and with two (and
/// ambient occlusion).
#[test]
fn the_cpu_shades_as_the_model_says() {
    let (scene, bodies) = scene();
    let tape = Tape::compile(&scene).unwrap();
    for (n, lighting) in lightings().iter().enumerate() {
        let settings = settings(n);
        let expect = oracle(&bodies, lighting, &settings);
        let f32 = render::<f32>(&tape, &camera(), lighting, &settings).unwrap();
        assert_shaded(&format!("{} lights [cpu-f32]", n + 1), &f32, &expect);
        let f64 = render::<f64>(&tape, &camera(), lighting, &settings).unwrap();
        assert_shaded(&format!("{} lights [cpu-f64]", n + 1), &f64, &expect);
    }
}

/// Each GPU kernel on the compute pass, and the fragment pass.
const GPU_PATHS: [(KernelKind, Pass); 4] = [
    (KernelKind::Specialised, Pass::Compute),
    (KernelKind::Generic, Pass::Compute),
    (KernelKind::Generated, Pass::Compute),
    (KernelKind::Specialised, Pass::Fragment),
];

/// Each GPU kernel, and the fragment pass, against the model, with one light and with
/// two (and ambient occlusion).
#[test]
fn the_gpu_shades_as_the_model_says() {
    let Some(mut r) = shared() else { return };
    let (scene, bodies) = scene();
    r.upload(&Tape::compile(&scene).unwrap()).unwrap();
    for (n, lighting) in lightings().iter().enumerate() {
        let settings = settings(n);
        let expect = oracle(&bodies, lighting, &settings);
        for (kind, pass) in GPU_PATHS {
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
    let body = |shape| Body { shape, joined: 0.0, albedo: albedo.as_dvec3(), roughness: 0.5, metalness: 0.0 };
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

/// A ground plane, one instruction, seen from above, lit from above by a light that casts
/// shadows, from above by one that does not, and from below by one that does: every
/// evaluation runs that instruction once, so the shading's counters are known per pixel
/// without the crate's shading.
fn counted() -> (Tape, Camera, [Lighting; 2]) {
    let mut scene = Scene::new();
    let grey = scene.add_material(Material::new(Vec3::splat(0.5))).unwrap();
    let ground = scene.add_primitive(sdfmarch::scene::Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, grey).unwrap();
    scene.add_root(ground).unwrap();
    let light = |direction: Vec3, shadows| DirectionalLight { direction, color: Vec3::splat(0.5), shadows };
    let above = light(Vec3::new(0.3, 1.0, 0.2), true);
    let unshadowed = light(Vec3::new(-0.4, 0.8, 0.1), false);
    let below = light(Vec3::new(0.2, -1.0, 0.3), true);
    let shadowed = Lighting { lights: vec![above, unshadowed, below], ..Lighting::default() };
    let shadowless = Lighting { lights: vec![unshadowed, below], ..shadowed.clone() };
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 3.0, 3.0), Vec3::ZERO, 40.0);
    (Tape::compile(&scene).unwrap(), camera, [shadowed, shadowless])
}

const COUNTED_SIZE: u32 = 24;

/// The ambient occlusion's samples in [`assert_counts_shading_work`].
const COUNTED_AO: u32 = 3;

/// The settings of [`assert_counts_shading_work`]'s frames.
fn counted_settings(shading: bool) -> RenderSettings {
    let size = COUNTED_SIZE;
    RenderSettings { width: size, height: size, shading, ao_samples: COUNTED_AO, ..RenderSettings::default() }
}

/// The shading's counters against what the model says it runs: on each hit, the normal's
/// four taps, the material's sample and [`COUNTED_AO`] ambient-occlusion samples, an
/// instruction each, and one per shadow step; a shadow ray only for the light that casts shadows and faces the surface,
/// of at least one step and at most `shadow_steps`; nothing on a miss, nothing without
/// that light, nothing depth only. `render` gives the frame of the lighting and the
/// shading.
fn assert_counts_shading_work(what: &str, mut render: impl FnMut(&Lighting, bool) -> Frame) {
    use sdfmarch::Counter::{ShadingEvals, ShadowSteps};
    let (_, _, [shadowed, shadowless]) = counted();
    let steps = RenderSettings::default().shadow_steps;
    let depth_only = render(&shadowed, false);
    assert!(depth_only.counts.iter().all(|c| c[ShadowSteps as usize] == 0 && c[ShadingEvals as usize] == 0), "{what}");
    let (lit, dark) = (render(&shadowed, true), render(&shadowless, true));
    let hits = lit.depth.iter().filter(|d| d.is_finite()).count();
    assert!(hits * 2 > lit.depth.len(), "{what}: {hits} hits");
    for (px, (l, d)) in lit.counts.iter().zip(&dark.counts).enumerate() {
        let (shadow, evals) = (l[ShadowSteps as usize], l[ShadingEvals as usize]);
        if !lit.depth[px].is_finite() {
            assert_eq!((shadow, evals), (0, 0), "{what}: pixel {px} misses");
            continue;
        }
        assert!((1..=steps).contains(&shadow), "{what}: pixel {px} takes {shadow} shadow steps");
        assert_eq!(evals, 5 + COUNTED_AO + shadow, "{what}: pixel {px}, {shadow} shadow steps");
        let without = (d[ShadowSteps as usize], d[ShadingEvals as usize]);
        assert_eq!(without, (0, 5 + COUNTED_AO), "{what}: pixel {px} without shadows");
    }
    let n = lit.counts.len() as f64;
    let sum = |k: sdfmarch::Counter| lit.counts.iter().map(|c| c[k as usize] as f64).sum::<f64>() / n;
    assert_eq!(lit.stats.shadow_steps_per_pixel, sum(ShadowSteps), "{what}");
    assert_eq!(lit.stats.shading_evals_per_pixel, sum(ShadingEvals), "{what}");
}

/// The CPU paths count the shading's work as the model runs it.
#[test]
fn the_cpu_counts_the_shading_work() {
    let (tape, camera, _) = counted();
    assert_counts_shading_work("cpu-f32", |l, shading| {
        render::<f32>(&tape, &camera, l, &counted_settings(shading)).unwrap()
    });
    assert_counts_shading_work("cpu-f64", |l, shading| {
        render::<f64>(&tape, &camera, l, &counted_settings(shading)).unwrap()
    });
}

/// Each GPU kernel, and the fragment pass, count the shading's work as the model runs it.
#[test]
fn the_gpu_counts_the_shading_work() {
    let Some(mut r) = shared() else { return };
    let (tape, camera, _) = counted();
    r.upload(&tape).unwrap();
    for (kind, pass) in GPU_PATHS {
        r.set_kernel(kind);
        r.set_pass(pass);
        let what = format!("gpu {} {}", kind.name(), pass.name());
        assert_counts_shading_work(&what, |l, shading| r.render(&camera, l, &counted_settings(shading)).unwrap());
    }
    r.set_pass(Pass::Compute);
    r.set_kernel(KernelKind::default());
}

/// Nine spheres of radius 0.3 in one smooth chain (k = 0.02, their gaps of at least 0.4
/// past the blend's reach, 4k, so each keeps its own surface), over the ground plane of
/// [`scene`], lit from behind so that their shadows fall towards the camera: an object of
/// cells, whose far leaves' bounds stand for its value on the shadow rays that are clear
/// of it (`march::SHADOW_CLEAR`).
fn beads() -> (Scene, Vec<Body>, Lighting) {
    let mut scene = Scene::new();
    let (albedo, k) = (Vec3::new(0.7, 0.4, 0.3), 0.02);
    let grey = Vec3::new(0.5, 0.5, 0.45);
    let body =
        |shape, joined, albedo: Vec3| Body { shape, joined, albedo: albedo.as_dvec3(), roughness: 0.5, metalness: 0.0 };
    let red = scene.add_material(Material { albedo, roughness: 0.5, metalness: 0.0 }).unwrap();
    let ground = scene.add_material(Material { albedo: grey, roughness: 0.5, metalness: 0.0 }).unwrap();
    let (mut bodies, mut chain) = (Vec::new(), None);
    for (i, x) in [-0.5f32, 0.5, 1.5].into_iter().enumerate() {
        for (j, z) in [-1.0f32, 0.0, 1.0].into_iter().enumerate() {
            let at = Vec3::new(x, 0.35 + 0.05 * (i + j) as f32, z);
            let s = scene.add_primitive(sdfmarch::scene::Primitive::Sphere { radius: 0.3 }, red).unwrap();
            scene.set_transform(s, Transform::from_translation(at)).unwrap();
            let joined = if chain.is_some() { k } else { 0.0 };
            bodies.push(body(Shape::Sphere { c: at.as_dvec3(), r: 0.3 }, joined, albedo));
            chain = Some(match chain {
                Some(c) => scene.add_blend(Blend::smooth_union(k as f32), c, s).unwrap(),
                None => s,
            });
        }
    }
    scene.add_root(chain.unwrap()).unwrap();
    let plane =
        scene.add_primitive(sdfmarch::scene::Primitive::Plane { normal: Vec3::Y, offset: 0.0 }, ground).unwrap();
    scene.add_root(plane).unwrap();
    bodies.push(body(Shape::Plane { n: DVec3::Y, offset: 0.0 }, 0.0, grey));
    let light =
        DirectionalLight { direction: Vec3::new(0.4, 0.7, -0.6), color: Vec3::new(1.3, 1.25, 1.15), shadows: true };
    (scene, bodies, Lighting { lights: vec![light], ..Lighting::default() })
}

/// Shadow rays over an object of cells, on every path, against the model: the steps that
/// take a cell's bound for the scene's value leave every lit pixel lit and every
/// shadowed one shadowed.
#[test]
fn shadow_rays_on_cell_bounds_shade_as_the_model_says() {
    let (scene, bodies, lighting) = beads();
    let tape = Tape::compile(&scene).unwrap();
    let lighting = &lighting;
    let settings = settings(0);
    let expect = oracle(&bodies, lighting, &settings);
    let f32 = render::<f32>(&tape, &camera(), lighting, &settings).unwrap();
    assert_shaded("beads [cpu-f32]", &f32, &expect);
    let f64 = render::<f64>(&tape, &camera(), lighting, &settings).unwrap();
    assert_shaded("beads [cpu-f64]", &f64, &expect);
    let Some(mut r) = shared() else { return };
    r.upload(&tape).unwrap();
    for kind in [KernelKind::Specialised, KernelKind::Generic] {
        r.set_kernel(kind);
        let frame = r.render(&camera(), lighting, &settings).unwrap();
        assert_shaded(&format!("beads [gpu {}]", kind.name()), &frame, &expect);
    }
    r.set_kernel(KernelKind::default());
}

/// Shadow rays on the cells, as primary rays are: on a molecule-like chain of 1001
/// spheres, one object of 2 001 instructions, shaded at 32², the shading runs at most
/// twice the primary rays' instructions a pixel. Its far leaves store no code of their
/// own, so a shadow step there would run the whole object; one that is clear of the
/// model by `SHADOW_CLEAR * t / hardness` takes the leaf's bound, one instruction.
#[test]
fn shadow_rays_cost_what_primary_rays_do_on_a_model() {
    use common::models::{Joined, molecule, molecule_view};
    let tape = Tape::compile(&molecule(1001, 1, Joined::Chain)).unwrap();
    let (camera, settings) = molecule_view(32);
    let settings = RenderSettings { shading: true, ..settings };
    let frame = render::<f32>(&tape, &camera, &Lighting::default(), &settings).unwrap();
    let (primary, shading) = (frame.stats.node_evals_per_pixel.unwrap(), frame.stats.shading_evals_per_pixel);
    assert!(frame.stats.shadow_steps_per_pixel > 1.0, "{} shadow steps a pixel", frame.stats.shadow_steps_per_pixel);
    assert!(shading <= 2.0 * primary, "{shading} shading instructions a pixel, {primary} primary");
}

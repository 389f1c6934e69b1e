//! The stability suite: degenerate and extreme scenes, each rendered on the CPU in f32 and
//! f64 and on the GPU (whatever adapter wgpu finds; lavapipe in CI), at small sizes.
//!
//! Every render is checked for:
//! - sanity: no NaN depth, depth finite and non-negative on a hit and `+inf` on a miss;
//!   on the CPU, unit normals on hits and zero normals on misses; the exact background
//!   colour on a miss (within one 8-bit step on the GPU, whose `pow` rounds differently);
//! - completeness, on the GPU: the targets are filled with poison (alpha 4, NaN depth)
//!   before the dispatch, and no poison may survive it. The GPU path returns no normals;
//!   a NaN normal or colour shows there as a colour that disagrees with the references.
//!
//! Agreement. [`ROUNDING`] is the bound of `tests/gpu.rs`, justified there: the f32 and GPU
//! paths run the f64 reference's algorithm step for step, so where the f64 field is well
//! conditioned they differ from it only by rounding, and discrete decisions (hit or not,
//! shadowed or not) flip only on a vanishing set of pixels. A case that breaks that bound
//! has an f32 conditioning problem, which is what this suite is for.
//!
//! Independent oracles where the geometry allows: closed-form ray hits ([`Shape`]). A
//! ray stops where the distance first falls under `tol(t) = epsilon * (cone * t + flat)`;
//! for an exact convex shape sphere tracing never passes the surface, and a point `delta`
//! before a hit of incidence cosine `c` is at least `delta * c` away, so
//! `0 <= t* - depth <= tol(t*) / c` ([`assert_closed_form`]). Pixels whose ray passes
//! within twice the tolerance of a silhouette it misses, or of another surface before
//! its hit, are ambiguous and skipped; each check requires most pixels to be decided.

mod common;

use std::sync::{Mutex, OnceLock};

use common::shapes::Shape;
use glam::{DQuat, DVec3, Vec3};
use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{encode_srgb, render};
use sdfmarch::gpu::{RenderTargets, Renderer};
use sdfmarch::scene::{
    Blend, BlendOp, Camera, Lighting, Material, Primitive, RenderSettings, Scene, SmoothKernel, Transform,
};

/// One renderer for the whole binary, so that each pipeline compiles once.
fn shared() -> Option<&'static Mutex<Renderer>> {
    static R: OnceLock<Option<Mutex<Renderer>>> = OnceLock::new();
    R.get_or_init(|| common::renderer().map(Mutex::new)).as_ref()
}

/// How closely a frame must agree with another.
#[derive(Clone, Copy, Debug)]
struct Bound {
    /// Least fraction of pixels whose hit/miss agree.
    mask: f64,
    /// Largest relative depth difference where both hit.
    depth_rel: f64,
    /// Per-channel colour tolerance (0-255)...
    color_tol: u8,
    /// ...and the largest fraction of pixels allowed over it.
    color_frac: f64,
}

/// Rounding-only differences (see the module documentation).
const ROUNDING: Bound = Bound { mask: 0.999, depth_rel: 1e-3, color_tol: 2, color_frac: 0.001 };

/// A scene with its view, ready to render.
struct Case {
    name: String,
    tape: Tape,
    camera: Camera,
    settings: RenderSettings,
    lighting: Lighting,
}

/// The three renders of a case.
struct Views {
    f64: Frame,
    f32: Frame,
    gpu: Option<Frame>,
}

impl Views {
    /// The renders held to the f64 reference, by name.
    fn approximations(&self) -> Vec<(&'static str, &Frame)> {
        let mut v = vec![("cpu-f32", &self.f32)];
        if let Some(g) = &self.gpu {
            v.push(("gpu", g));
        }
        v
    }

    /// Every render, by name.
    fn all(&self) -> Vec<(&'static str, &Frame)> {
        let mut v = vec![("cpu-f64", &self.f64)];
        v.extend(self.approximations());
        v
    }
}

fn settings(size: u32) -> RenderSettings {
    RenderSettings { width: size, height: size, ..RenderSettings::default() }
}

fn background(l: &Lighting) -> [u8; 3] {
    let b = l.background;
    [encode_srgb(b.x as f64), encode_srgb(b.y as f64), encode_srgb(b.z as f64)]
}

/// Renders `case` three ways and checks each render's sanity and completeness.
fn render_views(case: &Case) -> Views {
    let f64 = render::<f64>(&case.tape, &case.camera, &case.lighting, &case.settings).expect("f64 render");
    let f32 = render::<f32>(&case.tape, &case.camera, &case.lighting, &case.settings).expect("f32 render");
    let gpu = shared().map(|r| gpu_render(&mut r.lock().unwrap(), case));
    let views = Views { f64, f32, gpu };
    let bg = background(&case.lighting);
    for (path, f) in views.all() {
        assert_sane(&format!("{} [{path}]", case.name), f, bg, if path == "gpu" { 1 } else { 0 });
    }
    views
}

/// Renders on the GPU into poisoned targets, and checks that every texel was written.
fn gpu_render(r: &mut Renderer, case: &Case) -> Frame {
    let s = &case.settings;
    r.upload(&case.tape).expect("upload");
    let targets = RenderTargets::new(r.device(), s.width, s.height).expect("targets");
    let texels = (s.width * s.height) as usize;
    let poison = |texture: &wgpu::Texture, texel: &[u8]| {
        let bytes: Vec<u8> = texel.iter().copied().cycle().take(texel.len() * texels).collect();
        r.queue().write_texture(
            texture.as_image_copy(),
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(s.width * texel.len() as u32),
                rows_per_image: Some(s.height),
            },
            wgpu::Extent3d { width: s.width, height: s.height, depth_or_array_layers: 1 },
        );
    };
    poison(&targets.color, &[1, 2, 3, 4]);
    poison(&targets.depth, &f32::NAN.to_le_bytes());
    let frame = r.render_to(&targets, &case.camera, &case.lighting, s).expect("GPU render");
    let name = &case.name;
    assert!(frame.color.pixels().all(|p| p.0[3] == 255), "{name} [gpu]: a colour texel kept its poison");
    assert!(frame.depth.iter().all(|d| !d.is_nan()), "{name} [gpu]: a depth texel kept its poison");
    frame
}

/// No NaN or -inf depth; unit normals on hits and zero ones on misses (where the path
/// returns normals); the background colour, within `bg_tol`, on misses.
fn assert_sane(name: &str, f: &Frame, bg: [u8; 3], bg_tol: u8) {
    for (px, &d) in f.depth.iter().enumerate() {
        assert!(d == f32::INFINITY || (d.is_finite() && d >= 0.0), "{name}: pixel {px} has depth {d}");
        let c = f.color.as_raw()[4 * px..4 * px + 3].to_vec();
        if d.is_infinite() {
            let off = (0..3).map(|i| c[i].abs_diff(bg[i])).max().unwrap_or(0);
            assert!(off <= bg_tol, "{name}: pixel {px} misses but has colour {c:?}, not the background {bg:?}");
        }
        if let Some(normals) = &f.normals {
            let n = Vec3::from(normals[px]);
            if d.is_infinite() {
                assert_eq!(n, Vec3::ZERO, "{name}: pixel {px} misses with normal {n}");
            } else {
                assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-3, "{name}: pixel {px} has normal {n}");
            }
        }
    }
}

/// The worst measured agreement of `a` with `b`, checked against `bound`.
fn assert_agree(what: &str, a: &Frame, b: &Frame, bound: Bound) -> common::Agreement {
    let g = common::agreement(a, b, bound.color_tol);
    assert!(g.mask >= bound.mask, "{what}: hit/miss agree on only {:.3}% of pixels ({g:?})", g.mask * 100.0);
    assert!(g.depth_rel <= bound.depth_rel, "{what}: depth differs by {:e} relative ({g:?})", g.depth_rel);
    assert!(
        g.color_over <= bound.color_frac,
        "{what}: {:.3}% of pixels differ by more than {}/255 in colour ({g:?})",
        g.color_over * 100.0,
        bound.color_tol
    );
    g
}

/// The f32 and GPU renders against the f64 reference.
fn assert_match_f64(case: &Case, views: &Views, bound: Bound) {
    for (path, f) in views.approximations() {
        assert_agree(&format!("{} [{path} vs cpu-f64]", case.name), f, &views.f64, bound);
    }
}

/// `frame` with its depth divided by `s`, to compare a scene scaled by `s` with the original.
fn unscaled(frame: &Frame, s: f64) -> Frame {
    let mut f = frame.clone();
    for d in &mut f.depth {
        *d = (*d as f64 / s) as f32;
    }
    f
}

/// Holds `frame` to the closed-form hits of `shapes` (the scene drawn, as analytic
/// shapes), as the module documentation explains; `slack` is the relative depth error of
/// the path's arithmetic. Returns the worst `(t* - depth) / t*` over decided hits.
fn assert_closed_form(what: &str, case: &Case, frame: &Frame, shapes: &[Shape], slack: f64) -> f64 {
    let s = &case.settings;
    let (cone, flat) = case.camera.pixel_footprint(s.height);
    let eps = s.epsilon as f64;
    // Twice the hit tolerance marks a ray ambiguous.
    let tol = |t: f64| 2.0 * eps * (cone * t + flat);
    let max_d = s.max_distance as f64;
    let (mut decided, mut worst) = (0usize, 0f64);
    for j in 0..s.height {
        for i in 0..s.width {
            let px = (j * s.width + i) as usize;
            let (o, d) = case.camera.ray(i, j, s.width, s.height);
            let depth = frame.depth[px] as f64;
            let nearest = shapes
                .iter()
                .enumerate()
                .filter_map(|(k, sh)| sh.hit(o, d).map(|(t, n)| (t, n, k)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match nearest {
                Some((t, n, k)) if t + tol(t) < max_d => {
                    let clear =
                        shapes.iter().enumerate().all(|(m, sh)| m == k || sh.min_clearance(o, d, t, &tol) > 0.0);
                    if !clear {
                        continue;
                    }
                    let cos = -n.dot(d);
                    let bound = eps * (cone * t + flat) / cos + slack * t;
                    assert!(
                        depth.is_finite() && depth <= t + slack * t && t - depth <= bound,
                        "{what}: pixel ({i}, {j}) has depth {depth}, the surface is at {t} (allowed {bound} short)"
                    );
                    worst = worst.max((t - depth) / t);
                }
                Some(_) => continue,
                None => {
                    if shapes.iter().any(|sh| sh.min_clearance(o, d, max_d, &tol) <= 0.0) {
                        continue;
                    }
                    assert_eq!(depth, f64::INFINITY, "{what}: pixel ({i}, {j}) should miss");
                }
            }
            decided += 1;
        }
    }
    let total = (s.width * s.height) as usize;
    assert!(decided * 10 >= total * 8, "{what}: only {decided} of {total} pixels decided; pick another view");
    worst
}

/// A scene of `shapes`, each a root with its own material.
fn scene_of(shapes: &[(Primitive, Transform)]) -> Scene {
    let mut s = Scene::new();
    for (i, &(p, t)) in shapes.iter().enumerate() {
        let c = i as f32 / shapes.len().max(1) as f32;
        let m = s.add_material(Material::new(Vec3::new(0.8 - 0.5 * c, 0.3 + 0.4 * c, 0.4))).unwrap();
        let id = s.add_primitive(p, m).unwrap();
        s.set_transform(id, t).unwrap();
        s.add_root(id).unwrap();
    }
    s
}

fn case(name: impl Into<String>, scene: &Scene, camera: Camera, settings: RenderSettings) -> Case {
    Case { name: name.into(), tape: Tape::compile(scene).unwrap(), camera, settings, lighting: Lighting::default() }
}

fn at(p: Vec3) -> Transform {
    Transform::from_translation(p)
}

/// A box and a sphere in two materials, blended by `blend`.
fn box_and_sphere(blend: Blend) -> Scene {
    let mut s = Scene::new();
    let m0 = s.add_material(Material::new(Vec3::new(0.8, 0.2, 0.2))).unwrap();
    let m1 = s.add_material(Material { albedo: Vec3::new(0.2, 0.3, 0.9), roughness: 0.3, metalness: 0.5 }).unwrap();
    let a = s.add_primitive(Primitive::Box { half_extents: Vec3::splat(0.6) }, m0).unwrap();
    let b = s.add_primitive(Primitive::Sphere { radius: 0.75 }, m1).unwrap();
    s.set_transform(b, at(Vec3::new(0.4, 0.35, 0.3))).unwrap();
    let u = s.add_blend(blend, a, b).unwrap();
    s.add_root(u).unwrap();
    s
}

/// k = 0, 1e-12 and 1e-6 give the hard blend's picture, per path, for every smooth
/// operation and kernel: the bound is ROUNDING, since the two fields differ by at most
/// `k` (under 1e-6, far below the hit tolerance of about 1e-2 here).
#[test]
fn tiny_blend_radius_is_the_hard_blend() {
    let camera = Camera::perspective(Vec3::new(2.2, 1.8, 3.0), Vec3::ZERO, 40.0);
    let hard_of = |op| match op {
        BlendOp::SmoothUnion => BlendOp::Union,
        BlendOp::SmoothIntersection => BlendOp::Intersection,
        _ => BlendOp::Subtraction,
    };
    for op in [BlendOp::SmoothUnion, BlendOp::SmoothIntersection, BlendOp::SmoothSubtraction] {
        let hard = render_views(&case(op.name(), &box_and_sphere(Blend::hard(hard_of(op))), camera, settings(48)));
        for &kernel in SmoothKernel::ALL {
            for k in [0.0, 1e-12, 1e-6] {
                let name = format!("{} {} k={k:e}", op.name(), kernel.name());
                let c = case(&name, &box_and_sphere(Blend::smooth(op, k).with_kernel(kernel)), camera, settings(48));
                let v = render_views(&c);
                assert_match_f64(&c, &v, ROUNDING);
                for ((path, a), (_, b)) in v.all().into_iter().zip(hard.all()) {
                    assert_agree(&format!("{name} [{path} vs hard]"), a, b, ROUNDING);
                }
            }
        }
    }
}

/// k = 1e3 around objects of size 1: the blob is a sphere-like shape of radius about
/// 1e3; every path stays finite and agrees with f64 to ROUNDING.
#[test]
fn huge_blend_radius_stays_finite() {
    for &kernel in SmoothKernel::ALL {
        for op in [BlendOp::SmoothUnion, BlendOp::SmoothIntersection, BlendOp::SmoothSubtraction] {
            let name = format!("{} {} k=1e3", op.name(), kernel.name());
            let camera = Camera::perspective(Vec3::new(2200.0, 1800.0, 3000.0), Vec3::ZERO, 40.0);
            let s = RenderSettings { max_distance: 1e4, ..settings(48) };
            let c = case(&name, &box_and_sphere(Blend::smooth(op, 1e3).with_kernel(kernel)), camera, s);
            let v = render_views(&c);
            assert_match_f64(&c, &v, ROUNDING);
        }
    }
}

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
    let ab = scene.add_blend(Blend::hard(BlendOp::Union), a, b).unwrap();
    let all = scene.add_blend(Blend::hard(BlendOp::Union), ab, g).unwrap();
    scene.set_transform(all, at(offset)).unwrap();
    scene.add_root(all).unwrap();
    // Integer offsets, so that the f32 eye is exact at 1e7 too.
    let camera = Camera::perspective(offset + Vec3::new(1.0, 2.0, 4.0) * s, offset, 45.0);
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
/// hits hold at every scale.
#[test]
fn extreme_scales_give_the_same_picture() {
    let (unit, shapes) = framed(1.0, Vec3::ZERO);
    let reference = render_views(&unit);
    assert_closed_form("scale 1 [cpu-f64]", &unit, &reference.f64, &shapes, 1e-6);
    for s in [1e-4f32, 1e4] {
        let (c, shapes) = framed(s, Vec3::ZERO);
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
        for ((path, a), (_, b)) in v.all().into_iter().zip(reference.all()) {
            assert_agree(&format!("{} [{path} vs scale 1]", c.name), &unscaled(a, s as f64), b, ROUNDING);
            // f32 arithmetic: about 1e-7 per operation over a few hundred steps.
            let slack = if path == "cpu-f64" { 1e-6 } else { 2e-5 };
            assert_closed_form(&format!("{} [{path}]", c.name), &c, a, &shapes, slack);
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
            let slack = if path == "cpu-f64" { 1e-6 } else { 2e-5 };
            assert_closed_form(&format!("{} [{path}]", c.name), &c, a, &shapes, slack);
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
    let camera = Camera::perspective(Vec3::new(1.0, 1.0, 6.0), Vec3::new(1.0, 1.0, 0.0), 50.0);
    let c = case("grazing", &scene, camera, settings(49));
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    for (path, f) in v.all() {
        let slack = if path == "cpu-f64" { 1e-6 } else { 2e-5 };
        assert_closed_form(&format!("grazing [{path}]"), &c, f, &shapes, slack);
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
        let camera = Camera::perspective(Vec3::new(0.3, 0.2, 0.1), Vec3::new(1.0, 0.0, 0.0), 60.0);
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
    let camera = Camera::perspective(Vec3::new(0.0, 0.0, 4.0), Vec3::new(0.0, -0.3, 0.0), 50.0);
    let c = case("on a surface", &scene, camera, settings(48));
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    let sphere = Shape::Sphere { c: DVec3::new(0.0, 0.9, 0.0), r: 0.6 };
    let s = &c.settings;
    let (cone, _) = c.camera.pixel_footprint(s.height);
    let tol = |t: f64| s.epsilon as f64 * cone * t;
    let ambiguous = |t: f64| 2.0 * tol(t);
    for (path, f) in v.all() {
        for j in 0..s.height {
            for i in 0..s.width {
                let (o, d) = c.camera.ray(i, j, s.width, s.height);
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
        let c = case(name, &scene, Camera::perspective(eye, Vec3::ZERO, 45.0), settings(64));
        let v = render_views(&c);
        // A flat face makes the stopping step flip between paths on many pixels (the
        // distance falls under the tolerance at a different step), moving the depth by up to
        // tol / cos: that bound is checked per pixel against the closed form below.
        assert_match_f64(&c, &v, Bound { depth_rel: f64::INFINITY, ..ROUNDING });
        for (path, f) in v.all() {
            let slack = if path == "cpu-f64" { 1e-6 } else { 2e-5 };
            assert_closed_form(&format!("{name} [{path}]"), &c, f, &shapes, slack);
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
    let camera = Camera::perspective(Vec3::new(0.5, 2.0, 3.0), Vec3::new(0.0, 0.1, 0.0), 50.0);
    let c = Case {
        settings: RenderSettings { max_distance: 12.0, ..settings(64) },
        ..case("degenerate", &scene, camera, settings(64))
    };
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    for (path, f) in v.all() {
        let slack = if path == "cpu-f64" { 1e-6 } else { 2e-5 };
        assert_closed_form(&format!("degenerate [{path}]"), &c, f, &shapes, slack);
    }
}

/// Two coincident spheres in a union, of one material and of two: on every path, the
/// picture is bit-identical to the first sphere alone (`min(a, a) = a`, and ties keep
/// `a`'s material), so the surface cannot sparkle.
#[test]
fn coincident_surfaces_do_not_sparkle() {
    let camera = Camera::perspective(Vec3::new(0.4, 1.0, 3.0), Vec3::ZERO, 45.0);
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
        let u = scene.add_blend(Blend::hard(BlendOp::Union), a, b).unwrap();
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
    let camera = Camera::perspective(Vec3::new(0.4, 1.0, 3.0), Vec3::ZERO, 45.0);
    for blend in [Blend::hard(BlendOp::Subtraction), Blend::smooth(BlendOp::SmoothSubtraction, 0.1)] {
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

/// Spheres along a helix, `leaves` of them, joined by `join`: as a left-deep chain or a
/// balanced tree.
fn spheres(leaves: usize, radius: f32, join: Blend, balanced: bool) -> Scene {
    let mut s = Scene::new();
    let m0 = s.add_material(Material::new(Vec3::new(0.8, 0.4, 0.2))).unwrap();
    let m1 = s.add_material(Material::new(Vec3::new(0.2, 0.5, 0.8))).unwrap();
    let mut level: Vec<_> = (0..leaves)
        .map(|i| {
            let id = s.add_primitive(Primitive::Sphere { radius }, if i % 2 == 0 { m0 } else { m1 }).unwrap();
            let a = i as f32 * 2.399;
            let p = Vec3::new(a.cos(), (i as f32 / leaves as f32) - 0.5, a.sin()) * 0.8;
            s.set_transform(id, at(p)).unwrap();
            id
        })
        .collect();
    while level.len() > 1 {
        level = if balanced {
            level.chunks(2).map(|c| s.add_blend(join, c[0], c[1]).unwrap()).collect()
        } else {
            let mut rest = vec![s.add_blend(join, level[0], level[1]).unwrap()];
            rest.extend_from_slice(&level[2..]);
            rest
        };
    }
    s.add_root(level[0]).unwrap();
    s
}

/// A chain of 4096 smooth blends, a balanced tree of 4096 leaves, and a smooth union of
/// 1024 spheres whose blend supports overlap (4k = 0.2 against neighbours about 0.05
/// apart): finite, and ROUNDING against f64 (the f32 error of a minimum does not grow
/// with the number of operands, and each smooth step is Lipschitz). Shadows are off:
/// llvmpipe ends a pixel's loops at 65535 iterations, and shadow rays over 8193
/// instructions pass that even unrolled (`docs/stability.md`).
#[test]
fn deep_and_wide_trees_are_stable() {
    trees(&[("1024 overlapping smooth unions", spheres(1024, 0.06, Blend::smooth(BlendOp::SmoothUnion, 0.05), true))]);
}

/// The chain of 4096 smooth blends and the balanced tree of 4096 leaves, as above. On
/// llvmpipe the interpreter runs 16 instructions per iteration here: unrolled four ways,
/// a pixel's march, normal taps and material pass over 8193 instructions added up past
/// the driver's loop limit, and 2.9% of the chain's pixels had the wrong colour
/// (`docs/stability.md`).
#[test]
fn trees_of_4096_leaves_are_stable() {
    trees(&[
        ("chain of 4096 smooth blends", spheres(4097, 0.05, Blend::smooth(BlendOp::SmoothUnion, 0.02), false)),
        ("balanced tree of 4096 leaves", spheres(4096, 0.05, Blend::smooth(BlendOp::SmoothUnion, 0.02), true)),
    ]);
}

fn trees(scenes: &[(&str, Scene)]) {
    let camera = Camera::perspective(Vec3::new(0.0, 1.5, 3.0), Vec3::ZERO, 45.0);
    let s = RenderSettings { shadow_steps: 0, ..settings(32) };
    for (name, scene) in scenes {
        let c = case(*name, scene, camera, s);
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
    }
}

/// Ellipsoids of axis ratio 1000 (a bound, not a distance), and a smooth intersection:
/// finite, never beyond the closed-form ellipsoid surface (a lower bound cannot pass it,
/// though it may stop short of it),
/// and ROUNDING against f64 for mask and colour. Depth: as for the thin slab, the stop
/// step may flip, moving the depth within the pixel's tolerance.
#[test]
fn non_exact_fields_are_stable() {
    let camera = Camera::perspective(Vec3::new(1.2, 1.6, 3.0), Vec3::ZERO, 45.0);
    for (name, radii) in
        [("flat ellipsoid", Vec3::new(1.0, 1e-3, 0.8)), ("needle ellipsoid", Vec3::new(1.2, 1.2e-3, 1.2e-3))]
    {
        let scene = scene_of(&[(Primitive::Ellipsoid { radii }, Transform::IDENTITY)]);
        let c = case(name, &scene, camera, settings(64));
        let v = render_views(&c);
        assert_match_f64(&c, &v, Bound { depth_rel: f64::INFINITY, ..ROUNDING });
        let r = radii.as_dvec3();
        let s = &c.settings;
        for (path, f) in v.all() {
            for j in 0..s.height {
                for i in 0..s.width {
                    // The ray in the ellipsoid's unit-sphere coordinates.
                    let (o, d) = c.camera.ray(i, j, s.width, s.height);
                    let (ou, du) = (o / r, d / r);
                    let (a, b, cc) = (du.length_squared(), ou.dot(du), ou.length_squared() - 1.0);
                    let disc = b * b - a * cc;
                    let depth = f.depth[(j * s.width + i) as usize] as f64;
                    if disc >= 0.0 {
                        let t = (-b - disc.sqrt()) / a;
                        assert!(
                            depth <= t * (1.0 + 2e-5) || depth.is_infinite(),
                            "{name} [{path}]: depth {depth} > {t}"
                        );
                    }
                }
            }
        }
    }
    for &kernel in SmoothKernel::ALL {
        let name = format!("smooth intersection {}", kernel.name());
        let scene = box_and_sphere(Blend::smooth(BlendOp::SmoothIntersection, 0.2).with_kernel(kernel));
        let c = case(&name, &scene, camera, settings(64));
        let v = render_views(&c);
        assert_match_f64(&c, &v, Bound { depth_rel: f64::INFINITY, ..ROUNDING });
    }
}

/// A steep smooth blend: two spheres whose distances differ by up to about 1 across the
/// view, joined with k = 1e-4. The CPU normals stay finite, and their angle to the f64
/// normals is small: the 99th percentile within 1e-3 rad (the f32 error of a tap is
/// about 1e-7 |p| over a tap spacing of about 3e-3 t, so 1e-4 even after the blend's
/// curvature), and ROUNDING for the GPU's colour.
#[test]
fn stiff_blend_has_continuous_normals() {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::new(0.7, 0.6, 0.3))).unwrap();
    let a = s.add_primitive(Primitive::Sphere { radius: 0.7 }, m).unwrap();
    let b = s.add_primitive(Primitive::Sphere { radius: 0.5 }, m).unwrap();
    s.set_transform(b, at(Vec3::new(0.9, 0.3, 0.0))).unwrap();
    let u = s.add_blend(Blend::smooth(BlendOp::SmoothUnion, 1e-4), a, b).unwrap();
    s.add_root(u).unwrap();
    let camera = Camera::perspective(Vec3::new(0.3, 0.8, 3.0), Vec3::new(0.3, 0.1, 0.0), 45.0);
    let c = case("stiff blend", &s, camera, settings(64));
    let v = render_views(&c);
    assert_match_f64(&c, &v, Bound { depth_rel: f64::INFINITY, ..ROUNDING });
    let (n32, n64) = (v.f32.normals.as_ref().unwrap(), v.f64.normals.as_ref().unwrap());
    let mut errors: Vec<f64> = (0..n32.len())
        .filter(|&px| v.f32.depth[px].is_finite() && v.f64.depth[px].is_finite())
        .map(|px| Vec3::from(n32[px]).as_dvec3().angle_between(Vec3::from(n64[px]).as_dvec3()))
        .collect();
    errors.sort_by(f64::total_cmp);
    let p99 = errors[errors.len() * 99 / 100];
    assert!(p99 <= 1e-3, "stiff blend: 99th-percentile normal error {p99:e} rad");
}

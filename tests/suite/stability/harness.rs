//! The suite's harness: a case rendered on every path, each render checked for sanity
//! and completeness, held to the f64 reference and to closed-form ray hits.

use glam::Vec3;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::{encode_srgb, render};
use sdfmarch::gpu::{RenderTargets, Renderer};
use sdfmarch::scene::{Blend, Camera, Lighting, Material, Primitive, Projection, RenderSettings, Scene, Transform};
use sdfmarch::{Error, Frame, GpuError};

use crate::common::agree::{Bound, ROUNDING, assert_agree};
use crate::common::gpu::{poison, shared};
use crate::common::rays::Rays;
use crate::common::shapes::Shape;

/// A scene with its view, ready to render.
pub struct Case {
    pub name: String,
    pub tape: Tape,
    pub camera: Camera,
    pub settings: RenderSettings,
    pub lighting: Lighting,
}

/// Agreement to the hit band, not to rounding: a march accepts a hit anywhere its pixel's
/// cone touches the surface (`docs/march.md`), so where two paths settle a contact apart,
/// or leave it unsettled, their depths differ by up to `epsilon` times the pixel's size,
/// relative `epsilon * cone` in a perspective view (the centre pixel's cone, the widest).
pub fn hit_band(case: &Case) -> Bound {
    let (cone, _) = case.camera.pixel_footprint(case.settings.height);
    assert!(cone > 0.0, "{}: a relative hit band needs a perspective view", case.name);
    Bound { depth_rel: case.settings.epsilon as f64 * cone, ..ROUNDING }
}

/// The three renders of a case.
pub struct Views {
    pub f64: Frame,
    pub f32: Frame,
    pub gpu: Option<Frame>,
}

impl Views {
    /// The renders held to the f64 reference, by name.
    pub fn approximations(&self) -> Vec<(&'static str, &Frame)> {
        let mut v = vec![("cpu-f32", &self.f32)];
        if let Some(g) = &self.gpu {
            v.push(("gpu", g));
        }
        v
    }

    /// Every render, by name.
    pub fn all(&self) -> Vec<(&'static str, &Frame)> {
        let mut v = vec![("cpu-f64", &self.f64)];
        v.extend(self.approximations());
        v
    }
}

pub fn background(l: &Lighting) -> [u8; 3] {
    let b = l.background;
    [encode_srgb(b.x as f64), encode_srgb(b.y as f64), encode_srgb(b.z as f64)]
}

/// Renders `case` three ways and checks each render's sanity and completeness. The GPU
/// must render it wherever a GPU renderer exists (without one, `common::gpu::skip` says
/// so, and fails under `SDFMARCH_REQUIRE_GPU`).
pub fn render_views(case: &Case) -> Views {
    views(case, false)
}

/// [`render_views`] for a case whose frame llvmpipe's loop limit may refuse
/// (`GpuError::LoopLimit`), where the GPU's view is then `None`.
pub fn render_views_past_loop_limits(case: &Case) -> Views {
    views(case, true)
}

fn views(case: &Case, loop_limit: bool) -> Views {
    let f64 = render::<f64>(&case.tape, &case.camera, &case.lighting, &case.settings).expect("f64 render");
    let f32 = render::<f32>(&case.tape, &case.camera, &case.lighting, &case.settings).expect("f32 render");
    let gpu = shared().and_then(|mut r| {
        let frame = gpu_render(&mut r, case);
        assert!(frame.is_some() || loop_limit, "{} [gpu]: refused by llvmpipe's loop limit", case.name);
        frame
    });
    let views = Views { f64, f32, gpu };
    let bg = background(&case.lighting);
    for (path, f) in views.all() {
        assert_sane(&format!("{} [{path}]", case.name), f, bg, if path == "gpu" { 1 } else { 0 });
    }
    views
}

/// Renders on the GPU into poisoned targets, and checks that every texel was written;
/// `None` where llvmpipe's loop limit refuses the frame (a software adapter, and a pixel
/// whose worst case passes what the unrolled interpreter covers), the one refusal
/// accepted.
fn gpu_render(r: &mut Renderer, case: &Case) -> Option<Frame> {
    let s = &case.settings;
    r.upload(&case.tape).expect("upload");
    let mut targets = RenderTargets::new(r.device(), s.width, s.height).expect("targets");
    if s.shading {
        targets = targets.with_surface();
    }
    poison(r, &targets);
    let name = &case.name;
    let frame = match r.render_to(&targets, &case.camera, &case.lighting, s) {
        Err(Error::Gpu(GpuError::LoopLimit { .. })) if r.is_software() => return None,
        frame => frame.expect("GPU render"),
    };
    assert!(frame.color.pixels().all(|p| p.0[3] == 255), "{name} [gpu]: a colour texel kept its poison");
    assert!(frame.depth.iter().all(|d| !d.is_nan()), "{name} [gpu]: a depth texel kept its poison");
    let normals = frame.normals.iter().flatten().flatten();
    assert!(normals.clone().all(|n| !n.is_nan()), "{name} [gpu]: a surface texel kept its poison");
    Some(frame)
}

/// No NaN or -inf depth; unit normals on hits and zero ones on misses (where the path
/// returns normals); the background colour, within `bg_tol`, on misses.
pub fn assert_sane(name: &str, f: &Frame, bg: [u8; 3], bg_tol: u8) {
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

/// The f32 and GPU renders against the f64 reference.
pub fn assert_match_f64(case: &Case, views: &Views, bound: Bound) {
    for (path, f) in views.approximations() {
        assert_agree(&format!("{} [{path} vs cpu-f64]", case.name), f, &views.f64, bound);
    }
}

/// `frame` with its depth divided by `s`, to compare a scene scaled by `s` with the original.
pub fn unscaled(frame: &Frame, s: f64) -> Frame {
    let mut f = frame.clone();
    for d in &mut f.depth {
        *d = (*d as f64 / s) as f32;
    }
    f
}

/// What the closed form says of one pixel's ray.
#[derive(Clone, Copy, Debug)]
pub enum Expect {
    /// It passes within twice its hit tolerance of a silhouette it misses, or of another
    /// surface before its hit, or hits past `max_distance` less that: either answer is
    /// right, at a depth that depends on where the march's lattice points fall.
    Ambiguous,
    /// It misses.
    Miss,
    /// It hits first at `t`, where a depth may fall short by `short` (the tolerance over
    /// the incidence cosine), before the path's arithmetic slack.
    Hit { t: f64, short: f64 },
}

/// The closed form's verdict on each pixel of `case`, whose scene is `shapes`, as the
/// module documentation explains.
pub fn expected(case: &Case, shapes: &[Shape]) -> Vec<Expect> {
    let s = &case.settings;
    let rays = Rays::new(&case.camera, s.width, s.height);
    let perspective = matches!(case.camera.projection, Projection::Perspective { .. });
    let (eps, max_d) = (s.epsilon as f64, s.max_distance as f64);
    let flat_floor = rays.flat_floor(case.tape.bounds(), max_d);
    let mut out = Vec::with_capacity((s.width * s.height) as usize);
    for j in 0..s.height {
        for i in 0..s.width {
            // The rays and hit tolerances of the conventions (`common::rays`); a perspective
            // one is at least 16 * 2^-24 of the distance, and an orthographic one
            // `Rays::flat_floor`, as `march` documents.
            let (o, d) = rays.ray(i, j);
            let floor = if perspective { 16.0 / (1u64 << 24) as f64 } else { 0.0 };
            let hit_tol = |t: f64| rays.tol(eps, t, d).max(floor * t).max(flat_floor);
            // Twice the hit tolerance marks a ray ambiguous.
            let tol = |t: f64| 2.0 * hit_tol(t);
            let nearest = shapes
                .iter()
                .enumerate()
                .filter_map(|(k, sh)| sh.hit(o, d).map(|(t, n)| (t, n, k)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            out.push(match nearest {
                Some((t, n, k)) if t + tol(t) < max_d => {
                    if shapes.iter().enumerate().all(|(m, sh)| m == k || sh.min_clearance(o, d, t, &tol) > 0.0) {
                        Expect::Hit { t, short: hit_tol(t) / -n.dot(d) }
                    } else {
                        Expect::Ambiguous
                    }
                }
                Some(_) => Expect::Ambiguous,
                None if shapes.iter().any(|sh| sh.min_clearance(o, d, max_d, &tol) <= 0.0) => Expect::Ambiguous,
                None => Expect::Miss,
            });
        }
    }
    out
}

/// Holds `path`'s `frame` of `case` to the closed-form hits of `shapes` (the scene drawn,
/// as analytic shapes), as the module documentation explains, with the relative depth
/// error of the path's arithmetic as slack: 1e-6 in f64, 2e-5 in f32 (about 1e-7 per
/// operation over a few hundred steps). Returns the worst `(t* - depth) / t*` over
/// decided hits.
pub fn assert_closed_form(case: &Case, path: &str, frame: &Frame, shapes: &[Shape]) -> f64 {
    let what = format!("{} [{path}]", case.name);
    let slack = if path == "cpu-f64" { 1e-6 } else { 2e-5 };
    let (mut decided, mut worst) = (0usize, 0f64);
    let expect = expected(case, shapes);
    let width = case.settings.width as usize;
    for (px, e) in expect.iter().enumerate() {
        let (i, j, depth) = (px % width, px / width, frame.depth[px] as f64);
        match *e {
            Expect::Ambiguous => continue,
            Expect::Hit { t, short } => {
                let bound = short + slack * t;
                assert!(
                    depth.is_finite() && depth <= t + slack * t && t - depth <= bound,
                    "{what}: pixel ({i}, {j}) has depth {depth}, the surface is at {t} (allowed {bound} short)"
                );
                worst = worst.max((t - depth) / t);
            }
            Expect::Miss => assert_eq!(depth, f64::INFINITY, "{what}: pixel ({i}, {j}) should miss"),
        }
        decided += 1;
    }
    let total = expect.len();
    assert!(decided * 10 >= total * 8, "{what}: only {decided} of {total} pixels decided; pick another view");
    worst
}

/// `frame` with the pixels that `expect` marks ambiguous taken from `other`: what two
/// renders of one view can be compared on where their lattices differ.
pub fn decided_only(frame: &Frame, other: &Frame, expect: &[Expect]) -> Frame {
    let mut f = frame.clone();
    for (px, _) in expect.iter().enumerate().filter(|(_, e)| matches!(e, Expect::Ambiguous)) {
        f.depth[px] = other.depth[px];
        let (x, y) = (px as u32 % f.width, px as u32 / f.width);
        f.color.put_pixel(x, y, *other.color.get_pixel(x, y));
        if let (Some(n), Some(m)) = (f.normals.as_mut(), other.normals.as_ref()) {
            n[px] = m[px];
        }
        if let (Some(n), Some(m)) = (f.material_ids.as_mut(), other.material_ids.as_ref()) {
            n[px] = m[px];
        }
    }
    f
}

/// A scene of `shapes`, each a root with its own material.
pub fn scene_of(shapes: &[(Primitive, Transform)]) -> Scene {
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

pub fn case(name: impl Into<String>, scene: &Scene, camera: Camera, settings: RenderSettings) -> Case {
    Case { name: name.into(), tape: Tape::compile(scene).unwrap(), camera, settings, lighting: Lighting::default() }
}

pub fn at(p: Vec3) -> Transform {
    Transform::from_translation(p)
}

/// A box and a sphere in two materials, blended by `blend`.
pub fn box_and_sphere(blend: Blend) -> Scene {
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

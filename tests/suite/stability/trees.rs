//! Deep and wide trees, bound fields and stiff blends.

use glam::Vec3;
use sdfmarch::scene::{Blend, Camera, Material, Primitive, RenderSettings, Scene, SmoothKernel, Transform};

use super::harness::{
    Views, assert_match_f64, at, box_and_sphere, case, render_views, render_views_past_loop_limits, scene_of,
};
use crate::common::agree::ROUNDING;
use crate::common::rays::Rays;
use crate::common::settings;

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
/// instructions pass that even unrolled (`docs/stability.md`). At most 120 steps, which
/// every ray finishes within: 120 steps over the 2047 instructions keep llvmpipe's
/// interpreter unrolled four ways, not sixteen, whose compile takes minutes with a cold
/// shader cache.
#[test]
fn deep_and_wide_trees_are_stable() {
    let scene = spheres(1024, 0.06, Blend::smooth_union(0.05), true);
    let views = trees(&[("1024 overlapping smooth unions", scene)], false, 120);
    for f in [&views[0].f64, &views[0].f32] {
        assert_eq!(f.stats.out_of_steps, 0, "every ray finishes within 120 steps");
    }
}

/// The chain of 4096 smooth blends and the balanced tree of 4096 leaves, as above. On
/// llvmpipe a pixel's worst case, 256 steps over 8193 instructions, passes what even the
/// interpreter unrolled 16 ways can prove within the driver's loop limit, so the GPU
/// refuses the frame (`GpuError::LoopLimit`) and the f32 CPU path alone is held to f64;
/// unrolled four ways, 2.9% of the chain's pixels once had the wrong colour
/// (`docs/stability.md`). Other adapters render it.
#[test]
fn trees_of_4096_leaves_are_stable() {
    let views = trees(
        &[
            ("chain of 4096 smooth blends", spheres(4097, 0.05, Blend::smooth_union(0.02), false)),
            ("balanced tree of 4096 leaves", spheres(4096, 0.05, Blend::smooth_union(0.02), true)),
        ],
        true,
        RenderSettings::default().max_steps,
    );
    let software = crate::common::gpu::shared().map(|r| r.is_software());
    for v in views {
        assert_eq!(v.gpu.is_some(), software == Some(false), "the GPU renders exactly where it has no loop limit");
    }
}

/// Each scene's views at most `max_steps` steps, held to f64; `loop_limit`: llvmpipe may
/// refuse them.
fn trees(scenes: &[(&str, Scene)], loop_limit: bool, max_steps: u32) -> Vec<Views> {
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.5, 3.0), Vec3::ZERO, 45.0);
    let s = RenderSettings { shadow_steps: 0, max_steps, ..settings(32) };
    scenes
        .iter()
        .map(|(name, scene)| {
            let c = case(*name, scene, camera, s);
            let v = if loop_limit { render_views_past_loop_limits(&c) } else { render_views(&c) };
            assert_match_f64(&c, &v, ROUNDING);
            v
        })
        .collect()
}

/// Ellipsoids of axis ratio 1000 (a bound, not a distance), and a smooth intersection:
/// finite, never beyond the closed-form ellipsoid surface (a lower bound cannot pass it,
/// though it may stop short of it), a hit wherever the ray passes well inside the
/// silhouette, and ROUNDING against f64 (each path settles its hits on the surface).
#[test]
fn non_exact_fields_are_stable() {
    let camera = Camera::perspective_degrees(Vec3::new(1.2, 1.6, 3.0), Vec3::ZERO, 45.0);
    for (name, radii) in
        [("flat ellipsoid", Vec3::new(1.0, 1e-3, 0.8)), ("needle ellipsoid", Vec3::new(1.2, 1.2e-3, 1.2e-3))]
    {
        let scene = scene_of(&[(Primitive::Ellipsoid { radii }, Transform::IDENTITY)]);
        let c = case(name, &scene, camera, settings(64));
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
        let r = radii.as_dvec3();
        let s = &c.settings;
        let rays = Rays::new(&c.camera, s.width, s.height);
        for (path, f) in v.all() {
            for j in 0..s.height {
                for i in 0..s.width {
                    // The ray in the ellipsoid's unit-sphere coordinates.
                    let (o, d) = rays.ray(i, j);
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
                        // A ray that passes within 0.9 of the centre in the unit sphere's
                        // coordinates crosses the surface well inside its silhouette: a hit.
                        let closest = (cc + 1.0 - b * b / a).max(0.0).sqrt();
                        assert!(closest > 0.9 || depth.is_finite(), "{name} [{path}]: pixel ({i}, {j}) misses");
                    }
                }
            }
        }
    }
    for &kernel in SmoothKernel::ALL {
        let name = format!("smooth intersection {}", kernel.name());
        let scene = box_and_sphere(Blend::smooth_intersection(0.2).with_kernel(kernel));
        let c = case(&name, &scene, camera, settings(64));
        let v = render_views(&c);
        assert_match_f64(&c, &v, ROUNDING);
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
    let u = s.add_blend(Blend::smooth_union(1e-4), a, b).unwrap();
    s.add_root(u).unwrap();
    let camera = Camera::perspective_degrees(Vec3::new(0.3, 0.8, 3.0), Vec3::new(0.3, 0.1, 0.0), 45.0);
    let c = case("stiff blend", &s, camera, settings(64));
    let v = render_views(&c);
    assert_match_f64(&c, &v, ROUNDING);
    let (n32, n64) = (v.f32.normals.as_ref().unwrap(), v.f64.normals.as_ref().unwrap());
    let mut errors: Vec<f64> = (0..n32.len())
        .filter(|&px| v.f32.depth[px].is_finite() && v.f64.depth[px].is_finite())
        .map(|px| Vec3::from(n32[px]).as_dvec3().angle_between(Vec3::from(n64[px]).as_dvec3()))
        .collect();
    errors.sort_by(f64::total_cmp);
    let p99 = errors[errors.len() * 99 / 100];
    assert!(p99 <= 1e-3, "stiff blend: 99th-percentile normal error {p99:e} rad");
}

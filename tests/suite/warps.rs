//! The warps (twist, bend, displace) against their geometry, written here from
//! `Modifier`'s definitions: the child's exact distance at the point the warp moves, or
//! plus the displacement. A turn keeps a sphere about its axis; every warp's value is a
//! bound that never reaches past its surface, and is within the stretch where the point
//! is of the field there; the CPU and GPU renders stop where that field's surface is.

use crate::common;

use common::Rng;
use common::gpu::{gpu_frame, shared};
use common::rays::Rays;
use common::settings;
use glam::{DQuat, DVec3, Quat, Vec3};
use sdfmarch::Frame;
use sdfmarch::compile::Tape;
use sdfmarch::cpu::distance;
use sdfmarch::gpu::KernelKind;
use sdfmarch::scene::{Camera, Lighting, Material, Modifier, Primitive, Projection, RenderSettings, Scene, Transform};

/// One warped shape: its scene (the warp its one root, under a transform of its own), its
/// field from the definition, the sphere that holds its surface, and the largest its
/// field's slope is inside that sphere (`1 + rate r` at the distance `r` from a turn's
/// axis, `1 + amplitude frequency` for a displacement).
struct Warped {
    name: &'static str,
    scene: Scene,
    field: Box<dyn Fn(DVec3) -> f64>,
    /// The field's stretch at a world point, where the bound divides by it.
    stretch: Box<dyn Fn(DVec3) -> f64>,
    centre: DVec3,
    radius: f64,
    slope: f64,
}

fn box_sd(p: DVec3, h: DVec3) -> f64 {
    let q = p.abs() - h;
    q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
}

/// A point turned about y by `a` radians, by the right hand, as a twist turns it.
fn about_y(p: DVec3, a: f64) -> DVec3 {
    let (s, c) = a.sin_cos();
    DVec3::new(c * p.x + s * p.z, p.y, c * p.z - s * p.x)
}

/// A point turned about z by `a` radians, by the right hand, as a bend turns it.
fn about_z(p: DVec3, a: f64) -> DVec3 {
    let (s, c) = a.sin_cos();
    DVec3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z)
}

/// `modifier` of `child` as the scene's one root, the modifier under `place`.
fn warped_scene(child: Primitive, modifier: Modifier, place: Transform) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new(Vec3::new(0.8, 0.5, 0.3))).unwrap();
    let c = s.add_primitive(child, m).unwrap();
    let w = s.add_modifier(modifier, c).unwrap();
    s.set_transform(w, place).unwrap();
    s.add_root(w).unwrap();
    s
}

/// A box twisted by 2.5 radians a unit, under a turned, moved frame scaled by 1.25; a
/// thin bar bent by 0.7 radians a unit; a sphere displaced by 0.05 at frequency 12.
fn cases() -> Vec<Warped> {
    let (rate, h) = (2.5, DVec3::new(0.25, 0.8, 0.2));
    let place = Transform {
        translation: Vec3::new(0.3, -0.1, 0.2),
        rotation: Quat::from_axis_angle(Vec3::new(0.3, 0.2, 1.0).normalize(), 0.4),
        scale: 1.25,
    };
    let (t, q, s) = (place.translation.as_dvec3(), place.rotation.as_dquat(), place.scale as f64);
    let frame = move |p: DVec3| q.conjugate() * (p - t) / s;
    let twisted = Warped {
        name: "twisted box",
        scene: warped_scene(Primitive::Box { half_extents: h.as_vec3() }, Modifier::Twist { rate: rate as f32 }, place),
        field: Box::new(move |p| s * box_sd(about_y(frame(p), rate * frame(p).y), h)),
        stretch: Box::new(move |p| 1.0 + rate * frame(p).x.hypot(frame(p).z)),
        centre: t,
        radius: s * h.length(),
        slope: 1.0 + rate * h.length(),
    };
    let (rate, h) = (0.7, DVec3::new(0.9, 0.1, 0.14));
    let bent = Warped {
        name: "bent bar",
        scene: warped_scene(
            Primitive::Box { half_extents: h.as_vec3() },
            Modifier::Bend { rate: rate as f32 },
            Transform::IDENTITY,
        ),
        field: Box::new(move |p| box_sd(about_z(p, rate * p.x), h)),
        stretch: Box::new(move |p| 1.0 + rate * p.x.hypot(p.y)),
        centre: DVec3::ZERO,
        radius: h.length(),
        slope: 1.0 + rate * h.length(),
    };
    let (a, f, r) = (0.05, 12.0, 0.5);
    let wave = move |p: DVec3| (f * p.x).sin() * (f * p.y).sin() * (f * p.z).sin();
    let displaced = Warped {
        name: "displaced sphere",
        scene: warped_scene(
            Primitive::Sphere { radius: r as f32 },
            Modifier::Displace { amplitude: a as f32, frequency: f as f32 },
            Transform::IDENTITY,
        ),
        field: Box::new(move |p| p.length() - r + a * wave(p)),
        stretch: Box::new(move |_| 1.0 + a * f),
        centre: DVec3::ZERO,
        radius: r + a,
        slope: 1.0 + a * f,
    };
    vec![twisted, bent, displaced]
}

/// A sphere about a twist's axis, or a bend's, turns into itself: outside it the warp's
/// value is the sphere's distance (the bound's sphere holds the sphere exactly, and the
/// turn's bound is below it), and inside it a bound of the depth, of its sign.
#[test]
fn a_turn_keeps_a_sphere_about_its_axis() {
    // A turn by a third of a turn about (1, 1, 1), whose quaternion is exact in f32.
    let place =
        Transform { translation: Vec3::new(0.4, -0.3, 0.2), rotation: Quat::from_xyzw(0.5, 0.5, 0.5, 0.5), scale: 1.5 };
    let (r, s) = (0.5, 1.5);
    let (t, q) = (place.translation.as_dvec3(), place.rotation.as_dquat());
    for (modifier, centre) in [
        (Modifier::Twist { rate: 3.0 }, DVec3::new(0.0, 0.3, 0.0)),
        (Modifier::Bend { rate: -2.0 }, DVec3::new(0.0, 0.0, 0.2)),
    ] {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::ONE)).unwrap();
        let ball = scene.add_primitive(Primitive::Sphere { radius: r as f32 }, m).unwrap();
        scene.set_transform(ball, Transform::from_translation(centre.as_vec3())).unwrap();
        let w = scene.add_modifier(modifier, ball).unwrap();
        scene.set_transform(w, place).unwrap();
        scene.add_root(w).unwrap();
        let tape = Tape::compile(&scene).unwrap();
        // The centre as the scene holds it, in f32.
        let world_centre = t + q * centre.as_vec3().as_dvec3() * s;
        let mut rng = Rng::new(41);
        let (mut outside, mut inside) = (0, 0);
        for _ in 0..4000 {
            let p = world_centre + rng.dvec(1.5);
            let (d, exact) = (distance::<f64>(&tape, p), (p - world_centre).length() - r * s);
            if exact > 0.0 {
                outside += 1;
                assert!((d - exact).abs() <= 1e-12 * (1.0 + p.length()), "{modifier:?} at {p}: {d} against {exact}");
            } else {
                inside += 1;
                assert!(exact <= d && d <= 0.0, "{modifier:?} at {p}: {d} against {exact}");
            }
        }
        assert!(outside > 1000 && inside > 100, "{outside} points outside, {inside} inside");
    }
}

/// At 20 000 points in and around each warped shape, the warp's value has its field's
/// sign, and near the surface, where the field is under 0.02, it is within 5% of the
/// field over the stretch at the point (the bound divides by the stretch where the point
/// is, not by the largest over the shape). At the first 2000, no surface lies within the
/// value's size of the point: along 8 random directions, the field keeps its sign at 48
/// points up to it.
#[test]
fn warps_never_reach_past_their_surface() {
    let mut rng = Rng::new(43);
    for w in cases() {
        let tape = Tape::compile(&w.scene).unwrap();
        let (mut near, mut checked) = (0, 0);
        for n in 0..20_000 {
            let p = w.centre + rng.dvec(1.5 * w.radius);
            let (d, g) = (distance::<f64>(&tape, p), (w.field)(p));
            if g.abs() < 1e-9 {
                continue;
            }
            assert_eq!(d < 0.0, g < 0.0, "{} at {p}: value {d}, field {g}", w.name);
            if g.abs() < 0.02 {
                near += 1;
                let tight = g.abs() / (w.stretch)(p);
                assert!(d.abs() >= 0.95 * tight, "{} at {p}: value {d}, field {g} over the stretch {tight}", w.name);
            }
            for _ in 0..if n < 2000 { 8 } else { 0 } {
                let u = rng.dvec(1.0).normalize();
                for k in 1..=48 {
                    let x = p + u * d.abs() * k as f64 / 48.0 * (1.0 - 1e-9);
                    let gx = (w.field)(x);
                    assert!(gx.abs() < 1e-12 || (gx < 0.0) == (g < 0.0), "{}: {d} at {p}, but {gx} at {x}", w.name);
                    checked += 1;
                }
            }
        }
        assert!(near > 30 && checked > 700_000, "{}: {near} points near the surface, {checked} checked", w.name);
    }
}

/// The oracle's first contact along the ray from `o` in the unit direction `u` (up to
/// `far`): sphere tracing by the field over its largest slope inside the shape's sphere
/// (a bound there, since the way from a point inside it to the surface stays inside), by
/// the distance to the sphere outside it, until the field is under `1e-9`.
fn oracle_hit(w: &Warped, o: DVec3, u: DVec3, far: f64) -> Option<f64> {
    let mut t = 0.0;
    for _ in 0..200_000 {
        let p = o + u * t;
        let out = (p - w.centre).length() - w.radius;
        let step = if out > 1e-6 { out } else { (w.field)(p) / w.slope };
        if step < 1e-9 {
            return Some(t);
        }
        t += step;
        if t > far {
            return None;
        }
    }
    panic!("{}: the oracle's march from {o} along {u} did not end", w.name)
}

/// The view of each shape, in perspective, from a turned side.
fn view(w: &Warped) -> Camera {
    let eye = w.centre + DQuat::from_rotation_y(0.6) * DVec3::new(0.3, 0.8, 3.2) * w.radius.max(0.8);
    Camera {
        eye: eye.as_vec3(),
        target: w.centre.as_vec3(),
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y_degrees: 40.0 },
    }
}

/// Holds `frame` of `w`, rendered with settings `s`, to the oracle: every pixel whose ray
/// the oracle finds a contact on hits, no hit lies past the oracle's contact by more than
/// the pixel's tolerance, and each hit stops where the field is at most three times the
/// shape's slope times that tolerance (a contact of the pixel's cone, through the bound:
/// where the bound is the tolerance, the field is at most about twice the stretch times
/// it). A ray that runs out of steps is counted as such (`RenderStats::out_of_steps`, which
/// the CLI warns of) and not held; at most `out_of_steps` of them.
fn assert_holds_to_the_oracle(
    w: &Warped,
    frame: &Frame,
    camera: &Camera,
    path: &str,
    s: &RenderSettings,
    out_of_steps: u64,
) {
    let counted = frame.counts.iter().filter(|c| c[0] >= s.max_steps).count() as u64;
    assert_eq!(frame.stats.out_of_steps, counted, "{} on {path}: rays out of steps, counted", w.name);
    assert!(counted <= out_of_steps, "{} on {path}: {counted} rays out of steps", w.name);
    let rays = Rays::new(camera, frame.width, frame.height);
    let mut hits = 0;
    for j in 0..frame.height {
        for i in 0..frame.width {
            if frame.counts[(j * frame.width + i) as usize][0] >= s.max_steps {
                continue;
            }
            let (o, u) = rays.ray(i, j);
            let t = frame.depth[(j * frame.width + i) as usize] as f64;
            let want = oracle_hit(w, o, u, s.max_distance as f64);
            let at = format!("{} on {path}, pixel ({i}, {j})", w.name);
            match (t.is_finite(), want) {
                (false, None) => {}
                (false, Some(t0)) => panic!("{at}: a miss where the oracle meets the surface at {t0}"),
                (true, want) => {
                    hits += 1;
                    let tol = rays.tol(s.epsilon as f64, t, u);
                    let g = (w.field)(o + u * t);
                    assert!(
                        g <= 3.0 * w.slope * tol + 1e-6,
                        "{at}: stops at {t}, where the field is {g} (tolerance {tol})"
                    );
                    if let Some(t0) = want {
                        assert!(
                            t <= t0 + tol + 1e-5 * t0,
                            "{at}: hits at {t}, past the oracle's {t0} (tolerance {tol})"
                        );
                    }
                }
            }
        }
    }
    assert!(hits > 100, "{} on {path}: {hits} hits", w.name);
}

/// Each warped shape rendered at 40 x 40 on the CPU in f32, and on the GPU where there
/// is one, holds to the oracle: the twisted box by the kernel generated from its tape,
/// the others by the specialised kernel (`functions.rs` holds the generic kernel's
/// dispatch of each warp to its Rust twin).
#[test]
fn warped_renders_stop_at_the_surface() {
    let mut gpu = shared();
    let kinds = [KernelKind::Generated, KernelKind::Specialised, KernelKind::Specialised];
    for (w, kind) in cases().into_iter().zip(kinds) {
        let tape = Tape::compile(&w.scene).unwrap();
        let (camera, s) = (view(&w), settings(40));
        let frame = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &s).unwrap();
        assert_holds_to_the_oracle(&w, &frame, &camera, "the CPU", &s, 0);
        if let Some(r) = gpu.as_deref_mut() {
            r.set_kernel(kind);
            let frame = gpu_frame(r, &tape, &camera, &Lighting::default(), &s);
            r.set_kernel(KernelKind::Specialised);
            assert_eq!(frame.stats.kernel.as_deref(), Some(kind.name()), "{}", w.name);
            assert_holds_to_the_oracle(&w, &frame, &camera, &format!("the GPU's {} kernel", kind.name()), &s, 0);
        }
    }
}

/// Stiff warps: a box twisted by 17 radians a unit (a stretch of up to 15.6 over its
/// bounds) and a sphere displaced by 0.05 at frequency 290 (a stretch of 15.5), at 32 x 32
/// on the CPU in f32, each contact unrefined: every pixel holds to the oracle, or runs out
/// of steps and is counted, a few at most; none is a silent hole or a hit past the
/// surface. (Refined, a box twisted by 30 had a pixel whose contact's forward secant
/// steps over a sliver 0.02 thick and settles 0.12 past the oracle's surface:
/// `docs/reliability.md`.)
#[test]
fn stiff_warps_hold_or_say_they_ran_out() {
    let h = DVec3::new(0.25, 0.8, 0.2);
    let twisted = Warped {
        name: "a box twisted by 17",
        scene: warped_scene(
            Primitive::Box { half_extents: h.as_vec3() },
            Modifier::Twist { rate: 17.0 },
            Transform::IDENTITY,
        ),
        field: Box::new(move |p| box_sd(about_y(p, 17.0 * p.y), h)),
        stretch: Box::new(move |p| 1.0 + 17.0 * p.x.hypot(p.z)),
        centre: DVec3::ZERO,
        radius: h.length(),
        slope: 1.0 + 17.0 * h.length(),
    };
    let (a, f) = (0.05, 290.0);
    let displaced = Warped {
        name: "a sphere displaced at 290",
        scene: warped_scene(
            Primitive::Sphere { radius: 0.5 },
            Modifier::Displace { amplitude: a as f32, frequency: f as f32 },
            Transform::IDENTITY,
        ),
        field: Box::new(move |p| p.length() - 0.5 + a * (f * p.x).sin() * (f * p.y).sin() * (f * p.z).sin()),
        stretch: Box::new(move |_| 1.0 + a * f),
        centre: DVec3::ZERO,
        radius: 0.5 + a,
        slope: 1.0 + a * f,
    };
    for w in [twisted, displaced] {
        let tape = Tape::compile(&w.scene).unwrap();
        let (camera, s) = (view(&w), RenderSettings { refine: false, ..settings(32) });
        let frame = sdfmarch::cpu::render::<f32>(&tape, &camera, &Lighting::default(), &s).unwrap();
        assert_holds_to_the_oracle(&w, &frame, &camera, "the CPU", &s, 16);
    }
}

/// A warp that stretches its child's field by more than `MAX_STRETCH` over its bounds is
/// refused when the scene compiles, naming its field: a twist of 20 over a box whose
/// bounding sphere is 0.86 wide (a stretch of 18.2), a displacement of 0.1 at 200 (21);
/// the twist of 17 (15.6) compiles.
#[test]
fn too_stiff_warps_are_refused() {
    for (modifier, field) in [
        (Modifier::Twist { rate: -20.0 }, Some("rate")),
        (Modifier::Displace { amplitude: 0.1, frequency: 200.0 }, Some("frequency")),
        (Modifier::Twist { rate: 17.0 }, None),
    ] {
        let scene =
            warped_scene(Primitive::Box { half_extents: Vec3::new(0.25, 0.8, 0.2) }, modifier, Transform::IDENTITY);
        match (Tape::compile(&scene), field) {
            (Ok(_), None) => {}
            (Err(e), Some(field)) => {
                let e = e.to_string();
                assert!(e.contains(field) && e.contains("stretches"), "{modifier:?}: {e}");
            }
            (other, _) => panic!("{modifier:?}: {:?}", other.map(|_| ())),
        }
    }
}

/// A warp's bad parameter is refused, naming its field.
#[test]
fn bad_warps_name_their_field() {
    for (modifier, field) in [
        (Modifier::Twist { rate: f32::NAN }, "rate"),
        (Modifier::Bend { rate: -2e6 }, "rate"),
        (Modifier::Displace { amplitude: -0.1, frequency: 1.0 }, "amplitude"),
        (Modifier::Displace { amplitude: 0.1, frequency: f32::INFINITY }, "frequency"),
        (Modifier::Displace { amplitude: 0.1, frequency: -1.0 }, "frequency"),
    ] {
        let mut s = Scene::new();
        let m = s.add_material(Material::new(Vec3::ONE)).unwrap();
        let ball = s.add_primitive(Primitive::Sphere { radius: 1.0 }, m).unwrap();
        let err = s.add_modifier(modifier, ball).unwrap_err().to_string();
        assert!(err.contains(field), "{modifier:?}: {err}");
    }
}

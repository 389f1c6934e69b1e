//! The example viewer, driven headless through egui_kittest on egui's wgpu renderer (on
//! the first adapter, lavapipe in CI): what it shows is what the library renders, edits
//! show without rebuilding the pipeline, clicks select what the closed-form projection
//! says is there, undo and redo restore the document, a broken file leaves the scene
//! alone, and the outline's structural edits keep the field they should.

#![allow(dead_code)]

#[path = "../../examples/viewer/app.rs"]
mod app;
#[path = "../../examples/viewer/colormap.rs"]
mod colormap;
#[path = "../suite/common/mod.rs"]
mod common;
#[path = "../../examples/viewer/cpu_path.rs"]
mod cpu_path;
#[path = "../../examples/viewer/document.rs"]
mod document;
#[path = "../../examples/viewer/gizmo.rs"]
mod gizmo;
#[path = "../../examples/viewer/grid.rs"]
mod grid;
#[path = "../../examples/viewer/input.rs"]
mod input;
#[path = "../../examples/viewer/inspector.rs"]
mod inspector;
#[path = "../../examples/viewer/menus.rs"]
mod menus;
#[path = "../../examples/viewer/orbit.rs"]
mod orbit;
#[path = "../../examples/viewer/outline.rs"]
mod outline;
#[path = "../../examples/viewer/panels.rs"]
mod panels;
#[path = "../../examples/viewer/planes.rs"]
mod planes;
#[path = "../../examples/viewer/prebuild.rs"]
mod prebuild;
#[path = "../../examples/viewer/selection.rs"]
mod selection;

mod camera;
mod hiding;
mod modifiers;
mod moving;
mod pictures;
#[path = "../../examples/viewer/viewport.rs"]
mod viewport;

use std::path::PathBuf;

use eframe::egui::{self, accesskit::Role};
use eframe::egui_wgpu;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions, wgpu};
use glam::Vec3;
use sdfmarch::scene::{Blend, Camera, Material, Primitive, RenderSettings, Scene, SceneFile, Transform};

use app::Viewer;
use document::{Item, ItemKind};

/// The harness's window, in points.
const WINDOW: [f32; 2] = [900.0, 520.0];

/// The viewer with the scene file at `path`, rendering on the GPU whatever the adapter,
/// settled at full resolution; `None` (after `common::gpu::skip`) without an adapter.
fn viewer(path: PathBuf) -> Option<Harness<'static, Viewer>> {
    common::gpu::adapter()?;
    // egui's own test device, which the viewer renders on as it does on eframe's.
    let state = wgpu::create_render_state(wgpu::default_wgpu_setup(), egui_wgpu::RendererOptions::PREDICTABLE);
    let mut viewer = Viewer::new(&state, Some(path)).expect("the viewer starts");
    viewer.set_cpu_path(false);
    // The tests look at whole pictures: each refines in one frame, which waits for it.
    viewer.viewport.refine_budget_ms = f64::INFINITY;
    viewer.viewport.wait_for_device = true;
    let mut harness = Harness::builder()
        .with_size(WINDOW)
        .with_max_steps(8)
        .renderer(wgpu::WgpuTestRenderer::from_render_state(state))
        .build_ui_state(|ui, viewer: &mut Viewer| viewer.show(ui), viewer);
    harness.run();
    Some(harness)
}

/// A file of the test's own, in the system's temporary directory: a directory per call,
/// since tests running side by side write files of the same name.
fn temp_file(name: &str, text: &str) -> PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sdfmarch-viewer-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temporary file");
    path
}

/// What the viewer's viewport shows, read back.
fn picture(h: &Harness<'_, Viewer>) -> sdfmarch::image::RgbaImage {
    let v = h.state();
    v.viewport.screenshot(v.mode).expect("a frame was rendered")
}

#[test]
fn a_radius_edit_in_the_inspector_shows_without_a_pipeline_rebuild() {
    let Some(mut h) = viewer(app::shipped("showcase")) else { return };
    let (before, builds) = (picture(&h), h.state().renderer.pipeline_builds());
    h.get_by_label("sphere #3").click();
    h.run();
    assert_eq!(h.state().selected, Some(vec![1, 1, 0, 1]), "sphere #3 is b of the intersection");
    h.get_by_role_and_label(Role::SpinButton, "radius").set_value_accesskit(0.8);
    h.run();
    let v = h.state();
    let item = v.doc.get(&[1, 1, 0, 1]).expect("the sphere");
    assert!(matches!(item.kind, ItemKind::Primitive { shape: Primitive::Sphere { radius }, .. } if radius == 0.8));
    let after = picture(&h);
    let differ = before.pixels().zip(after.pixels()).filter(|(a, b)| a != b).count();
    assert!(differ > 100, "the picture changed in {differ} pixels");
    assert_eq!(v.renderer.pipeline_builds(), builds, "a parameter edit reuses the pipeline");
}

/// Two unit spheres at x = -1.5 and x = +1.5, seen from z = 8.
fn two_spheres() -> PathBuf {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).expect("material");
    for x in [-1.5, 1.5] {
        let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).expect("sphere");
        scene.set_transform(s, Transform::from_translation(Vec3::new(x, 0.0, 0.0))).expect("transform");
        scene.add_root(s).expect("root");
    }
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 8.0), Vec3::ZERO, 40.0);
    let file = SceneFile { scene, camera, lighting: Default::default(), settings: RenderSettings::default() };
    temp_file("two-spheres.json", &file.to_json())
}

/// Where [`two_spheres`]' sphere at `x` has its centre in the viewport `rect`: eight
/// units away, through a 40° pinhole, the right half of the view spans tan(20°) * 8
/// units across at that depth.
fn sphere_centre(rect: egui::Rect, x: f32) -> egui::Pos2 {
    let aspect = rect.width() / rect.height();
    let u = 0.5 + x / (8.0 * 20f32.to_radians().tan() * aspect) * 0.5;
    rect.min + egui::vec2(u * rect.width(), 0.5 * rect.height())
}

/// The stats' floor, counted when asked on a small CPU frame: exactly one primitive a step
/// over two separate spheres (each step's nearest sphere alone can change the field),
/// and between one and two over two spheres 0.2 apart in one smooth union (its support
/// 0.4), both of which can near where they blend, and only one elsewhere.
#[test]
fn the_floor_is_counted_when_asked() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    assert_eq!(h.state().floor, None, "not counted before it is asked");
    count_floor(&mut h);
    assert_eq!(h.state().floor, Some(1.0));
    assert!(h.query_by_label_contains("1.00 primitives").is_some(), "the stats show the floor");
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new(Vec3::ONE)).expect("material");
    let spheres = [-1.1, 1.1].map(|x| {
        let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).expect("sphere");
        scene.set_transform(s, Transform::from_translation(Vec3::new(x, 0.0, 0.0))).expect("transform");
        s
    });
    let blend = scene.add_blend(Blend::smooth_union(0.1), spheres[0], spheres[1]).expect("blend");
    scene.add_root(blend).expect("root");
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 8.0), Vec3::ZERO, 40.0);
    let file = SceneFile { scene, camera, lighting: Default::default(), settings: RenderSettings::default() };
    let Some(mut h) = viewer(temp_file("smooth-pair.json", &file.to_json())) else { return };
    count_floor(&mut h);
    let floor = h.state().floor.expect("counted");
    assert!(floor > 1.0 && floor < 2.0, "a floor of {floor}");
}

/// Scrolls the inspector to the stats' "Count the floor" button and clicks it.
fn count_floor(h: &mut Harness<'_, Viewer>) {
    h.get_by_label("Count the floor").scroll_to_me();
    h.run();
    h.get_by_label("Count the floor").click();
    h.run();
}

/// Dragging `sphere #3` in the outline onto `plane #0` moves it into a union with the
/// plane, selected, and the rest of its old intersection takes the intersection's place.
#[test]
fn dragging_a_node_onto_another_in_the_outline_unions_them() {
    let Some(mut h) = viewer(app::shipped("showcase")) else { return };
    let from = h.get_by_label("sphere #3").rect().center();
    let onto = h.get_by_label("plane #0").rect().center();
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    h.event(egui::Event::PointerMoved(from));
    h.run();
    h.event(button(from, true));
    h.run();
    for k in 1..=6 {
        h.event(egui::Event::PointerMoved(from + (onto - from) * (k as f32 / 6.0)));
        h.run();
    }
    h.event(button(onto, false));
    h.run();
    let v = h.state();
    let names = |p: &[usize]| v.doc.get(p).map(|i| i.name.clone());
    assert_eq!((names(&[0, 0]), names(&[0, 1])), (Some("plane #0".into()), Some("sphere #3".into())));
    assert_eq!(v.selected, Some(vec![0, 1]), "the dropped node is selected");
    assert_eq!(names(&[1, 1, 0]), Some("round_box #2".into()), "the box takes the intersection's place");
}

/// A left click at `at`, in points.
/// Clicks each label in turn, a frame after each: a path through the menus.
fn click_through(h: &mut Harness<'_, Viewer>, labels: &[&str]) {
    for label in labels {
        h.get_by_label(label).click();
        h.run();
    }
}

fn click(h: &Harness<'_, Viewer>, at: egui::Pos2) {
    h.event(egui::Event::PointerMoved(at));
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
    }
}

#[test]
fn undo_and_redo_restore_the_document() {
    let Some(mut h) = viewer(app::shipped("showcase")) else { return };
    let original = h.state().doc.clone();
    h.get_by_label("sphere #3").click();
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "radius").set_value_accesskit(0.5);
    h.run();
    let edited = h.state().doc.clone();
    assert!(edited != original, "the edit took");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert!(h.state().doc == original, "undo restores the original");
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.run();
    assert!(h.state().doc == edited, "redo restores the edit");
}

#[test]
fn a_broken_file_shows_its_error_and_keeps_the_scene() {
    let Some(mut h) = viewer(app::shipped("showcase")) else { return };
    let before = h.state().doc.clone();
    let bad = temp_file(
        "broken.json",
        r#"{"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "projection": {"type": "perspective", "fov_y_degrees": 40}},
            "materials": [{"albedo": [1, 1, 1]}],
            "nodes": [{"primitive": {"type": "sphere", "radius": -1}, "material": 0}],
            "roots": [0]}"#,
    );
    h.state_mut().open(&bad);
    h.run();
    let shown = h.get_by_label_contains("error:").value().unwrap_or_default();
    assert!(shown.contains("nodes[0]") && shown.contains("radius"), "the error names the field: {shown}");
    assert!(h.state().doc == before, "the scene is kept");
}

/// Chooses `mode` from the View menu.
fn view(h: &mut Harness<'_, Viewer>, mode: &str) {
    h.get_by_label("View").click();
    h.run();
    h.get_by_label(mode).click();
    h.run();
}

/// Files the outline cannot hold are refused with the figure, and the scene kept: 40 blends
/// each of the one before taken twice (2^41 - 1 items once the shared nodes are copied),
/// and a chain 600 blends deep, which the library compiles.
#[test]
fn a_file_too_large_for_the_outline_is_refused_and_the_scene_kept() {
    let Some(mut h) = viewer(app::shipped("showcase")) else { return };
    let before = h.state().doc.clone();
    for (name, shared, needle) in
        [("shared.json", true, "2199023255551 items"), ("deep.json", false, "601 levels deep")]
    {
        let mut scene = Scene::new();
        let m = scene.add_material(Material::new(Vec3::ONE)).expect("material");
        let mut top = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).expect("sphere");
        for _ in 0..if shared { 40 } else { 600 } {
            let other =
                if shared { top } else { scene.add_primitive(Primitive::Sphere { radius: 0.5 }, m).expect("sphere") };
            top = scene.add_blend(Blend::union(), top, other).expect("blend");
        }
        scene.add_root(top).expect("root");
        let camera = Camera::perspective_degrees(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 40.0);
        if !shared {
            sdfmarch::compile::Tape::compile(&scene).expect("the library takes it");
        }
        let file = SceneFile { scene, camera, lighting: Default::default(), settings: RenderSettings::default() };
        h.state_mut().open(&temp_file(name, &file.to_json()));
        h.run();
        let shown = h.get_by_label_contains("error:").value().unwrap_or_default();
        assert!(shown.contains(needle), "{name}: {shown}");
        assert!(h.state().doc == before, "{name}: the scene is kept");
    }
}

/// The showcase's field at a few hundred points around its objects, in f64.
fn field(doc: &document::Document) -> Vec<f64> {
    let tape = doc.compile().expect("compiles").tape;
    let mut rng = common::Rng::new(3);
    (0..400)
        .map(|_| {
            sdfmarch::cpu::distance::<f64>(
                &tape,
                sdfmarch::cpu::v3(rng.range(-3.0, 3.0), rng.range(0.0, 2.5), rng.range(-1.5, 3.0)),
            )
        })
        .collect()
}

fn assert_same_field(what: &str, a: &[f64], b: &[f64]) {
    let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-5, "{what}: the field moved by {worst}");
}

#[test]
fn structural_edits_keep_the_field_of_a_union() {
    let file = SceneFile::load(app::shipped("showcase")).expect("showcase");
    let doc = document::Document::from_file(&file).expect("the showcase");
    let before = field(&doc);
    // `union #11` is union(rounded cylinder, a subtraction rotated and scaled inside it):
    // moving the subtraction to a root of its own leaves the union of everything alone.
    let mut moved = doc.clone();
    let new = moved.make_root(&[1, 1]).expect("an operand");
    assert_eq!(moved.get(&new).map(|i| i.name.as_str()), Some("subtraction #10"));
    assert!(moved.get(&[1]).is_some_and(|i| i.name == "rounded_cylinder #1"), "the cylinder takes the union's place");
    assert_same_field("make_root", &before, &field(&moved));
    // And a union of two translated roots, one moved into the other's frame.
    let mut combined = moved.clone();
    let blend = combined.combine_roots(combined.roots.len() - 1, 3, Blend::union()).expect("two roots");
    assert_eq!(combined.roots.len(), moved.roots.len() - 1);
    assert!(matches!(combined.get(&blend).map(|i| &i.kind), Some(ItemKind::Blend { .. })));
    assert_same_field("combine_roots", &before, &field(&combined));
    // A union with a new primitive, then deleting that primitive, is where it began.
    let mut wrapped = doc.clone();
    let at = wrapped.wrap(
        &[2],
        Blend::union(),
        document::Item::primitive("extra".into(), Primitive::Sphere { radius: 0.1 }, 0),
    );
    let at = at.expect("a root");
    // The new primitive sits at the wrapped item's own origin, where the user sees it.
    let world =
        |d: &document::Document, p: &[usize]| (d.parent_frame(p) * d.get(p).expect("an item").transform).translation;
    assert!((world(&wrapped, &[at[0], 1]) - world(&doc, &[2])).length() < 1e-6, "placed at the item");
    wrapped.take(&[at[0], 1]).expect("the new operand");
    assert_same_field("wrap then take", &before, &field(&wrapped));
    // Drag and drop: an operand of `union #11` onto another root, onto its own sibling
    // (whose place is then the union's), and a root onto a later root, each in a union,
    // stays where it was in the world. Onto itself or inside itself is refused.
    for (from, onto, lands) in
        [(vec![1, 1], vec![0], vec![0]), (vec![1, 1], vec![1, 0], vec![1]), (vec![0], vec![2], vec![1])]
    {
        let mut dropped = doc.clone();
        let at = dropped.move_onto(&from, &onto, Blend::union()).expect("a drop");
        assert_eq!(at, lands, "{from:?} onto {onto:?}");
        let name = &doc.get(&from).expect("the dragged item").name;
        assert_eq!(dropped.get(&[at.clone(), vec![1]].concat()).map(|i| &i.name), Some(name), "the dragged item is b");
        assert_same_field(&format!("{from:?} onto {onto:?}"), &before, &field(&dropped));
    }
    assert_eq!(doc.clone().move_onto(&[1], &[1, 1, 0], Blend::union()), None, "inside itself");
    assert_eq!(doc.clone().move_onto(&[1], &[1], Blend::union()), None, "onto itself");
}

/// The outline's "+ Add" menu adds a root of the primitive clicked, with its example
/// parameters, and so does `add_root` for every kind; "Blend with a new" wraps an item in
/// a blend of the operation chosen with a new primitive of the kind chosen.
#[test]
fn the_palette_adds_every_primitive_and_blends_with_any() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    let roots = h.state().doc.roots.len();
    h.get_by_label("+ Add").click();
    h.run();
    h.get_by_label("torus").click();
    h.run();
    let doc = &h.state().doc;
    assert_eq!(doc.roots.len(), roots + 1);
    let shape = |item: &document::Item| match &item.kind {
        ItemKind::Primitive { shape, .. } => Some(*shape),
        ItemKind::Blend { .. } | ItemKind::Modifier { .. } => None,
    };
    let torus = sdfmarch::scene::PrimitiveKind::Torus.example();
    assert_eq!(shape(&doc.roots[roots]), Some(torus), "the clicked kind, with its example parameters");
    for &kind in sdfmarch::scene::PrimitiveKind::ALL {
        h.state_mut().add_root(kind);
        let doc = &h.state().doc;
        assert_eq!(shape(doc.roots.last().unwrap()), Some(kind.example()), "{}", kind.name());
        assert_eq!(h.state().selected, Some(vec![doc.roots.len() - 1]), "the new root is selected");
    }
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let op = sdfmarch::scene::BlendOp::SmoothSubtraction;
    h.state_mut().blend_with(&[0], op, sdfmarch::scene::PrimitiveKind::Box);
    let ItemKind::Blend { blend, b, .. } = &h.state().doc.roots[0].kind else { panic!("a blend at the first root") };
    assert_eq!((blend.op, shape(b)), (op, Some(sdfmarch::scene::PrimitiveKind::Box.example())));
}

/// The inspector's angles of an unrotated node, or of one turned about y alone, hold no
/// negative zero (which egui shows as "-0.0").
#[test]
fn unrotated_axes_show_zero_not_negative_zero() {
    for q in [glam::Quat::IDENTITY, glam::Quat::from_rotation_y(0.5), glam::Quat::from_rotation_y(-0.5)] {
        let angles = document::euler_degrees(q);
        let zeros = [angles[0], angles[2]];
        assert!(zeros.iter().all(|a| *a == 0.0 && a.is_sign_positive()), "{q}: {angles:?}");
    }
}

/// File > New makes an untitled scene of one sphere, with nothing to undo, framed in the
/// view, and shows it.
#[test]
fn file_new_starts_an_untitled_scene_of_one_sphere() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    click_through(&mut h, &["File", "New"]);
    let v = h.state();
    assert_eq!(v.doc.roots.len(), 1);
    assert!(matches!(v.doc.roots[0].kind, ItemKind::Primitive { shape: Primitive::Sphere { .. }, .. }));
    assert!(v.file.is_none() && !v.unsaved() && v.error.is_none(), "{:?}", v.error);
    assert!(v.viewport.is_refined() && v.viewport.counters.is_some_and(|c| c.hits > 0), "the sphere is drawn");
}

/// Shift+D copies the selected node as a new root where it stands in the world, and
/// selects the copy: a root's copy has its transform; a sphere inside a blend, its place
/// in the world (x = 1.5, raised 2 with the blend), whatever frame the blend puts it in.
#[test]
fn duplicating_copies_the_selection_as_a_root_in_place() {
    let Some(mut h) = viewer(two_spheres()) else { return };
    h.state_mut().select(Some(vec![1]));
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::D);
    h.run();
    let v = h.state();
    assert_eq!(v.doc.roots.len(), 3);
    let (original, copy) = (&v.doc.roots[1], &v.doc.roots[2]);
    assert!(copy.kind == original.kind && copy.transform == original.transform, "{:?}", copy.transform);
    assert_eq!(v.selected, Some(vec![2]), "the copy is selected");
    h.state_mut().blend_with(&[1], sdfmarch::scene::BlendOp::Union, sdfmarch::scene::PrimitiveKind::Box);
    h.state_mut().edit(|doc| doc.roots[1].transform.translation += Vec3::new(0.0, 2.0, 0.0));
    h.state_mut().duplicate(&[1, 0]);
    let copy = h.state().doc.roots.last().unwrap().transform;
    assert!((copy.translation - Vec3::new(1.5, 2.0, 0.0)).length() < 1e-6, "at {}", copy.translation);
}

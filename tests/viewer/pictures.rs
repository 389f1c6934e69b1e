//! What the viewport draws: the library's pictures on the GPU path and on the CPU path,
//! band by band, the surface plane's views, and the window against its snapshot.

use super::*;

/// The viewport shows what the library renders of the file's view, in a panel narrower
/// than the file's image with its field of view widened to show the image's whole width:
/// `tan(fov' / 2) = tan(fov / 2) * image aspect / panel aspect`.
#[test]
fn shows_what_the_library_renders() {
    let Some(h) = viewer(app::shipped("showcase")) else { return };
    let v = h.state();
    assert_eq!(v.viewport.scale, 1.0, "settled at full resolution");
    let shown = picture(&h);
    // The same scene, camera and size through the library's own render call.
    let file = SceneFile::load(app::shipped("showcase")).expect("showcase");
    let mut r = common::gpu::renderer().expect("a renderer");
    r.upload(&sdfmarch::compile::Tape::compile(&file.scene).expect("compiles")).expect("upload");
    let settings = RenderSettings { width: shown.width(), height: shown.height(), ..file.settings };
    let (image, panel) =
        (file.settings.width as f32 / file.settings.height as f32, shown.width() as f32 / shown.height() as f32);
    assert!(panel < image, "a panel ({panel}) narrower than the file's image ({image})");
    let sdfmarch::scene::Projection::Perspective { fov_y_degrees } = file.camera.projection else {
        panic!("perspective")
    };
    let widened = (2.0 * ((fov_y_degrees.to_radians() * 0.5).tan() * image / panel).atan()).to_degrees();
    let expected =
        Camera { projection: sdfmarch::scene::Projection::Perspective { fov_y_degrees: widened }, ..file.camera };
    let frame = r.render(&expected, &file.lighting, &settings).expect("renders");
    let camera = v.orbit.camera();
    let sdfmarch::scene::Projection::Perspective { fov_y_degrees: fov } = camera.projection else {
        panic!("perspective")
    };
    assert!(
        camera.up == file.camera.up && (fov - widened).abs() < 1e-4,
        "the file's camera, widened: {fov} against {widened}"
    );
    assert!((camera.eye - file.camera.eye).length() < 1e-5 && camera.target == file.camera.target);
    // The orbit's eye is the file's to a rounding, which may flip a pixel or two.
    let differ = shown.pixels().zip(frame.color.pixels()).filter(|(a, b)| a != b).count();
    assert!(differ * 500 < shown.len() / 4, "{differ} of {} pixels differ from Renderer::render", shown.len() / 4);
    assert!(v.viewport.counters.is_some_and(|c| c.hits > 0 && c.steps_per_pixel > 1.0));
}

/// egui's test device, a renderer on it with the shipped scene `name` uploaded, the
/// scene's file and its tape; `None` (after `common::gpu::skip`) without an adapter.
fn on_egui_device(
    name: &str,
) -> Option<(egui_wgpu::RenderState, sdfmarch::gpu::Renderer, SceneFile, std::sync::Arc<sdfmarch::compile::Tape>)> {
    common::gpu::adapter()?;
    let state = wgpu::create_render_state(wgpu::default_wgpu_setup(), egui_wgpu::RendererOptions::PREDICTABLE);
    let mut renderer = sdfmarch::gpu::Renderer::new(&state.device, &state.queue).expect("a renderer");
    let file = SceneFile::load(app::shipped(name)).expect("a shipped scene");
    let tape = std::sync::Arc::new(sdfmarch::compile::Tape::compile(&file.scene).expect("compiles"));
    renderer.upload(&tape).expect("upload");
    Some((state, renderer, file, tape))
}

/// With no time to spare, the refinement draws one band of rows a frame, each shown over
/// the moving view's picture, and the bands assemble the picture the library renders at
/// once, bit for bit, counters included. The GPU path does not wait: each call submits
/// and returns with the band in flight, and a second picture is refused until it lands;
/// the next poll after the device finishes takes its row.
#[test]
fn the_refinement_draws_band_by_band_what_the_library_renders() {
    let Some(mut r) = common::gpu::renderer() else { return };
    let Some((state, mut renderer, file, tape)) = on_egui_device("primitives") else { return };
    let mut v = viewport::Viewport::new(&state);
    v.refine_budget_ms = 0.0;
    let (full, view) = ([72, 40], (viewport::ViewMode::Shaded, 0.0, 1.0));
    let (camera, lighting, settings) = (&file.camera, &file.lighting, &file.settings);
    let moving = |v: &mut viewport::Viewport, renderer: &mut sdfmarch::gpu::Renderer| {
        v.render(renderer, &tape, full, 0.25, camera, lighting, settings, view).expect("the moving view")
    };
    assert!(moving(&mut v, &mut renderer) && v.busy(), "the moving view's picture is in flight");
    assert!(!moving(&mut v, &mut renderer), "a second picture waits for the first");
    let settle = |v: &mut viewport::Viewport, renderer: &mut sdfmarch::gpu::Renderer| {
        viewport::wait(&state.device).expect("the device");
        v.poll(renderer).expect("lands");
        assert!(!v.busy(), "the submission landed");
    };
    settle(&mut v, &mut renderer);
    let mut frames = 0;
    while !v.is_refined() {
        v.refine(&mut renderer, &tape, full, camera, lighting, settings, view).expect("a band");
        assert!(v.busy() && v.progress().unwrap_or(0.0) == frames as f32 / 40.0, "the band is in flight");
        settle(&mut v, &mut renderer);
        frames += 1;
        if !v.is_refined() {
            assert_eq!(v.progress(), Some(frames as f32 / 40.0), "one row a frame");
            assert!(v.partial(view.0).is_some() && v.scale == 0.25, "the moving view's picture, under the rows so far");
        }
    }
    assert_eq!((frames, v.scale, v.size), (40, 1.0, full));
    r.upload(&tape).expect("upload");
    let frame = r.render(camera, lighting, &RenderSettings { width: 72, height: 40, ..*settings }).expect("renders");
    assert!(v.screenshot(view.0).expect("the picture") == frame.color, "the bands assemble the library's picture");
    let c = v.counters.expect("the counters of the whole picture");
    assert_eq!((c.hits, c.steps_per_pixel), (frame.stats.hits, frame.stats.steps_per_pixel));
}

/// The GPU path builds the pipelines of every view ahead, off the UI thread: the first
/// `prepare` returns with none built yet (they land on a later call), the view's
/// picture waits until its own is in, and then neither the shaded nor the normal view
/// builds one when it draws.
#[test]
fn the_gpu_path_builds_the_views_pipelines_ahead_off_the_ui_thread() {
    let Some((state, mut renderer, file, tape)) = on_egui_device("primitives") else { return };
    let mut v = viewport::Viewport::new(&state);
    let (camera, lighting, settings) = (&file.camera, &file.lighting, &file.settings);
    let normals = viewport::ViewMode::Mapped(colormap::Quantity::Normals);
    let ready = v.prepare(&mut renderer, lighting, settings, normals).expect("the builds start");
    assert!(!ready && renderer.pipeline_builds() == 0, "the first call returns before any build is in");
    let start = std::time::Instant::now();
    while !v.prepare(&mut renderer, lighting, settings, normals).expect("the builds land") {
        assert!(start.elapsed().as_secs() < 300, "the builds did not finish");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    while !v.prepare(&mut renderer, lighting, settings, viewport::ViewMode::Shaded).expect("the builds land") {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(renderer.pipeline_builds(), 2, "one for the shaded view's targets, one for the surface plane's");
    v.wait_for_device = true;
    for mode in [viewport::ViewMode::Shaded, normals] {
        v.render(&mut renderer, &tape, [32, 24], 1.0, camera, lighting, settings, (mode, 0.0, 1.0)).expect("draws");
    }
    assert_eq!(renderer.pipeline_builds(), 2, "neither view built a pipeline of its own");
}

/// The CPU path draws the moving view's picture and then the full one, band by band
/// ([`cpu_path::BAND_ROWS`] rows each), on a thread of its own: each `refine` returns at
/// once and shows what has come in, and the bands assemble, bit for bit, the picture and
/// the counters that the library's CPU render of the view gives.
#[test]
fn the_cpu_path_draws_band_by_band_off_the_ui_thread_what_the_library_renders() {
    let Some((state, mut renderer, file, tape)) = on_egui_device("showcase") else { return };
    let mut v = viewport::Viewport::new(&state);
    v.set_cpu_path(true);
    let (full, view) = ([120, 70], (viewport::ViewMode::Shaded, 0.0, 1.0));
    let (camera, lighting, settings) = (&file.camera, &file.lighting, &file.settings);
    assert!(v.render(&mut renderer, &tape, full, 0.25, camera, lighting, settings, view).expect("the moving view"));
    assert!(v.busy() && v.texture(view.0).is_some(), "the moving view's picture is under way");
    let (start, mut seen) = (std::time::Instant::now(), Vec::new());
    while !v.is_refined() {
        assert!(start.elapsed().as_secs() < 300, "the picture did not finish");
        v.refine(&mut renderer, &tape, full, camera, lighting, settings, view).expect("the bands so far");
        if let Some(done) = v.progress() {
            seen.push((done * 70.0).round() as u32);
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert!(!v.busy() && (v.scale, v.size) == (1.0, full));
    assert!(seen.iter().all(|rows| rows % cpu_path::BAND_ROWS == 0), "whole bands at a time: {seen:?}");
    let s = RenderSettings { width: 120, height: 70, ..*settings };
    let frame = sdfmarch::cpu::render::<f32>(&tape, camera, lighting, &s).expect("renders");
    assert!(frame.stats.hits > 1000, "{}", frame.stats);
    assert!(v.screenshot(view.0).expect("the picture") == frame.color, "the bands assemble the library's picture");
    let c = v.counters.expect("the counters of the whole picture");
    let own_steps = frame.counts.iter().map(|c| c[0] as u64).sum::<u64>() as f64 / (120.0 * 70.0);
    assert_eq!((c.hits, c.steps_per_pixel), (frame.stats.hits, own_steps));
}

/// On a software adapter the viewer renders on the CPU path (on a hardware one, on the
/// GPU), and View > "Render on the CPU path" switches between the two. On the CPU path the
/// window keeps stepping while the thread draws, and the showcase refines at the panel's
/// full resolution to the library's CPU render of the view, bit for bit.
#[test]
fn the_viewer_renders_on_the_cpu_path_on_a_software_adapter() {
    let Some(found) = common::gpu::renderer() else { return };
    let state = wgpu::create_render_state(wgpu::default_wgpu_setup(), egui_wgpu::RendererOptions::PREDICTABLE);
    let viewer = Viewer::new(&state, Some(app::shipped("showcase"))).expect("the viewer starts");
    let mut h = Harness::builder()
        .with_size(WINDOW)
        .with_max_steps(8)
        .renderer(wgpu::WgpuTestRenderer::from_render_state(state))
        .build_ui_state(|ui, viewer: &mut Viewer| viewer.show(ui), viewer);
    h.run();
    assert_eq!(h.state().viewport.on_cpu_path(), found.is_software(), "{}", found.adapter_name());
    for _ in 0..2 {
        let before = h.state().viewport.on_cpu_path();
        // Each path keeps repainting while it draws: a few frames, not until it settles.
        h.get_by_label("View").click();
        h.run_steps(2);
        h.get_by_label("Render on the CPU path").click();
        h.run_steps(2);
        assert_eq!(h.state().viewport.on_cpu_path(), !before, "the menu switches the path");
    }
    if !h.state().viewport.on_cpu_path() {
        h.state_mut().set_cpu_path(true);
    }
    let start = std::time::Instant::now();
    // Until the picture is whole, and the GPU path's last band, which does not stop for
    // the switch, has landed.
    while !h.state().viewport.is_refined() || h.state().viewport.busy() {
        assert!(start.elapsed().as_secs() < 300, "the picture did not finish");
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let v = h.state();
    let shown = picture(&h);
    let file = SceneFile::load(app::shipped("showcase")).expect("showcase");
    let s = RenderSettings { width: shown.width(), height: shown.height(), ..file.settings };
    let frame = sdfmarch::cpu::render::<f32>(&v.compiled.tape, &v.orbit.camera(), &file.lighting, &s).expect("renders");
    assert_eq!((v.viewport.scale, v.viewport.size), (1.0, [shown.width(), shown.height()]));
    assert!(shown == frame.color, "the CPU path's picture is the library's");
    // A view switch shows the refined picture in the new view at once: the CPU path wrote
    // every plane, so nothing renders again. The normals view shows the frame's normals,
    // `(n + 1) / 2`, to the 8-bit rounding (1 of 255).
    for mode in ["Depth", "Normals"] {
        view(&mut h, mode);
        let v = &h.state().viewport;
        assert!(v.is_refined() && !v.busy(), "{mode}: the refined picture kept");
    }
    let (normals, n) = (picture(&h), frame.normals.as_ref().expect("normals"));
    for (k, p) in normals.pixels().enumerate().filter(|(k, _)| frame.depth[*k].is_finite()) {
        let expected = n[k].map(|c| ((c * 0.5 + 0.5) * 255.0).round());
        assert!(
            (0..3).all(|c| (p.0[c] as f32 - expected[c]).abs() <= 1.0),
            "pixel {k}: {p:?} for the normal {:?}",
            n[k]
        );
    }
    view(&mut h, "Shaded");
    assert!(h.state().viewport.is_refined() && picture(&h) == frame.color, "back to the shaded picture");
}

/// The normals and material-id views show the library's surface plane: on every pixel
/// where the library's own frame of the view hits, `(n + 1) / 2` of its normal, and its
/// material's palette colour (`tests/suite/gpu/targets.rs` holds those normals to the CPU's, and
/// `tests/suite/conformance.rs` to the closed form). The kernel that writes the plane was built
/// ahead with the shaded view's (`prebuild`), so neither view builds one, and the tile-list
/// overlay lists a sphere on the tiles over each and nothing between them.
#[test]
fn the_normal_and_material_views_show_the_surface_plane() {
    let mut scene = Scene::new();
    for (x, albedo) in [(-1.5, Vec3::X), (1.5, Vec3::Z)] {
        let m = scene.add_material(Material::new(albedo)).expect("material");
        let s = scene.add_primitive(Primitive::Sphere { radius: 1.0 }, m).expect("sphere");
        scene.set_transform(s, Transform::from_translation(Vec3::new(x, 0.0, 0.0))).expect("transform");
        scene.add_root(s).expect("root");
    }
    let camera = Camera::perspective_degrees(Vec3::new(0.0, 1.0, 8.0), Vec3::ZERO, 40.0);
    let file = SceneFile { scene, camera, lighting: Default::default(), settings: RenderSettings::default() };
    let Some(mut h) = viewer(temp_file("two-materials.json", &file.to_json())) else { return };
    let builds = h.state().renderer.pipeline_builds();
    view(&mut h, "Normals");
    let normals = picture(&h);
    assert_eq!(h.state().renderer.pipeline_builds(), builds, "the kernel that writes the plane was built ahead");
    view(&mut h, "Material id");
    let materials = picture(&h);
    assert_eq!(h.state().renderer.pipeline_builds(), builds, "the same kernel for both views");
    let mut r = common::gpu::renderer().expect("a renderer");
    r.upload(&sdfmarch::compile::Tape::compile(&file.scene).expect("compiles")).expect("upload");
    let settings = RenderSettings { width: normals.width(), height: normals.height(), ..file.settings };
    let frame = r.render(&h.state().orbit.camera(), &file.lighting, &settings).expect("renders");
    let (n, m) = (frame.normals.as_ref().expect("normals"), frame.material_ids.as_ref().expect("materials"));
    let (mut hits, mut differ) = (0, 0);
    for (px, d) in frame.depth.iter().enumerate() {
        let (x, y) = (px as u32 % normals.width(), px as u32 / normals.width());
        let shown = (normals.get_pixel(x, y).0, materials.get_pixel(x, y).0);
        if d.is_finite() {
            hits += 1;
            let expected = n[px].map(|c| ((c * 0.5 + 0.5) * 255.0).round());
            let near = (0..3).all(|c| (shown.0[c] as f32 - expected[c]).abs() <= 1.0);
            if !near || shown.1[..3] != colormap::palette(m[px] as usize).to_array()[..3] {
                differ += 1;
            }
        } else if shown.0 != shown.1 {
            differ += 1;
        }
    }
    assert!(hits > 1000, "{hits} hits");
    // The orbit's eye is the file's to a rounding, which may flip a pixel or two.
    assert!(differ * 500 < frame.depth.len(), "{differ} pixels differ from the library's surface plane");
    view(&mut h, "Tile-list overlay");
    let tiles = h.state().tiles.clone().expect("the overlay's lists");
    let row = tiles.tiles_y / 2 * sdfmarch::compile::TILE_SIZE;
    let counts: Vec<usize> =
        (0..tiles.tiles_x).map(|i| tiles.list(i * sdfmarch::compile::TILE_SIZE, row).len()).collect();
    let first = counts.iter().position(|&n| n == 1).expect("a tile over the left sphere");
    let last = counts.iter().rposition(|&n| n == 1).expect("a tile over the right sphere");
    assert!(counts[first..last].contains(&0), "the middle row's lists: {counts:?}");
}

#[test]
fn the_window_matches_its_snapshot() {
    let Some(mut h) = viewer(app::shipped("showcase")) else { return };
    // The stats name the adapter and its timings, which vary between machines and runs.
    let stats = h.get_by_label("Stats").rect();
    h.mask(egui::Rect::from_min_max(stats.min, egui::pos2(WINDOW[0], WINDOW[1])));
    // A GPU's shading may differ from lavapipe's by a rounding in a few texels.
    h.snapshot_options("viewer-showcase", &SnapshotOptions::new().max_failed_pixels(16));
}

//! Draws an sdfmarch scene in an eframe window, on eframe's own wgpu device: the renderer
//! writes into a texture that egui shows in its central panel, re-rendered only when the
//! view, the scene or the panel's size changes.
//!
//! ```sh
//! cargo run --release --example egui
//! ```
//!
//! Drag the picture to orbit; the sliders edit the scene, which is compiled and uploaded
//! again (a parameter edit, so the pipeline is reused). The side panel shows the GPU time
//! of the last dispatch where the adapter has timestamp queries.

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;
use sdfmarch::compile::Tape;
use sdfmarch::glam::Vec3;
use sdfmarch::gpu::{COLOR_FORMAT, RenderTargets, Renderer};
use sdfmarch::scene::{Blend, Camera, Lighting, Material, NodeId, Primitive, RenderSettings, Scene, Transform};
use sdfmarch::wgpu;

#[path = "viewer/wgpu_setup.rs"]
mod wgpu_setup;

fn main() -> eframe::Result {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([800.0, 520.0]),
        // The scene's texels reach the window unchanged.
        dithering: false,
        wgpu_options: egui_wgpu::WgpuConfiguration { wgpu_setup: wgpu_setup::wgpu_setup(), ..Default::default() },
        ..Default::default()
    };
    eframe::run_native("sdfmarch in egui", options, Box::new(|cc| Ok(Box::new(SceneView::new(cc)?))))
}

/// The side panel's width, in points.
const PANEL_WIDTH: f32 = 240.0;

/// The scene's parameters that the side panel edits.
struct Edits {
    radius: f32,
    k: f32,
    yaw: f32,
    pitch: f32,
}

/// The texture egui draws and the renderer writes, at the panel's size in pixels.
struct View {
    targets: RenderTargets,
    id: egui::TextureId,
}

struct SceneView {
    device: wgpu::Device,
    queue: wgpu::Queue,
    egui_renderer: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    renderer: Renderer,
    scene: Scene,
    ball: NodeId,
    blend: NodeId,
    edits: Edits,
    view: Option<View>,
    /// Whether the picture is out of date.
    dirty: bool,
    error: Option<String>,
}

impl SceneView {
    fn new(cc: &eframe::CreationContext<'_>) -> Result<Self, Box<dyn std::error::Error + Send + Sync>> {
        let state = cc.wgpu_render_state.as_ref().ok_or("eframe is not running on wgpu")?;
        let edits = Edits { radius: 0.8, k: 0.1, yaw: 0.6, pitch: 0.35 };
        let mut scene = Scene::new();
        let red = scene.add_material(Material::new(Vec3::new(0.8, 0.15, 0.1)))?;
        let blue = scene.add_material(Material::new(Vec3::new(0.1, 0.3, 0.8)))?;
        let ball = scene.add_primitive(Primitive::Sphere { radius: edits.radius }, red)?;
        let ring = scene.add_primitive(Primitive::Torus { major_radius: 1.0, minor_radius: 0.2 }, blue)?;
        scene.set_transform(ring, Transform::from_translation(Vec3::new(0.0, -0.3, 0.0)))?;
        let blend = scene.add_blend(Blend::smooth_union(edits.k), ball, ring)?;
        scene.add_root(blend)?;

        let mut renderer = Renderer::new(&state.device, &state.queue)?;
        renderer.upload(&Tape::compile(&scene)?)?;
        // Build the pipeline now rather than in the first frame.
        renderer.prepare(&Lighting::default(), &RenderSettings::default())?;
        Ok(SceneView {
            device: state.device.clone(),
            queue: state.queue.clone(),
            egui_renderer: Arc::clone(&state.renderer),
            renderer,
            scene,
            ball,
            blend,
            edits,
            view: None,
            dirty: true,
            error: None,
        })
    }

    fn camera(&self) -> Camera {
        let Edits { yaw, pitch, .. } = self.edits;
        let eye = 4.0 * Vec3::new(yaw.sin() * pitch.cos(), pitch.sin(), yaw.cos() * pitch.cos());
        Camera::perspective_degrees(eye, Vec3::ZERO, 40.0)
    }

    /// Applies the sliders to the scene and uploads it again.
    fn edit(&mut self) -> sdfmarch::Result<()> {
        self.scene.set_shape(self.ball, Primitive::Sphere { radius: self.edits.radius })?;
        self.scene.set_blend(self.blend, Blend::smooth_union(self.edits.k))?;
        self.renderer.upload(&Tape::compile(&self.scene)?)?;
        self.dirty = true;
        Ok(())
    }

    /// Makes the texture match `size` pixels, creating it or replacing it.
    fn resize(&mut self, size: [u32; 2]) -> sdfmarch::Result<()> {
        if self.view.as_ref().is_some_and(|v| [v.targets.width(), v.targets.height()] == size) {
            return Ok(());
        }
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sdfmarch view"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: COLOR_FORMAT,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let texture_view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        // Drawn only, never read back: no depth or counter planes at this size.
        let targets = RenderTargets::color_only(&self.device, texture)?;
        let mut egui_renderer = self.egui_renderer.write();
        let id = match &self.view {
            Some(old) => {
                let filter = wgpu::FilterMode::Nearest;
                egui_renderer.update_egui_texture_from_wgpu_texture(&self.device, &texture_view, filter, old.id);
                old.id
            }
            None => egui_renderer.register_native_texture(&self.device, &texture_view, wgpu::FilterMode::Nearest),
        };
        self.view = Some(View { targets, id });
        self.dirty = true;
        Ok(())
    }

    /// Renders into the texture, on the shared queue, before egui draws it this frame.
    fn render(&mut self) -> sdfmarch::Result<()> {
        let Some(view) = &self.view else { return Ok(()) };
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        let camera = self.camera();
        self.renderer.encode(&mut encoder, &view.targets, &camera, &Lighting::default(), &RenderSettings::default())?;
        self.queue.submit([encoder.finish()]);
        self.dirty = false;
        Ok(())
    }
}

impl eframe::App for SceneView {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        egui::Panel::left("controls").resizable(false).exact_size(PANEL_WIDTH).show(ui, |ui| {
            ui.heading("sdfmarch");
            let radius = ui.add(egui::Slider::new(&mut self.edits.radius, 0.2..=1.4).text("radius"));
            let k = ui.add(egui::Slider::new(&mut self.edits.k, 0.0..=0.6).text("blend k"));
            if (radius.changed() || k.changed())
                && let Err(e) = self.edit()
            {
                self.error = Some(e.to_string());
            }
            ui.separator();
            ui.add(egui::Label::new(self.renderer.adapter_name()).wrap());
            match self.renderer.last_gpu_ms() {
                Some(ms) => ui.label(format!("GPU {ms:.2} ms")),
                None => ui.label("GPU time: not available"),
            };
            if let Some(e) = &self.error {
                ui.colored_label(egui::Color32::RED, e);
            }
        });
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let ppp = ui.pixels_per_point();
            let rect = ui.available_rect_before_wrap();
            let size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
            let response = ui.allocate_rect(rect, egui::Sense::drag());
            if response.dragged() {
                let delta = response.drag_delta();
                self.edits.yaw -= delta.x * 0.01;
                self.edits.pitch = (self.edits.pitch + delta.y * 0.01).clamp(-1.4, 1.4);
                self.dirty = true;
            }
            match self.resize(size).and_then(|()| if self.dirty { self.render().map(|()| true) } else { Ok(false) }) {
                // Once more, to show this frame's GPU time when its timestamps are back.
                Ok(true) => ui.ctx().request_repaint(),
                Ok(false) => {}
                Err(e) => self.error = Some(e.to_string()),
            }
            if let Some(view) = &self.view {
                let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
                ui.painter().image(view.id, rect, uv, egui::Color32::WHITE);
            }
        });
    }
}

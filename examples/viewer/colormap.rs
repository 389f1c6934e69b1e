//! The viewer's false-colour views (`colormap.wgsl`): a render pass that maps the depth or
//! counter target through one colour ramp, and the surface plane's normals and material
//! ids to colours, which the legends draw too.

use eframe::egui;
use sdfmarch::wgpu;

/// Entries in the ramp texture.
const RAMP_LEN: u32 = 256;

/// The ramp's colour at `x` in `[0, 1]`: viridis, as `Frame::save_heatmap` draws.
pub fn ramp(x: f32) -> egui::Color32 {
    let c = colorous::VIRIDIS.eval_continuous(x.clamp(0.0, 1.0) as f64);
    egui::Color32::from_rgb(c.r, c.g, c.b)
}

/// The material palette's colour of material id `id`: Tableau's ten categories, in turn.
pub fn palette(id: usize) -> egui::Color32 {
    let c = colorous::TABLEAU10[id % PALETTE.len()];
    egui::Color32::from_rgb(c.r, c.g, c.b)
}

/// The palette's entries.
const PALETTE: [colorous::Color; 10] = colorous::TABLEAU10;

/// What a false-colour view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Depth,
    Steps,
    Evaluations,
    /// The unit normal, `(n + 1) / 2` as RGB.
    Normals,
    /// The material id, in the palette.
    Materials,
}

impl Quantity {
    /// Whether the view reads the surface plane.
    pub fn needs_surface(self) -> bool {
        matches!(self, Quantity::Normals | Quantity::Materials)
    }
}

/// The pipeline, its ramp and palette, and the surface plane's stand-in for the views
/// that do not read it.
pub struct ColorMap {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    ramp: wgpu::TextureView,
    palette: wgpu::TextureView,
    no_surface: wgpu::TextureView,
    params: wgpu::Buffer,
}

/// The colour-mapped picture's format.
pub const MAPPED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

impl ColorMap {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> ColorMap {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("viewer colormap"),
            source: wgpu::ShaderSource::Wgsl(include_str!("colormap.wgsl").into()),
        });
        let texture = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("viewer colormap"),
            entries: &[
                texture(0, wgpu::TextureSampleType::Float { filterable: false }),
                texture(1, wgpu::TextureSampleType::Uint),
                texture(2, wgpu::TextureSampleType::Float { filterable: false }),
                texture(4, wgpu::TextureSampleType::Uint),
                texture(5, wgpu::TextureSampleType::Float { filterable: false }),
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewer colormap"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("viewer colormap"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vertex"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fragment"),
                compilation_options: Default::default(),
                targets: &[Some(MAPPED_FORMAT.into())],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        // A one-row texture of `bytes`.
        let row = |label, bytes: &[u8], format: wgpu::TextureFormat| {
            let texel = format.block_copy_size(None).unwrap_or(4);
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: bytes.len() as u32 / texel, height: 1, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            queue.write_texture(
                texture.as_image_copy(),
                bytes,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: None, rows_per_image: None },
                texture.size(),
            );
            texture.create_view(&Default::default())
        };
        let colors = |c: Vec<egui::Color32>| c.iter().flat_map(|c| c.to_array()).collect::<Vec<u8>>();
        let ramp_texels = colors((0..RAMP_LEN).map(|i| ramp(i as f32 / (RAMP_LEN - 1) as f32)).collect());
        let palette_texels = colors((0..PALETTE.len()).map(palette).collect());
        let no_surface = row("viewer no surface", &[0; 16], wgpu::TextureFormat::Rgba32Uint);
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("viewer colormap params"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ColorMap {
            pipeline,
            layout,
            ramp: row("viewer ramp", &ramp_texels, MAPPED_FORMAT),
            palette: row("viewer palette", &palette_texels, MAPPED_FORMAT),
            no_surface,
            params,
        }
    }

    /// Records the pass that maps `quantity` of the `depth`, `counts` or `surface`
    /// targets, from `low` to `high` along the ramp (depth and counters), into `out`.
    pub fn encode(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        (depth, counts, surface): (&wgpu::Texture, &wgpu::Texture, Option<&wgpu::Texture>),
        out: &wgpu::Texture,
        (quantity, low, high): (Quantity, f32, f32),
    ) {
        let mode = match quantity {
            Quantity::Depth => 0u32,
            Quantity::Steps => 1,
            Quantity::Evaluations => 2,
            Quantity::Normals => 3,
            Quantity::Materials => 4,
        };
        let words = [mode, low.to_bits(), high.to_bits(), 0];
        queue.write_buffer(&self.params, 0, &words.iter().flat_map(|w| w.to_le_bytes()).collect::<Vec<_>>());
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (depth, counts) = (view(depth), view(counts));
        let surface = surface.map(view);
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("viewer colormap"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&depth) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&counts) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&self.ramp) },
                wgpu::BindGroupEntry { binding: 3, resource: self.params.as_entire_binding() },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(surface.as_ref().unwrap_or(&self.no_surface)),
                },
                wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&self.palette) },
            ],
        });
        let target = view(out);
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("viewer colormap"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// Draws the ramp as a bar with its two ends labelled, `low` and `high` in `unit`.
pub fn legend(ui: &mut egui::Ui, low: f32, high: f32, unit: &str) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width().min(220.0), 12.0), egui::Sense::hover());
    let n = 64;
    for i in 0..n {
        let x0 = rect.left() + rect.width() * i as f32 / n as f32;
        let x1 = rect.left() + rect.width() * (i + 1) as f32 / n as f32;
        let r = egui::Rect::from_min_max(egui::pos2(x0, rect.top()), egui::pos2(x1, rect.bottom()));
        ui.painter().rect_filled(r, 0.0, ramp((i as f32 + 0.5) / n as f32));
    }
    ui.horizontal(|ui| {
        ui.label(format!("{} {unit}", number(low)));
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.label(format!("{} {unit}", number(high)))
        });
    });
}

/// A legend's end: a whole number as it is, else to three decimals.
fn number(v: f32) -> String {
    if v.fract() == 0.0 { format!("{v}") } else { format!("{v:.3}") }
}

/// The material view's legend: each material's palette colour, with its albedo beside it.
pub fn material_legend(ui: &mut egui::Ui, albedos: &[[f32; 3]]) {
    egui::Grid::new("material legend").num_columns(3).show(ui, |ui| {
        for (id, a) in albedos.iter().enumerate() {
            swatch(ui, palette(id));
            ui.label(format!("material {id}"));
            swatch(ui, egui::Rgba::from_rgb(a[0], a[1], a[2]).into());
            ui.end_row();
        }
    });
    if albedos.len() > PALETTE.len() {
        ui.label(format!("the palette repeats every {} materials", PALETTE.len()));
    }
}

/// The normal view's legend: the colour of each axis' direction.
pub fn normal_legend(ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        for (axis, c) in [("+x", [255, 128, 128]), ("+y", [128, 255, 128]), ("+z", [128, 128, 255])] {
            swatch(ui, egui::Color32::from_rgb(c[0], c[1], c[2]));
            ui.label(axis);
        }
    });
    ui.label("(n + 1) / 2 as RGB, world axes");
}

/// A small square of colour `c`.
fn swatch(ui: &mut egui::Ui, c: egui::Color32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(14.0, 14.0), egui::Sense::hover());
    ui.painter().rect_filled(rect, 2.0, c);
}

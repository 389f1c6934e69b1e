//! The viewer's side panels: the quality settings and the stats.

use eframe::egui;
use sdfmarch::compile::TILE_SIZE;
use sdfmarch::gpu::KernelKind;
use sdfmarch::scene::RenderSettings;

use super::app::{FLOOR_WIDTH, Viewer};
use super::colormap::{Quantity, legend, material_legend, normal_legend};
use super::viewport::ViewMode;

impl Viewer {
    pub(crate) fn quality(&mut self, ui: &mut egui::Ui) {
        ui.heading("Quality");
        let defaults = RenderSettings::default();
        let mut s = self.doc.settings;
        egui::Grid::new("quality").num_columns(2).show(ui, |ui| {
            let label = ui.label("Max steps").id;
            ui.add(egui::DragValue::new(&mut s.max_steps).range(1..=RenderSettings::MAX_STEPS)).labelled_by(label);
            ui.end_row();
            let label = ui.label("Epsilon").id;
            ui.add(egui::DragValue::new(&mut s.epsilon).speed(0.01).range(1e-4..=10.0).clamp_existing_to_range(false))
                .labelled_by(label);
            ui.end_row();
            let label = ui.label("Omega").id;
            ui.add(egui::Slider::new(&mut s.omega, 1.0..=1.99).clamping(egui::SliderClamping::Edits))
                .labelled_by(label);
            ui.end_row();
            let label = ui.label("Shadow steps").id;
            ui.add(egui::DragValue::new(&mut s.shadow_steps).range(0..=RenderSettings::MAX_STEPS)).labelled_by(label);
            ui.end_row();
            let label = ui.label("Occlusion samples").id;
            ui.add(egui::DragValue::new(&mut s.ao_samples).range(0..=RenderSettings::MAX_AO_SAMPLES))
                .labelled_by(label);
            ui.end_row();
            ui.label("Culling");
            ui.checkbox(&mut s.cull, "culling and pruning");
            ui.end_row();
            ui.label("Refinement");
            ui.checkbox(&mut s.refine, "settle hits on the surface");
            ui.end_row();
        });
        ui.label(format!(
            "Recommended (the quality example's default): {} steps, epsilon {}, omega {}, culling and refinement on",
            defaults.max_steps, defaults.epsilon, defaults.omega
        ));
        if ui.button("Recommended").clicked() {
            s = RenderSettings { width: s.width, height: s.height, ..defaults };
        }
        if s != self.doc.settings {
            self.edit(|doc| doc.settings = s);
        }
        let mut kernel = self.kernel;
        egui::ComboBox::new("gpu-kernel", "Kernel").selected_text(kernel.name()).show_ui(ui, |ui| {
            for k in [KernelKind::Specialised, KernelKind::Generic, KernelKind::Generated] {
                ui.selectable_value(&mut kernel, k, k.name());
            }
        });
        if kernel != self.kernel {
            self.kernel = kernel;
            self.renderer.set_kernel(kernel);
            match self.renderer.upload(&self.compiled.tape) {
                Ok(()) => self.changed(),
                Err(e) => self.error = Some(e.to_string()),
            }
        }
        if let Some(tiles) = &self.tiles {
            ui.separator();
            let most = tiles.ranges.iter().map(|r| r[1]).max().unwrap_or(0);
            ui.label(format!(
                "Tile lists: {} tiles of {TILE_SIZE} px, {:.1} objects each",
                tiles.tiles(),
                tiles.objects_per_tile()
            ));
            legend(ui, 0.0, most.max(1) as f32, "objects");
        }
        if let ViewMode::Mapped(q) = self.mode {
            ui.separator();
            let (low, high) = self.view_range();
            match q {
                Quantity::Depth => legend(ui, low, high, "units"),
                Quantity::Steps => {
                    if ui
                        .add(egui::DragValue::new(&mut self.steps_max).range(1.0..=4096.0).prefix("scale to "))
                        .changed()
                    {
                        self.set_mode(self.mode);
                    }
                    legend(ui, low, high, "steps");
                }
                Quantity::Evaluations => {
                    if ui.add(egui::DragValue::new(&mut self.evals_max).range(1.0..=1e6).prefix("scale to ")).changed()
                    {
                        self.set_mode(self.mode);
                    }
                    legend(ui, low, high, "evals");
                }
                Quantity::Normals => normal_legend(ui),
                Quantity::Materials => {
                    let albedos: Vec<_> = self.doc.materials.iter().map(|m| m.albedo.to_array()).collect();
                    material_legend(ui, &albedos);
                }
            }
        }
    }

    pub(crate) fn stats(&mut self, ui: &mut egui::Ui) {
        ui.heading("Stats");
        let v = &self.viewport;
        let tape = &self.compiled.tape;
        let path = match v.on_cpu_path() {
            true => format!("the CPU path (the adapter: {})", self.renderer.adapter_name()),
            false => self.renderer.adapter_name().to_string(),
        };
        let mut rows =
            vec![("Renders on", path), ("Resolution", format!("{} x {} (scale {:.2})", v.size[0], v.size[1], v.scale))];
        if let Some(done) = v.progress() {
            rows.push(("Refining", format!("{:.0}%", done * 100.0)));
        }
        if let Some((ms, gpu)) = v.frame_ms {
            rows.push(if gpu { ("GPU", format!("{ms:.2} ms")) } else { ("Frame (wall)", format!("{ms:.1} ms")) });
        }
        rows.push(("Nodes / instructions", format!("{} / {}", self.compiled.paths.len(), tape.len())));
        rows.push(("Stack depth", tape.max_depth().to_string()));
        if let Some(c) = v.counters {
            rows.push(("Steps / px", format!("{:.2}", c.steps_per_pixel)));
            rows.push(("Evaluations / px", format!("{:.1}", c.evals_per_pixel)));
            rows.push(("Evaluations / step", format!("{:.1}", c.evals_per_pixel / c.steps_per_pixel.max(1e-9))));
            rows.push(("Shadow steps / px", format!("{:.2}", c.shadow_steps_per_pixel)));
            rows.push(("Shading evals / px", format!("{:.1}", c.shading_evals_per_pixel)));
            rows.push(("Hits", c.hits.to_string()));
        }
        if let Some(floor) = self.floor {
            rows.push(("Floor / step", format!("{floor:.2} primitives ({FLOOR_WIDTH} px wide)")));
        }
        rows.push(("Pipeline builds", self.renderer.pipeline_builds().to_string()));
        rows.push(("Last upload", format!("{} bytes", self.renderer.last_upload_bytes())));
        egui::Grid::new("stats").num_columns(2).show(ui, |ui| {
            for (k, v) in rows {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            }
        });
        let hint = "The primitives that can change the field at a march step's point, averaged over a small CPU \
                    frame's steps: what a perfect pruning would evaluate";
        if self.floor.is_none() && ui.button("Count the floor").on_hover_text(hint).clicked() {
            self.count_floor();
        }
        if let Some(p) = &self.picked {
            ui.label(format!("Picked: {p}"));
        }
    }
}

//! The viewer's inspector: the selected node's name, transform, shape, blend or modifier,
//! and its material.

use eframe::egui;
use sdfmarch::scene::{Blend, BlendOp, Modifier, ModifierKind, Primitive, PrimitiveKind, SmoothKernel};

use super::app::Viewer;
use super::document::{ItemKind, euler_degrees, from_euler_degrees};

impl Viewer {
    pub(crate) fn inspector(&mut self, ui: &mut egui::Ui) {
        ui.heading("Inspector");
        let Some(path) = self.selected.clone() else {
            ui.label("Select a node in the outline or click the picture.");
            return;
        };
        let Some(item) = self.doc.get(&path).cloned() else { return };
        let mut new = item.clone();
        ui.horizontal(|ui| {
            let label = ui.label("Name").id;
            ui.text_edit_singleline(&mut new.name).labelled_by(label);
        });
        egui::Grid::new("transform").num_columns(2).show(ui, |ui| {
            let label = ui.label("Translation").id;
            ui.horizontal(|ui| {
                for v in new.transform.translation.as_mut() {
                    ui.add(egui::DragValue::new(v).speed(0.01)).labelled_by(label);
                }
            });
            ui.end_row();
            let label = ui.label("Rotation (°)").id;
            let mut angles = euler_degrees(new.transform.rotation);
            let before = angles;
            ui.horizontal(|ui| {
                // Pitch spans a half turn, the others a whole one (`euler_degrees`).
                for (a, limit) in angles.iter_mut().zip([90.0, 180.0, 180.0]) {
                    ui.add(egui::DragValue::new(a).speed(0.5).range(-limit..=limit)).labelled_by(label);
                }
            });
            if angles != before {
                new.transform.rotation = from_euler_degrees(angles);
            }
            ui.end_row();
            let label = ui.label("Scale").id;
            ui.add(
                egui::DragValue::new(&mut new.transform.scale)
                    .speed(0.005)
                    .range(1e-6..=1e6)
                    .clamp_existing_to_range(false),
            )
            .labelled_by(label);
            ui.end_row();
        });
        ui.separator();
        match &mut new.kind {
            ItemKind::Primitive { shape, material } => {
                kind_ui(
                    ui,
                    "Primitive",
                    PrimitiveKind::ALL,
                    (Primitive::kind, PrimitiveKind::name, PrimitiveKind::example),
                    shape,
                );
                ui.separator();
                material_ui(ui, material, self.doc.materials.len());
            }
            ItemKind::Blend { blend, .. } => blend_ui(ui, blend),
            ItemKind::Modifier { modifier, .. } => {
                kind_ui(
                    ui,
                    "Modifier",
                    ModifierKind::ALL,
                    (Modifier::kind, ModifierKind::name, ModifierKind::example),
                    modifier,
                );
            }
        }
        if new != item {
            self.edit(|doc| {
                if let Some(slot) = doc.get_mut(&path) {
                    *slot = new;
                }
            });
        }
        if let ItemKind::Primitive { material, .. } = item.kind {
            self.material_editor(ui, material);
        }
    }

    /// The selected primitive's material's own parameters (shared by its other users).
    pub(crate) fn material_editor(&mut self, ui: &mut egui::Ui, index: usize) {
        let Some(m) = self.doc.materials.get(index).copied() else { return };
        let mut new = m;
        egui::Grid::new("material").num_columns(2).show(ui, |ui| {
            let label = ui.label("Albedo").id;
            let mut rgb = new.albedo.to_array();
            // The picker's colour round trip is not exact: only an edit writes back.
            if ui.color_edit_button_rgb(&mut rgb).labelled_by(label).changed() {
                new.albedo = rgb.into();
            }
            ui.end_row();
            let label = ui.label("Roughness").id;
            ui.add(egui::Slider::new(&mut new.roughness, 0.0..=1.0)).labelled_by(label);
            ui.end_row();
            let label = ui.label("Metalness").id;
            ui.add(egui::Slider::new(&mut new.metalness, 0.0..=1.0)).labelled_by(label);
            ui.end_row();
        });
        if new != m {
            self.edit(|doc| doc.materials[index] = new);
        }
    }
}

/// The kind of a value, a kind's name, and its example.
type KindTable<K, T> = (fn(&T) -> K, fn(K) -> &'static str, fn(K) -> T);

/// A shape's or a modifier's kind, from `kinds`, and drag values for every parameter of
/// `value`; changing the kind puts that kind's `example` in its place. `label` names the
/// kind's menu and the parameters' grid.
fn kind_ui<K: Copy + PartialEq, T: serde::Serialize + serde::de::DeserializeOwned + Copy>(
    ui: &mut egui::Ui,
    label: &str,
    kinds: &[K],
    (kind_of, name, example): KindTable<K, T>,
    value: &mut T,
) {
    let mut kind = kind_of(value);
    egui::ComboBox::from_label(label).selected_text(name(kind)).show_ui(ui, |ui| {
        for &k in kinds {
            ui.selectable_value(&mut kind, k, name(k));
        }
    });
    if kind != kind_of(value) {
        *value = example(kind);
        return;
    }
    fields_ui(ui, label, value);
}

/// Drag values for every parameter of `value`, through its file form (each field a
/// number, a count or a flag, or three), which `id` names: a count drags in whole steps
/// from 1, a flag is a checkbox.
fn fields_ui<T: serde::Serialize + serde::de::DeserializeOwned + Copy>(ui: &mut egui::Ui, id: &str, value: &mut T) {
    let Ok(sdfmarch::serde_json::Value::Object(mut fields)) = sdfmarch::serde_json::to_value(*value) else { return };
    egui::Grid::new(id).num_columns(2).show(ui, |ui| {
        for (name, value) in fields.iter_mut().filter(|(k, _)| k.as_str() != "type") {
            let label = ui.label(name.as_str()).id;
            let signed = matches!(name.as_str(), "offset" | "a" | "b" | "normal");
            let range = if signed { -1e4..=1e4 } else { 0.0..=1e4 };
            let drag = |ui: &mut egui::Ui, v: &mut sdfmarch::serde_json::Value| {
                if let Some(mut flag) = v.as_bool() {
                    if ui.checkbox(&mut flag, "").labelled_by(label).changed() {
                        *v = flag.into();
                    }
                } else if let Some(mut n) = v.as_u64() {
                    let widget = egui::DragValue::new(&mut n).speed(0.05).range(1..=sdfmarch::scene::MAX_COPIES as u64);
                    if ui.add(widget).labelled_by(label).changed() {
                        *v = n.into();
                    }
                } else {
                    let mut x = v.as_f64().unwrap_or(0.0) as f32;
                    let widget =
                        egui::DragValue::new(&mut x).speed(0.005).range(range.clone()).clamp_existing_to_range(false);
                    if ui.add(widget).labelled_by(label).changed() {
                        *v = x.into();
                    }
                }
            };
            ui.horizontal(|ui| match value {
                sdfmarch::serde_json::Value::Array(xs) => xs.iter_mut().for_each(|x| drag(ui, x)),
                v => drag(ui, v),
            });
            ui.end_row();
        }
    });
    if let Ok(edited) = sdfmarch::serde_json::from_value(sdfmarch::serde_json::Value::Object(fields)) {
        *value = edited;
    }
}

/// The material a primitive uses, from the scene's table.
fn material_ui(ui: &mut egui::Ui, material: &mut usize, count: usize) {
    egui::ComboBox::from_label("Material").selected_text(format!("material {material}")).show_ui(ui, |ui| {
        for i in 0..count {
            ui.selectable_value(material, i, format!("material {i}"));
        }
    });
}

/// The blend's operation, kernel and thickness.
fn blend_ui(ui: &mut egui::Ui, blend: &mut Blend) {
    let mut op = blend.op;
    egui::ComboBox::from_label("Blend").selected_text(op.name()).show_ui(ui, |ui| {
        for &o in BlendOp::ALL {
            ui.selectable_value(&mut op, o, o.name());
        }
    });
    if op != blend.op {
        // A hard operation has no thickness or kernel; a smooth one needs a thickness.
        *blend = match op.is_smooth() {
            true if blend.op.is_smooth() => Blend { op, ..*blend },
            true => Blend::new(op, 0.1),
            false => Blend::new(op, 0.0),
        };
    }
    if blend.op.is_smooth() {
        egui::ComboBox::new("blend-kernel", "Kernel").selected_text(blend.kernel.name()).show_ui(ui, |ui| {
            for &k in SmoothKernel::ALL {
                ui.selectable_value(&mut blend.kernel, k, k.name());
            }
        });
        ui.add(egui::DragValue::new(&mut blend.k).speed(0.002).range(0.0..=10.0).prefix("k "));
    }
}

//! The viewer's state and its actions: the document and its file (new, open, save),
//! edits with undo, the camera's framing, picking, and the layout of the window, whose
//! parts are each a file of their own (`menus`, `outline`, `inspector`, `panels`,
//! `input`).

use std::path::{Path as FilePath, PathBuf};

use eframe::{egui, egui_wgpu};
use sdfmarch::compile::{Tape, TileLists};
use sdfmarch::gpu::{KernelKind, Renderer};
use sdfmarch::scene::{Material, PrimitiveKind, RenderSettings, SceneFile};

use super::colormap::Quantity;
use super::document::{Compiled, Document, History, Item, Path, Snapshot};
use super::menus::Side;
use super::orbit::Orbit;
use super::viewport::{ViewMode, Viewport};

/// The scenes that ship with the crate, by name.
pub const SHIPPED: &[&str] = &["showcase", "primitives", "spheres-1024", "modifiers"];

/// The shipped scene `name`'s path.
pub fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(format!("{name}.json"))
}

/// Where Save writes a file opened from `path`: the file itself, or for a shipped scene
/// (the tests' input) a copy of that name in the working directory.
pub(crate) fn save_path(path: &FilePath) -> String {
    let shipped_dir = shipped("showcase");
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) if Some(parent) == shipped_dir.parent() => name.to_string_lossy().into_owned(),
        _ => path.display().to_string(),
    }
}

/// What the status bar says when the file dialog returns no file: cancelled, or no dialog
/// on this system (Linux needs the XDG desktop portal).
pub(crate) const NO_DIALOG: &str = "no file chosen (without a file dialog, the path field opens and saves by name)";

/// How long after the last input the view counts as still moving, in seconds.
pub(crate) const SETTLE: f64 = 0.25;
/// The most recent files kept.
pub(crate) const RECENT: usize = 8;

/// The whole viewer.
pub struct Viewer {
    pub doc: Document,
    /// The document as last saved or opened, for the unsaved-changes marker.
    pub saved: Document,
    pub compiled: Compiled,
    pub history: History,
    /// Whether the current pointer gesture has recorded its undo step.
    pub in_gesture: bool,
    pub selected: Option<Path>,
    /// What the last click in the viewport hit.
    pub picked: Option<String>,
    /// Whether the ground grid and the axes are drawn, and their picture with the full
    /// picture it was made for.
    pub grid: bool,
    pub grid_image: Option<(u64, egui::TextureHandle)>,
    /// The gizmo's drag under way, what a drag does, and whether its handles follow the
    /// node's own axes.
    pub dragging: Option<super::gizmo::Drag>,
    pub tool: super::gizmo::Tool,
    pub local_axes: bool,
    /// The selection's outline, and the selection and picture it was made for.
    pub selection_outline: Option<((Path, u64), egui::TextureHandle)>,
    pub orbit: Orbit,
    pub renderer: Renderer,
    pub viewport: Viewport,
    pub mode: ViewMode,
    /// Where the viewport was last drawn, in points.
    pub viewport_rect: egui::Rect,
    /// Whether the tile-list overlay is drawn, and the lists of the last full-resolution
    /// frame's view.
    pub tile_overlay: bool,
    pub tiles: Option<TileLists>,
    /// The false-colour views' ends, per quantity.
    pub steps_max: f32,
    pub evals_max: f32,
    pub kernel: KernelKind,
    /// The scene file's path, and the path field's text.
    pub file: Option<PathBuf>,
    pub path_field: String,
    pub screenshot_field: String,
    pub recent: Vec<PathBuf>,
    /// The last error, shown until the next success.
    pub error: Option<String>,
    pub status: String,
    /// Whether the picture is out of date, and when the view last changed (egui's clock,
    /// in seconds; `now` is this frame's).
    pub dirty: bool,
    pub last_change: f64,
    pub now: f64,
    /// The floor of the current view, once counted ([`FLOOR_WIDTH`]).
    pub floor: Option<f64>,
}

/// The width in pixels of the CPU frame whose steps the floor is averaged over: it prunes
/// each object's whole code at every step, so it is counted when asked, on a small frame.
pub(crate) const FLOOR_WIDTH: u32 = 64;

impl Viewer {
    /// The viewer on egui's device (eframe's own, in the app), with the scene file at
    /// `path` or the showcase; a file that does not load, compile or upload is reported,
    /// and the showcase shown.
    pub fn new(state: &egui_wgpu::RenderState, path: Option<PathBuf>) -> Result<Viewer, String> {
        let requested = path.unwrap_or_else(|| shipped("showcase"));
        let mut renderer = Renderer::new(&state.device, &state.queue).map_err(|e| e.to_string())?;
        let mut start = |path: &FilePath| -> Result<(Document, Compiled), String> {
            let doc = Document::from_file(&SceneFile::load(path).map_err(|e| e.to_string())?)?;
            let compiled = doc.compile().map_err(|e| e.to_string())?;
            renderer.upload(&compiled.tape).map_err(|e| e.to_string())?;
            Ok((doc, compiled))
        };
        let (path, (doc, compiled), error) = match start(&requested) {
            Ok(started) => (requested, started, None),
            Err(e) => {
                let showcase = shipped("showcase");
                let started = start(&showcase)?;
                (showcase, started, Some(format!("{}: {e}", requested.display())))
            }
        };
        // A software adapter draws on the CPU path, which is faster on the same cores.
        let mut viewport = Viewport::new(state);
        viewport.set_cpu_path(renderer.is_software());
        Ok(Viewer {
            orbit: Orbit::of_file(&doc.camera, &doc.settings),
            saved: doc.clone(),
            doc,
            compiled,
            history: History::default(),
            in_gesture: false,
            selected: None,
            picked: None,
            selection_outline: None,
            dragging: None,
            tool: super::gizmo::Tool::Move,
            grid: true,
            grid_image: None,
            local_axes: false,
            renderer,
            viewport,
            mode: ViewMode::Shaded,
            viewport_rect: egui::Rect::NOTHING,
            tile_overlay: false,
            tiles: None,
            steps_max: 64.0,
            evals_max: 512.0,
            kernel: KernelKind::default(),
            path_field: save_path(&path),
            screenshot_field: "viewer.png".into(),
            recent: vec![path.clone()],
            file: Some(path),
            error,
            status: String::new(),
            dirty: true,
            floor: None,
            // The first frame renders at the budget's scale, then refines.
            last_change: 0.0,
            now: 0.0,
        })
    }

    /// Opens the scene file at `path`; a bad file leaves the current scene and says why.
    pub fn open(&mut self, path: &FilePath) {
        let loaded = SceneFile::load(path).map_err(|e| e.to_string()).and_then(|file| Document::from_file(&file));
        match loaded.and_then(|doc| self.upload(&doc).map(|c| (doc, c)).map_err(|e| e.to_string())) {
            Ok((doc, compiled)) => {
                self.orbit = Orbit::of_file(&doc.camera, &doc.settings);
                (self.saved, self.doc, self.compiled) = (doc.clone(), doc, compiled);
                self.history = History::default();
                self.selected = None;
                self.file = Some(path.to_path_buf());
                self.path_field = save_path(path);
                self.recent.retain(|p| p != path);
                self.recent.insert(0, path.to_path_buf());
                self.recent.truncate(RECENT);
                self.error = None;
                self.status = format!("opened {}", path.display());
                self.changed();
            }
            Err(e) => self.error = Some(format!("{}: {e}", path.display())),
        }
    }

    /// A new document of one unit sphere, with the current lighting and settings, framed;
    /// untitled until saved. Undo starts over.
    pub fn new_document(&mut self) {
        let item = Item::primitive("sphere".into(), PrimitiveKind::Sphere.example(), 0);
        let doc = Document {
            roots: vec![item],
            materials: vec![Material::new(sdfmarch::glam::Vec3::splat(0.7))],
            ..self.doc.clone()
        };
        match self.upload(&doc) {
            Ok(compiled) => {
                (self.saved, self.doc, self.compiled) = (doc.clone(), doc, compiled);
                self.history = History::default();
                (self.selected, self.file, self.error) = (None, None, None);
                self.status = "a new scene".into();
                self.frame_all();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Saves the document to `path`.
    pub fn save(&mut self, path: &FilePath) {
        let doc = Document { camera: self.orbit.file_camera(), ..self.doc.clone() };
        match doc.to_file().and_then(|(file, _)| file.save(path)) {
            Ok(()) => {
                self.saved = self.doc.clone();
                self.file = Some(path.to_path_buf());
                self.status = format!("saved {}", path.display());
                self.error = None;
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// The system's file dialog for scene files, in the current file's directory.
    pub(crate) fn dialog(&self) -> rfd::FileDialog {
        let dialog = rfd::FileDialog::new().add_filter("scene", &["json"]);
        match self.file.as_ref().and_then(|f| f.parent()) {
            Some(dir) => dialog.set_directory(dir),
            None => dialog,
        }
    }

    /// Whether the document differs from the file (what is hidden aside, which the file
    /// does not hold).
    pub fn unsaved(&self) -> bool {
        !self.doc.same_file(&self.saved)
    }

    /// Selects the item at `path`, or nothing.
    pub fn select(&mut self, path: Option<Path>) {
        self.selected = path.filter(|p| self.doc.get(p).is_some());
    }

    /// Compiles `doc` and uploads it.
    pub(crate) fn upload(&mut self, doc: &Document) -> sdfmarch::Result<Compiled> {
        let compiled = doc.compile()?;
        self.renderer.upload(&compiled.tape)?;
        Ok(compiled)
    }

    /// Applies `edit` to the document and shows it, and returns whether it took; an edit
    /// the scene rejects is undone and its error shown. One pointer gesture is one undo
    /// step. An edit of the settings alone leaves the tape as it is.
    pub fn edit(&mut self, edit: impl FnOnce(&mut Document)) -> bool {
        let mut doc = self.doc.clone();
        edit(&mut doc);
        if doc == self.doc {
            return false;
        }
        let geometry = doc.roots != self.doc.roots || doc.materials != self.doc.materials;
        if geometry {
            match self.upload(&doc) {
                Ok(compiled) => self.compiled = compiled,
                Err(e) => {
                    self.error = Some(e.to_string());
                    return false;
                }
            }
        }
        let before = std::mem::replace(&mut self.doc, doc);
        if !self.in_gesture {
            self.history.record(Snapshot { doc: before, selected: self.selected.clone() });
        }
        self.in_gesture = true;
        self.error = None;
        self.changed();
        true
    }

    /// Steps back one edit, to the document and selection before it.
    pub fn undo(&mut self) {
        self.step(true);
    }

    /// Steps forward one undone edit.
    pub fn redo(&mut self) {
        self.step(false);
    }

    /// Undoes (`back`) or redoes one edit; the history moves only once the document
    /// it returns to has compiled and uploaded.
    pub(crate) fn step(&mut self, back: bool) {
        let target = if back { self.history.peek_undo() } else { self.history.peek_redo() };
        let Some(target) = target.cloned() else { return };
        match self.upload(&target.doc) {
            Ok(compiled) => {
                let now = Snapshot {
                    doc: std::mem::replace(&mut self.doc, target.doc),
                    selected: std::mem::replace(&mut self.selected, target.selected),
                };
                if back {
                    self.history.undo(now);
                } else {
                    self.history.redo(now);
                }
                self.compiled = compiled;
                self.changed();
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Marks the picture out of date, the view as moving.
    pub(crate) fn changed(&mut self) {
        self.dirty = true;
        self.last_change = self.now;
        self.floor = None;
    }

    /// Counts the floor of the current view (`cpu::floor_per_step`) on a CPU frame
    /// [`FLOOR_WIDTH`] pixels wide, of the viewport's shape.
    pub fn count_floor(&mut self) {
        let [w, h] = self.viewport.size;
        let height = (FLOOR_WIDTH as f64 * h as f64 / w.max(1) as f64).round().max(1.0) as u32;
        let settings = RenderSettings { width: FLOOR_WIDTH, height, ..self.doc.settings };
        match sdfmarch::cpu::floor_per_step(&self.compiled.tape, &self.orbit.camera(), &self.doc.lighting, &settings) {
            Ok(floor) => self.floor = Some(floor),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Selects the primitive under `at`, in `[0, 1]` across the viewport of `full`
    /// pixels, by a CPU ray cast on the same tape.
    pub fn pick(&mut self, at: egui::Vec2, full: [u32; 2]) {
        if full.contains(&0) {
            return;
        }
        let camera = self.orbit.camera();
        let (i, j) = ((at.x * full[0] as f32) as u32, (at.y * full[1] as f32) as u32);
        let (origin, dir) = camera.ray(i.min(full[0] - 1), j.min(full[1] - 1), full[0], full[1]);
        let max = self.doc.settings.max_distance as f64;
        match sdfmarch::cpu::pick(&self.compiled.tape, origin, dir, max) {
            Some(hit) => {
                // The shape seen is the primitive's under the modifiers above it.
                let path = self.doc.modified(&self.compiled.paths[hit.node.index()]);
                let name = self.doc.get(&path).map_or_else(String::new, |item| item.name.clone());
                self.picked = Some(format!("{name} at depth {:.3}", hit.depth));
                self.selected = Some(path);
            }
            None => {
                self.picked = Some("nothing".into());
                self.selected = None;
            }
        }
    }

    pub(crate) fn frame_all(&mut self) {
        self.orbit.frame(&object_bounds(&self.compiled.tape), self.aspect());
        self.changed();
    }

    /// The viewport's width over its height, 1 before its first frame.
    pub(crate) fn aspect(&self) -> f32 {
        let [w, h] = self.viewport.size;
        if h > 0 { w as f32 / h as f32 } else { 1.0 }
    }

    /// Looks at the target from `side`, keeping the distance.
    pub fn look_from(&mut self, side: Side) {
        (self.orbit.yaw, self.orbit.pitch) = side.angles();
        self.changed();
    }

    pub(crate) fn frame_selected(&mut self) {
        if let Some(tape) = self.selected_tape() {
            self.orbit.frame(&object_bounds(&tape), self.aspect());
            self.changed();
        }
    }

    /// The selected node alone, in its place in the world, compiled.
    pub fn selected_tape(&self) -> Option<Tape> {
        let path = self.selected.as_ref()?;
        let item = self.doc.get(path)?;
        let mut only = Document { roots: vec![item.clone()], ..self.doc.clone() };
        only.roots[0].transform = self.doc.parent_frame(path) * item.transform;
        only.compile().ok().and_then(|c| std::sync::Arc::into_inner(c.tape))
    }

    /// The ground grid and axes over the refined picture ([`grid`](super::grid)), made
    /// anew for each picture; `None` while the view moves or where they are off.
    pub fn grid_overlay(&mut self, ctx: &egui::Context) -> Option<egui::TextureId> {
        let depth = self.viewport.depth().filter(|_| self.grid)?;
        let pictures = self.viewport.pictures;
        if self.grid_image.as_ref().is_none_or(|(n, _)| *n != pictures) {
            let image = super::grid::image(&self.orbit.camera(), self.viewport.size, depth);
            self.grid_image = Some((pictures, ctx.load_texture("grid", image, egui::TextureOptions::NEAREST)));
        }
        self.grid_image.as_ref().map(|(_, t)| t.id())
    }

    /// The selection's outline over the refined picture, made anew for each selection and
    /// each picture ([`selection`](super::selection)); `None` while the view moves or
    /// nothing is selected.
    pub fn selection_outline(&mut self, ctx: &egui::Context) -> Option<egui::TextureId> {
        let key = (self.selected.clone()?, self.viewport.pictures);
        // Only over a refined picture, which alone has its depth.
        self.viewport.depth()?;
        if self.selection_outline.as_ref().is_none_or(|(k, _)| *k != key) {
            let tape = self.selected_tape()?;
            let depth = self.viewport.depth()?;
            let mask = super::selection::mask(&tape, &self.orbit.camera(), self.viewport.size, depth);
            let image = super::selection::edge(&mask, self.viewport.size);
            let texture = ctx.load_texture("selection outline", image, egui::TextureOptions::NEAREST);
            self.selection_outline = Some((key, texture));
        }
        self.selection_outline.as_ref().map(|(_, t)| t.id())
    }

    pub(crate) fn screenshot(&mut self) {
        let path = PathBuf::from(&self.screenshot_field);
        match self
            .viewport
            .screenshot(self.mode)
            .and_then(|img| img.save(&path).map_err(|e| format!("{}: {e}", path.display())))
        {
            Ok(()) => {
                self.status =
                    format!("screenshot {} ({}x{})", path.display(), self.viewport.size[0], self.viewport.size[1])
            }
            Err(e) => self.error = Some(e),
        }
    }

    pub(crate) fn view_range(&self) -> (f32, f32) {
        match self.mode {
            ViewMode::Mapped(Quantity::Depth) => {
                let b = finite_bounds(&self.compiled.tape);
                let eye = self.orbit.camera().eye.as_dvec3();
                if b.is_infinite() || b.is_empty() {
                    (0.0, self.doc.settings.max_distance)
                } else {
                    let d = (eye - b.center).length();
                    ((d - b.radius).max(0.0) as f32, (d + b.radius) as f32)
                }
            }
            ViewMode::Mapped(Quantity::Steps) => (0.0, self.steps_max),
            ViewMode::Mapped(Quantity::Evaluations) => (0.0, self.evals_max),
            ViewMode::Mapped(Quantity::Normals | Quantity::Materials) | ViewMode::Shaded => (0.0, 1.0),
        }
    }

    /// Shows `mode`, with its false colours' current ends: from the pictures drawn so far
    /// where they hold what it reads (the surface plane, which the CPU path always draws),
    /// else from a new render.
    pub fn set_mode(&mut self, mode: ViewMode) {
        self.mode = mode;
        let (lo, hi) = self.view_range();
        if !self.viewport.recolor((mode, lo, hi)) {
            self.changed();
        }
    }

    /// Renders on the CPU path or on the GPU's, from the next picture on.
    pub fn set_cpu_path(&mut self, on: bool) {
        self.viewport.set_cpu_path(on);
        self.changed();
    }
}

impl eframe::App for Viewer {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

impl Viewer {
    /// The whole window's contents.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.now = ctx.input(|i| i.time);
        if !ctx.input(|i| i.pointer.any_down()) {
            self.in_gesture = false;
        }
        self.shortcuts(&ctx);
        egui::Panel::top("menu").show(ui, |ui| self.menu(ui));
        egui::Panel::bottom("status").show(ui, |ui| match &self.error {
            Some(e) => ui.colored_label(egui::Color32::from_rgb(230, 80, 60), format!("error: {e}")),
            None => ui.label(&self.status),
        });
        egui::Panel::left("outline").resizable(true).default_size(220.0).show(ui, |ui| self.outline(ui));
        egui::Panel::right("inspector").resizable(true).default_size(300.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.inspector(ui);
                ui.separator();
                self.quality(ui);
                ui.separator();
                self.stats(ui);
            });
        });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport_ui(ui));
    }
}

/// The bounding spheres of the tape's objects, for framing.
pub(crate) fn object_bounds(tape: &Tape) -> Vec<sdfmarch::scene::Bounds> {
    tape.objects().iter().map(|o| o.bounds).collect()
}

/// The bounds of the tape's bounded objects (a plane's are infinite).
pub(crate) fn finite_bounds(tape: &Tape) -> sdfmarch::scene::Bounds {
    tape.objects()
        .iter()
        .map(|o| o.bounds)
        .filter(|b| !b.is_infinite())
        .fold(sdfmarch::scene::Bounds::EMPTY, |acc, b| acc.union(&b))
}

//! The example viewer: explore and edit a scene live, on eframe's own wgpu device.
//!
//! ```sh
//! cargo run --release --example viewer [scene.json]
//! ```
//!
//! Drag to orbit, right- or middle-drag (or shift-drag) to pan, scroll or pinch to zoom,
//! click to select the primitive under the cursor. The outline edits the blend tree (drag
//! a node onto another, or right-click it), the inspector its parameters; Ctrl+Z and Ctrl+Shift+Z undo and
//! redo, F frames the selection and Home the scene. While the view moves the picture
//! renders at the resolution that fits a 50 ms frame; when it stops, the full resolution
//! is drawn band by band, 50 ms a frame, so that the window answers input throughout. On
//! a software adapter it renders on the CPU path, on a thread of its own (View menu).

mod app;
mod colormap;
mod cpu_path;
mod document;
mod gizmo;
mod grid;
mod input;
mod inspector;
mod menus;
mod orbit;
mod outline;
mod panels;
mod planes;
mod prebuild;
mod selection;
mod viewport;
mod wgpu_setup;

use eframe::egui;
use eframe::egui_wgpu;

fn main() -> eframe::Result {
    let path = std::env::args_os().nth(1).map(std::path::PathBuf::from);
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("sdfmarch viewer"),
        // The scene's texels reach the window unchanged.
        dithering: false,
        wgpu_options: egui_wgpu::WgpuConfiguration { wgpu_setup: wgpu_setup::wgpu_setup(), ..Default::default() },
        ..Default::default()
    };
    eframe::run_native(
        "sdfmarch viewer",
        options,
        Box::new(move |cc| {
            let state = cc.wgpu_render_state.as_ref().ok_or("eframe is not running on wgpu")?;
            Ok(Box::new(app::Viewer::new(state, path)?))
        }),
    )
}

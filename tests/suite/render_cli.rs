//! The render command checks every output before it does any work, and writes its outputs
//! all or none: a bad output path or format is an error before the scene is even read,
//! and a failure leaves nothing behind.

#[path = "../../examples/render.rs"]
#[allow(dead_code)]
mod render;

use std::path::{Path, PathBuf};

use clap::Parser;

/// A directory of the test's own, empty.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sdfmarch-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temporary directory");
    d
}

/// The render command's result for `args` (after the program name).
fn render(args: &[&str]) -> sdfmarch::Result<()> {
    render::run(render::Args::parse_from(std::iter::once("render").chain(args.iter().copied())))
}

/// The names of the files in `d`.
fn files(d: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

fn showcase() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/examples/scenes/showcase.json").into()
}

#[test]
fn a_bad_output_is_refused_before_the_scene_is_read() {
    let d = dir("early");
    let stats = d.join("stats.json");
    let stats = stats.to_str().unwrap();
    // The scene does not exist: an error about it would mean the outputs came second.
    // An output in a directory that does not exist names the flag and the directory, not
    // the temporary file the output is first written to.
    for (output, names) in [
        ("/nonexistent/x.png", "--output /nonexistent/x.png is in /nonexistent, which is not a directory"),
        ("x.jpg", "--output"),
    ] {
        let e = render(&["/no/such/scene.json", "-o", output, "--stats-json", stats]).unwrap_err().to_string();
        assert!(e.contains(names) && !e.contains("scene.json") && !e.contains(".sdfmarch-"), "{output}: {e}");
    }
    let depth_png = d.join("d.png");
    let e = render(&[
        "/no/such/scene.json",
        "-o",
        d.join("a.png").to_str().unwrap(),
        "--depth",
        depth_png.to_str().unwrap(),
    ])
    .unwrap_err()
    .to_string();
    assert!(e.contains("--depth") && e.contains("exr"), "{e}");
    // A directory for a file, and one path named twice.
    let a = d.join("a.png");
    let a = a.to_str().unwrap();
    let dir_path = d.to_str().unwrap();
    for args in [["-o", a, "--depth", dir_path], ["-o", a, "--stats-json", a]] {
        let mut all = vec!["/no/such/scene.json"];
        all.extend(args);
        let e = render(&all).unwrap_err().to_string();
        assert!(!e.contains("scene.json"), "{args:?}: {e}");
    }
    // A window's heatmap without a fixed top would not paste into the image's.
    let heat = d.join("h.png");
    let args = ["/no/such/scene.json", "-o", a, "--heatmap", "steps", heat.to_str().unwrap(), "--region", "0,0,8,8"];
    let e = render(&args).unwrap_err().to_string();
    assert!(e.contains("--heatmap") && e.contains("--heatmap-max") && !e.contains("scene.json"), "{e}");
    assert!(files(&d).is_empty(), "nothing is written: {:?}", files(&d));
}

/// Two spellings of one file are one output, and an output that is the scene file is
/// refused before anything is written: the scene stays as it was.
#[test]
fn an_output_that_is_another_output_or_the_scene_is_refused() {
    let d = dir("same-file");
    let b = d.join("b.png");
    let dotted = d.join(".").join("b.png");
    let e = render(&["/no/such/scene.json", "-o", dotted.to_str().unwrap(), "--heatmap", "steps", b.to_str().unwrap()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("are one file") && !e.contains("scene.json"), "{e}");
    let scene = d.join("scene.json");
    let text = std::fs::read_to_string(showcase()).unwrap();
    std::fs::write(&scene, &text).unwrap();
    let link = d.join("link.json");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&scene, &link).unwrap();
    #[cfg(not(unix))]
    std::fs::copy(&scene, &link).unwrap();
    let out = d.join("a.png");
    let mut stats = vec![scene.clone()];
    if cfg!(unix) {
        stats.push(link.clone());
    }
    for stats in stats {
        let args = [scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--stats-json", stats.to_str().unwrap()];
        let e = render(&args).unwrap_err().to_string();
        assert!(e.contains("overwrite the scene"), "{stats:?}: {e}");
    }
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), text, "the scene is unchanged");
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn outputs_are_written_all_or_none() {
    let d = dir("atomic");
    let (png, exr, json) = (d.join("a.png"), d.join("d.exr"), d.join("s.json"));
    let common = ["--device", "cpu", "--width", "32", "--height", "24"];
    // An unwritable depth: the picture is not left behind either.
    let mut args =
        vec![showcase(), "-o".into(), png.display().to_string(), "--depth".into(), "/nonexistent/d.exr".into()];
    args.extend(common.iter().map(|s| s.to_string()));
    let e = render(&args.iter().map(String::as_str).collect::<Vec<_>>()).unwrap_err().to_string();
    assert!(e.contains("/nonexistent"), "the error names the depth's directory: {e}");
    assert!(files(&d).is_empty(), "a failed render leaves {:?}", files(&d));
    let mut args =
        vec![showcase(), "-o".into(), png.display().to_string(), "--depth".into(), exr.display().to_string()];
    args.extend(["--stats-json".into(), json.display().to_string()]);
    args.extend(common.iter().map(|s| s.to_string()));
    render(&args.iter().map(String::as_str).collect::<Vec<_>>()).expect("renders");
    assert_eq!(files(&d), ["a.png", "d.exr", "s.json"], "the three outputs and no temporary file");
    // Each output read back holds the frame the CPU path draws of the scene at that size:
    // the picture and the depth bit for bit, and the statistics of that frame.
    let file = sdfmarch::scene::SceneFile::load(showcase()).unwrap();
    let settings = sdfmarch::scene::RenderSettings { width: 32, height: 24, ..file.settings };
    let tape = sdfmarch::compile::Tape::compile(&file.scene).unwrap();
    let frame = sdfmarch::cpu::render::<f32>(&tape, &file.camera, &file.lighting, &settings).unwrap();
    let picture = sdfmarch::image::open(&png).expect("a PNG").to_rgba8();
    assert_eq!(picture, frame.color, "the PNG is the frame's colour");
    let depth = exr::prelude::read_first_flat_layer_from_file(&exr).expect("an EXR");
    let layer = &depth.layer_data;
    assert_eq!((layer.size.0, layer.size.1), (32, 24));
    let z = layer.channel_data.list.iter().find(|c| c.name.eq("Z")).expect("a Z channel");
    match &z.sample_data {
        exr::prelude::FlatSamples::F32(z) => {
            let same = z.iter().zip(&frame.depth).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same && z.len() == frame.depth.len(), "the EXR's Z is the frame's depth");
        }
        other => panic!("Z holds {other:?}, not f32"),
    }
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).expect("JSON");
    assert_eq!((stats["width"].as_u64(), stats["height"].as_u64()), (Some(32), Some(24)));
    assert_eq!(stats["hits"].as_u64(), Some(frame.stats.hits), "{stats}");
    assert_eq!(stats["steps_per_pixel"].as_f64(), Some(frame.stats.steps_per_pixel), "{stats}");
    assert_eq!(stats["device"].as_str(), Some("cpu-f32"), "{stats}");
}

/// Set in the child processes of `windows_rendered_by_separate_processes_paste_into_the_image`:
/// the render command's arguments, one to a line.
const CHILD_ARGS: &str = "SDFMARCH_RENDER_CHILD_ARGS";

/// The depth plane of an EXR the render command wrote, with its size.
fn read_depth(path: &Path) -> (usize, usize, Vec<f32>) {
    let image = exr::prelude::read_first_flat_layer_from_file(path).expect("an EXR");
    let layer = &image.layer_data;
    let z = layer.channel_data.list.iter().find(|c| c.name.eq("Z")).expect("a Z channel");
    match &z.sample_data {
        exr::prelude::FlatSamples::F32(z) => (layer.size.0, layer.size.1, z.clone()),
        other => panic!("Z holds {other:?}, not f32"),
    }
}

/// Three windows of uneven sizes, each rendered by a process of its own with `--region`,
/// paste into the whole 64 x 48 image that another process renders: colour, depth and a
/// heatmap of one fixed top (`--heatmap-max`) bit for bit. Each window's files have the window's size. The processes are this test
/// binary run again on this test alone, which renders the arguments it is given.
#[test]
fn windows_rendered_by_separate_processes_paste_into_the_image() {
    if let Ok(args) = std::env::var(CHILD_ARGS) {
        return render(&args.lines().collect::<Vec<_>>()).expect("the child's render");
    }
    let d = dir("windows");
    let me = std::env::current_exe().unwrap();
    let run = |name: &str, region: Option<[u32; 4]>| {
        let (png, exr) = (d.join(format!("{name}.png")), d.join(format!("{name}.exr")));
        let heat = d.join(format!("{name}-steps.png"));
        let mut args =
            vec![showcase(), "-o".into(), png.display().to_string(), "--depth".into(), exr.display().to_string()];
        args.extend(["--device", "cpu", "--width", "64", "--height", "48"].map(String::from));
        args.extend([
            "--heatmap".into(),
            "steps".into(),
            heat.display().to_string(),
            "--heatmap-max".into(),
            "40".into(),
        ]);
        if let Some([x, y, w, h]) = region {
            args.extend(["--region".into(), format!("{x},{y},{w},{h}")]);
        }
        // The test's name in the binary's list: its path below the crate.
        let name = format!("{}::windows_rendered_by_separate_processes_paste_into_the_image", module_path!());
        let name = name.split_once("::").map_or(name.as_str(), |(_, below)| below);
        let status = std::process::Command::new(&me)
            .args(["--exact", name, "--test-threads", "1"])
            .env(CHILD_ARGS, args.join("\n"))
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "the render of {name}");
        let open = |p: &Path| sdfmarch::image::open(p).expect("a PNG").to_rgba8();
        (open(&png), read_depth(&exr), open(&heat))
    };
    let (color, (w, h, depth), heat) = run("whole", None);
    assert_eq!((w, h, color.dimensions()), (64, 48, (64, 48)));
    let windows = [[0, 0, 23, 48], [23, 0, 41, 17], [23, 17, 41, 31]];
    let (mut pasted, mut pasted_depth) = (sdfmarch::image::RgbaImage::new(64, 48), vec![f32::NAN; 64 * 48]);
    let mut pasted_heat = sdfmarch::image::RgbaImage::new(64, 48);
    for (k, [x, y, ww, wh]) in windows.into_iter().enumerate() {
        let (c, (cw, ch, z), hm) = run(&format!("window{k}"), Some([x, y, ww, wh]));
        assert_eq!((cw, ch, c.dimensions()), (ww as usize, wh as usize, (ww, wh)), "window {k}'s files");
        for (px, py, p) in c.enumerate_pixels() {
            pasted.put_pixel(x + px, y + py, *p);
            pasted_heat.put_pixel(x + px, y + py, *hm.get_pixel(px, py));
            pasted_depth[((y + py) * 64 + x + px) as usize] = z[(py * ww + px) as usize];
        }
    }
    assert!(pasted == color, "the windows' colours paste into the image's");
    assert!(pasted_heat == heat, "the windows' heatmaps paste into the image's");
    let same = pasted_depth.iter().zip(&depth).all(|(a, b)| a.to_bits() == b.to_bits());
    assert!(same, "the windows' depths paste into the image's");
}

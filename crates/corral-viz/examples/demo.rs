//! Writes demo pictures of `ocp/sort-goals-24` (seed 1) and times a 100-frame GIF.
//!
//! `cargo run --release -p corral-viz --example demo [OUT_PREFIX]` writes
//! `OUT_PREFIX.svg`, `OUT_PREFIX.png`, `OUT_PREFIX-frame.png` and `OUT_PREFIX.gif`
//! (default prefix `/tmp/viz-demo`).

use corral_core::math::{Pose2, Vec2};
use corral_core::task::Task;
use corral_viz::{
    raster_frame, write_gif_file, write_png_file, write_svg_file, Frame, PusherDraw, PusherShape,
    RenderOptions,
};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let prefix = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/viz-demo".to_string());
    let task = Task::load("ocp/sort-goals-24", Some(1))?;
    let opts = RenderOptions::default();
    let still = Frame::new(task.initial.clone());
    write_svg_file(format!("{prefix}.svg"), &task, &still, &opts)?;
    write_png_file(format!("{prefix}.png"), &task, &still, &opts)?;

    // A frame with everything: active object, pusher, path, caption and title; object 0
    // moved into its goal region.
    let mut state = task.initial.clone();
    let goal = Vec2::new(-0.1, 0.1);
    let o = task
        .objects
        .iter()
        .position(|o| o.class.0 == 0)
        .unwrap_or(0);
    state.poses[o] = Pose2::new(goal.x, goal.y, 0.3);
    let start = task.initial.poses[1].position();
    let mut frame = Frame::new(state).with_caption("step 3/12: push object 1 to (0.10, 0.10)");
    frame.active = Some(1);
    frame.path = vec![
        start,
        start.lerp(Vec2::new(0.1, 0.1), 0.5),
        Vec2::new(0.1, 0.1),
    ];
    let dir = (Vec2::new(0.1, 0.1) - start).normalized();
    let pp = start - dir * 0.035;
    frame.pusher = Some(PusherDraw {
        pose: Pose2::new(pp.x, pp.y, dir.angle()),
        shape: PusherShape::Fence {
            width: 0.05,
            thickness: 0.006,
        },
        lifted: false,
    });
    let titled = RenderOptions {
        title: Some(format!("{} (seed 1)", task.name)),
        ..RenderOptions::default()
    };
    raster_frame(&task, &frame, &titled).save_png(format!("{prefix}-frame.png"))?;
    write_svg_file(format!("{prefix}-frame.svg"), &task, &frame, &titled)?;

    // 100 frames: object 1 pushed along the path.
    let n = 100;
    let frames: Vec<Frame> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            let mut f = frame.clone();
            let p = start.lerp(Vec2::new(0.1, 0.1), t);
            f.state.poses[1] = Pose2::new(p.x, p.y, 0.0);
            let q = p - dir * 0.035;
            f.pusher = Some(PusherDraw {
                pose: Pose2::new(q.x, q.y, dir.angle()),
                shape: PusherShape::Disk { radius: 0.01 },
                lifted: k % 20 < 3,
            });
            f.caption = format!("frame {k}/{n}");
            f
        })
        .collect();
    let t0 = Instant::now();
    write_gif_file(format!("{prefix}.gif"), &task, &frames, &titled, 4)?;
    let len = std::fs::metadata(format!("{prefix}.gif"))?.len();
    println!(
        "100-frame GIF: {:.2} s, {} KiB",
        t0.elapsed().as_secs_f64(),
        len / 1024
    );
    check_gif(&format!("{prefix}.gif"), 50, &format!("{prefix}-gif50.png"))?;

    // Other features: band, obstacle, compound/polygon/disk shapes, pose and polygon
    // goals, a wide table; and a cluster goal.
    let spec = corral_core::TaskSpec::from_toml(GALLERY, "gallery")?;
    let g = spec.validate(None)?;
    let mut f = Frame::new(g.initial.clone()).with_caption("lifted disk pusher");
    f.pusher = Some(PusherDraw {
        pose: Pose2::new(0.0, 0.0, 0.0),
        shape: PusherShape::Disk { radius: 0.015 },
        lifted: true,
    });
    f.active = Some(0);
    write_png_file(
        format!("{prefix}-gallery.png"),
        &g,
        &f,
        &RenderOptions {
            title: Some("gallery".into()),
            ..RenderOptions::default()
        },
    )?;
    let c = Task::load("ocp/sort-nogoal-L3-N20", Some(2))?;
    write_png_file(
        format!("{prefix}-clusters.png"),
        &c,
        &Frame::new(c.initial.clone()),
        &RenderOptions {
            width_px: 400,
            ..RenderOptions::default()
        },
    )?;
    Ok(())
}

const GALLERY: &str = r##"
name = "gallery"
[workspace]
min = [-0.25, -0.15]
max = [0.25, 0.15]
out_of_bounds = 0.03
[[classes]]
name = "a"
color = "#9467bd"
[[classes]]
name = "b"
color = "#17becf"
[[obstacles]]
polygon = [[0.05, -0.12], [0.09, -0.12], [0.09, -0.02], [0.05, -0.02]]
[[objects]]
id = 1
class = "a"
pose = [-0.15, 0.05, 0.4]
shape = { type = "compound", parts = [{ type = "box", size = [0.06, 0.02], offset = [0.0, 0.0, 0.0] }, { type = "box", size = [0.02, 0.04], offset = [-0.02, 0.03, 0.0] }] }
[[objects]]
id = 2
class = "b"
pose = [-0.05, -0.06, 0.0]
shape = { type = "circle", radius = 0.025 }
[[objects]]
id = 3
class = "b"
pose = [0.15, 0.06, 0.2]
shape = { type = "polygon", points = [[-0.02, -0.02], [0.03, -0.015], [0.0, 0.03]] }
[[goal.poses]]
object = 1
pose = [0.15, -0.07, -0.5]
[[goal.regions]]
class = "b"
polygons = [[[-0.2, -0.12], [-0.1, -0.12], [-0.1, -0.03], [-0.2, -0.03]]]
"##;

/// Decodes the GIF, composites frames up to `at` and saves that picture as a PNG.
fn check_gif(path: &str, at: usize, png: &str) -> Result<(), Box<dyn std::error::Error>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::fs::File::open(path)?)?;
    let (w, h) = (dec.width() as usize, dec.height() as usize);
    let mut canvas = vec![255u8; w * h * 4];
    let mut k = 0;
    while let Some(f) = dec.read_next_frame()? {
        let (l, t, fw, fh) = (
            f.left as usize,
            f.top as usize,
            f.width as usize,
            f.height as usize,
        );
        for y in 0..fh {
            let src = &f.buffer[y * fw * 4..(y + 1) * fw * 4];
            canvas[((t + y) * w + l) * 4..((t + y) * w + l + fw) * 4].copy_from_slice(src);
        }
        if k == at {
            let size = tiny_skia::IntSize::from_wh(w as u32, h as u32).ok_or("bad size")?;
            tiny_skia::Pixmap::from_vec(canvas.clone(), size)
                .ok_or("bad pixmap")?
                .save_png(png)?;
        }
        k += 1;
    }
    println!("GIF decodes to {k} frames");
    Ok(())
}

//! Unit tests of the public API.

use super::*;
use crate::scene::{class_color, colors, Layout};
use corral_core::task::Task;

fn sort4() -> Task {
    Task::load("test/sort-4", Some(0)).expect("catalog task test/sort-4")
}

fn sort24() -> Task {
    Task::load("ocp/sort-goals-24", Some(1)).expect("catalog task ocp/sort-goals-24")
}

fn pixel(pm: &tiny_skia::Pixmap, x: f64, y: f64) -> [u8; 3] {
    let p = pm
        .pixel(x.round() as u32, y.round() as u32)
        .expect("pixel inside the picture");
    [p.red(), p.green(), p.blue()]
}

fn rgb_of(c: crate::scene::Rgba) -> [u8; 3] {
    [c.r, c.g, c.b]
}

fn temp_path(name: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    std::env::temp_dir().join(format!("corral-viz-{}-{nanos}-{name}", std::process::id()))
}

#[test]
fn svg_has_one_group_per_object_and_goal_circles() {
    let task = sort24();
    let svg = svg_state(&task, &task.initial, &RenderOptions::default());
    assert!(svg.starts_with("<svg"));
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(
        svg.matches("<g class=\"object\"").count(),
        task.objects.len()
    );
    assert_eq!(svg.matches("<circle class=\"goal-region\"").count(), 4);
    assert_eq!(svg.matches("<g").count(), svg.matches("</g>").count());
    // Ids as text, class colours as fills.
    for o in &task.objects {
        assert!(svg.contains(&format!("data-id=\"{}\"", o.id.0)));
    }
    for c in &task.classes {
        assert!(svg.contains(&c.color), "{}", c.color);
    }
    let no_goals = svg_state(
        &task,
        &task.initial,
        &RenderOptions {
            show_goals: false,
            show_ids: false,
            ..Default::default()
        },
    );
    assert_eq!(no_goals.matches("goal-region").count(), 0);
    assert_eq!(no_goals.matches("<text").count(), 0);
}

#[test]
fn svg_escapes_caption_and_title() {
    let task = sort4();
    let frame = Frame::new(task.initial.clone()).with_caption("a < b & c");
    let svg = svg_frame(
        &task,
        &frame,
        &RenderOptions {
            title: Some("\"t\"".into()),
            ..Default::default()
        },
    );
    assert!(svg.contains("a &lt; b &amp; c"));
    assert!(svg.contains("&quot;t&quot;"));
}

#[test]
fn height_follows_aspect_ratio_and_text_lines() {
    let task = sort4(); // square table
    let plain = raster_frame(
        &task,
        &Frame::new(task.initial.clone()),
        &RenderOptions::default(),
    );
    assert_eq!(plain.width(), 640);
    assert_eq!(plain.height(), 640);
    let captioned = raster_frame(
        &task,
        &Frame::new(task.initial.clone()).with_caption("step 1"),
        &RenderOptions::default(),
    );
    assert!(captioned.height() > 640);
    let titled = raster_frame(
        &task,
        &Frame::new(task.initial.clone()).with_caption("x"),
        &RenderOptions {
            title: Some("T".into()),
            ..Default::default()
        },
    );
    assert!(titled.height() > captioned.height());
}

#[test]
fn object_at_top_of_workspace_is_drawn_near_top() {
    let task = sort4();
    let mut state = task.initial.clone();
    let top = task.workspace.max.y - 0.03;
    let bottom = task.workspace.min.y + 0.03;
    // Objects 0 and 1 are red, 2 and 3 blue: red object 0 at the top, the rest at the bottom.
    assert_eq!(task.objects[0].class, task.objects[1].class);
    state.poses[0] = Pose2::new(0.0, top, 0.0);
    state.poses[1] = Pose2::new(-0.07, bottom, 0.0);
    state.poses[2] = Pose2::new(0.0, bottom, 0.0);
    state.poses[3] = Pose2::new(0.07, bottom, 0.0);
    let opts = RenderOptions {
        show_ids: false,
        show_goals: false,
        ..Default::default()
    };
    let pm = raster_frame(&task, &Frame::new(state), &opts);
    let red = rgb_of(class_color(&task, task.objects[0].class.0 as usize));
    let h = pm.height() as f64;
    let (mut top_hits, mut bottom_hits) = (0, 0);
    for y in 0..pm.height() {
        for x in 0..pm.width() {
            if pixel(&pm, x as f64, y as f64) == red {
                if (y as f64) < h / 3.0 {
                    top_hits += 1;
                } else if (y as f64) > 2.0 * h / 3.0 {
                    bottom_hits += 1;
                }
            }
        }
    }
    assert!(top_hits > 100, "{top_hits}");
    assert!(bottom_hits > 100, "{bottom_hits}");
    // Left-right is not mirrored: object 1 at negative x has red pixels in the left half.
    let lay = Layout::new(&task, &opts, false);
    let (x1, y1) = lay.px(Vec2::new(-0.07, bottom));
    assert!(x1 < pm.width() as f64 / 2.0);
    assert_eq!(pixel(&pm, x1, y1), red);
    let (x0, y0) = lay.px(Vec2::new(0.0, top));
    assert!(y0 < h / 4.0);
    assert_eq!(pixel(&pm, x0, y0), red);
}

#[test]
fn raster_has_class_colour_at_object_centres() {
    let task = sort24();
    let opts = RenderOptions {
        show_ids: false,
        ..Default::default()
    };
    let frame = Frame::new(task.initial.clone());
    let pm = raster_frame(&task, &frame, &opts);
    let lay = Layout::new(&task, &opts, false);
    for (o, pose) in task.objects.iter().zip(&task.initial.poses) {
        let (x, y) = lay.px(pose.position());
        let want = rgb_of(class_color(&task, o.class.0 as usize));
        assert_eq!(pixel(&pm, x, y), want, "object {}", o.id);
    }
    // The table colour in a free corner of the inner table (generated objects keep their
    // whole footprint away from the inner edges, goal circles are far from the corners).
    let (x, y) = lay.px(task.workspace.inner().0 + Vec2::new(0.003, 0.003));
    assert_eq!(pixel(&pm, x, y), rgb_of(colors::TABLE));
    // rgb_frame gives the same pixels without alpha.
    let (w, h, rgb) = rgb_frame(&task, &frame, &opts);
    assert_eq!((w, h), (pm.width(), pm.height()));
    assert_eq!(rgb.len(), (w * h * 3) as usize);
    let i = ((y.round() as u32 * w + x.round() as u32) * 3) as usize;
    assert_eq!(rgb[i..i + 3], rgb_of(colors::TABLE));
}

#[test]
fn ids_are_drawn_in_raster() {
    let task = sort24();
    let with = raster_frame(
        &task,
        &Frame::new(task.initial.clone()),
        &RenderOptions::default(),
    );
    let without = raster_frame(
        &task,
        &Frame::new(task.initial.clone()),
        &RenderOptions {
            show_ids: false,
            ..Default::default()
        },
    );
    let lay = Layout::new(&task, &RenderOptions::default(), false);
    let (x, y) = lay.px(task.initial.poses[0].position());
    // Some pixel near the first object's centre differs (the digits).
    let differs = (-8..=8).any(|dx| {
        (-8..=8).any(|dy| {
            pixel(&with, x + dx as f64, y + dy as f64)
                != pixel(&without, x + dx as f64, y + dy as f64)
        })
    });
    assert!(differs);
}

#[test]
fn pusher_path_and_highlight_are_drawn() {
    let task = sort4();
    let opts = RenderOptions {
        show_ids: false,
        show_goals: false,
        ..Default::default()
    };
    let lay = Layout::new(&task, &opts, false);
    let mut frame = Frame::new(task.initial.clone());
    frame.active = Some(0);
    let p0 = task.initial.poses[0].position();
    frame.pusher = Some(PusherDraw {
        pose: Pose2::new(0.09, -0.09, 0.3),
        shape: PusherShape::Disk { radius: 0.01 },
        lifted: false,
    });
    frame.path = vec![Vec2::new(-0.1, -0.1), Vec2::new(0.1, -0.1)];
    let pm = raster_frame(&task, &frame, &opts);
    let (px, py) = lay.px(Vec2::new(0.09, -0.09));
    assert_eq!(pixel(&pm, px, py), rgb_of(colors::PUSHER));
    let hl = rgb_of(colors::HIGHLIGHT);
    let (cx, cy) = lay.px(p0);
    let r = task.objects[0].shape.bounding_radius() * lay.scale + 6.0;
    let found = (-(r as i32)..=r as i32).any(|d| {
        [(cx + d as f64, cy), (cx, cy + d as f64)]
            .iter()
            .any(|&(x, y)| {
                x >= 0.0
                    && y >= 0.0
                    && x < lay.w as f64
                    && y < lay.h as f64
                    && pixel(&pm, x, y) == hl
            })
    });
    assert!(found, "no highlight around the active object");
    // Fence: long side along the local y axis (theta = 0: vertical on screen).
    frame.pusher = Some(PusherDraw {
        pose: Pose2::new(0.0, 0.0, 0.0),
        shape: PusherShape::Fence {
            width: 0.08,
            thickness: 0.006,
        },
        lifted: false,
    });
    frame.state.poses = task
        .initial
        .poses
        .iter()
        .map(|_| Pose2::new(0.1, 0.1, 0.0))
        .collect();
    frame.active = None;
    let pm = raster_frame(&task, &frame, &opts);
    let (fx, fy) = lay.px(Vec2::new(0.0, 0.03));
    assert_eq!(pixel(&pm, fx, fy), rgb_of(colors::PUSHER));
    let (gx, gy) = lay.px(Vec2::new(0.03, 0.0));
    assert_eq!(pixel(&pm, gx, gy), rgb_of(colors::TABLE));
    // A lifted pusher is translucent.
    frame.pusher = Some(PusherDraw {
        pose: Pose2::new(0.0, 0.0, 0.0),
        shape: PusherShape::Disk { radius: 0.02 },
        lifted: true,
    });
    let pm = raster_frame(&task, &frame, &opts);
    let (qx, qy) = lay.px(Vec2::new(0.0, 0.0));
    let c = pixel(&pm, qx, qy);
    assert_ne!(c, rgb_of(colors::PUSHER));
    assert_ne!(c, rgb_of(colors::TABLE));
}

#[test]
fn at_goal_objects_get_a_badge() {
    let task = sort4();
    let mut state = task.initial.clone();
    // Put red objects 0 and 1 in the red circle at (-0.06, 0.06).
    state.poses[0] = Pose2::new(-0.075, 0.06, 0.0);
    state.poses[1] = Pose2::new(-0.03, 0.06, 0.0);
    let report = task.goal.report(&task, &state);
    assert!(report.at_goal[0] && report.at_goal[1]);
    let svg = svg_state(&task, &state, &RenderOptions::default());
    let badges = svg.matches("class=\"at-goal\"").count();
    assert_eq!(badges, report.objects_at_goal());
}

#[test]
fn gif_roundtrip() {
    let task = sort4();
    let n = 6;
    let frames: Vec<Frame> = (0..n)
        .map(|k| {
            let mut s = task.initial.clone();
            s.poses[0].x += 0.005 * k as f64;
            let mut f = Frame::new(s).with_caption(format!("step {k}/{n}"));
            if k == 2 {
                f.caption.clear(); // frames without caption keep the size
            }
            f.active = Some(0);
            f
        })
        .collect();
    let path = temp_path("roundtrip.gif");
    let opts = RenderOptions {
        width_px: 200,
        title: Some("sort-4".into()),
        ..Default::default()
    };
    write_gif_file(&path, &task, &frames, &opts, 8).expect("GIF written");
    let bytes = std::fs::read(&path).expect("GIF readable");
    let _ = std::fs::remove_file(&path);
    assert!(bytes.starts_with(b"GIF89a"));
    let mut dec_opts = gif::DecodeOptions::new();
    dec_opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = dec_opts.read_info(bytes.as_slice()).expect("GIF header");
    assert_eq!(dec.width(), 200);
    let mut delays = Vec::new();
    while let Some(f) = dec.read_next_frame().expect("GIF frame") {
        delays.push(f.delay);
    }
    assert_eq!(delays.len(), n);
    assert_eq!(delays[0], 8);
    assert_eq!(delays[n - 1], 40);
    assert_eq!(dec.repeat(), gif::Repeat::Infinite);
}

#[test]
fn gif_first_frame_matches_raster_colours() {
    let task = sort24();
    let opts = RenderOptions {
        show_ids: false,
        ..Default::default()
    };
    let frames = vec![Frame::new(task.initial.clone())];
    let mut buf = Vec::new();
    write_gif(&task, &frames, &opts, 10, &mut buf).expect("GIF encoded");
    let mut dec_opts = gif::DecodeOptions::new();
    dec_opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = dec_opts.read_info(buf.as_slice()).expect("GIF header");
    let f = dec.read_next_frame().expect("frame").expect("one frame");
    let w = f.width as usize;
    let lay = Layout::new(&task, &opts, false);
    for (o, pose) in task.objects.iter().zip(&task.initial.poses) {
        let (x, y) = lay.px(pose.position());
        let i = (y.round() as usize * w + x.round() as usize) * 4;
        assert_eq!(
            f.buffer[i..i + 3],
            rgb_of(class_color(&task, o.class.0 as usize))
        );
    }
}

#[test]
fn errors() {
    let task = sort4();
    let frames: Vec<Frame> = Vec::new();
    assert!(matches!(
        write_gif(&task, &frames, &RenderOptions::default(), 10, Vec::new()),
        Err(VizError::NoFrames)
    ));
    let bad = std::env::temp_dir()
        .join("corral-viz-no-such-dir")
        .join("x")
        .join("out.svg");
    let err = write_svg_file(
        &bad,
        &task,
        &Frame::new(task.initial.clone()),
        &RenderOptions::default(),
    )
    .unwrap_err();
    match &err {
        VizError::Io { path, .. } => assert_eq!(path, &bad),
        other => panic!("unexpected error {other:?}"),
    }
    assert!(err.to_string().contains("out.svg"));
    let bad_gif = bad.with_extension("gif");
    let frames = vec![Frame::new(task.initial.clone())];
    assert!(matches!(
        write_gif_file(&bad_gif, &task, &frames, &RenderOptions::default(), 10),
        Err(VizError::Io { .. })
    ));
}

#[test]
fn svg_and_png_files() {
    let task = sort4();
    let frame = Frame::new(task.initial.clone());
    let svg = temp_path("pic.svg");
    let png = temp_path("pic.png");
    write_svg_file(&svg, &task, &frame, &RenderOptions::default()).expect("SVG written");
    write_png_file(&png, &task, &frame, &RenderOptions::default()).expect("PNG written");
    let s = std::fs::read_to_string(&svg).expect("SVG readable");
    let p = std::fs::read(&png).expect("PNG readable");
    let _ = std::fs::remove_file(&svg);
    let _ = std::fs::remove_file(&png);
    assert!(s.starts_with("<svg"));
    assert!(p.starts_with(b"\x89PNG"));
}

#[test]
fn robust_to_odd_input() {
    let task = sort4();
    // Fewer poses than objects, a NaN pose, an out-of-range active index, tiny width.
    let mut state = task.initial.clone();
    state.poses.truncate(3);
    state.poses[1].x = f64::NAN;
    let mut frame = Frame::new(state);
    frame.active = Some(99);
    frame.path = vec![Vec2::new(0.0, 0.0)];
    let opts = RenderOptions {
        width_px: 1,
        ..Default::default()
    };
    let (w, h, px) = rgb_frame(&task, &frame, &opts);
    assert!(w >= 32 && h >= 16);
    assert_eq!(px.len(), (w * h * 3) as usize);
    let svg = svg_frame(&task, &frame, &opts);
    assert_eq!(svg.matches("<g class=\"object\"").count(), 2);
}

#[test]
fn band_is_hatched() {
    let mut task = sort4();
    task.workspace.band = 0.02;
    let svg = svg_state(&task, &task.initial, &RenderOptions::default());
    assert!(svg.contains("class=\"out-of-bounds\""));
    assert!(svg.contains("class=\"out-of-bounds-hatch\""));
}

/// A Panda-like arm standing 15 cm off the table's left edge, reaching to `tip`.
fn arm_to(task: &Task, tip: Vec2) -> ArmDraw {
    let base = Vec2::new(task.workspace.min.x - 0.15, 0.0);
    ArmDraw {
        points: vec![
            base,
            base, // a vertical link projects onto its joint
            Vec2::new(base.x + 0.12, 0.02),
            Vec2::new(base.x + 0.25, -0.03),
            tip,
        ],
    }
}

#[test]
fn arm_is_drawn_in_svg_and_raster_below_the_pusher() {
    let task = sort4();
    let base = Vec2::new(task.workspace.min.x - 0.15, 0.0);
    let opts = RenderOptions {
        show_ids: false,
        show_goals: false,
        include: vec![base],
        ..Default::default()
    };
    let tip = Vec2::new(0.09, -0.09);
    let mut frame = Frame::new(task.initial.clone());
    frame.arm = Some(arm_to(&task, tip));
    frame.pusher = Some(PusherDraw {
        pose: Pose2::new(tip.x, tip.y, 0.0),
        shape: PusherShape::Disk { radius: 0.01 },
        lifted: false,
    });
    let svg = svg_frame(&task, &frame, &opts);
    assert_eq!(svg.matches("<g class=\"arm\">").count(), 1);
    assert_eq!(svg.matches("<polyline class=\"arm-links\"").count(), 1);
    assert_eq!(svg.matches("<circle class=\"arm-base\"").count(), 1);
    assert!(svg.contains("class=\"arm-joint\""));
    assert_eq!(svg.matches("<g").count(), svg.matches("</g>").count());
    // the arm comes after the objects and before the pusher
    let arm_at = svg.find("class=\"arm\"").unwrap();
    assert!(svg.rfind("class=\"object\"").unwrap() < arm_at);
    assert!(arm_at < svg.find("class=\"pusher\"").unwrap());

    let pm = raster_frame(&task, &frame, &opts);
    let lay = Layout::new(&task, &opts, false);
    let (bx, by) = lay.px(base);
    assert!(bx > 0.0 && by > 0.0, "base inside the picture");
    let at_base = pixel(&pm, bx, by);
    assert_ne!(at_base, rgb_of(colors::BACKGROUND));
    // translucent: lighter than the opaque arm colour
    assert!(at_base[0] > colors::ARM.r + 40, "{at_base:?}");
    // a link over the table darkens it without hiding it
    let (lx, ly) = lay.px(Vec2::new(
        0.5 * (task.workspace.min.x + tip.x),
        0.5 * (-0.03 + tip.y),
    ));
    let on_link = pixel(&pm, lx, ly);
    assert_ne!(on_link, rgb_of(colors::TABLE));
    assert!(on_link[0] > colors::ARM.r && on_link[0] < colors::TABLE.r);
    // the pusher stays opaque on top
    let (px, py) = lay.px(tip);
    assert_eq!(pixel(&pm, px, py), rgb_of(colors::PUSHER));
    // without the arm the base spot is background
    frame.arm = None;
    let bare = raster_frame(&task, &frame, &opts);
    assert_eq!(pixel(&bare, bx, by), rgb_of(colors::BACKGROUND));
    assert!(!svg_frame(&task, &frame, &opts).contains("class=\"arm"));
}

#[test]
fn arm_with_odd_points_still_renders() {
    let task = sort4();
    let opts = RenderOptions::default();
    for points in [
        vec![],
        vec![Vec2::new(0.0, 0.0)],
        vec![
            Vec2::new(f64::NAN, 0.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.1, 0.0),
        ],
    ] {
        let mut frame = Frame::new(task.initial.clone());
        frame.arm = Some(ArmDraw { points });
        let svg = svg_frame(&task, &frame, &opts);
        assert_eq!(svg.matches("<g").count(), svg.matches("</g>").count());
        let (w, h, px) = rgb_frame(&task, &frame, &opts);
        assert_eq!(px.len(), (w * h * 3) as usize);
    }
}

#[test]
fn arm_animates_in_a_gif() {
    let task = sort4();
    let base = Vec2::new(task.workspace.min.x - 0.15, 0.0);
    let opts = RenderOptions {
        width_px: 200,
        include: vec![base],
        ..Default::default()
    };
    let frames: Vec<Frame> = (0..4)
        .map(|i| {
            let mut f = Frame::new(task.initial.clone());
            f.arm = Some(arm_to(&task, Vec2::new(0.02 * i as f64, -0.05)));
            f
        })
        .collect();
    let mut buf = Vec::new();
    write_gif(&task, &frames, &opts, 10, &mut buf).expect("GIF encoded");
    assert!(buf.starts_with(b"GIF89a"));
    let lay = Layout::new(&task, &opts, false);
    assert_eq!(u16::from_le_bytes([buf[6], buf[7]]) as u32, lay.w);
    assert_eq!(u16::from_le_bytes([buf[8], buf[9]]) as u32, lay.h);
}

#[test]
fn empty_include_keeps_the_layout() {
    let task = sort4();
    for opts in [
        RenderOptions::default(),
        RenderOptions {
            width_px: 333,
            title: Some("t".into()),
            ..Default::default()
        },
    ] {
        for caption in [false, true] {
            let lay = Layout::new(&task, &opts, caption);
            assert_eq!((lay.min, lay.max), (task.workspace.min, task.workspace.max));
            // the golden of the square table: 640 × 640 px, a 16 px margin
            if opts == RenderOptions::default() && !caption {
                assert_eq!((lay.w, lay.h), (640, 640));
                assert_eq!((lay.x0, lay.y0), (16.0, 16.0));
                let ww = task.workspace.max.x - task.workspace.min.x;
                assert_eq!(lay.scale, (640.0 - 32.0) / ww);
            }
            // a point well inside the table (and a non-finite one) changes nothing
            let inside = RenderOptions {
                include: vec![Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 5.0)],
                ..opts.clone()
            };
            let same = Layout::new(&task, &inside, caption);
            assert_eq!(
                (same.w, same.h, same.scale, same.x0, same.y0, same.min, same.max),
                (lay.w, lay.h, lay.scale, lay.x0, lay.y0, lay.min, lay.max)
            );
        }
    }
    // and the pictures are the same
    let inside = RenderOptions {
        include: vec![Vec2::new(0.0, 0.0)],
        ..Default::default()
    };
    let frame = Frame::new(task.initial.clone());
    assert_eq!(
        svg_frame(&task, &frame, &RenderOptions::default()),
        svg_frame(&task, &frame, &inside)
    );
}

#[test]
fn far_include_point_enlarges_the_view_and_keeps_the_table_in_place() {
    let task = sort4();
    let ws = task.workspace;
    let plain = Layout::new(&task, &RenderOptions::default(), false);
    // a point 0.5 m below the table: same width and scale, a taller picture
    let below = Vec2::new(0.0, ws.min.y - 0.5);
    let opts = RenderOptions {
        show_goals: false,
        show_ids: false,
        include: vec![below],
        ..Default::default()
    };
    let lay = Layout::new(&task, &opts, false);
    assert_eq!(lay.w, plain.w);
    assert!((lay.scale - plain.scale).abs() < 1e-9);
    assert!(lay.h as f64 >= plain.h as f64 + 0.5 * plain.scale);
    assert!(lay.min.y < below.y && lay.max == ws.max);
    let (_, y) = lay.px(below);
    assert!(y > 0.0 && y < lay.h as f64);
    let pm = raster_frame(&task, &Frame::new(task.initial.clone()), &opts);
    assert_eq!((pm.width(), pm.height()), (lay.w, lay.h));
    // the table is where the workspace is: its free inner corner has the table colour,
    // the world below the table is background
    let (x, y) = lay.px(ws.inner().0 + Vec2::new(0.003, 0.003));
    assert_eq!(pixel(&pm, x, y), rgb_of(colors::TABLE));
    let (x, y) = lay.px(below);
    assert_eq!(pixel(&pm, x, y), rgb_of(colors::BACKGROUND));
    // a point far to the left: the same width now holds more world, so a smaller scale
    let left = RenderOptions {
        include: vec![Vec2::new(ws.min.x - 1.0, 0.0)],
        ..Default::default()
    };
    let lay = Layout::new(&task, &left, false);
    assert_eq!(lay.w, plain.w);
    assert!(lay.scale < 0.5 * plain.scale);
    assert!(lay.min.x <= ws.min.x - 1.0 && lay.max == ws.max);
    let (x, _) = lay.px(ws.min);
    assert!(x > 0.5 * lay.w as f64);
}

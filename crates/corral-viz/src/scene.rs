//! Layout (world → pixel mapping) and the back-end independent display list that both the
//! SVG writer and the tiny-skia rasteriser draw. Building the picture once as a list of
//! items keeps the two outputs identical.

use crate::{Frame, PusherShape, RenderOptions};
use corral_core::geometry::Convex;
use corral_core::goal::{class_hulls, GoalTerm, Region};
use corral_core::math::Vec2;
use corral_core::task::Task;

/// An RGB colour with an opacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rgba {
    pub r: u8,
    pub g: u8,
    pub b: u8,
    /// Opacity in `[0, 1]`.
    pub a: f32,
}

impl Rgba {
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self { r, g, b, a: 1.0 }
    }
    pub fn with_alpha(self, a: f32) -> Self {
        Self { a, ..self }
    }
    /// Parses `#rrggbb` or `#rgb`; anything else gives a neutral grey.
    pub fn parse(s: &str) -> Self {
        let h = s.trim().trim_start_matches('#');
        let val = |t: &str| u8::from_str_radix(t, 16).ok();
        let parsed = match h.len() {
            6 if h.is_ascii() => match (val(&h[0..2]), val(&h[2..4]), val(&h[4..6])) {
                (Some(r), Some(g), Some(b)) => Some(Self::rgb(r, g, b)),
                _ => None,
            },
            3 if h.is_ascii() => match (val(&h[0..1]), val(&h[1..2]), val(&h[2..3])) {
                (Some(r), Some(g), Some(b)) => Some(Self::rgb(r * 17, g * 17, b * 17)),
                _ => None,
            },
            _ => None,
        };
        parsed.unwrap_or(Self::rgb(0x88, 0x88, 0x88))
    }
    pub fn hex(&self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }
    /// Relative luminance in `[0, 1]` (sRGB weights, no gamma).
    pub fn luma(&self) -> f64 {
        (0.299 * self.r as f64 + 0.587 * self.g as f64 + 0.114 * self.b as f64) / 255.0
    }
    /// `top` composited with opacity `t` over `self` (opaque result).
    pub fn blend(self, top: Rgba, t: f64) -> Rgba {
        let m = |a: u8, b: u8| {
            (a as f64 + (b as f64 - a as f64) * t)
                .round()
                .clamp(0.0, 255.0) as u8
        };
        Rgba::rgb(m(self.r, top.r), m(self.g, top.g), m(self.b, top.b))
    }
}

/// The fixed colour scheme.
pub(crate) mod colors {
    use super::Rgba;
    pub const BACKGROUND: Rgba = Rgba::rgb(0xff, 0xff, 0xff);
    pub const TABLE: Rgba = Rgba::rgb(0xf3, 0xf0, 0xe8);
    pub const BAND: Rgba = Rgba::rgb(0xdf, 0xd9, 0xcb);
    pub const HATCH: Rgba = Rgba::rgb(0xb5, 0xac, 0x98);
    pub const TABLE_EDGE: Rgba = Rgba::rgb(0x55, 0x55, 0x55);
    pub const OBSTACLE: Rgba = Rgba::rgb(0x5a, 0x5a, 0x5a);
    pub const OBSTACLE_EDGE: Rgba = Rgba::rgb(0x33, 0x33, 0x33);
    pub const OUTLINE: Rgba = Rgba::rgb(0x22, 0x22, 0x22);
    pub const HIGHLIGHT: Rgba = Rgba::rgb(0xff, 0xcc, 0x00);
    pub const PATH: Rgba = Rgba::rgb(0x7b, 0x1f, 0xa2);
    pub const PUSHER: Rgba = Rgba::rgb(0x45, 0x5a, 0x64);
    pub const PUSHER_EDGE: Rgba = Rgba::rgb(0x26, 0x32, 0x38);
    pub const BADGE: Rgba = Rgba::rgb(0xff, 0xff, 0xff);
    pub const CHECK: Rgba = Rgba::rgb(0x2e, 0x7d, 0x32);
    pub const TEXT: Rgba = Rgba::rgb(0x22, 0x22, 0x22);
    pub const WHITE: Rgba = Rgba::rgb(0xff, 0xff, 0xff);
    pub const BLACK: Rgba = Rgba::rgb(0x00, 0x00, 0x00);
    pub const NEUTRAL: Rgba = Rgba::rgb(0x66, 0x66, 0x66);
    /// Opacity of goal-region fills.
    pub const REGION_ALPHA: f32 = 0.18;
    /// Opacity of a lifted pusher.
    pub const LIFTED_ALPHA: f32 = 0.35;
    /// The robot arm (drawn translucent).
    pub const ARM: Rgba = Rgba::rgb(0x3c, 0x3c, 0x3c);
    pub const ARM_EDGE: Rgba = Rgba::rgb(0x26, 0x26, 0x26);
    /// Opacity of the arm's links, joints and base.
    pub const ARM_ALPHA: f32 = 0.35;
}

/// Display colour of a class (grey for an unknown class index).
pub(crate) fn class_color(task: &Task, class: usize) -> Rgba {
    task.classes
        .get(class)
        .map(|c| Rgba::parse(&c.color))
        .unwrap_or(colors::NEUTRAL)
}

/// Colour of id text drawn on a fill of colour `c`.
pub(crate) fn text_on(c: Rgba) -> Rgba {
    if c.luma() > 0.62 {
        colors::BLACK
    } else {
        colors::WHITE
    }
}

/// World → pixel mapping and sizes of one picture.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub w: u32,
    pub h: u32,
    /// Pixels per metre.
    pub scale: f64,
    /// Pixel x of `min.x`.
    pub x0: f64,
    /// Pixel y of `max.y` (world y up, pixel y down).
    pub y0: f64,
    /// Lower-left corner of the view (world): the workspace's, or lower where
    /// [`RenderOptions::include`] points lie beyond it.
    pub min: Vec2,
    /// Upper-right corner of the view (world).
    pub max: Vec2,
    pub margin: f64,
    /// Scale of the bitmap font for title and caption (glyph cell 6k × 7k px).
    pub k: u32,
    /// Line-width unit (px).
    pub lw: f64,
    /// Vertical centre of the title line, if any.
    pub title_y: Option<f64>,
    /// Vertical centre of the caption line, if reserved.
    pub caption_y: Option<f64>,
}

/// Margin (m) kept around each [`RenderOptions::include`] point: an arm's base disk and
/// its outline fit inside.
pub(crate) const INCLUDE_PAD: f64 = ARM_BASE_RADIUS + 0.01;

/// Width (m) of the band drawn along an arm's links.
pub(crate) const ARM_WIDTH: f64 = 0.05;
/// Radius (m) of the disk drawn at an arm's base.
pub(crate) const ARM_BASE_RADIUS: f64 = 0.06;

/// Smallest and largest accepted picture widths (px).
pub(crate) const MIN_WIDTH: u32 = 32;
pub(crate) const MAX_WIDTH: u32 = 8192;

impl Layout {
    pub fn new(task: &Task, opts: &RenderOptions, has_caption: bool) -> Layout {
        let w = opts.width_px.clamp(MIN_WIDTH, MAX_WIDTH);
        let wf = w as f64;
        // The view: the workspace, grown to contain the padded `include` points.
        let mut min = task.workspace.min;
        let mut max = task.workspace.max;
        for p in opts.include.iter().filter(|p| p.is_finite()) {
            min = Vec2::new(min.x.min(p.x - INCLUDE_PAD), min.y.min(p.y - INCLUDE_PAD));
            max = Vec2::new(max.x.max(p.x + INCLUDE_PAD), max.y.max(p.y + INCLUDE_PAD));
        }
        let ww = (max.x - min.x).abs().max(1e-9);
        let wh = (max.y - min.y).abs().max(1e-9);
        let margin = (wf / 40.0).round().max(4.0);
        let k = (w / 320).clamp(1, 4);
        let bar = 13.0 * k as f64;
        let scale = (wf - 2.0 * margin) / ww;
        let has_title = opts.title.as_deref().is_some_and(|t| !t.is_empty());
        let mut top = margin;
        let mut title_y = None;
        if has_title {
            title_y = Some(margin * 0.5 + bar * 0.5);
            top = margin * 0.5 + bar;
        }
        let bottom = top + wh * scale;
        let mut hf = bottom + margin;
        let mut caption_y = None;
        if has_caption {
            caption_y = Some(bottom + margin * 0.5 + bar * 0.5);
            hf = bottom + margin * 0.5 + bar + margin * 0.5;
        }
        let h = (hf.ceil() as u32).clamp(MIN_WIDTH / 2, 4 * MAX_WIDTH);
        Layout {
            w,
            h,
            scale,
            x0: margin,
            y0: top,
            min,
            max,
            margin,
            k,
            lw: (wf / 640.0).max(0.5),
            title_y,
            caption_y,
        }
    }

    /// World point → pixel coordinates.
    #[inline]
    pub fn px(&self, p: Vec2) -> (f64, f64) {
        (
            self.x0 + (p.x - self.min.x) * self.scale,
            self.y0 + (self.max.y - p.y) * self.scale,
        )
    }

    /// Text scale for object ids (0 when objects are too small to label).
    fn id_k(&self, task: &Task) -> u32 {
        let size = task
            .objects
            .iter()
            .map(|o| o.shape.size())
            .fold(f64::INFINITY, f64::min);
        if !size.is_finite() {
            return 0;
        }
        let px = size * self.scale;
        if px < 10.0 {
            0
        } else {
            ((px / 24.0).floor() as u32).clamp(1, 3)
        }
    }
}

/// One piece of geometry in pixel coordinates.
#[derive(Debug, Clone)]
pub(crate) enum Geom {
    Poly {
        pts: Vec<(f64, f64)>,
        closed: bool,
    },
    Circle {
        c: (f64, f64),
        r: f64,
    },
    /// An axis-aligned rectangle with top-left corner `(x, y)` (SVG `<rect>`).
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
    },
}

/// Paint of a shape item.
#[derive(Debug, Clone)]
pub(crate) struct Style {
    pub fill: Option<Rgba>,
    pub stroke: Option<Rgba>,
    pub width: f64,
    /// Dash `[on, off]` lengths (px).
    pub dash: Option<[f64; 2]>,
    /// Round joins and caps (otherwise miter joins, butt caps).
    pub round: bool,
}

impl Style {
    pub(crate) fn fill(c: Rgba) -> Style {
        Style {
            fill: Some(c),
            stroke: None,
            width: 0.0,
            dash: None,
            round: true,
        }
    }
    pub(crate) fn stroke(c: Rgba, width: f64) -> Style {
        Style {
            fill: None,
            stroke: Some(c),
            width,
            dash: None,
            round: true,
        }
    }
    pub(crate) fn both(fill: Rgba, stroke: Rgba, width: f64) -> Style {
        Style {
            fill: Some(fill),
            stroke: Some(stroke),
            width,
            dash: None,
            round: true,
        }
    }
    pub(crate) fn dashed(mut self, on: f64, off: f64) -> Style {
        self.dash = Some([on, off]);
        self
    }
    /// Miter joins and butt caps (crisp rectangles and axis lines).
    pub(crate) fn square(mut self) -> Style {
        self.round = false;
        self
    }
}

/// Horizontal text alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Anchor {
    Start,
    Middle,
    /// Right-aligned: the text ends at `x`.
    End,
}

/// An element of the picture.
#[derive(Debug, Clone)]
pub(crate) enum Item {
    Shape {
        class: Option<&'static str>,
        geoms: Vec<Geom>,
        style: Style,
    },
    /// Text whose glyph box is vertically centred on `y`; `k` is the bitmap-font scale
    /// (cap height 7k px).
    Text {
        x: f64,
        y: f64,
        k: u32,
        color: Rgba,
        anchor: Anchor,
        bold: bool,
        text: String,
    },
    /// Text rotated a quarter turn counter-clockwise (reading bottom to top), its glyph box
    /// centred on `(x, y)` in both directions; `k` as for [`Item::Text`].
    VText {
        x: f64,
        y: f64,
        k: u32,
        color: Rgba,
        bold: bool,
        text: String,
    },
    /// Opens an SVG group with these attributes (ignored by the rasteriser).
    Begin(String),
    End,
}

fn convex_geom(lay: &Layout, c: &Convex) -> Geom {
    match c {
        Convex::Polygon(v) => Geom::Poly {
            pts: v.iter().map(|p| lay.px(*p)).collect(),
            closed: true,
        },
        Convex::Circle { center, radius } => Geom::Circle {
            c: lay.px(*center),
            r: radius * lay.scale,
        },
    }
}

fn rect_geom(a: (f64, f64), b: (f64, f64)) -> Geom {
    Geom::Poly {
        pts: vec![(a.0, a.1), (b.0, a.1), (b.0, b.1), (a.0, b.1)],
        closed: true,
    }
}

/// Truncates `text` to at most `max` characters, ending in `...` when shortened.
pub(crate) fn fit_text(text: &str, max: usize) -> String {
    let n = text.chars().count();
    if n <= max {
        return text.to_string();
    }
    if max <= 3 {
        return text.chars().take(max).collect();
    }
    let mut s: String = text.chars().take(max - 3).collect();
    s.push_str("...");
    s
}

/// Diagonal hatch segments covering the axis-aligned pixel rectangle `[a, b]`.
fn hatch(a: (f64, f64), b: (f64, f64), spacing: f64, out: &mut Vec<Geom>) {
    let (x0, x1) = (a.0.min(b.0), a.0.max(b.0));
    let (y0, y1) = (a.1.min(b.1), a.1.max(b.1));
    if x1 - x0 < 0.5 || y1 - y0 < 0.5 {
        return;
    }
    // Lines y = c - x ("/" on screen), c on a global grid so strips line up.
    let c_lo = ((x0 + y0) / spacing).floor() as i64;
    let c_hi = ((x1 + y1) / spacing).ceil() as i64;
    for ci in c_lo..=c_hi {
        let c = ci as f64 * spacing;
        // x range where y = c - x lies within [y0, y1]
        let t0 = x0.max(c - y1);
        let t1 = x1.min(c - y0);
        if t1 - t0 > 0.25 {
            out.push(Geom::Poly {
                pts: vec![(t0, c - t0), (t1, c - t1)],
                closed: false,
            });
        }
    }
}

/// Builds the display list of one frame.
pub(crate) fn build(task: &Task, frame: &Frame, opts: &RenderOptions, lay: &Layout) -> Vec<Item> {
    let mut items = Vec::new();
    let lw = lay.lw;
    let ws = &task.workspace;
    let state = &frame.state;
    let consistent = state.poses.len() == task.objects.len();

    // --- table and out-of-bounds band
    let outer_a = lay.px(Vec2::new(ws.min.x, ws.max.y));
    let outer_b = lay.px(Vec2::new(ws.max.x, ws.min.y));
    items.push(Item::Shape {
        class: Some("table"),
        geoms: vec![rect_geom(outer_a, outer_b)],
        style: Style::fill(colors::TABLE),
    });
    if ws.band > 0.0 {
        let (lo, hi) = ws.inner();
        let ia = lay.px(Vec2::new(lo.x, hi.y));
        let ib = lay.px(Vec2::new(hi.x, lo.y));
        // four strips: top, bottom, left, right
        let strips = [
            (outer_a, (outer_b.0, ia.1)),
            ((outer_a.0, ib.1), outer_b),
            ((outer_a.0, ia.1), (ia.0, ib.1)),
            ((ib.0, ia.1), (outer_b.0, ib.1)),
        ];
        let mut band = Vec::new();
        let mut lines = Vec::new();
        for (a, b) in strips {
            if (b.0 - a.0).abs() > 0.01 && (b.1 - a.1).abs() > 0.01 {
                band.push(rect_geom(a, b));
                hatch(a, b, 8.0 * lw, &mut lines);
            }
        }
        items.push(Item::Shape {
            class: Some("out-of-bounds"),
            geoms: band,
            style: Style::fill(colors::BAND),
        });
        if !lines.is_empty() {
            let mut st = Style::stroke(colors::HATCH, 1.0 * lw);
            st.round = false;
            items.push(Item::Shape {
                class: Some("out-of-bounds-hatch"),
                geoms: lines,
                style: st,
            });
        }
        items.push(Item::Shape {
            class: Some("inner-bounds"),
            geoms: vec![rect_geom(ia, ib)],
            style: Style::stroke(colors::HATCH, 1.0 * lw).dashed(4.0 * lw, 3.0 * lw),
        });
    }
    let mut edge = Style::stroke(colors::TABLE_EDGE, 1.5 * lw);
    edge.round = false;
    items.push(Item::Shape {
        class: Some("table-edge"),
        geoms: vec![rect_geom(outer_a, outer_b)],
        style: edge,
    });
    // where the pusher's centre may be (the robot's reach ∩ the cameras' view), if limited
    if let Some((lo, hi)) = task.reachable {
        items.push(Item::Shape {
            class: Some("reachable"),
            geoms: vec![rect_geom(
                lay.px(Vec2::new(lo.x, hi.y)),
                lay.px(Vec2::new(hi.x, lo.y)),
            )],
            style: Style::stroke(colors::CHECK, 1.5 * lw).dashed(6.0 * lw, 4.0 * lw),
        });
    }

    // --- goals
    if opts.show_goals {
        for term in &task.goal.terms {
            match term {
                GoalTerm::Regions(group) => {
                    let color = group_color(task, &group.objects);
                    for r in &group.regions {
                        let g = match r {
                            Region::Circle { center, radius } => Geom::Circle {
                                c: lay.px(*center),
                                r: radius * lay.scale,
                            },
                            Region::Polygon { points } => Geom::Poly {
                                pts: points.iter().map(|p| lay.px(*p)).collect(),
                                closed: true,
                            },
                        };
                        items.push(Item::Shape {
                            class: Some("goal-region"),
                            geoms: vec![g],
                            style: Style::both(
                                color.with_alpha(colors::REGION_ALPHA),
                                color,
                                2.0 * lw,
                            ),
                        });
                    }
                }
                GoalTerm::Poses { targets } => {
                    for t in targets {
                        let Some(obj) = task.objects.get(t.object) else {
                            continue;
                        };
                        if !t.pose.is_finite() {
                            continue;
                        }
                        let color = class_color(task, obj.class.0 as usize);
                        let geoms: Vec<Geom> = obj
                            .shape
                            .world_parts(&t.pose)
                            .iter()
                            .map(|c| convex_geom(lay, c))
                            .collect();
                        items.push(Item::Shape {
                            class: Some("goal-pose"),
                            geoms,
                            style: Style::both(color.with_alpha(0.10), color, 1.5 * lw)
                                .dashed(5.0 * lw, 3.0 * lw),
                        });
                    }
                }
                GoalTerm::Clusters(_) => {
                    if !consistent || state.poses.iter().any(|p| !p.is_finite()) {
                        continue;
                    }
                    for (k, hull) in class_hulls(task, state).iter().enumerate() {
                        if hull.len() < 3 {
                            continue;
                        }
                        let color = class_color(task, k);
                        items.push(Item::Shape {
                            class: Some("class-hull"),
                            geoms: vec![Geom::Poly {
                                pts: hull.iter().map(|p| lay.px(*p)).collect(),
                                closed: true,
                            }],
                            style: Style::both(
                                color.with_alpha(0.08),
                                color.with_alpha(0.7),
                                1.2 * lw,
                            )
                            .dashed(4.0 * lw, 4.0 * lw),
                        });
                    }
                }
            }
        }
    }

    // --- obstacles
    for o in &task.obstacles {
        if o.polygon.len() < 3 {
            continue;
        }
        items.push(Item::Shape {
            class: Some("obstacle"),
            geoms: vec![Geom::Poly {
                pts: o.polygon.iter().map(|p| lay.px(*p)).collect(),
                closed: true,
            }],
            style: Style::both(colors::OBSTACLE, colors::OBSTACLE_EDGE, 1.0 * lw),
        });
    }

    // --- objects
    let at_goal: Vec<bool> =
        if opts.show_goals && consistent && state.poses.iter().all(|p| p.is_finite()) {
            task.goal.report(task, state).at_goal
        } else {
            vec![false; task.objects.len()]
        };
    let ow = 1.5 * lw;
    let id_k = if opts.show_ids { lay.id_k(task) } else { 0 };
    let mut labels = Vec::new();
    for (i, (obj, pose)) in task.objects.iter().zip(&state.poses).enumerate() {
        if !pose.is_finite() {
            continue;
        }
        let color = class_color(task, obj.class.0 as usize);
        let geoms: Vec<Geom> = obj
            .shape
            .world_parts(pose)
            .iter()
            .map(|c| convex_geom(lay, c))
            .collect();
        items.push(Item::Begin(format!(
            "class=\"object\" data-id=\"{}\" data-index=\"{i}\"",
            obj.id.0
        )));
        if frame.active == Some(i) {
            items.push(Item::Shape {
                class: Some("active-halo"),
                geoms: geoms.clone(),
                style: Style::stroke(colors::HIGHLIGHT, 2.0 * ow + 7.0 * lw),
            });
        }
        // Stroke at double width first, then fill on top: only the outer half of the
        // stroke stays visible, so compound shapes show no internal edges.
        items.push(Item::Shape {
            class: None,
            geoms: geoms.clone(),
            style: Style::stroke(colors::OUTLINE, 2.0 * ow),
        });
        items.push(Item::Shape {
            class: None,
            geoms,
            style: Style::fill(color),
        });
        items.push(Item::End);

        let (cx, cy) = lay.px(pose.position());
        if at_goal.get(i).copied().unwrap_or(false) {
            labels.extend(badge(lay, obj.shape.bounding_radius(), (cx, cy)));
        }
        if id_k > 0 {
            labels.push(Item::Text {
                x: cx,
                y: cy,
                k: id_k,
                color: text_on(color),
                anchor: Anchor::Middle,
                bold: true,
                text: obj.id.0.to_string(),
            });
        }
    }
    items.extend(labels);

    // --- the arm's projection, above the objects, below the path and the pusher
    if let Some(arm) = &frame.arm {
        items.extend(arm_items(arm, lay));
    }

    // --- path being followed
    let pts: Vec<(f64, f64)> = frame
        .path
        .iter()
        .filter(|p| p.is_finite())
        .map(|p| lay.px(*p))
        .collect();
    if pts.len() >= 2 {
        let end = pts[pts.len() - 1];
        items.push(Item::Shape {
            class: Some("path"),
            geoms: vec![Geom::Poly { pts, closed: false }],
            style: Style::stroke(colors::PATH, 2.0 * lw).dashed(6.0 * lw, 4.0 * lw),
        });
        items.push(Item::Shape {
            class: Some("path-end"),
            geoms: vec![Geom::Circle {
                c: end,
                r: 3.0 * lw,
            }],
            style: Style::fill(colors::PATH),
        });
    }

    // --- pusher
    if let Some(p) = &frame.pusher {
        if p.pose.is_finite() {
            let geoms = match p.shape {
                PusherShape::Disk { radius } => vec![Geom::Circle {
                    c: lay.px(p.pose.position()),
                    r: radius.abs() * lay.scale,
                }],
                PusherShape::ThreeFinger { radius, spacing } => [-1.0, 0.0, 1.0]
                    .iter()
                    .map(|k| Geom::Circle {
                        c: lay.px(p.pose.transform_point(Vec2::new(0.0, k * spacing))),
                        r: radius.abs() * lay.scale,
                    })
                    .collect(),
                PusherShape::Fence { width, thickness } => {
                    let (hx, hy) = (thickness.abs() / 2.0, width.abs() / 2.0);
                    let corners = [
                        Vec2::new(-hx, -hy),
                        Vec2::new(hx, -hy),
                        Vec2::new(hx, hy),
                        Vec2::new(-hx, hy),
                    ];
                    vec![Geom::Poly {
                        pts: corners
                            .iter()
                            .map(|c| lay.px(p.pose.transform_point(*c)))
                            .collect(),
                        closed: true,
                    }]
                }
            };
            let style = if p.lifted {
                Style::both(
                    colors::PUSHER.with_alpha(colors::LIFTED_ALPHA),
                    colors::PUSHER_EDGE,
                    1.2 * lw,
                )
                .dashed(3.0 * lw, 2.0 * lw)
            } else {
                Style::both(colors::PUSHER, colors::PUSHER_EDGE, 1.2 * lw)
            };
            items.push(Item::Shape {
                class: Some(if p.lifted { "pusher lifted" } else { "pusher" }),
                geoms,
                style,
            });
        }
    }

    // --- title and caption
    let max_chars = ((lay.w as f64 - 2.0 * lay.margin) / (6.0 * lay.k as f64))
        .floor()
        .max(1.0) as usize;
    if let (Some(y), Some(t)) = (lay.title_y, opts.title.as_deref()) {
        items.push(Item::Text {
            x: lay.margin,
            y,
            k: lay.k,
            color: colors::TEXT,
            anchor: Anchor::Start,
            bold: true,
            text: fit_text(t, max_chars),
        });
    }
    if let Some(y) = lay.caption_y {
        if !frame.caption.is_empty() {
            items.push(Item::Text {
                x: lay.margin,
                y,
                k: lay.k,
                color: colors::TEXT,
                anchor: Anchor::Start,
                bold: false,
                text: fit_text(&frame.caption, max_chars),
            });
        }
    }
    items
}

/// The display items of an arm: one SVG group `class="arm"` with the links (a wide
/// translucent polyline), the joints (small rings) and the base (a disk).
fn arm_items(arm: &crate::ArmDraw, lay: &Layout) -> Vec<Item> {
    let lw = lay.lw;
    let base = arm
        .points
        .first()
        .filter(|p| p.is_finite())
        .map(|p| lay.px(*p));
    let pts: Vec<(f64, f64)> = arm
        .points
        .iter()
        .filter(|p| p.is_finite())
        .map(|p| lay.px(*p))
        .collect();
    if pts.is_empty() {
        return Vec::new();
    }
    let width = (ARM_WIDTH * lay.scale).max(2.0);
    let fill = colors::ARM.with_alpha(colors::ARM_ALPHA);
    let mut items = vec![Item::Begin("class=\"arm\"".to_string())];
    if pts.len() >= 2 {
        items.push(Item::Shape {
            class: Some("arm-links"),
            geoms: vec![Geom::Poly {
                pts: pts.clone(),
                closed: false,
            }],
            style: Style::stroke(fill, width),
        });
    }
    // Joints: one ring per distinct point (vertical links project onto their joint; the
    // base has its own disk). One shape, so overlapping rings do not darken each other.
    let mut joints: Vec<(f64, f64)> = Vec::new();
    for &p in &pts {
        let near = |q: &(f64, f64)| (q.0 - p.0).hypot(q.1 - p.1) < 1.0;
        if base.as_ref().is_some_and(near) || joints.iter().any(near) {
            continue;
        }
        joints.push(p);
    }
    if !joints.is_empty() {
        let r = 0.6 * width;
        items.push(Item::Shape {
            class: Some("arm-joint"),
            geoms: joints.iter().map(|&c| Geom::Circle { c, r }).collect(),
            style: Style::both(fill, colors::ARM_EDGE.with_alpha(0.6), 1.0 * lw),
        });
    }
    if let Some(c) = base {
        items.push(Item::Shape {
            class: Some("arm-base"),
            geoms: vec![Geom::Circle {
                c,
                r: (ARM_BASE_RADIUS * lay.scale).max(3.0),
            }],
            style: Style::both(fill, colors::ARM_EDGE.with_alpha(0.8), 1.2 * lw),
        });
    }
    items.push(Item::End);
    items
}

/// Colour of a region group: its objects' class colour, or neutral grey for mixed classes.
fn group_color(task: &Task, objects: &[usize]) -> Rgba {
    let mut classes = objects
        .iter()
        .filter_map(|&i| task.objects.get(i))
        .map(|o| o.class);
    match classes.next() {
        Some(c) if classes.all(|d| d == c) => class_color(task, c.0 as usize),
        _ => colors::NEUTRAL,
    }
}

/// The "at goal" badge: a small white disk with a green check mark, up-right of the centre.
fn badge(lay: &Layout, bounding_radius: f64, (cx, cy): (f64, f64)) -> Vec<Item> {
    let rpx = bounding_radius * lay.scale;
    let rb = (0.2 * rpx).clamp(3.0, 9.0 * lay.lw);
    let off = 0.38 * rpx;
    let (bx, by) = (cx + off, cy - off);
    vec![
        Item::Shape {
            class: Some("at-goal"),
            geoms: vec![Geom::Circle { c: (bx, by), r: rb }],
            style: Style::both(colors::BADGE, colors::CHECK, (0.12 * rb).max(0.8)),
        },
        Item::Shape {
            class: None,
            geoms: vec![Geom::Poly {
                pts: vec![
                    (bx - 0.5 * rb, by + 0.02 * rb),
                    (bx - 0.12 * rb, by + 0.42 * rb),
                    (bx + 0.52 * rb, by - 0.4 * rb),
                ],
                closed: false,
            }],
            style: Style::stroke(colors::CHECK, (0.28 * rb).max(1.0)),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_colors() {
        assert_eq!(Rgba::parse("#d62728"), Rgba::rgb(0xd6, 0x27, 0x28));
        assert_eq!(Rgba::parse("#fff"), Rgba::rgb(255, 255, 255));
        assert_eq!(Rgba::parse("nonsense"), Rgba::rgb(0x88, 0x88, 0x88));
        assert_eq!(Rgba::parse("#d62728").hex(), "#d62728");
    }

    #[test]
    fn fit_text_truncates() {
        assert_eq!(fit_text("hello", 10), "hello");
        assert_eq!(fit_text("hello world", 8), "hello...");
    }

    #[test]
    fn the_reachable_region_is_drawn_where_a_task_limits_the_pusher() {
        let opts = crate::RenderOptions::default();
        let limited = corral_core::task::Task::load("nrs/tabletop-2", Some(0)).unwrap();
        let svg = crate::svg_state(&limited, &limited.initial, &opts);
        assert_eq!(svg.matches("class=\"reachable\"").count(), 1);
        let free = corral_core::task::Task::load("test/sort-4", Some(0)).unwrap();
        let svg = crate::svg_state(&free, &free.initial, &opts);
        assert!(!svg.contains("class=\"reachable\""));
    }

    #[test]
    fn hatch_stays_in_rect() {
        let mut out = Vec::new();
        hatch((10.0, 20.0), (50.0, 30.0), 4.0, &mut out);
        assert!(!out.is_empty());
        for g in out {
            if let Geom::Poly { pts, .. } = g {
                for (x, y) in pts {
                    assert!(
                        (10.0 - 1e-9..=50.0 + 1e-9).contains(&x)
                            && (20.0 - 1e-9..=30.0 + 1e-9).contains(&y)
                    );
                }
            }
        }
    }
}

//! tiny-skia back-end of the display list.

use crate::font;
use crate::scene::{colors, Anchor, Geom, Item, Layout, Rgba};
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash,
    Transform,
};

fn color(c: Rgba) -> Color {
    Color::from_rgba8(c.r, c.g, c.b, (c.a.clamp(0.0, 1.0) * 255.0).round() as u8)
}

fn paint(c: Rgba, anti_alias: bool) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(color(c));
    p.anti_alias = anti_alias;
    p
}

fn path(geoms: &[Geom]) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    for g in geoms {
        match g {
            Geom::Poly { pts, closed } => {
                let mut it = pts.iter().filter(|(x, y)| x.is_finite() && y.is_finite());
                let Some(&(x, y)) = it.next() else { continue };
                pb.move_to(x as f32, y as f32);
                for &(x, y) in it {
                    pb.line_to(x as f32, y as f32);
                }
                if *closed {
                    pb.close();
                }
            }
            Geom::Rect { x, y, w, h } => {
                let r = Rect::from_xywh(*x as f32, *y as f32, *w as f32, *h as f32);
                if let Some(r) = r {
                    pb.push_rect(r);
                }
            }
            Geom::Circle { c: (cx, cy), r } => {
                if r.is_finite() && *r > 0.0 && cx.is_finite() && cy.is_finite() {
                    pb.push_circle(*cx as f32, *cy as f32, *r as f32);
                }
            }
        }
    }
    pb.finish()
}

/// Allocates a `w` × `h` pixmap filled with the background colour.
fn canvas(w: u32, h: u32) -> Pixmap {
    // Callers clamp both sides to a positive range, so this only fails on absurd sizes.
    let mut pm = Pixmap::new(w.max(1), h.max(1))
        .or_else(|| Pixmap::new(1, 1))
        .unwrap_or_else(|| unreachable!("a 1x1 pixmap can always be allocated"));
    pm.fill(color(colors::BACKGROUND));
    pm
}

/// Draws the display list.
pub(crate) fn render(items: &[Item], lay: &Layout) -> Pixmap {
    render_sized(items, lay.w, lay.h)
}

/// Draws the display list into a new `w` × `h` pixmap.
pub(crate) fn render_sized(items: &[Item], w: u32, h: u32) -> Pixmap {
    let mut pm = canvas(w, h);
    for it in items {
        match it {
            Item::Begin(_) | Item::End => {}
            Item::Shape { geoms, style, .. } => {
                let Some(p) = path(geoms) else { continue };
                if let Some(f) = style.fill {
                    pm.fill_path(
                        &p,
                        &paint(f, true),
                        FillRule::Winding,
                        Transform::identity(),
                        None,
                    );
                }
                if let Some(c) = style.stroke {
                    let mut st = Stroke {
                        width: style.width.max(0.1) as f32,
                        ..Stroke::default()
                    };
                    if style.round {
                        st.line_join = LineJoin::Round;
                        st.line_cap = LineCap::Round;
                    }
                    if let Some([on, off]) = style.dash {
                        st.dash =
                            StrokeDash::new(vec![on.max(0.1) as f32, off.max(0.1) as f32], 0.0);
                    }
                    pm.stroke_path(&p, &paint(c, true), &st, Transform::identity(), None);
                }
            }
            Item::Text {
                x,
                y,
                k,
                color: c,
                anchor,
                bold,
                text,
            } => {
                draw_text(&mut pm, *x, *y, *k, *c, *anchor, *bold, text);
            }
            Item::VText {
                x,
                y,
                k,
                color: c,
                bold,
                text,
            } => {
                draw_vtext(&mut pm, *x, *y, *k, *c, *bold, text);
            }
        }
    }
    pm
}

/// Draws `text` with the bitmap font, glyph box vertically centred on `y`.
/// Bold text widens every run by half a font pixel (at least one pixel).
#[allow(clippy::too_many_arguments)]
fn draw_text(
    pm: &mut Pixmap,
    x: f64,
    y: f64,
    k: u32,
    c: Rgba,
    anchor: Anchor,
    bold: bool,
    text: &str,
) {
    let k = k.max(1);
    let w = font::text_width(text, k) as f64;
    let left = match anchor {
        Anchor::Start => x,
        Anchor::Middle => x - w / 2.0,
        Anchor::End => x - w,
    }
    .round();
    let top = (y - (font::GLYPH_H * k) as f64 / 2.0).round();
    let p = paint(c, false);
    let kf = k as f32;
    let extra = if bold { (k as f32 / 2.0).ceil() } else { 0.0 };
    let left = left - (extra / 2.0).floor() as f64;
    font::runs(text, |fx, fy, len| {
        if let Some(r) = Rect::from_xywh(
            left as f32 + fx as f32 * kf,
            top as f32 + fy as f32 * kf,
            len as f32 * kf + extra,
            kf,
        ) {
            pm.fill_rect(r, &p, Transform::identity(), None);
        }
    });
}

/// Draws `text` rotated a quarter turn counter-clockwise (reading bottom to top), its
/// glyph box centred on `(x, y)`. Font x runs along screen -y, font y along screen +x.
fn draw_vtext(pm: &mut Pixmap, x: f64, y: f64, k: u32, c: Rgba, bold: bool, text: &str) {
    let k = k.max(1);
    let w = font::text_width(text, k) as f64;
    let bottom = (y + w / 2.0).round();
    let left = (x - (font::GLYPH_H * k) as f64 / 2.0).round();
    let p = paint(c, false);
    let kf = k as f32;
    let extra = if bold { (k as f32 / 2.0).ceil() } else { 0.0 };
    let bottom = bottom + (extra / 2.0).floor() as f64;
    font::runs(text, |fx, fy, len| {
        let h = len as f32 * kf + extra;
        if let Some(r) = Rect::from_xywh(
            left as f32 + fy as f32 * kf,
            bottom as f32 - (fx + len) as f32 * kf - extra,
            kf,
            h,
        ) {
            pm.fill_rect(r, &p, Transform::identity(), None);
        }
    });
}

/// RGB8 pixels of an opaque pixmap (premultiplied alpha equals straight alpha there).
/// An opaque picture as an 8-bit RGB PNG with adaptive filtering and best compression (a
/// twentieth of tiny-skia's RGBA PNG for charts with many translucent lines).
pub(crate) fn encode_rgb_png(pm: &Pixmap) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, pm.width(), pm.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut w = enc.write_header()?;
        w.write_image_data(&to_rgb(pm))?;
    }
    Ok(out)
}

pub(crate) fn to_rgb(pm: &Pixmap) -> Vec<u8> {
    let mut out = Vec::with_capacity(pm.width() as usize * pm.height() as usize * 3);
    for px in pm.data().chunks_exact(4) {
        out.extend_from_slice(&px[..3]);
    }
    out
}

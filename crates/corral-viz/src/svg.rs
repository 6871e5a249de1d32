//! SVG back-end of the display list.

use crate::scene::{colors, Anchor, Geom, Item, Layout, Rgba, Style};
use std::fmt::Write;

/// Font stack of SVG text; monospace so that widths match the raster font.
const FONT: &str = "ui-monospace, Menlo, Consolas, 'DejaVu Sans Mono', monospace";

fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Escapes text for XML content and attribute values.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

fn style_attrs(s: &Style) -> String {
    let mut a = String::new();
    match s.fill {
        Some(c) => {
            let _ = write!(a, " fill=\"{}\"", c.hex());
            if c.a < 1.0 {
                let _ = write!(a, " fill-opacity=\"{}\"", num(c.a as f64));
            }
        }
        None => a.push_str(" fill=\"none\""),
    }
    if let Some(c) = s.stroke {
        let _ = write!(
            a,
            " stroke=\"{}\" stroke-width=\"{}\"",
            c.hex(),
            num(s.width)
        );
        if c.a < 1.0 {
            let _ = write!(a, " stroke-opacity=\"{}\"", num(c.a as f64));
        }
        if s.round {
            a.push_str(" stroke-linejoin=\"round\" stroke-linecap=\"round\"");
        }
        if let Some([on, off]) = s.dash {
            let _ = write!(a, " stroke-dasharray=\"{} {}\"", num(on), num(off));
        }
    }
    a
}

fn points(pts: &[(f64, f64)]) -> String {
    let mut s = String::new();
    for (k, (x, y)) in pts.iter().enumerate() {
        if k > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{},{}", num(*x), num(*y));
    }
    s
}

fn path_data(geoms: &[Geom]) -> String {
    let mut d = String::new();
    for g in geoms {
        match g {
            Geom::Poly { pts, closed } => {
                for (k, (x, y)) in pts.iter().enumerate() {
                    let _ = write!(
                        d,
                        "{}{} {} ",
                        if k == 0 { 'M' } else { 'L' },
                        num(*x),
                        num(*y)
                    );
                }
                if *closed {
                    d.push_str("Z ");
                }
            }
            Geom::Rect { x, y, w, h } => {
                let _ = write!(
                    d,
                    "M{} {} H{} V{} H{} Z ",
                    num(*x),
                    num(*y),
                    num(x + w),
                    num(y + h),
                    num(*x)
                );
            }
            Geom::Circle { c: (cx, cy), r } => {
                let _ = write!(
                    d,
                    "M{} {} A{r} {r} 0 1 0 {} {} A{r} {r} 0 1 0 {} {} Z ",
                    num(cx - r),
                    num(*cy),
                    num(cx + r),
                    num(*cy),
                    num(cx - r),
                    num(*cy),
                    r = num(*r)
                );
            }
        }
    }
    d.trim_end().to_string()
}

/// Writes the display list as a standalone SVG document.
pub(crate) fn render(items: &[Item], lay: &Layout) -> String {
    render_sized(items, lay.w, lay.h)
}

/// Writes the display list as a standalone SVG document of `w` × `h` pixels.
pub(crate) fn render_sized(items: &[Item], w: u32, h: u32) -> String {
    let mut s = String::with_capacity(4096 + 300 * items.len());
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">"
    );
    let _ = writeln!(
        s,
        "<rect class=\"background\" x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"{}\"/>",
        colors::BACKGROUND.hex()
    );
    let mut depth = 0usize;
    for it in items {
        match it {
            Item::Begin(attrs) => {
                let _ = writeln!(s, "<g {attrs}>");
                depth += 1;
            }
            Item::End => {
                if depth > 0 {
                    s.push_str("</g>\n");
                    depth -= 1;
                }
            }
            Item::Shape {
                class,
                geoms,
                style,
            } => {
                if geoms.is_empty() {
                    continue;
                }
                let cls = class.map(|c| format!(" class=\"{c}\"")).unwrap_or_default();
                let st = style_attrs(style);
                match geoms.as_slice() {
                    [Geom::Circle { c: (cx, cy), r }] => {
                        let _ = writeln!(
                            s,
                            "<circle{cls} cx=\"{}\" cy=\"{}\" r=\"{}\"{st}/>",
                            num(*cx),
                            num(*cy),
                            num(*r)
                        );
                    }
                    [Geom::Rect { x, y, w, h }] => {
                        let _ = writeln!(
                            s,
                            "<rect{cls} x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"{st}/>",
                            num(*x),
                            num(*y),
                            num(w.max(0.0)),
                            num(h.max(0.0))
                        );
                    }
                    [Geom::Poly { pts, closed: true }] => {
                        let _ = writeln!(s, "<polygon{cls} points=\"{}\"{st}/>", points(pts));
                    }
                    [Geom::Poly { pts, closed: false }] => {
                        let _ = writeln!(s, "<polyline{cls} points=\"{}\"{st}/>", points(pts));
                    }
                    _ => {
                        let _ = writeln!(s, "<path{cls} d=\"{}\"{st}/>", path_data(geoms));
                    }
                }
            }
            Item::Text {
                x,
                y,
                k,
                color,
                anchor,
                bold,
                text,
            } => {
                text_element(&mut s, *x, *y, *k, *color, *anchor, *bold, text);
            }
            Item::VText {
                x,
                y,
                k,
                color,
                bold,
                text,
            } => {
                // Same glyph box as horizontal text, rotated about its centre.
                let kf = *k as f64;
                let weight = if *bold { " font-weight=\"bold\"" } else { "" };
                let _ = writeln!(
                    s,
                    "<text x=\"{}\" y=\"{}\" transform=\"rotate(-90 {} {})\" font-family=\"{FONT}\" font-size=\"{}\"{weight} text-anchor=\"middle\" fill=\"{}\">{}</text>",
                    num(*x),
                    num(y + 3.5 * kf),
                    num(*x),
                    num(*y),
                    num(10.0 * kf),
                    color.hex(),
                    escape(text)
                );
            }
        }
    }
    for _ in 0..depth {
        s.push_str("</g>\n");
    }
    s.push_str("</svg>\n");
    s
}

#[allow(clippy::too_many_arguments)]
fn text_element(
    s: &mut String,
    x: f64,
    y: f64,
    k: u32,
    color: Rgba,
    anchor: Anchor,
    bold: bool,
    text: &str,
) {
    // A monospace font at size 10k has a cap height of about 7k and an advance of
    // about 6k, like the raster font's 5×7 glyphs in 6k cells. Baseline = centre + 3.5k.
    let kf = k as f64;
    let anchor = match anchor {
        Anchor::Start => "start",
        Anchor::Middle => "middle",
        Anchor::End => "end",
    };
    let weight = if bold { " font-weight=\"bold\"" } else { "" };
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" font-family=\"{FONT}\" font-size=\"{}\"{weight} text-anchor=\"{anchor}\" fill=\"{}\">{}</text>",
        num(x),
        num(y + 3.5 * kf),
        num(10.0 * kf),
        color.hex(),
        escape(text)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_escaping() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.256), "1.26");
        assert_eq!(num(-0.001), "0");
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}

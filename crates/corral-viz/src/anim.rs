//! Animated GIF output: one global palette per animation, nearest-colour mapping with a
//! cache, and sub-rectangle frames that only re-encode the changed part of the picture.

use crate::raster;
use crate::scene::{self, class_color, colors, text_on, Layout, Rgba};
use crate::{Frame, RenderOptions, VizError};
use corral_core::task::Task;
use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Write;

/// Weighted squared RGB distance (rough perceptual weights).
#[inline]
fn dist(a: [u8; 3], b: [u8; 3]) -> u32 {
    let d = |x: u8, y: u8| (x as i32 - y as i32).unsigned_abs();
    let (r, g, b) = (d(a[0], b[0]), d(a[1], b[1]), d(a[2], b[2]));
    3 * r * r + 4 * g * g + 2 * b * b
}

/// A GIF palette (≤ 256 colours) with a cache from exact RGB to palette index.
pub(crate) struct Palette {
    colors: Vec<[u8; 3]>,
    cache: HashMap<u32, u8>,
}

fn rgb(c: Rgba) -> [u8; 3] {
    [c.r, c.g, c.b]
}

impl Palette {
    fn nearest_uncached(&self, c: [u8; 3]) -> (u8, u32) {
        let mut best = (0u8, u32::MAX);
        for (i, p) in self.colors.iter().enumerate() {
            let d = dist(*p, c);
            if d < best.1 {
                best = (i as u8, d);
                if d == 0 {
                    break;
                }
            }
        }
        best
    }

    fn index(&mut self, c: [u8; 3]) -> u8 {
        let key = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
        if let Some(i) = self.cache.get(&key) {
            return *i;
        }
        let i = self.nearest_uncached(c).0;
        self.cache.insert(key, i);
        i
    }

    /// Maps an opaque RGBA pixmap buffer to palette indices.
    fn index_pixels(&mut self, rgba: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(rgba.len() / 4);
        let mut last: Option<([u8; 3], u8)> = None;
        for px in rgba.chunks_exact(4) {
            let c = [px[0], px[1], px[2]];
            let i = match last {
                Some((lc, li)) if lc == c => li,
                _ => {
                    let i = self.index(c);
                    last = Some((c, i));
                    i
                }
            };
            out.push(i);
        }
        out
    }

    /// The palette as `[r, g, b, …]`.
    fn flat(&self) -> Vec<u8> {
        self.colors.iter().flat_map(|c| c.iter().copied()).collect()
    }

    /// Builds the palette from the scheme's colours, the task's class colours, blends
    /// between colours that meet at anti-aliased edges, a grey ramp, and the most frequent
    /// remaining colours of a few sample pictures. With `arm`, also the colours of the
    /// translucent arm over the table, the band and the background.
    pub(crate) fn build(task: &Task, samples: &[Vec<u8>], arm: bool) -> Palette {
        let mut list: Vec<[u8; 3]> = Vec::with_capacity(256);
        fn push(c: [u8; 3], list: &mut Vec<[u8; 3]>) {
            if list.len() < 256 && !list.contains(&c) {
                list.push(c);
            }
        }
        let fixed = [
            colors::BACKGROUND,
            colors::TABLE,
            colors::BAND,
            colors::HATCH,
            colors::TABLE_EDGE,
            colors::OBSTACLE,
            colors::OBSTACLE_EDGE,
            colors::OUTLINE,
            colors::HIGHLIGHT,
            colors::PATH,
            colors::PUSHER,
            colors::PUSHER_EDGE,
            colors::BADGE,
            colors::CHECK,
            colors::TEXT,
            colors::WHITE,
            colors::BLACK,
            colors::NEUTRAL,
            colors::TABLE.blend(colors::PUSHER, colors::LIFTED_ALPHA as f64),
        ];
        for c in fixed {
            push(rgb(c), &mut list);
        }
        let classes: Vec<Rgba> = (0..task.classes.len())
            .map(|k| class_color(task, k))
            .collect();
        for c in &classes {
            push(rgb(*c), &mut list);
            push(
                rgb(colors::TABLE.blend(*c, colors::REGION_ALPHA as f64)),
                &mut list,
            );
        }
        // Blends for anti-aliased edges between colours that commonly meet.
        let steps = [0.25, 0.5, 0.75];
        let mut pairs: Vec<(Rgba, Rgba)> = Vec::new();
        for c in &classes {
            let region = colors::TABLE.blend(*c, colors::REGION_ALPHA as f64);
            pairs.push((*c, colors::OUTLINE));
            pairs.push((*c, text_on(*c)));
            pairs.push((colors::TABLE, *c));
            pairs.push((region, *c));
        }
        pairs.extend([
            (colors::OUTLINE, colors::TABLE),
            (colors::BACKGROUND, colors::TABLE),
            (colors::HIGHLIGHT, colors::OUTLINE),
            (colors::HIGHLIGHT, colors::TABLE),
            (colors::PATH, colors::TABLE),
            (colors::PUSHER_EDGE, colors::TABLE),
            (colors::CHECK, colors::BADGE),
            (colors::TEXT, colors::BACKGROUND),
            (colors::TABLE_EDGE, colors::BACKGROUND),
        ]);
        for (a, b) in &pairs {
            for t in steps {
                push(rgb(a.blend(*b, t)), &mut list);
            }
        }
        for g in 0..16u32 {
            let v = (g * 255 / 15) as u8;
            push([v, v, v], &mut list);
        }
        if arm {
            let a = colors::ARM_ALPHA as f64;
            // one layer (links, base), two layers (a joint over a link)
            for t in [a, 1.0 - (1.0 - a) * (1.0 - a)] {
                for under in [colors::TABLE, colors::BAND, colors::BACKGROUND] {
                    push(rgb(under.blend(colors::ARM, t)), &mut list);
                }
            }
            push(rgb(colors::ARM_EDGE), &mut list);
        }
        let mut pal = Palette {
            colors: list,
            cache: HashMap::new(),
        };
        pal.add_popular(samples);
        pal.cache.clear();
        pal
    }

    /// Adds the most frequent sample colours that the palette does not yet approximate well.
    fn add_popular(&mut self, samples: &[Vec<u8>]) {
        if self.colors.len() >= 256 {
            return;
        }
        // Histogram on 5-bit bins of colours that are poorly matched.
        const THRESHOLD: u32 = 9 * 8 * 8;
        let mut far: HashMap<u32, bool> = HashMap::new();
        let mut bins: HashMap<u32, [u64; 4]> = HashMap::new();
        for s in samples {
            let mut last: Option<([u8; 3], bool)> = None;
            for px in s.chunks_exact(4) {
                let c = [px[0], px[1], px[2]];
                let is_far = match last {
                    Some((lc, f)) if lc == c => f,
                    _ => {
                        let key = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
                        let f = *far
                            .entry(key)
                            .or_insert_with(|| self.nearest_uncached(c).1 > THRESHOLD);
                        last = Some((c, f));
                        f
                    }
                };
                if is_far {
                    let bin = (c[0] as u32 >> 3) << 10 | (c[1] as u32 >> 3) << 5 | c[2] as u32 >> 3;
                    let e = bins.entry(bin).or_insert([0; 4]);
                    e[0] += c[0] as u64;
                    e[1] += c[1] as u64;
                    e[2] += c[2] as u64;
                    e[3] += 1;
                }
            }
        }
        let mut bins: Vec<(u32, [u64; 4])> = bins.into_iter().collect();
        bins.sort_by(|a, b| b.1[3].cmp(&a.1[3]).then(a.0.cmp(&b.0)));
        for (_, [r, g, b, n]) in bins {
            if self.colors.len() >= 256 {
                break;
            }
            let c = [(r / n) as u8, (g / n) as u8, (b / n) as u8];
            if !self.colors.contains(&c) {
                self.colors.push(c);
            }
        }
    }
}

/// The bounding box `(left, top, width, height)` of the pixels that differ.
fn changed_rect(
    prev: &[u8],
    cur: &[u8],
    w: usize,
    h: usize,
) -> Option<(usize, usize, usize, usize)> {
    let mut top = None;
    let mut bottom = 0;
    let (mut left, mut right) = (w, 0);
    for y in 0..h {
        let a = &prev[y * w..(y + 1) * w];
        let b = &cur[y * w..(y + 1) * w];
        if a == b {
            continue;
        }
        top.get_or_insert(y);
        bottom = y;
        if let Some(x) = a.iter().zip(b).position(|(p, q)| p != q) {
            left = left.min(x);
        }
        if let Some(x) = a.iter().zip(b).rposition(|(p, q)| p != q) {
            right = right.max(x);
        }
    }
    top.map(|t| (left, t, right + 1 - left, bottom + 1 - t))
}

/// Writes an animated GIF (see [`crate::write_gif`]).
pub(crate) fn write<W: Write>(
    task: &Task,
    frames: &[Frame],
    opts: &RenderOptions,
    delay: u16,
    out: W,
) -> Result<(), VizError> {
    if frames.is_empty() {
        return Err(VizError::NoFrames);
    }
    let has_caption = frames.iter().any(|f| !f.caption.is_empty());
    let lay = Layout::new(task, opts, has_caption);
    let (gw, gh) = match (u16::try_from(lay.w), u16::try_from(lay.h)) {
        (Ok(w), Ok(h)) => (w, h),
        _ => {
            return Err(VizError::TooLarge {
                width: lay.w,
                height: lay.h,
            })
        }
    };
    let render = |f: &Frame| raster::render(&scene::build(task, f, opts, &lay), &lay);

    // Palette from a few sample frames.
    let n = frames.len();
    let mut idx: Vec<usize> = vec![0, n / 4, n / 2, (3 * n) / 4, n - 1];
    idx.dedup();
    let samples: Vec<Vec<u8>> = idx.iter().map(|&i| render(&frames[i]).take()).collect();
    let has_arm = frames.iter().any(|f| f.arm.is_some());
    let mut palette = Palette::build(task, &samples, has_arm);
    drop(samples);

    let mut enc = gif::Encoder::new(out, gw, gh, &palette.flat())?;
    enc.set_repeat(gif::Repeat::Infinite)?;
    let (w, h) = (lay.w as usize, lay.h as usize);
    let mut prev: Option<Vec<u8>> = None;
    for (i, f) in frames.iter().enumerate() {
        let pm = render(f);
        let cur = palette.index_pixels(pm.data());
        let d = if i + 1 == n {
            delay.saturating_mul(5)
        } else {
            delay
        };
        let (l, t, fw, fh) = match &prev {
            None => (0, 0, w, h),
            // An unchanged frame still needs a (1×1) image to carry its delay.
            Some(p) => changed_rect(p, &cur, w, h).unwrap_or((0, 0, 1, 1)),
        };
        let buf: Vec<u8> = if (l, t, fw, fh) == (0, 0, w, h) {
            cur.clone()
        } else {
            let mut b = Vec::with_capacity(fw * fh);
            for y in t..t + fh {
                b.extend_from_slice(&cur[y * w + l..y * w + l + fw]);
            }
            b
        };
        let frame = gif::Frame {
            delay: d,
            dispose: gif::DisposalMethod::Keep,
            left: l as u16,
            top: t as u16,
            width: fw as u16,
            height: fh as u16,
            buffer: Cow::Owned(buf),
            ..gif::Frame::default()
        };
        enc.write_frame(&frame)?;
        prev = Some(cur);
    }
    enc.into_inner()?
        .flush()
        .map_err(|e| VizError::Gif(gif::EncodingError::Io(e)))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changed_rect_finds_box() {
        let w = 5;
        let a = vec![0u8; 25];
        let mut b = a.clone();
        assert_eq!(changed_rect(&a, &b, w, 5), None);
        b[7] = 1; // (2, 1)
        b[3 * 5 + 4] = 1; // (4, 3)
        assert_eq!(changed_rect(&a, &b, w, 5), Some((2, 1, 3, 3)));
    }

    #[test]
    fn palette_is_small_and_exact_on_class_colors() {
        let task = Task::load("test/sort-4", Some(0)).expect("catalog task");
        let mut p = Palette::build(&task, &[], false);
        assert!(p.colors.len() <= 256 && p.colors.len() > 20);
        let red = rgb(class_color(&task, 0));
        let i = p.index(red) as usize;
        assert_eq!(p.colors[i], red);
    }
}

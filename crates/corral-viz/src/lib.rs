//! # corral-viz
//!
//! Rendering of corral tasks and plans: standalone SVG pictures, tiny-skia rasters (RGB8
//! pixels, PNG files) and animated GIFs.
//!
//! A picture shows the table (world y up; the picture is flipped so that +y points up),
//! the hatched out-of-bounds band, obstacles, goal regions and goal poses (with
//! [`RenderOptions::show_goals`]), the objects filled with their class colour and labelled
//! with their ids (with [`RenderOptions::show_ids`]), a check-mark badge on objects that
//! are at their goal, the highlighted active object, the robot arm's projection (see
//! [`ArmDraw`]), the pusher, the path being followed, and a title and caption line.
//!
//! ```
//! use corral_core::task::Task;
//! use corral_viz::{svg_state, Frame, RenderOptions, raster_frame};
//! let task = Task::load("test/sort-4", Some(0)).unwrap();
//! let svg = svg_state(&task, &task.initial, &RenderOptions::default());
//! assert!(svg.starts_with("<svg"));
//! let pixmap = raster_frame(&task, &Frame::new(task.initial.clone()), &RenderOptions::default());
//! assert_eq!(pixmap.width(), 640);
//! ```
//!
//! SVG and raster output are drawn from the same display list, so they show the same
//! picture; raster text uses a small built-in 5×7 bitmap font (upper case only).
//!
//! [`chart`] draws benchmark line and bar charts through the same display list.
#![warn(missing_docs)]

mod anim;
pub mod chart;
mod font;
mod raster;
mod scene;
mod svg;

use corral_core::math::{Pose2, Vec2};
use corral_core::scene::State;
use corral_core::task::Task;
use scene::Layout;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Picture options.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Picture width in pixels (clamped to 32–8192). The height follows the workspace's
    /// aspect ratio, plus a line for the title and one for the caption when present.
    pub width_px: u32,
    /// Label objects with their ids.
    pub show_ids: bool,
    /// Draw goal regions, goal poses, class hulls (cluster goals) and at-goal badges.
    pub show_goals: bool,
    /// Title line above the table.
    pub title: Option<String>,
    /// Extra world points (m) the view must contain besides the workspace, e.g. a robot's
    /// base standing off the table. Each is padded by 4 cm so that a marker drawn there is
    /// not cut off; non-finite points are ignored. Empty (the default): the view is the
    /// workspace. GIFs use one view for all frames, so list here every off-table point
    /// that any frame should show (see [`Frame::arm`]).
    pub include: Vec<Vec2>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width_px: 640,
            show_ids: true,
            show_goals: true,
            title: None,
            include: Vec::new(),
        }
    }
}

/// Shape of the pusher as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PusherShape {
    /// A disk.
    Disk {
        /// Radius (m).
        radius: f64,
    },
    /// Three disks in a row along the pose's local y axis, the middle one at the pose.
    ThreeFinger {
        /// Radius of each finger (m).
        radius: f64,
        /// Distance between neighbouring finger centres (m).
        spacing: f64,
    },
    /// A fence: a thin rectangle centred at the pose, its long side along the pose's
    /// local y axis.
    Fence {
        /// Length of the long side (m).
        width: f64,
        /// Length of the short side (m).
        thickness: f64,
    },
}

/// A robot arm seen from above: its joint origins projected on the table.
///
/// Drawn as a translucent dark-grey band about 5 cm wide through `points`, with a small
/// circle at each joint and a disk of 6 cm radius at the base. Parts outside the picture
/// are clipped; use [`RenderOptions::include`] to keep an off-table base in view.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmDraw {
    /// The arm's joint origins projected on the table, world coordinates in metres, base
    /// first, tool tip last. Non-finite points are skipped.
    pub points: Vec<Vec2>,
}

/// The pusher of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PusherDraw {
    /// Pose of the pusher's centre.
    pub pose: Pose2,
    /// Its shape.
    pub shape: PusherShape,
    /// Lifted above the table (drawn semi-transparent with a dashed outline).
    pub lifted: bool,
}

/// One picture of an animation: an arrangement plus what the planner is doing.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The arrangement (aligned with `task.objects`).
    pub state: State,
    /// Index (into `task.objects`) of the activated object, drawn with a yellow halo.
    pub active: Option<usize>,
    /// The pusher, if shown.
    pub pusher: Option<PusherDraw>,
    /// The arm carrying the pusher, if shown; drawn above the objects and below the
    /// pusher and the path.
    pub arm: Option<ArmDraw>,
    /// Trajectory being followed (world coordinates), drawn as a dashed line.
    pub path: Vec<Vec2>,
    /// Caption line below the table (empty: none).
    pub caption: String,
}

impl Frame {
    /// A frame showing just an arrangement.
    pub fn new(state: State) -> Self {
        Self {
            state,
            active: None,
            pusher: None,
            arm: None,
            path: Vec::new(),
            caption: String::new(),
        }
    }

    /// The same frame with a caption.
    pub fn with_caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = caption.into();
        self
    }
}

/// Errors of file and GIF output.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// Creating or writing a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// GIF encoding failed (including I/O errors of the writer given to [`write_gif`]).
    #[error("GIF encoding failed: {0}")]
    Gif(#[from] gif::EncodingError),
    /// PNG encoding or writing failed.
    #[error("cannot write PNG {}: {message}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Encoding a picture as PNG in memory failed.
    #[error("PNG encoding failed: {message}")]
    PngEncode {
        /// What went wrong.
        message: String,
    },
    /// An animation needs at least one frame.
    #[error("an animation needs at least one frame")]
    NoFrames,
    /// The picture is larger than a GIF allows (65535 px a side).
    #[error("picture of {width}x{height} px is too large for a GIF (max 65535 a side)")]
    TooLarge {
        /// Width (px).
        width: u32,
        /// Height (px).
        height: u32,
    },
}

/// A standalone SVG document of one frame.
///
/// Each object is a `<g class="object" data-id=… data-index=…>` group; goal regions have
/// `class="goal-region"`. Coordinates are pixels, world y is flipped to point up.
pub fn svg_frame(task: &Task, frame: &Frame, opts: &RenderOptions) -> String {
    let lay = Layout::new(task, opts, !frame.caption.is_empty());
    svg::render(&scene::build(task, frame, opts, &lay), &lay)
}

/// A standalone SVG document of an arrangement (no pusher, path or caption).
pub fn svg_state(task: &Task, state: &State, opts: &RenderOptions) -> String {
    svg_frame(task, &Frame::new(state.clone()), opts)
}

/// Draws one frame into a new opaque pixmap.
///
/// The picture is the one of [`svg_frame`]; its height grows by a caption line only when
/// `frame.caption` is non-empty (GIFs reserve the line when any frame has a caption).
pub fn raster_frame(task: &Task, frame: &Frame, opts: &RenderOptions) -> tiny_skia::Pixmap {
    let lay = Layout::new(task, opts, !frame.caption.is_empty());
    raster::render(&scene::build(task, frame, opts, &lay), &lay)
}

/// Draws one frame and returns `(width, height, pixels)` with RGB8 pixels, row-major,
/// top row first (`pixels.len() == width * height * 3`).
pub fn rgb_frame(task: &Task, frame: &Frame, opts: &RenderOptions) -> (u32, u32, Vec<u8>) {
    let pm = raster_frame(task, frame, opts);
    (pm.width(), pm.height(), raster::to_rgb(&pm))
}

/// Writes an animated GIF of `frames`, looping forever, `frame_delay_cs` hundredths of a
/// second per frame; the last frame is held five times as long.
///
/// All frames share one size (a caption line is reserved when any frame has a caption) and
/// one global palette built from the task's class colours, the fixed colour scheme and a
/// few sample frames. Only the changed rectangle of each frame is encoded.
pub fn write_gif<W: Write>(
    task: &Task,
    frames: &[Frame],
    opts: &RenderOptions,
    frame_delay_cs: u16,
    out: W,
) -> Result<(), VizError> {
    anim::write(task, frames, opts, frame_delay_cs, out)
}

fn create(path: &Path) -> Result<std::io::BufWriter<std::fs::File>, VizError> {
    std::fs::File::create(path)
        .map(std::io::BufWriter::new)
        .map_err(|source| VizError::Io {
            path: path.to_path_buf(),
            source,
        })
}

/// [`write_gif`] into a file.
pub fn write_gif_file<P: AsRef<Path>>(
    path: P,
    task: &Task,
    frames: &[Frame],
    opts: &RenderOptions,
    frame_delay_cs: u16,
) -> Result<(), VizError> {
    let path = path.as_ref();
    if frames.is_empty() {
        return Err(VizError::NoFrames);
    }
    let file = create(path)?;
    write_gif(task, frames, opts, frame_delay_cs, file).map_err(|e| match e {
        VizError::Gif(gif::EncodingError::Io(source)) => VizError::Io {
            path: path.to_path_buf(),
            source,
        },
        other => other,
    })
}

/// Writes [`svg_frame`] to a file.
pub fn write_svg_file<P: AsRef<Path>>(
    path: P,
    task: &Task,
    frame: &Frame,
    opts: &RenderOptions,
) -> Result<(), VizError> {
    let path = path.as_ref();
    let io = |source| VizError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = create(path)?;
    file.write_all(svg_frame(task, frame, opts).as_bytes())
        .map_err(io)?;
    file.flush().map_err(io)
}

/// Writes [`raster_frame`] to a PNG file.
pub fn write_png_file<P: AsRef<Path>>(
    path: P,
    task: &Task,
    frame: &Frame,
    opts: &RenderOptions,
) -> Result<(), VizError> {
    let path = path.as_ref();
    let bytes = raster_frame(task, frame, opts)
        .encode_png()
        .map_err(|e| VizError::Png {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    std::fs::write(path, bytes).map_err(|source| VizError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests;

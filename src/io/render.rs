//! Pictures of a sequence, drawn in software (tiny-skia, no GPU): the hand
//! (ellipsoid segments, palm, arm bones) and the objects at one time or a
//! strip of times, each in a front, a side and a top view, orthographic, so a
//! user can see the grasp at a glance.
//!
//! Views: the person faces +x. Front: seen from +x (screen right is world
//! -z, up +y); side: seen from +z (right +x, up +y); top: seen from +y
//! (right -z, up +x). Every shape is filled as the convex hull of its
//! projected surface points, far to near, shaded lighter toward the viewer;
//! in the front and side views the table top (y = 0) and what is below it
//! are grey.

use crate::geometry::contact::ContactShape;
use crate::geometry::pose::Pose;
use crate::io::sequence::Sequence;
use glam::{Vec2, Vec3};
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Transform};

/// Colour of the hand and arm, sRGB 8-bit, before shading.
pub const HAND_RGB: [u8; 3] = [214, 150, 112];
/// Colour of the objects, sRGB 8-bit, before shading.
pub const OBJECT_RGB: [u8; 3] = [60, 100, 210];
/// The table below y = 0 and the background.
pub const TABLE_RGB: [u8; 3] = [205, 205, 205];
pub const BACKGROUND_RGB: [u8; 3] = [255, 255, 255];
/// Radii of the upper arm and forearm as drawn, metres.
pub(crate) const UPPER_ARM_RADIUS_M: f32 = 0.04;
pub(crate) const FOREARM_RADIUS_M: f32 = 0.03;
/// Share of each panel left as margin around the drawing.
pub(crate) const MARGIN: f32 = 0.08;
/// Most frames in a strip, smallest panel side and largest picture side, pixels.
pub const MAX_FRAMES: usize = 64;
pub(crate) const MIN_PANEL_PX: u32 = 16;
pub(crate) const MAX_SIDE_PX: u32 = 8192;

/// Which way a panel looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From +x: screen right is world -z, up +y.
    Front,
    /// From +z: screen right is world +x, up +y.
    Side,
    /// From +y: screen right is world -z, up +x.
    Top,
}

impl View {
    pub const ALL: [View; 3] = [View::Front, View::Side, View::Top];

    /// (screen right, screen up, toward the viewer), world.
    fn axes(self) -> (Vec3, Vec3, Vec3) {
        match self {
            View::Front => (-Vec3::Z, Vec3::Y, Vec3::X),
            View::Side => (Vec3::X, Vec3::Y, Vec3::Z),
            View::Top => (-Vec3::Z, Vec3::X, Vec3::Y),
        }
    }

    /// Screen coordinates (metres, y down) of a world point.
    fn screen(self, p: Vec3) -> Vec2 {
        let (right, up, _) = self.axes();
        Vec2::new(p.dot(right), -p.dot(up))
    }
}

/// An orthographic camera of one panel: world point -> image pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub view: View,
    /// Pixels per metre.
    pub scale: f32,
    /// Image pixel of the world point whose screen coordinates are zero.
    pub origin: Vec2,
}

impl Camera {
    /// Image pixel (x right, y down) of a world point.
    pub fn project(&self, p: Vec3) -> Vec2 {
        self.origin + self.view.screen(p) * self.scale
    }

    /// Distance toward the viewer, metres (larger is nearer).
    pub fn depth(&self, p: Vec3) -> f32 {
        p.dot(self.view.axes().2)
    }
}

/// One panel of a picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Panel {
    pub view: View,
    /// Time of the sequence shown, seconds.
    pub time: f32,
    pub camera: Camera,
    /// Pixel rectangle (x, y, width, height) of the panel.
    pub rect: (u32, u32, u32, u32),
}

/// A rendered picture and how it was drawn.
pub struct Picture {
    pub pixmap: Pixmap,
    pub panels: Vec<Panel>,
}

impl Picture {
    pub fn png(&self) -> Vec<u8> {
        self.pixmap.encode_png().expect("PNG encodes in memory")
    }
}

/// Whether a pixel has the hand's hue (any shade of it).
pub fn is_hand_colour(c: [u8; 3]) -> bool {
    let [r, g, b] = c.map(i32::from);
    r > g && g > b && r - b > 60 && (r, g, b) != (255, 255, 255)
}

/// Whether a pixel has the objects' hue (any shade of it).
pub fn is_object_colour(c: [u8; 3]) -> bool {
    let [r, g, b] = c.map(i32::from);
    b > r + 60 && b > g + 40
}

/// What to draw: the picture's size and the times of its columns.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// One column per time; each column has a front, a side and a top panel.
    pub times: Vec<f32>,
}

/// A shape to fill: world points of its surface and its colour.
struct Solid {
    points: Vec<Vec3>,
    centre: Vec3,
    rgb: [u8; 3],
}

/// Points on the unit sphere (rings x segments).
fn unit_sphere_points() -> Vec<Vec3> {
    let (rings, segs) = (8, 16);
    let mut out = Vec::with_capacity((rings + 1) * segs);
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..segs {
            let t = std::f32::consts::TAU * s as f32 / segs as f32;
            out.push(Vec3::new(phi.sin() * t.cos(), phi.cos(), phi.sin() * t.sin()));
        }
    }
    out
}

/// The eight corners of a box of half extents `h` about the origin.
fn box_corners(h: Vec3) -> impl Iterator<Item = Vec3> {
    (0..8).map(move |k| h * Vec3::new(sign(k & 1), sign(k & 2), sign(k & 4)))
}

fn sign(bit: usize) -> f32 {
    if bit == 0 { -1.0 } else { 1.0 }
}

/// World points on the surface of a shape at `pose`.
fn surface_points(shape: &ContactShape, pose: &Pose, sphere: &[Vec3]) -> Vec<Vec3> {
    let local: Vec<Vec3> = match *shape {
        ContactShape::Ellipsoid { semi_axes } => sphere.iter().map(|p| *p * semi_axes).collect(),
        ContactShape::Sphere { radius } => sphere.iter().map(|p| *p * radius).collect(),
        // The inner box's corners, each with the rounding sphere around it.
        ContactShape::RoundBox { half_extents, radius } => box_corners(half_extents)
            .flat_map(|c| sphere.iter().map(move |p| c + *p * radius))
            .collect(),
        ContactShape::Cuboid { half_extents } => box_corners(half_extents).collect(),
        ContactShape::Cylinder { radius, half_height } => (0..32)
            .flat_map(|k| {
                let t = std::f32::consts::TAU * k as f32 / 32.0;
                let (x, z) = (radius * t.cos(), radius * t.sin());
                [Vec3::new(x, -half_height, z), Vec3::new(x, half_height, z)]
            })
            .collect(),
    };
    local.into_iter().map(|p| pose.transform_point(p)).collect()
}

/// Convex hull (counter-clockwise) of 2D points, Andrew's monotone chain.
fn convex_hull(mut pts: Vec<Vec2>) -> Vec<Vec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<Vec2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The hand, arm and objects of a sequence at time `t`.
fn solids(seq: &Sequence, t: f32, sphere: &[Vec3]) -> Vec<Solid> {
    let m = &seq.skeleton;
    let poses = seq.joint_poses_at(t);
    let mut out: Vec<Solid> = seq
        .objects
        .iter()
        .map(|o| Solid {
            points: surface_points(&o.shape, &o.pose, sphere),
            centre: o.pose.translation,
            rgb: OBJECT_RGB,
        })
        .collect();
    // Arm bones: capsules from each arm joint to the next.
    let chain: Vec<Vec3> = m.arm_joints.iter().map(|&j| poses[j].translation).collect();
    for (k, w) in chain.windows(2).enumerate() {
        let r = if k == 0 { UPPER_ARM_RADIUS_M } else { FOREARM_RADIUS_M };
        out.push(Solid {
            points: sphere.iter().flat_map(|p| [w[0] + *p * r, w[1] + *p * r]).collect(),
            centre: 0.5 * (w[0] + w[1]),
            rgb: HAND_RGB,
        });
    }
    for (i, seg) in m.segments.iter().enumerate() {
        let pose = m.segment_pose(i, &poses);
        out.push(Solid {
            points: surface_points(&seg.shape, &pose, sphere),
            centre: pose.translation,
            rgb: HAND_RGB,
        });
    }
    out
}

/// Why a picture cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    #[error(
        "the picture must be {min_width} to {MAX_SIDE_PX} pixels wide and {min_height} to {MAX_SIDE_PX} high ({MIN_PANEL_PX} per panel), got {width} x {height}"
    )]
    Size {
        width: u32,
        height: u32,
        min_width: u32,
        min_height: u32,
    },
    #[error("a strip needs 1 to {MAX_FRAMES} frames, got {0}")]
    Frames(usize),
    #[error("the sequence has no keyframes")]
    Empty,
}

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgba8(c[0], c[1], c[2], 255)
}

/// Draws the sequence: a column per time, the front view above the side
/// view above the top view, one camera per view for all columns (fitted to
/// everything drawn).
pub fn render(seq: &Sequence, opts: &RenderOptions) -> Result<Picture, RenderError> {
    let (w, h) = (opts.width, opts.height);
    let n = opts.times.len();
    if !(1..=MAX_FRAMES).contains(&n) {
        return Err(RenderError::Frames(n));
    }
    let rows = View::ALL.len() as u32;
    if !(MIN_PANEL_PX * n as u32..=MAX_SIDE_PX).contains(&w) || !(MIN_PANEL_PX * rows..=MAX_SIDE_PX).contains(&h) {
        return Err(RenderError::Size {
            width: w,
            height: h,
            min_width: MIN_PANEL_PX * n as u32,
            min_height: MIN_PANEL_PX * rows,
        });
    }
    if seq.keyframes.is_empty() {
        return Err(RenderError::Empty);
    }
    let mut pixmap = Pixmap::new(w, h).expect("a picture within the checked size");
    pixmap.fill(rgb(BACKGROUND_RGB));
    let sphere = unit_sphere_points();
    let frames: Vec<Vec<Solid>> = opts.times.iter().map(|&t| solids(seq, t, &sphere)).collect();
    let (pw, ph) = (w / n as u32, h / View::ALL.len() as u32);
    let mut panels = Vec::new();
    for (row, view) in View::ALL.into_iter().enumerate() {
        // Fit: the screen bounds of every point of every frame (and the table line).
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for p in frames.iter().flatten().flat_map(|s| &s.points) {
            let q = view.screen(*p);
            lo = lo.min(q);
            hi = hi.max(q);
        }
        if view != View::Top {
            hi.y = hi.y.max(0.0);
        }
        let span = (hi - lo).max(Vec2::splat(1e-3));
        let usable = Vec2::new(pw as f32, ph as f32) * (1.0 - 2.0 * MARGIN);
        let scale = (usable.x / span.x).min(usable.y / span.y);
        for (col, (frame, &time)) in frames.iter().zip(&opts.times).enumerate() {
            let rect = (col as u32 * pw, row as u32 * ph, pw, ph);
            let centre = Vec2::new(rect.0 as f32 + 0.5 * pw as f32, rect.1 as f32 + 0.5 * ph as f32);
            let camera = Camera {
                view,
                scale,
                origin: centre - 0.5 * (lo + hi) * scale,
            };
            draw_panel(&mut pixmap, &camera, rect, frame);
            panels.push(Panel {
                view,
                time,
                camera,
                rect,
            });
        }
    }
    Ok(Picture { pixmap, panels })
}

/// The table and the solids of one panel, far to near, clipped to its rectangle.
fn draw_panel(pixmap: &mut Pixmap, camera: &Camera, rect: (u32, u32, u32, u32), solids: &[Solid]) {
    let clip = Rect::from_xywh(rect.0 as f32, rect.1 as f32, rect.2 as f32, rect.3 as f32);
    let Some(clip) = clip else { return };
    let mut mask = tiny_skia::Mask::new(pixmap.width(), pixmap.height()).expect("mask of the image's size");
    mask.fill_path(
        &PathBuilder::from_rect(clip),
        FillRule::Winding,
        false,
        Transform::identity(),
    );
    let table_top = camera.project(Vec3::ZERO).y.clamp(clip.top(), clip.bottom());
    let table = (camera.view != View::Top)
        .then(|| Rect::from_ltrb(clip.left(), table_top, clip.right(), clip.bottom()))
        .flatten();
    if let Some(r) = table {
        let mut paint = Paint::default();
        paint.set_color(rgb(TABLE_RGB));
        pixmap.fill_rect(r, &paint, Transform::identity(), Some(&mask));
    }
    let mut order: Vec<&Solid> = solids.iter().collect();
    order.sort_by(|a, b| camera.depth(a.centre).total_cmp(&camera.depth(b.centre)));
    let depths: Vec<f32> = order.iter().map(|s| camera.depth(s.centre)).collect();
    let (near, far) = depths
        .iter()
        .fold((f32::NEG_INFINITY, f32::INFINITY), |(n, f), &d| (n.max(d), f.min(d)));
    for (s, d) in order.iter().zip(&depths) {
        let hull = convex_hull(s.points.iter().map(|p| camera.project(*p)).collect());
        let mut pb = PathBuilder::new();
        for (k, p) in hull.iter().enumerate() {
            if k == 0 {
                pb.move_to(p.x, p.y);
            } else {
                pb.line_to(p.x, p.y);
            }
        }
        pb.close();
        let Some(path) = pb.finish() else { continue };
        // Nearer is lighter: 80% of the colour at the back, 100% in front.
        let light = 0.8 + 0.2 * if near > far { (d - far) / (near - far) } else { 1.0 };
        let c = s.rgb.map(|v| (f32::from(v) * light).round() as u8);
        let mut paint = Paint::default();
        paint.set_color(rgb(c));
        paint.anti_alias = false;
        pixmap.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), Some(&mask));
    }
}

//! Ground truth per frame, so a run can be scored.

use reachline_camera::Pixel;
use reachline_frames::{Body, CameraOptical, Point, Stamp, Transform, World as WorldFrame};

use crate::world::{Surface, World};

/// Where an object's centre appears, for a visible object.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// The true pixel of the centre's projection (through the distortion model).
    pub pixel: Pixel,
    /// The visible surface point the ray through that pixel meets first, in the world.
    pub surface_W: Point<WorldFrame>,
    /// The same point in the optical frame; its z is the true depth at `pixel`.
    pub surface_C: Point<CameraOptical>,
    /// True when that depth lies in the depth range (the depth image has a value there).
    pub depth_in_range: bool,
}

/// Whether an object's centre can be seen, and if not, why.
#[derive(Debug, Clone, Copy)]
pub enum Visibility {
    /// The centre's pixel is on the image and its ray meets this object first.
    Visible(View),
    /// The centre is behind the camera, or beyond the lens model's field of view.
    OutsideFov,
    /// The centre projects outside the image.
    OutsideImage(Pixel),
    /// The ray through the centre's pixel meets something else first.
    Occluded {
        /// The centre's pixel.
        pixel: Pixel,
        /// The object in front (its index), or `None` for the ground plane.
        by: Option<usize>,
    },
}

/// One object's ground truth in one frame.
#[derive(Debug, Clone)]
pub struct ObjectTruth {
    /// Index in [`WorldSpec::objects`](crate::WorldSpec::objects).
    pub index: usize,
    /// The object's centre in the world.
    pub centre_W: Point<WorldFrame>,
    /// The centre in the true optical frame.
    pub centre_C: Point<CameraOptical>,
    /// Whether, and where, it is seen.
    pub visibility: Visibility,
}

impl ObjectTruth {
    /// The view, when the object is visible.
    pub fn view(&self) -> Option<&View> {
        match &self.visibility {
            Visibility::Visible(v) => Some(v),
            _ => None,
        }
    }
}

/// Ground truth of one frame.
#[derive(Debug, Clone)]
pub struct FrameTruth {
    /// World time of the frame.
    pub t: Stamp,
    /// The body's true pose.
    pub X_WB: Transform<WorldFrame, Body>,
    /// The camera's true pose, `X_WB * X_BC_true`.
    pub X_WC: Transform<WorldFrame, CameraOptical>,
    /// Every object, in file order.
    pub objects: Vec<ObjectTruth>,
}

impl World {
    /// The ground truth of the frame at world time `t`.
    pub fn truth(&self, t: Stamp) -> FrameTruth {
        let X_WB = self.X_WB(t);
        let X_WC = X_WB * self.spec.x_bc_true;
        let X_CW = X_WC.inverse();
        let range = self.spec.depth_range;
        let objects = self
            .spec
            .objects
            .iter()
            .enumerate()
            .map(|(index, o)| {
                let centre_W = Point::from_nalgebra(o.centre_m);
                let centre_C = X_CW * centre_W;
                let visibility = match self.camera().project(&centre_C) {
                    Err(_) => Visibility::OutsideFov,
                    Ok(pixel) if !self.camera().contains(pixel) => Visibility::OutsideImage(pixel),
                    Ok(pixel) => match self.cast(t, pixel) {
                        Some(hit) if hit.surface == Surface::Object(index) => Visibility::Visible(View {
                            pixel,
                            surface_W: hit.p_W,
                            surface_C: hit.p_C,
                            depth_in_range: hit.depth_m >= range.min_m() && hit.depth_m <= range.max_m(),
                        }),
                        Some(hit) => Visibility::Occluded {
                            pixel,
                            by: match hit.surface {
                                Surface::Object(k) => Some(k),
                                Surface::Ground | Surface::Plate(_) => None,
                            },
                        },
                        // The centre's own ray must meet its object unless the
                        // pixel has no ray (beyond the model's inverse).
                        None => Visibility::OutsideFov,
                    },
                };
                ObjectTruth { index, centre_W, centre_C, visibility }
            })
            .collect();
        FrameTruth { t, X_WB, X_WC, objects }
    }
}

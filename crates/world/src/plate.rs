//! Flat printed plates (a calibration target): a grey texture on a rectangle of a plane.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// A texture in a plate's own frame T: texel (`i`, `j`) covers
/// `x ∈ origin_x + [i, i + 1) texel_m`, `y ∈ origin_y + [j, j + 1) texel_m` on the plane
/// `z_T = 0`; row `j = 0` is the lowest `y` (a board's bottom edge, as Kalibr counts).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    texel_m: f64,
    origin_m: [f64; 2],
    width: u32,
    height: u32,
    grey: Vec<u8>,
}

/// A texture that does not describe a plate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TextureError {
    /// The texel size is not a positive finite length, or the origin is not finite.
    #[error("texture texel {texel_m} m at origin {origin_m:?}: expected a finite texel > 0 and a finite origin")]
    Geometry {
        /// Texel edge, metres.
        texel_m: f64,
        /// The texture's corner in the plate frame, metres.
        origin_m: [f64; 2],
    },
    /// `grey` does not hold `width * height` texels, or the texture is empty.
    #[error("texture of {width} x {height} texels has {len} values")]
    Size {
        /// Texels a row.
        width: u32,
        /// Rows.
        height: u32,
        /// Values given.
        len: usize,
    },
}

impl Texture {
    /// Checks the sizes.
    pub fn new(texel_m: f64, origin_m: [f64; 2], width: u32, height: u32, grey: Vec<u8>) -> Result<Self, TextureError> {
        if !(texel_m.is_finite() && texel_m > 0.0 && origin_m.iter().all(|v| v.is_finite())) {
            return Err(TextureError::Geometry { texel_m, origin_m });
        }
        if width == 0 || height == 0 || grey.len() != width as usize * height as usize {
            return Err(TextureError::Size { width, height, len: grey.len() });
        }
        Ok(Self { texel_m, origin_m, width, height, grey })
    }

    /// The grey level at (`x`, `y`) of the plate frame, `None` off the texture.
    #[inline(always)]
    fn at(&self, x: f64, y: f64) -> Option<u8> {
        let i = ((x - self.origin_m[0]) / self.texel_m).floor();
        let j = ((y - self.origin_m[1]) / self.texel_m).floor();
        if i < 0.0 || j < 0.0 || i >= f64::from(self.width) || j >= f64::from(self.height) {
            return None;
        }
        Some(self.grey[j as usize * self.width as usize + i as usize])
    }
}

/// A plate: its texture on the plane `z_T = 0` of frame T, placed at `X_WT`. Its printed face
/// looks along `+z_T`; from behind it is a flat `back_grey`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plate {
    /// A unique name (the ground truth's and the observations' target frame).
    pub name: String,
    /// The plate frame in the world.
    pub X_WT: Isometry3<f64>,
    /// What is printed on it.
    pub texture: Texture,
    /// The grey of its back.
    pub back_grey: u8,
}

/// A plate prepared for one camera position.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PreparedPlate<'a> {
    r_TW: Matrix3<f64>,
    o_T: Vector3<f64>,
    /// `+z_T` in the world.
    z_W: Vector3<f64>,
    texture: &'a Texture,
    back_grey: u8,
}

impl<'a> PreparedPlate<'a> {
    pub(crate) fn new(plate: &'a Plate, origin: &Point3<f64>) -> Self {
        let r_WT = plate.X_WT.rotation.to_rotation_matrix().into_inner();
        let r_TW = r_WT.transpose();
        let o_T = r_TW * (origin.coords - plate.X_WT.translation.vector);
        Self { r_TW, o_T, z_W: r_WT.column(2).into_owned(), texture: &plate.texture, back_grey: plate.back_grey }
    }

    /// The ray parameter of the hit on the plane and the texture's grey there, if the ray meets
    /// the textured rectangle.
    #[inline(always)]
    fn hit(&self, d: &Vector3<f64>) -> Option<(f64, u8)> {
        let d_T = self.r_TW * d;
        if d_T.z.abs() < 1e-12 {
            return None;
        }
        let t = -self.o_T.z / d_T.z;
        if t <= 0.0 {
            return None;
        }
        let p = self.o_T + d_T * t;
        self.texture.at(p.x, p.y).map(|g| (t, g))
    }

    /// The ray parameter of the hit on the textured rectangle, if any.
    #[inline(always)]
    pub(crate) fn t(&self, d: &Vector3<f64>) -> Option<f64> {
        self.hit(d).map(|(t, _)| t)
    }

    /// The grey the ray shows, if it hits the rectangle: the texture from the front, the back
    /// grey from behind.
    #[inline(always)]
    pub(crate) fn grey(&self, d: &Vector3<f64>) -> Option<u8> {
        self.hit(d).map(|(_, g)| if self.o_T.z > 0.0 { g } else { self.back_grey })
    }

    /// The grey of a pixel whose ray has no direction to sample around.
    pub(crate) fn back_grey_or_white(&self) -> u8 {
        if self.o_T.z > 0.0 { 255 } else { self.back_grey }
    }

    /// The plate's normal on the camera's side.
    pub(crate) fn normal(&self) -> Vector3<f64> {
        if self.o_T.z >= 0.0 { self.z_W } else { -self.z_W }
    }
}

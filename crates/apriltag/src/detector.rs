//! Detection through the AprilTag 3 C library (`libapriltag`), with a safe owner for the
//! detector and its family.

use std::ffi::{c_char, c_double, c_float, c_int, c_void};

use crate::{Family, Gray, refine};

/// How the library looks for tags. The defaults favour corner accuracy over speed, as a
/// calibration wants: no decimation, no blur, edges refined on the full image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorOptions {
    /// Quads are searched on an image this many times smaller (1 = full size); the corners
    /// are refined on the full image either way.
    pub quad_decimate: f32,
    /// Gaussian blur of the quad image, pixels (0 = none).
    pub quad_sigma: f32,
    /// Fit the edges to the full image's gradients.
    pub refine_edges: bool,
    /// Sharpening of the decoded cells.
    pub decode_sharpening: f64,
    /// Bit errors corrected (the library allows up to 3; more false detections as it rises).
    pub max_hamming: u8,
    /// Worker threads.
    pub threads: u8,
}

impl Default for DetectorOptions {
    fn default() -> Self {
        Self {
            quad_decimate: 1.0,
            quad_sigma: 0.0,
            refine_edges: true,
            decode_sharpening: 0.25,
            max_hamming: 2,
            threads: 1,
        }
    }
}

/// Options the library would take badly.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectorError {
    /// An option out of its range.
    #[error("detector option {name} = {value}: {why}")]
    Option {
        /// The option.
        name: &'static str,
        /// Its value.
        value: String,
        /// The range it must be in.
        why: &'static str,
    },
    /// The library returned no detector.
    #[error("libapriltag could not create a detector")]
    Create,
}

/// One tag found in an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// The tag's id in its family.
    pub id: u32,
    /// Bits corrected to decode it.
    pub hamming: u8,
    /// The library's confidence: the mean difference between the decoded cells' intensities
    /// and the threshold. Low values are weak or false detections.
    pub decision_margin: f32,
    /// The black square's corners, pixels `[u, v]` in reachline's convention (the top-left
    /// pixel's centre at 0, 0), in the library's order: bottom-left, bottom-right, top-right,
    /// top-left of the upright tag (counter-clockwise when viewed upright).
    pub corners: [[f64; 2]; 4],
    /// The library's own corners, before [`refine::corners`]; its edge fit puts them about
    /// 0.1 px outside the square.
    pub library_corners: [[f64; 2]; 4],
    /// The tag's centre, pixels.
    pub centre: [f64; 2],
}

/// The library's pixel centres sit at +0.5; reachline's (OpenCV's) at integers.
const CENTRE_OFFSET_PX: f64 = 0.5;

/// A libapriltag detector for one family.
pub struct Detector {
    td: *mut ffi::apriltag_detector_t,
    family: *mut ffi::apriltag_family_t,
    options: DetectorOptions,
}

// The detector is used by one thread at a time (`&mut self`); the library keeps no
// thread-local state.
unsafe impl Send for Detector {}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector").field("options", &self.options).finish_non_exhaustive()
    }
}

impl Detector {
    /// A detector for `family` with `options`.
    pub fn new(family: Family, options: DetectorOptions) -> Result<Self, DetectorError> {
        let bad = |name, value: String, why| Err(DetectorError::Option { name, value, why });
        if !(options.quad_decimate >= 1.0 && options.quad_decimate <= 16.0) {
            return bad("quad_decimate", options.quad_decimate.to_string(), "must be from 1 to 16");
        }
        if !(options.quad_sigma >= 0.0 && options.quad_sigma <= 10.0) {
            return bad("quad_sigma", options.quad_sigma.to_string(), "must be from 0 to 10");
        }
        if !(options.decode_sharpening >= 0.0 && options.decode_sharpening <= 10.0) {
            return bad("decode_sharpening", options.decode_sharpening.to_string(), "must be from 0 to 10");
        }
        if options.max_hamming > 3 {
            return bad("max_hamming", options.max_hamming.to_string(), "must be from 0 to 3");
        }
        if options.threads == 0 {
            return bad("threads", "0".into(), "must be at least 1");
        }
        // SAFETY: plain constructors; each result is checked and owned by `Self`, which frees
        // both in `drop` (the family after the detector that refers to it).
        unsafe {
            let fam = match family {
                Family::Tag36h11 => ffi::tag36h11_create(),
            };
            if fam.is_null() {
                return Err(DetectorError::Create);
            }
            let td = ffi::apriltag_detector_create();
            if td.is_null() {
                ffi::tag36h11_destroy(fam);
                return Err(DetectorError::Create);
            }
            let head = td.cast::<ffi::DetectorHead>();
            (*head).nthreads = c_int::from(options.threads);
            (*head).quad_decimate = options.quad_decimate;
            (*head).quad_sigma = options.quad_sigma;
            (*head).refine_edges = options.refine_edges;
            (*head).decode_sharpening = options.decode_sharpening;
            (*head).debug = false;
            ffi::apriltag_detector_add_family_bits(td, fam, c_int::from(options.max_hamming));
            Ok(Self { td, family: fam, options })
        }
    }

    /// The options it was made with.
    pub fn options(&self) -> DetectorOptions {
        self.options
    }

    /// The family's codes as the installed library has them (to check a table against).
    pub fn library_codes(&self) -> Vec<u64> {
        // SAFETY: `family` is live; `codes` holds `ncodes` values.
        unsafe {
            let f = &*self.family;
            std::slice::from_raw_parts(f.codes, f.ncodes as usize).to_vec()
        }
    }

    /// Every tag of the family in `image`, in the library's order.
    pub fn detect(&mut self, image: &Gray<'_>) -> Vec<Detection> {
        // With no decimation a blur is done in place on the input, so it gets a copy then.
        let blurs_input = self.options.quad_sigma != 0.0 && self.options.quad_decimate <= 1.0;
        let copy;
        let buf: *mut u8 = if blurs_input {
            copy = image.data().to_vec();
            copy.as_ptr().cast_mut()
        } else {
            // Read only: without an in-place blur the library does not write its input.
            image.data().as_ptr().cast_mut()
        };
        let im = ffi::image_u8_t {
            width: image.width() as i32,
            height: image.height() as i32,
            stride: image.stride() as i32,
            buf,
        };
        let mut out = vec![];
        // SAFETY: `im` describes `stride * (height - 1) + width` readable bytes (checked by
        // `Gray::new`), alive for the call; the returned array holds `size` detection pointers,
        // read before the array is destroyed.
        unsafe {
            let dets = ffi::apriltag_detector_detect(self.td, (&raw const im).cast_mut());
            if dets.is_null() {
                return out;
            }
            let n = usize::try_from((*dets).size).unwrap_or(0);
            let ptrs = (*dets).data.cast::<*const ffi::apriltag_detection_t>();
            for k in 0..n {
                let d = &**ptrs.add(k);
                let px = |p: [c_double; 2]| [p[0] - CENTRE_OFFSET_PX, p[1] - CENTRE_OFFSET_PX];
                let library_corners = [px(d.p[0]), px(d.p[1]), px(d.p[2]), px(d.p[3])];
                out.push(Detection {
                    id: u32::try_from(d.id).unwrap_or(u32::MAX),
                    hamming: u8::try_from(d.hamming).unwrap_or(u8::MAX),
                    decision_margin: d.decision_margin,
                    corners: library_corners,
                    library_corners,
                    centre: px(d.c),
                });
            }
            ffi::apriltag_detections_destroy(dets);
        }
        for d in &mut out {
            d.corners = refine::corners(image, &d.library_corners);
        }
        out
    }
}

impl Drop for Detector {
    fn drop(&mut self) {
        // SAFETY: both were created in `new` and are destroyed once, the detector first.
        unsafe {
            ffi::apriltag_detector_destroy(self.td);
            ffi::tag36h11_destroy(self.family);
        }
    }
}

/// The parts of libapriltag 3's `apriltag.h`, `common/image_types.h` and `common/zarray.h`
/// that reachline uses.
#[allow(non_camel_case_types)]
mod ffi {
    use super::*;

    /// Opaque: only its leading fields are touched, through [`DetectorHead`].
    #[repr(C)]
    pub struct apriltag_detector_t {
        _opaque: [u8; 0],
    }

    /// The first fields of `struct apriltag_detector`, in the header's order.
    #[repr(C)]
    pub struct DetectorHead {
        pub nthreads: c_int,
        pub quad_decimate: c_float,
        pub quad_sigma: c_float,
        pub refine_edges: bool,
        pub decode_sharpening: c_double,
        pub debug: bool,
    }

    #[repr(C)]
    pub struct apriltag_family_t {
        pub ncodes: u32,
        pub codes: *const u64,
        pub width_at_border: c_int,
        pub total_width: c_int,
        pub reversed_border: bool,
        pub nbits: u32,
        pub bit_x: *const u32,
        pub bit_y: *const u32,
        pub h: u32,
        pub name: *const c_char,
        pub impl_: *mut c_void,
    }

    #[repr(C)]
    pub struct apriltag_detection_t {
        pub family: *const apriltag_family_t,
        pub id: c_int,
        pub hamming: c_int,
        pub decision_margin: c_float,
        pub homography: *mut c_void,
        pub c: [c_double; 2],
        pub p: [[c_double; 2]; 4],
    }

    #[repr(C)]
    pub struct image_u8_t {
        pub width: i32,
        pub height: i32,
        pub stride: i32,
        pub buf: *mut u8,
    }

    #[repr(C)]
    pub struct zarray_t {
        pub el_sz: usize,
        pub size: c_int,
        pub alloc: c_int,
        pub data: *mut c_char,
    }

    unsafe extern "C" {
        pub fn apriltag_detector_create() -> *mut apriltag_detector_t;
        pub fn apriltag_detector_add_family_bits(
            td: *mut apriltag_detector_t,
            fam: *mut apriltag_family_t,
            bits: c_int,
        );
        pub fn apriltag_detector_destroy(td: *mut apriltag_detector_t);
        pub fn apriltag_detector_detect(td: *mut apriltag_detector_t, im: *mut image_u8_t) -> *mut zarray_t;
        pub fn apriltag_detections_destroy(detections: *mut zarray_t);
        pub fn tag36h11_create() -> *mut apriltag_family_t;
        pub fn tag36h11_destroy(tf: *mut apriltag_family_t);
    }
}

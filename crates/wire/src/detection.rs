//! `Detection` / `Detections`: what the detector found in one frame.

use iceoryx2::prelude::ZeroCopySend;

use crate::error::finite;
use crate::{Header, WireError};

/// One detected object: its pixel, box, score and class.
///
/// Pixels follow OpenCV: centres at integer coordinates, the image spans
/// `[-0.5, width - 0.5)` by `[-0.5, height - 0.5)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline.Detection.v3")]
#[repr(C)]
pub struct Detection {
    /// The pixel to back-project (e.g. the blob's centroid), column, px.
    pub u: f64,
    /// The pixel to back-project, row, px.
    pub v: f64,
    /// The bounding box's smallest column, px.
    pub box_min_u: f64,
    /// The bounding box's smallest row, px.
    pub box_min_v: f64,
    /// The bounding box's largest column, px (>= `box_min_u`).
    pub box_max_u: f64,
    /// The bounding box's largest row, px (>= `box_min_v`).
    pub box_max_v: f64,
    /// Confidence, 0 to 1.
    pub score: f32,
    /// The detector's class id.
    pub class: u16,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u16,
}

impl Detection {
    /// Checks that every coordinate is finite, the box is not inverted and the score is in [0, 1].
    pub fn validate(&self) -> Result<(), WireError> {
        for (field, value) in [
            ("detection.u", self.u),
            ("detection.v", self.v),
            ("detection.box_min_u", self.box_min_u),
            ("detection.box_min_v", self.box_min_v),
            ("detection.box_max_u", self.box_max_u),
            ("detection.box_max_v", self.box_max_v),
        ] {
            finite(field, value)?;
        }
        if self.box_max_u < self.box_min_u || self.box_max_v < self.box_min_v {
            return Err(WireError::OutOfRange {
                field: "detection.box_max_u/v",
                value: (self.box_max_u - self.box_min_u).min(self.box_max_v - self.box_min_v),
                allowed: "box_max >= box_min",
            });
        }
        let score = finite("detection.score", f64::from(self.score))?;
        if !(0.0..=1.0).contains(&score) {
            return Err(WireError::OutOfRange { field: "detection.score", value: score, allowed: "0 to 1" });
        }
        Ok(())
    }
}

/// The detections in one frame (possibly none): the header's `seq` and `capture_ns` are the
/// frame's, its `frame` is the camera's optical frame.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline.Detections.v3")]
#[repr(C)]
pub struct Detections {
    /// The frame's sequence and capture time, the optical frame, the latency trail.
    pub header: Header,
    /// How many of `items` are used, 0 to [`Detections::CAPACITY`].
    pub count: u32,
    /// Zero; keeps the layout free of implicit padding.
    pub reserved: u32,
    /// The detections; entries past `count` are ignored.
    pub items: [Detection; Detections::CAPACITY],
}

impl Detections {
    /// The most detections one message holds.
    pub const CAPACITY: usize = 128;

    /// No detections yet.
    pub fn new(header: Header) -> Detections {
        Detections { header, count: 0, reserved: 0, items: [Detection::default(); Self::CAPACITY] }
    }

    /// Appends a detection; fails when the message is full.
    pub fn push(&mut self, detection: Detection) -> Result<(), WireError> {
        let count = self.count as usize;
        if count >= Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "detections.count",
                count: count as u64 + 1,
                capacity: Self::CAPACITY,
            });
        }
        self.items[count] = detection;
        self.count += 1;
        Ok(())
    }

    /// The used detections (clamped to the capacity: call [`Self::validate`] on a received one).
    pub fn as_slice(&self) -> &[Detection] {
        &self.items[..(self.count as usize).min(Self::CAPACITY)]
    }

    /// Checks the header, the count and every used detection.
    pub fn validate(&self) -> Result<(), WireError> {
        self.header.validate()?;
        if self.count as usize > Self::CAPACITY {
            return Err(WireError::CountBeyondCapacity {
                field: "detections.count",
                count: u64::from(self.count),
                capacity: Self::CAPACITY,
            });
        }
        self.as_slice().iter().try_for_each(Detection::validate)
    }
}

impl Default for Detections {
    fn default() -> Detections {
        Detections::new(Header::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FrameName;

    fn blob() -> Detection {
        Detection {
            u: 380.0,
            v: 210.0,
            box_min_u: 370.0,
            box_min_v: 200.0,
            box_max_u: 390.0,
            box_max_v: 220.0,
            score: 0.9,
            class: 1,
            reserved: 0,
        }
    }

    fn detections() -> Detections {
        Detections::new(Header::new(3, 50, FrameName::new("camera_optical").unwrap()))
    }

    #[test]
    fn fills_up_to_capacity_and_validates() {
        let mut d = detections();
        d.validate().unwrap();
        for _ in 0..Detections::CAPACITY {
            d.push(blob()).unwrap();
        }
        assert!(matches!(d.push(blob()), Err(WireError::CountBeyondCapacity { count: 129, .. })));
        d.validate().unwrap();
        assert_eq!(d.as_slice().len(), 128);
    }

    #[test]
    fn rejects_over_capacity_counts_nan_inverted_boxes_and_bad_scores() {
        let mut d = detections();
        d.count = 129;
        assert!(matches!(d.validate(), Err(WireError::CountBeyondCapacity { count: 129, capacity: 128, .. })));
        assert_eq!(d.as_slice().len(), 128);
        assert!(matches!(
            Detection { u: f64::NAN, ..blob() }.validate(),
            Err(WireError::NonFinite { field: "detection.u", .. })
        ));
        assert!(matches!(Detection { box_max_u: 300.0, ..blob() }.validate(), Err(WireError::OutOfRange { .. })));
        assert!(matches!(Detection { score: 1.5, ..blob() }.validate(), Err(WireError::OutOfRange { .. })));
        assert!(matches!(
            Detection { score: f32::NAN, ..blob() }.validate(),
            Err(WireError::NonFinite { field: "detection.score", .. })
        ));
        let mut one_bad = detections();
        one_bad.push(blob()).unwrap();
        one_bad.push(Detection { v: f64::INFINITY, ..blob() }).unwrap();
        assert!(matches!(one_bad.validate(), Err(WireError::NonFinite { field: "detection.v", .. })));
    }
}

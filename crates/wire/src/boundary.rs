//! The boundaries between stages, each defined once: its name, payload type, user header and
//! queue sizes.
//!
//! A [`Boundary<P, H>`] ties the service name to the types that travel on it, so a port opened
//! from [`FRAMES`] can only carry `[u8]` pixels under an [`ImageHeader`], and one opened from
//! [`VERDICTS`] only [`Target`]s. The untyped [`BoundaryId`] is what a pipeline file names and
//! what the launcher, the recorder and the summary key their counts by; both come from the one
//! table in [`boundaries!`], so a new boundary is one line there.

use core::fmt;
use core::marker::PhantomData;

use crate::{
    Detections, Extrinsic, GroundTruth, ImageHeader, Liveness, Observation, Points, RobotState, Target, TargetPoints,
};

/// The queue sizes of one boundary, the same for every process that opens it (iceoryx2 refuses
/// an opener that asks for more than the creator set up).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples a subscriber queues before the oldest is overwritten (keep the newest).
    pub buffer: usize,
    /// Samples a subscriber may hold at once (backproject holds a few depth frames).
    pub borrowed: usize,
    /// Publishers on the service when the pipeline opens it to outside producers (an external
    /// detector beside the built-in one); a closed boundary allows one ([`CLOSED_PUBLISHERS`]).
    pub publishers: usize,
    /// Subscribers on the service (controllers, a recorder, a Python script).
    pub subscribers: usize,
    /// Samples a late subscriber receives on connecting (the current extrinsic).
    pub history: usize,
}

/// The publishers a boundary allows that the pipeline does not open to outside producers: the
/// stage that produces it.
pub const CLOSED_PUBLISHERS: usize = 1;

impl Qos {
    /// A late frame is worth less than the next: a short queue, a few frames held at once.
    pub const IMAGES: Qos = Qos { buffer: 4, borrowed: 4, publishers: 4, subscribers: 8, history: 0 };
    /// The small messages that must not be lost: a deep queue.
    pub const MESSAGES: Qos = Qos { buffer: 64, borrowed: 4, publishers: 4, subscribers: 8, history: 0 };
    /// The 200 Hz robot state: the deepest queue, so a stage busy with a frame loses no pose.
    pub const STATE: Qos = Qos { buffer: 256, borrowed: 2, publishers: 4, subscribers: 8, history: 0 };
    /// Like [`Qos::MESSAGES`], and a subscriber that connects late still gets the newest one.
    pub const LATEST: Qos = Qos { buffer: 64, borrowed: 4, publishers: 4, subscribers: 8, history: 1 };
}

/// A boundary whose payload is `P` and user header `H`: the only way to open a port on it.
pub struct Boundary<P: ?Sized + 'static, H: 'static = ()> {
    id: BoundaryId,
    types: PhantomData<fn() -> (H, *const P)>,
}

impl<P: ?Sized, H> Boundary<P, H> {
    const fn new(id: BoundaryId) -> Self {
        Boundary { id, types: PhantomData }
    }

    /// Which boundary this is.
    pub const fn id(&self) -> BoundaryId {
        self.id
    }

    /// Its name in service names, pipeline files and reports.
    pub const fn name(&self) -> &'static str {
        self.id.name()
    }

    /// Its queue sizes.
    pub const fn qos(&self) -> Qos {
        self.id.qos()
    }
}

impl<P: ?Sized, H> Clone for Boundary<P, H> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P: ?Sized, H> Copy for Boundary<P, H> {}

impl<P: ?Sized, H> fmt::Debug for Boundary<P, H> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Boundary({})", self.name())
    }
}

impl<P: ?Sized, H> From<Boundary<P, H>> for BoundaryId {
    fn from(b: Boundary<P, H>) -> BoundaryId {
        b.id
    }
}

impl fmt::Display for BoundaryId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Opens a boundary's service by the shape of its payload: images (an [`ImageHeader`] user
/// header) or fixed-size messages (`()`).
macro_rules! held {
    (ImageHeader, $payload:ty, $node:expr, $instance:expr, $name:expr, $qos:expr) => {
        crate::service::open_image_service_raw($node, $instance, $name, $qos).map(crate::service::HeldService::new)
    };
    ((), $payload:ty, $node:expr, $instance:expr, $name:expr, $qos:expr) => {
        crate::service::open_message_service_raw::<$payload>($node, $instance, $name, $qos)
            .map(crate::service::HeldService::new)
    };
}

/// Defines every boundary from one table: `CONST, Variant, "name", payload, header, qos;`.
macro_rules! boundaries {
    ($( $(#[$doc:meta])* $konst:ident, $variant:ident, $name:literal, $payload:ty, $header:tt, $qos:expr; )*) => {
        /// A boundary without its types: what pipeline files name and counts are keyed by.
        /// Ordered as the data flows.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum BoundaryId {
            $( $(#[$doc])* $variant, )*
        }

        impl BoundaryId {
            /// Every boundary, in the order the data flows.
            pub const ALL: &'static [BoundaryId] = &[$(BoundaryId::$variant),*];

            /// Its name in service names, pipeline files and reports.
            pub const fn name(self) -> &'static str {
                match self { $(BoundaryId::$variant => $name),* }
            }

            /// Its queue sizes.
            pub const fn qos(self) -> Qos {
                match self { $(BoundaryId::$variant => $qos),* }
            }

            /// The Rust types of its payload and user header, as written in the table.
            pub const fn types(self) -> (&'static str, &'static str) {
                match self { $(BoundaryId::$variant => (stringify!($payload), stringify!($header))),* }
            }

            /// The boundary named `name`, if there is one.
            pub fn parse(name: &str) -> Option<BoundaryId> {
                BoundaryId::ALL.iter().copied().find(|b| b.name() == name)
            }

            /// Creates the boundary's service of pipeline `instance` allowing at most `publishers`
            /// publishers (or opens it, when it exists and allows as many), and holds it open.
            ///
            /// The launcher does this for every boundary of a pipeline before any stage starts,
            /// so the pipeline file decides who may publish: one publisher (the stage that
            /// produces it) on a closed boundary, more on one it opens to outside producers.
            pub fn hold_service(
                self,
                node: &iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
                instance: &str,
                publishers: usize,
            ) -> Result<crate::service::HeldService, crate::TransportError> {
                match self {
                    $(BoundaryId::$variant => {
                        let qos = Qos { publishers, ..$qos };
                        held!($header, $payload, node, instance, $name, qos)
                    })*
                }
            }
        }

        $( $(#[$doc])* pub const $konst: Boundary<$payload, $header> = Boundary::new(BoundaryId::$variant); )*
    };
}

boundaries! {
    /// Ingest's RGB frames.
    FRAMES, Frames, "frames", [u8], ImageHeader, Qos::IMAGES;
    /// Ingest's depth frames.
    DEPTH, Depth, "depth", [u8], ImageHeader, Qos::IMAGES;
    /// The robot state stream (`X_WB` samples).
    STATE, State, "state", RobotState, (), Qos::STATE;
    /// Refine's extrinsic updates; a late subscriber gets the current one.
    EXTRINSIC, Extrinsic, "extrinsic", Extrinsic, (), Qos::LATEST;
    /// Calibration target observations.
    OBSERVATIONS, Observations, "observations", Observation, (), Qos::MESSAGES;
    /// A calibration target's points found in the frames, one message per frame looked at.
    TARGET_POINTS, TargetPoints, "target_points", TargetPoints, (), Qos::MESSAGES;
    /// The detector's detections, one message per frame.
    DETECTIONS, Detections, "detections", Detections, (), Qos::MESSAGES;
    /// Backproject's points in the body frame, one message per frame.
    POINTS, Points, "points", Points, (), Qos::MESSAGES;
    /// Reach's verdicts: a target of any verdict, one per detection.
    VERDICTS, Verdicts, "verdicts", Target, (), Qos::MESSAGES;
    /// The published, reachable and fresh targets, for controllers.
    TARGETS, Targets, "targets", Target, (), Qos::MESSAGES;
    /// Every verdict the gate decided on, published or rejected, with publish's hop on its
    /// trail and the gate's verdict (`stale` for a reachable one over the latency budget): the
    /// latency of each, for the report.
    GATED, Gated, "gated", Target, (), Qos::MESSAGES;
    /// A synthetic source's ground truth: the true point behind each detection's pixel.
    TRUTH, Truth, "truth", GroundTruth, (), Qos::MESSAGES;
    /// Publish's announcement that the pipeline is alive, at a fixed rate; a late subscriber
    /// gets the newest.
    ALIVE, Alive, "alive", Liveness, (), Qos::LATEST;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_boundary_parses_back_from_its_name_and_names_are_unique() {
        for &b in BoundaryId::ALL {
            assert_eq!(BoundaryId::parse(b.name()), Some(b));
            crate::service::validate_name("boundary", b.name()).unwrap();
        }
        let mut names: Vec<_> = BoundaryId::ALL.iter().map(|b| b.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), BoundaryId::ALL.len());
        assert_eq!(BoundaryId::parse("frame"), None);
    }

    #[test]
    fn typed_constants_carry_their_id_and_the_tables_types() {
        assert_eq!(VERDICTS.id(), BoundaryId::Verdicts);
        assert_eq!(VERDICTS.id().types(), ("Target", "()"));
        assert_eq!(FRAMES.id().types(), ("[u8]", "ImageHeader"));
        assert_eq!(EXTRINSIC.qos().history, 1);
        assert_eq!(STATE.qos().buffer, 256);
    }
}

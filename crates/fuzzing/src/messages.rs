//! Wire messages as a stage finds them in shared memory: any bytes another process wrote.

use core::mem::size_of;

use reachline_wire::{
    Detections, Extrinsic, GroundTruth, Header, ImageHeader, Observation, Points, RobotState, Target,
};

/// Marks the wire message types, which are plain data: integers, floats and byte arrays, with
/// explicit reserved fields instead of padding (`reachline_wire::layout` checks the layouts).
/// Every bit pattern of such a type is a value, which is what lets a stage read one that
/// another process wrote; it is also what makes [`read`] sound.
trait Plain: Copy {}
impl Plain for Header {}
impl Plain for ImageHeader {}
impl Plain for RobotState {}
impl Plain for Extrinsic {}
impl Plain for Observation {}
impl Plain for Detections {}
impl Plain for Points {}
impl Plain for Target {}
impl Plain for GroundTruth {}

/// The message `T` in the first `size_of::<T>()` bytes of `data`, zero-filled when short.
fn read<T: Plain>(data: &[u8]) -> T {
    let mut bytes = vec![0u8; size_of::<T>()];
    let n = data.len().min(bytes.len());
    bytes[..n].copy_from_slice(&data[..n]);
    // SAFETY: `bytes` holds size_of::<T>() initialised bytes, read unaligned, and every bit
    // pattern is a valid `T` (see `Plain`).
    #[allow(unsafe_code)]
    unsafe {
        core::ptr::read_unaligned(bytes.as_ptr().cast::<T>())
    }
}

/// What every stage does with a header it accepted: the trail's per-hop latencies, the frame
/// name as text.
fn use_header(h: &Header) {
    let _ = h.frame.as_str();
    let mut total = 0i64;
    for hop in h.trail.per_hop(h.capture_ns) {
        let _ = hop.stage.name();
        total = total.saturating_add(hop.transit_ns).saturating_add(hop.work_ns);
    }
    let _ = (total, h.trail.last_send_ns());
}

/// The first byte picks the message type, the rest is its memory. A message that validates is
/// then used the way the stage that reads it does; one that does not is refused with a label.
pub fn messages(data: &[u8]) {
    let Some((&kind, body)) = data.split_first() else { return };
    match kind % 9 {
        0 => {
            let m: Header = read(body);
            if m.validate().is_ok() {
                use_header(&m);
            }
        }
        1 => {
            let m: ImageHeader = read(body);
            // The payload length comes from iceoryx2, not from the header.
            let payload = body.get(size_of::<ImageHeader>()..).map_or(0, |rest| rest.len() * 4096);
            if m.validate(payload).is_ok() {
                use_header(&m.header);
                let _ = (m.encoding(), m.payload_len());
            }
        }
        2 => {
            let m: RobotState = read(body);
            if m.validate().is_ok() {
                use_header(&m.header);
                let _ = m.child.as_str();
            }
        }
        3 => {
            let m: Extrinsic = read(body);
            if m.validate().is_ok() {
                use_header(&m.header);
                let _ = (m.source(), m.child.as_str());
            }
        }
        4 => {
            let m: Observation = read(body);
            if m.validate().is_ok() {
                use_header(&m.header);
            }
        }
        5 => {
            let m: Detections = read(body);
            let _ = m.as_slice().len(); // clamped even before validation
            if m.validate().is_ok() {
                use_header(&m.header);
                for d in m.as_slice() {
                    let _ = (d.u.floor() as i64, d.v.floor() as i64, d.score);
                }
            }
        }
        6 => {
            let m: Points = read(body);
            let _ = m.as_slice().len();
            if m.validate().is_ok() {
                use_header(&m.header);
                for p in m.as_slice() {
                    let _ = p.status();
                }
            }
        }
        7 => {
            let m: Target = read(body);
            if m.validate().is_ok() {
                use_header(&m.header);
                let verdict = m.verdict().map(|v| (v.as_str(), v.meaning()));
                let _ = (verdict, m.world_frame.as_str(), m.header.capture_ns.checked_neg());
            }
        }
        _ => {
            let m: GroundTruth = read(body);
            let _ = m.as_slice().len();
            if m.validate().is_ok() {
                use_header(&m.header);
            }
        }
    }
}

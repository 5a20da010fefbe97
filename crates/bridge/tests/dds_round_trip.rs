//! Two participants in one process, over 127.0.0.1 only: 50 `PoseStamped` messages written
//! reliably arrive whole, in order, and decode as they were encoded.
#![cfg(feature = "dds")]

use std::time::{Duration, Instant};

use reachline_bridge::dds::{Network, Participant, Qos};
use reachline_ros2::msg::{Header, Point, Pose, PoseStamped, Quaternion, Time};

/// Bounds a hang (discovery that never happens), not a speed.
const WATCHDOG: Duration = Duration::from_secs(20);
const COUNT: usize = 50;

fn pose(i: usize) -> PoseStamped {
    let f = i as f64;
    PoseStamped {
        header: Header {
            stamp: Time { sec: 1_700_000_000 + i as i32, nanosec: 7 * i as u32 },
            frame_id: format!("base_{i}"),
        },
        pose: Pose {
            position: Point { x: f, y: -0.5 * f, z: 1e-3 },
            orientation: Quaternion { x: 0.0, y: 0.0, z: (f * 0.01).sin(), w: (f * 0.01).cos() },
        },
    }
}

#[test]
fn fifty_poses_arrive_whole_and_in_order() {
    let net = Network { domain_id: 41, loopback_only: true };
    let topic = format!("/reachline_test/round_trip_{}", std::process::id());
    let (a, b) = (Participant::new(&net).unwrap(), Participant::new(&net).unwrap());
    // Deep enough that no sample is overwritten before it is acknowledged.
    let qos = Qos::Reliable { depth: COUNT as i32 };
    let writer = a.writer(&topic, PoseStamped::TYPE, qos).unwrap();
    let reader = b.reader(&topic, PoseStamped::TYPE, qos).unwrap();

    let start = Instant::now();
    // Volatile: only what is written after both ends match is delivered.
    while writer.status().matched < 1 || reader.status().matched < 1 {
        assert!(start.elapsed() < WATCHDOG, "no match: writer {:?}, reader {:?}", writer.status(), reader.status());
        std::thread::sleep(Duration::from_millis(10));
    }
    for i in 0..COUNT {
        writer.write_cdr(&pose(i).encode()).unwrap();
    }

    let mut got = Vec::new();
    while got.len() < COUNT {
        assert!(start.elapsed() < WATCHDOG, "{} of {COUNT} arrived; reader {:?}", got.len(), reader.status());
        match reader.take_cdr().unwrap() {
            Some(cdr) => got.push(PoseStamped::decode(&cdr).unwrap()),
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    let want: Vec<PoseStamped> = (0..COUNT).map(pose).collect();
    assert_eq!(got, want);
    assert_eq!(reader.take_cdr().unwrap(), None, "a 51st sample");
}

#[test]
fn a_header_that_is_not_little_endian_cdr_is_refused() {
    let p = Participant::new(&Network { domain_id: 44, loopback_only: true }).unwrap();
    let w = p
        .writer(&format!("/reachline_test/not_cdr_{}", std::process::id()), PoseStamped::TYPE, Qos::SensorData)
        .unwrap();
    let mut big_endian = pose(0).encode();
    big_endian[1] = 0x00;
    for bad in [&[][..], &[0x00, 0x01, 0x00][..], &big_endian[..]] {
        let err = w.write_cdr(bad).unwrap_err();
        assert!(matches!(err, reachline_bridge::dds::DdsError::NotCdr { .. }), "{err}");
    }
    w.write_cdr(&pose(0).encode()).unwrap();
}

#[test]
fn handles_can_move_to_and_be_shared_by_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Participant>();
    send_sync::<reachline_bridge::dds::Writer>();
    send_sync::<reachline_bridge::dds::Reader>();
}

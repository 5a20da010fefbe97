//! A best-effort writer and a reliable reader of the same topic never match: both ends report
//! the refused reliability, and no sample reaches the reader.
#![cfg(feature = "dds")]

use std::time::{Duration, Instant};

use reachline_bridge::dds::{Network, Participant, Qos};
use reachline_ros2::msg::PoseStamped;

/// Bounds a hang (discovery that never happens), not a speed.
const WATCHDOG: Duration = Duration::from_secs(20);

#[test]
fn best_effort_writer_and_reliable_reader_are_refused_both_ways() {
    let net = Network { domain_id: 43, loopback_only: true };
    let topic = format!("/reachline_test/qos_mismatch_{}", std::process::id());
    let (a, b) = (Participant::new(&net).unwrap(), Participant::new(&net).unwrap());
    let writer = a.writer(&topic, PoseStamped::TYPE, Qos::SensorData).unwrap();
    let reader = b.reader(&topic, PoseStamped::TYPE, Qos::Reliable { depth: 10 }).unwrap();
    let cdr = PoseStamped::default().encode();

    let start = Instant::now();
    let (w, r) = loop {
        writer.write_cdr(&cdr).unwrap(); // samples a wrong match would deliver
        let (w, r) = (writer.status(), reader.status());
        if w.incompatible_qos >= 1 && r.incompatible_qos >= 1 {
            break (w, r);
        }
        assert!(start.elapsed() < WATCHDOG, "no refusal reported: writer {w:?}, reader {r:?}");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(w.incompatible_policy.as_deref(), Some("Reliability"), "{w:?}");
    assert_eq!(r.incompatible_policy.as_deref(), Some("Reliability"), "{r:?}");

    // Keep writing a while after discovery settled: nothing may arrive, nothing may match.
    let settled = Instant::now();
    while settled.elapsed() < Duration::from_millis(500) {
        writer.write_cdr(&cdr).unwrap();
        assert_eq!(reader.take_cdr().unwrap(), None, "a sample crossed a refused match");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!((writer.status().matched, reader.status().matched), (0, 0));
}

//! Frames cross real shared memory between two OS processes.
//!
//! The parent test subscribes; it starts this same test binary again as a child process
//! (`--exact child_publishes_frames --ignored`, told what to do by `REACHLINE_WIRE_CHILD`), which
//! publishes 640x480 RGB8 frames loaned from shared memory and written once. Every wait is an
//! event-service wait bounded by a watchdog; no test asserts speed.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use reachline_wire::service::{self, instance_files, open_event_service_raw, remove_instance_leftovers};
use reachline_wire::{
    Encoding, FrameName, Header, ImageHeader, StageId, create_node, monotonic_ns, open_event_service,
    open_image_service,
};

const CHILD_ENV: &str = "REACHLINE_WIRE_CHILD";
const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;
const FRAMES: u64 = 12;
/// Bounds every wait: a hang fails the test instead of stalling CI.
const WATCHDOG: Duration = Duration::from_secs(60);
/// The parent's acknowledgements travel on this boundary, so the child never outruns the
/// subscriber's buffer.
const ACK: &str = "frames_ack";

/// A name no other run (or parallel test) uses.
fn unique_instance(tag: &str) -> String {
    let nanos = monotonic_ns() % 1_000_000_000_000;
    format!("{tag}-{}-{nanos}", std::process::id())
}

/// The byte the child writes at `index` of frame `seq`.
fn pattern(seq: u64, index: usize) -> u8 {
    ((index as u64 + seq * 7) % 251) as u8
}

/// After every node of `instance` has dropped, only iceoryx2's persistent node counter of the
/// domain remains (`/dev/shm/<prefix><hash>_node.<version>.global_mgmt`); removing it leaves nothing.
fn assert_clean_after_shutdown(instance: &str) {
    let left = instance_files(instance).unwrap();
    let names: Vec<String> = left.iter().map(|p| p.display().to_string()).collect();
    assert!(
        names.len() == 1 && names[0].starts_with("/dev/shm/iox2_rl_") && names[0].ends_with(".global_mgmt"),
        "expected only the node counter to remain, found {names:?}"
    );
    assert_eq!(remove_instance_leftovers(instance).unwrap(), left);
    assert_eq!(instance_files(instance).unwrap(), Vec::<std::path::PathBuf>::new());
}

fn spawn_child(instance: &str) -> Child {
    Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_publishes_frames", "--ignored", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, instance)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .expect("start the child test process")
}

fn wait_for_exit(child: &mut Child, deadline: Instant) -> std::process::ExitStatus {
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > deadline {
            child.kill().ok();
            panic!("watchdog: the child did not exit in {WATCHDOG:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn frames_cross_between_two_processes_zero_copy_and_leave_no_files() {
    let instance = unique_instance("frames");
    let deadline = Instant::now() + WATCHDOG;
    let mut child;
    {
        let node = create_node(&instance, "subscriber").unwrap();
        let frames = open_image_service(&node, &instance, &service::FRAMES).unwrap();
        let subscriber = frames.subscriber_builder().create().unwrap();
        let listener =
            open_event_service(&node, &instance, service::FRAMES).unwrap().listener_builder().create().unwrap();
        let ack_service = open_event_service_raw(&node, &instance, ACK).unwrap();
        let ack = ack_service.notifier_builder().create().unwrap();
        assert!(!instance_files(&instance).unwrap().is_empty(), "a live node keeps files with the instance prefix");

        child = spawn_child(&instance);
        let mut expected_seq = 0;
        while expected_seq < FRAMES {
            let left = deadline.saturating_duration_since(Instant::now());
            assert!(!left.is_zero(), "watchdog: got {expected_seq} of {FRAMES} frames");
            // Event-driven: sleeps until the child notifies (or the watchdog runs out).
            listener.timed_wait(|_| {}, left).unwrap();
            while let Some(sample) = subscriber.receive().unwrap() {
                let recv_ns = monotonic_ns();
                let image = sample.user_header();
                let payload = sample.payload();
                image.validate(payload.len()).unwrap();
                assert_eq!(image.header.seq, expected_seq, "frames arrive in order, none lost");
                assert_eq!((image.width, image.height, image.encoding()), (WIDTH, HEIGHT, Ok(Encoding::Rgb8)));
                assert_eq!(image.header.frame.as_str().unwrap(), "camera_optical");
                if let Some(i) = (0..payload.len()).find(|&i| payload[i] != pattern(expected_seq, i)) {
                    panic!("frame {expected_seq}: byte {i} is {}, expected {}", payload[i], pattern(expected_seq, i));
                }
                // One clock in both processes: capture <= child's recv <= child's send <= our recv.
                let hops = image.header.trail.hops();
                assert_eq!(hops.len(), 1);
                assert_eq!(hops[0].stage, StageId::INGEST);
                assert!(image.header.capture_ns <= hops[0].recv_ns && hops[0].recv_ns <= hops[0].send_ns);
                let transit = recv_ns - hops[0].send_ns;
                // A plausibility bound for "the same clock" (another clock is off by years), not a speed check.
                assert!((0..WATCHDOG.as_nanos() as i64).contains(&transit), "transit {transit} ns");
                let mut trail = image.header.trail;
                trail.push_hop(StageId::DETECT, recv_ns, monotonic_ns()).unwrap();
                trail.validate(image.header.capture_ns).unwrap();
                assert_eq!(trail.per_hop(image.header.capture_ns).nth(1).unwrap().transit_ns, transit);
                drop(sample);
                expected_seq += 1;
                ack.notify().unwrap();
            }
        }
        let status = wait_for_exit(&mut child, deadline);
        assert!(status.success(), "child failed: {status}");
    }
    // Both nodes have dropped: iceoryx2 removed every file of the instance but its node counter.
    assert_clean_after_shutdown(&instance);
}

/// The child half of the tests here; does nothing unless started by one of them.
#[test]
#[ignore = "started as a child process by the other tests in this file"]
fn child_publishes_frames() {
    let Ok(instance) = std::env::var(CHILD_ENV) else { return };
    if let Some(instance) = instance.strip_prefix("crash:") {
        return open_ports_then_hang(instance);
    }
    let deadline = Instant::now() + WATCHDOG;
    let node = create_node(&instance, "ingest").unwrap();
    let frames = open_image_service(&node, &instance, &service::FRAMES).unwrap();
    let len = (WIDTH * HEIGHT * 3) as usize;
    let publisher = frames.publisher_builder().initial_max_slice_len(len).create().unwrap();
    let notifier = open_event_service(&node, &instance, service::FRAMES).unwrap().notifier_builder().create().unwrap();
    let ack = open_event_service_raw(&node, &instance, ACK).unwrap().listener_builder().create().unwrap();
    let camera = FrameName::new("camera_optical").unwrap();
    for seq in 0..FRAMES {
        let capture_ns = monotonic_ns();
        let mut sample = publisher.loan_slice_uninit(len).unwrap();
        // Written once, in place in shared memory: the header, then the pixels.
        *sample.user_header_mut() =
            ImageHeader::packed(Header::new(seq, capture_ns, camera), WIDTH, HEIGHT, Encoding::Rgb8, 0.0);
        let mut sample = sample.write_from_fn(|i| pattern(seq, i));
        let header = &mut sample.user_header_mut().header;
        header.trail.push_hop(StageId::INGEST, capture_ns, monotonic_ns()).unwrap();
        sample.send().unwrap();
        notifier.notify().unwrap();
        // Wait for the parent's acknowledgement, event-driven and bounded.
        let mut acked = 0;
        while acked == 0 {
            let left = deadline.saturating_duration_since(Instant::now());
            assert!(!left.is_zero(), "watchdog: no acknowledgement of frame {seq}");
            acked = ack.timed_wait(|_| {}, left).unwrap();
        }
    }
}

/// The crash test's child: opens a publisher, says so on stdout, and waits to be killed.
fn open_ports_then_hang(instance: &str) {
    let node = create_node(instance, "ingest").unwrap();
    let frames = open_image_service(&node, instance, &service::FRAMES).unwrap();
    let _publisher = frames.publisher_builder().initial_max_slice_len(1024).create().unwrap();
    println!("\nREADY");
    std::thread::sleep(WATCHDOG);
    panic!("watchdog: the crash test did not kill this process");
}

#[test]
fn a_killed_stage_leaves_files_that_remove_instance_leftovers_removes() {
    use std::io::BufRead;
    let instance = unique_instance("crash");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_publishes_frames", "--ignored", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, format!("crash:{instance}"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the child test process");
    // Blocks until the child has its ports (or has died: then the pipe closes).
    let stdout = std::io::BufReader::new(child.stdout.take().unwrap());
    assert!(stdout.lines().map_while(Result::ok).any(|line| line == "READY"), "the child died before its ports opened");
    child.kill().unwrap(); // SIGKILL: no destructor runs, the child's node is left dead.
    child.wait().unwrap();

    let left = instance_files(&instance).unwrap();
    assert!(left.len() > 1, "a killed node leaves its files behind: {left:?}");
    let removed = remove_instance_leftovers(&instance).unwrap();
    assert_eq!(removed, left);
    assert_eq!(instance_files(&instance).unwrap(), Vec::<std::path::PathBuf>::new());
}

#[test]
fn a_subscriber_of_another_layout_version_fails_to_connect() {
    /// What a build of layout version 4 (the next) would call its image header (same size, new meaning).
    #[derive(Debug, Default, Clone, Copy, ZeroCopySend)]
    #[type_name("reachline.ImageHeader.v4")]
    #[repr(C)]
    struct ImageHeaderV4 {
        words: [[u64; 17]; 2],
    }
    assert_eq!(size_of::<ImageHeaderV4>(), size_of::<ImageHeader>());

    let instance = unique_instance("mismatch");
    {
        let node = create_node(&instance, "ingest").unwrap();
        let frames = open_image_service(&node, &instance, &service::FRAMES).unwrap();
        let _publisher = frames.publisher_builder().initial_max_slice_len(16).create().unwrap();

        let other = create_node(&instance, "old_detector").unwrap();
        let name = reachline_wire::service_name(&instance, service::FRAMES).unwrap();
        let err = other
            .service_builder(&name)
            .publish_subscribe::<[u8]>()
            .user_header::<ImageHeaderV4>()
            .open()
            .expect_err("a different header type must not connect");
        assert_eq!(err, PublishSubscribeOpenError::IncompatibleTypes);

        // Through the crate's helper the error names the service and iceoryx2's reason.
        #[derive(Debug, Clone, Copy, ZeroCopySend)]
        #[type_name("reachline.Header.v4")]
        #[repr(C)]
        struct HeaderV4 {
            seq: u64,
        }
        let wrong = reachline_wire::service::open_message_service_raw::<HeaderV4>(
            &other,
            &instance,
            service::FRAMES.name(),
            service::FRAMES.qos(),
        )
        .unwrap_err();
        assert_eq!(wrong.op, format!("open message service reachline/{instance}/frames"));
        assert!(wrong.is_incompatible_types(), "{wrong:?}");
        assert_eq!(wrong.publish_subscribe_open(), Some(PublishSubscribeOpenError::IncompatibleTypes));
    }
    assert_clean_after_shutdown(&instance);
}

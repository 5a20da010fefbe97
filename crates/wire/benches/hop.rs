#![allow(missing_docs)] // criterion_group! generates undocumented items
//! One-way latency of one hop between two processes, event-driven (listener + notifier), for a
//! 64 B and a 1.5 MB `[u8]` payload loaned from shared memory.
//!
//! `cargo bench -p reachline-wire --bench hop`
//!
//! The bench process publishes a ping and sleeps on the pong listener; a second process (this
//! binary again, told by `REACHLINE_WIRE_BENCH_CHILD`) sleeps on the ping listener, stamps its
//! receive time and answers with a `Header` carrying that stamp. The time reported per
//! iteration is the one-way latency `child recv_ns - parent send_ns` on the shared
//! `CLOCK_MONOTONIC`, not the round trip; filling the 1.5 MB payload happens before the send
//! stamp and is not counted. Back to back: the receiver is woken for every message, never paced.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use reachline_wire::service::{
    Qos, open_event_service_raw, open_image_service_raw, open_message_service_raw, remove_instance_leftovers,
};
use reachline_wire::{Encoding, FrameName, Header, ImageHeader, StageId, create_node, monotonic_ns};

const CHILD_ENV: &str = "REACHLINE_WIRE_BENCH_CHILD";
const PING: &str = "ping";
const PONG: &str = "pong";
const READY: u64 = u64::MAX - 1;
const STOP: u64 = u64::MAX;
const WATCHDOG: Duration = Duration::from_secs(30);

/// (name, width, height, encoding): 64 B as 32x1 DEPTH_U16, 1.5 MB as 1000x500 RGB8.
const SIZES: [(&str, u32, u32, Encoding); 2] =
    [("64B", 32, 1, Encoding::DepthU16), ("1.5MB", 1000, 500, Encoding::Rgb8)];

fn wait(listener: &Listener<ipc::Service>, what: &str) {
    let start = Instant::now();
    while listener.timed_wait(|_| {}, WATCHDOG).expect("listener wait") == 0 {
        assert!(start.elapsed() < WATCHDOG, "watchdog: no {what}");
    }
}

fn send_ping(
    publisher: &Publisher<ipc::Service, [u8], ImageHeader>,
    notifier: &Notifier<ipc::Service>,
    seq: u64,
    (width, height, encoding): (u32, u32, Encoding),
) -> i64 {
    let capture_ns = monotonic_ns();
    let image = ImageHeader::packed(
        Header::new(seq, capture_ns, FrameName::new("camera_optical").unwrap()),
        width,
        height,
        encoding,
        1000.0,
    );
    let mut sample = publisher.loan_slice_uninit(image.payload_len()).expect("loan");
    *sample.user_header_mut() = image;
    let mut sample = sample.write_from_fn(|i| i as u8);
    let send_ns = monotonic_ns();
    sample.user_header_mut().header.trail.push_hop(StageId::INGEST, capture_ns, send_ns).unwrap();
    sample.send().expect("send ping");
    notifier.notify().expect("notify ping");
    send_ns
}

/// Waits for the pong of `seq`.
fn recv_pong(subscriber: &Subscriber<ipc::Service, Header, ()>, listener: &Listener<ipc::Service>, seq: u64) -> Header {
    loop {
        while let Some(sample) = subscriber.receive().expect("receive pong") {
            let pong = sample.payload();
            pong.validate().expect("valid pong");
            if pong.seq == seq {
                return *pong;
            }
        }
        wait(listener, "pong");
    }
}

fn one_way(c: &mut Criterion) {
    let mut group = c.benchmark_group("hop_one_way_event_driven");
    group.warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(4));
    for (name, width, height, encoding) in SIZES {
        let instance = format!("bench-{}-{}", std::process::id(), name.replace('.', "_").to_lowercase());
        let mut child: Child;
        {
            let node = create_node(&instance, "bench").unwrap();
            let len = (width * height * encoding.bytes_per_pixel()) as usize;
            let publisher = open_image_service_raw(&node, &instance, PING, Qos::IMAGES)
                .unwrap()
                .publisher_builder()
                .initial_max_slice_len(len)
                .create()
                .unwrap();
            let ping_notifier =
                open_event_service_raw(&node, &instance, PING).unwrap().notifier_builder().create().unwrap();
            let pongs = open_message_service_raw::<Header>(&node, &instance, PONG, Qos::MESSAGES)
                .unwrap()
                .subscriber_builder()
                .create()
                .unwrap();
            let pong_listener =
                open_event_service_raw(&node, &instance, PONG).unwrap().listener_builder().create().unwrap();
            child = Command::new(std::env::current_exe().unwrap())
                .env(CHILD_ENV, &instance)
                .stdin(Stdio::null())
                .spawn()
                .expect("start the echo process");
            recv_pong(&pongs, &pong_listener, READY);

            let mut seq = 0;
            group.bench_function(name, |b| {
                b.iter_custom(|iters| {
                    let mut total_ns = 0;
                    for _ in 0..iters {
                        let send_ns = send_ping(&publisher, &ping_notifier, seq, (width, height, encoding));
                        let pong = recv_pong(&pongs, &pong_listener, seq);
                        total_ns += (pong.trail.hops().last().expect("the echo's hop").recv_ns - send_ns) as u64;
                        seq += 1;
                    }
                    Duration::from_nanos(total_ns)
                })
            });
            // DESIGN.md's yardstick: 3000 messages, median and p99 of the one-way latency.
            let mut one_way_ns: Vec<i64> = (0..3000)
                .map(|_| {
                    let send_ns = send_ping(&publisher, &ping_notifier, seq, (width, height, encoding));
                    let pong = recv_pong(&pongs, &pong_listener, seq);
                    seq += 1;
                    pong.trail.hops().last().expect("the echo's hop").recv_ns - send_ns
                })
                .collect();
            one_way_ns.sort_unstable();
            let us = |q: f64| one_way_ns[((one_way_ns.len() - 1) as f64 * q) as usize] as f64 / 1000.0;
            println!(
                "{name}: one-way over 3000 messages: p50 {:.1} us, p99 {:.1} us, max {:.1} us",
                us(0.5),
                us(0.99),
                us(1.0)
            );
            send_ping(&publisher, &ping_notifier, STOP, (width, height, encoding));
            let status = child.wait().expect("reap the echo process");
            assert!(status.success(), "echo process failed: {status}");
        }
        remove_instance_leftovers(&instance).unwrap();
    }
    group.finish();
}

/// The second process: answers every ping with a `Header` that carries its receive stamp.
fn echo(instance: &str) {
    let node = create_node(instance, "echo").unwrap();
    let pings =
        open_image_service_raw(&node, instance, PING, Qos::IMAGES).unwrap().subscriber_builder().create().unwrap();
    let ping_listener = open_event_service_raw(&node, instance, PING).unwrap().listener_builder().create().unwrap();
    let publisher = open_message_service_raw::<Header>(&node, instance, PONG, Qos::MESSAGES)
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let notifier = open_event_service_raw(&node, instance, PONG).unwrap().notifier_builder().create().unwrap();
    let pong = |header: Header| {
        publisher.loan_uninit().expect("loan pong").write_payload(header).send().expect("send pong");
        notifier.notify().expect("notify pong");
    };
    pong(Header::new(READY, monotonic_ns(), FrameName::new("ready").unwrap()));
    loop {
        wait(&ping_listener, "ping");
        while let Some(sample) = pings.receive().expect("receive ping") {
            let recv_ns = monotonic_ns();
            let image = sample.user_header();
            if image.header.seq == STOP {
                return;
            }
            image.validate(sample.payload().len()).expect("valid ping");
            let mut header = image.header;
            header.trail.push_hop(StageId::EXTERNAL, recv_ns, monotonic_ns()).unwrap();
            pong(header);
        }
    }
}

criterion_group!(benches, one_way);

fn main() {
    if let Ok(instance) = std::env::var(CHILD_ENV) {
        echo(&instance);
        return;
    }
    benches();
    criterion::Criterion::default().configure_from_args().final_summary();
}

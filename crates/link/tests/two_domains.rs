//! Two iceoryx2 domains on one machine, as two hosts would be: each has its own iceoryx2 root
//! directory and file prefix, so neither sees the other's services through shared memory, and
//! each runs a [`LinkThread`] on a zenoh session on 127.0.0.1 with scouting off.
//!
//! - A message and a 640x480 RGB frame under a user header cross from one domain to the other,
//!   byte for byte, and a service the allow-list leaves out is never mirrored.
//! - A link that goes away (its host gone) takes its mirrors with it; the other side keeps
//!   running, and once it is back, the samples cross again without the other side restarting.

use std::time::{Duration, Instant};

use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeBuilder};
use iceoryx2::prelude::{FileName, SemanticString, ZeroCopySend};
use iceoryx2::service::ipc;
use iceoryx2::service::service_name::ServiceName;
use reachline_link::{Endpoints, LinkThread};

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("reachline_link_test::Message")]
struct Message {
    seq: u64,
    values: [f64; 7],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("reachline_link_test::Header")]
struct Header {
    seq: u64,
    width: u32,
    height: u32,
}

const FRAME_BYTES: usize = 640 * 480 * 3;

/// A domain of its own: root and prefix unique to this test process and `name`.
fn domain(name: &str) -> Config {
    let mut config = Config::default();
    let tag = format!("rl_link_{name}_{}_", std::process::id());
    config.global.prefix = FileName::new(tag.as_bytes()).unwrap();
    let root = format!("/tmp/{tag}/");
    config.global.set_root_path(&iceoryx2::prelude::Path::new(root.as_bytes()).unwrap());
    config
}

fn node(config: &Config) -> Node<ipc::Service> {
    NodeBuilder::new().config(config).create::<ipc::Service>().unwrap()
}

fn free_port() -> std::net::SocketAddr {
    std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).unwrap()
}

fn until<T>(what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "{what}: not within 20 s");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn messages_and_frames_cross_two_domains_only_where_allowed_and_the_link_resumes() {
    let (a, b) = (domain("a"), domain("b"));
    let prefix = format!("reachline/link-test/{}", std::process::id());
    let names = ["reachline/t/targets", "reachline/t/frames", "reachline/t/verdicts"];
    let allow = vec![names[0].to_string(), names[1].to_string()];
    let (port_a, port_b) = (free_port(), free_port());
    let side_a = || Endpoints { listen: vec![port_a], connect: vec![port_b] };
    let side_b = Endpoints { listen: vec![port_b], connect: vec![port_a] };
    let link_a = LinkThread::spawn(a.clone(), side_a(), prefix.clone(), allow.clone()).unwrap();
    let _link_b = LinkThread::spawn(b.clone(), side_b, prefix.clone(), allow.clone()).unwrap();

    // Domain A produces all three; domain B consumes what crosses.
    let (node_a, node_b) = (node(&a), node(&b));
    let name = |n: &str| ServiceName::new(n).unwrap();
    let targets_a = node_a.service_builder(&name(names[0])).publish_subscribe::<Message>().open_or_create().unwrap();
    let frames_a = node_a
        .service_builder(&name(names[1]))
        .publish_subscribe::<[u8]>()
        .user_header::<Header>()
        .open_or_create()
        .unwrap();
    let verdicts_a = node_a.service_builder(&name(names[2])).publish_subscribe::<Message>().open_or_create().unwrap();
    let targets_pub = targets_a.publisher_builder().create().unwrap();
    let frames_pub = frames_a.publisher_builder().initial_max_slice_len(FRAME_BYTES).create().unwrap();
    let verdicts_pub = verdicts_a.publisher_builder().create().unwrap();

    // The mirrors appear in B; the left-out service does not.
    let exists = |n: &str| {
        use iceoryx2::service::Service;
        ipc::Service::does_exist(&name(n), &b, iceoryx2::service::messaging_pattern::MessagingPattern::PublishSubscribe)
            .unwrap()
    };
    until("targets and frames mirrored in B", || (exists(names[0]) && exists(names[1])).then_some(()));
    let targets_b = node_b.service_builder(&name(names[0])).publish_subscribe::<Message>().open().unwrap();
    let frames_b =
        node_b.service_builder(&name(names[1])).publish_subscribe::<[u8]>().user_header::<Header>().open().unwrap();
    let targets_sub = targets_b.subscriber_builder().create().unwrap();
    let frames_sub = frames_b.subscriber_builder().create().unwrap();

    let frame: Vec<u8> = (0..FRAME_BYTES).map(|i| (i * 7 % 251) as u8).collect();
    let send = |seq: u64| {
        targets_pub.send_copy(Message { seq, values: [seq as f64; 7] }).unwrap();
        verdicts_pub.send_copy(Message { seq, values: [0.0; 7] }).unwrap();
        let mut s = frames_pub.loan_slice_uninit(FRAME_BYTES).unwrap();
        *s.user_header_mut() = Header { seq, width: 640, height: 480 };
        let s = s.write_from_slice(&frame);
        s.send().unwrap();
    };
    // Until the subscribers' side is bridged end to end, sends may go nowhere: send until one lands.
    let mut seq = 0;
    until("a first target crosses", || {
        seq += 1;
        send(seq);
        std::thread::sleep(Duration::from_millis(20));
        targets_sub.receive().unwrap().map(|_| ())
    });
    while frames_sub.receive().unwrap().is_some() {}
    for k in 1..=5 {
        send(seq + k);
        let m = until("a target", || targets_sub.receive().unwrap());
        assert_eq!(*m.payload(), Message { seq: seq + k, values: [(seq + k) as f64; 7] });
        // A frame sent while the link was still being bridged may land after the drain above.
        let f = until("a frame", || frames_sub.receive().unwrap().filter(|f| f.user_header().seq >= seq + k));
        assert_eq!(*f.user_header(), Header { seq: seq + k, width: 640, height: 480 });
        assert!(f.payload() == &frame[..], "the frame's bytes crossed unchanged");
    }
    assert!(!exists(names[2]), "verdicts are not on the allow-list");

    // A's link goes (its host is gone): B's mirror of A's targets goes with it.
    let before = seq + 5;
    seq = before;
    drop(link_a);
    drop(targets_sub);
    drop(frames_sub);
    drop(targets_b);
    drop(frames_b);
    until("B withdraws the mirrors of a link that is gone", || (!exists(names[0])).then_some(()));

    // A comes back: the services cross again, B never restarted.
    let _link_a = LinkThread::spawn(a.clone(), side_a(), prefix, allow).unwrap();
    until("targets mirrored in B again", || exists(names[0]).then_some(()));
    let targets_b = node_b.service_builder(&name(names[0])).publish_subscribe::<Message>().open().unwrap();
    let targets_sub = targets_b.subscriber_builder().create().unwrap();
    // The publisher's history may cross first (iceoryx2 hands it to the new bridge); a sample
    // sent after the link came back then follows.
    until("a target sent after the link resumed", || {
        seq += 1;
        send(seq);
        std::thread::sleep(Duration::from_millis(20));
        std::iter::from_fn(|| targets_sub.receive().unwrap()).find(|m| m.payload().seq > before).map(|_| ())
    });
}

/// A 1.5 MB frame: 1024x512 RGB.
const BIG_FRAME_BYTES: usize = 1024 * 512 * 3;

/// Warm-up samples, then measured ones, 10 ms apart.
const WARM_UP: usize = 30;
const SAMPLES: usize = 300;

/// p50 and p99 of one-way latencies, us.
fn quantiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    (q(0.5), q(0.99))
}

/// One-way latency of one path: `send(t)` sends a sample stamped `t` (ns on `clock`), `receive`
/// returns the stamp of a sample that arrived. One sample in flight at a time, the receiver
/// polling; the first [`WARM_UP`] are not counted.
fn one_way(clock: Instant, mut send: impl FnMut(u64), mut receive: impl FnMut() -> Option<u64>) -> (f64, f64) {
    let now_ns = || clock.elapsed().as_nanos() as u64;
    let mut lat = Vec::new();
    for i in 0..WARM_UP + SAMPLES {
        send(now_ns());
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(2) {
            if let Some(stamp) = receive() {
                if i >= WARM_UP {
                    lat.push((now_ns() - stamp) as f64 / 1e3);
                }
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(lat.len() > SAMPLES * 9 / 10, "most samples arrived: {} of {SAMPLES}", lat.len());
    quantiles(lat)
}

/// One-way latency of a 64 B message and a 1.5 MB frame: within one iceoryx2 domain, across the
/// link, and over zenoh alone (two sessions on 127.0.0.1, put and subscribe with the carrier's
/// settings), each path and size measured on its own, p50 and p99 over 300 samples 10 ms apart
/// (a record, not a check: run with
/// `cargo test --release -p reachline-link --features zenoh --test two_domains -- --ignored --nocapture`).
#[test]
#[ignore = "a measurement: run it by name"]
fn record_the_hop_latency_within_a_domain_across_the_link_and_over_zenoh_alone() {
    use iceoryx2::service::Service;
    let clock = Instant::now();
    let (a, b) = (domain("la"), domain("lb"));
    let prefix = format!("reachline/link-hop/{}", std::process::id());
    let names = ["reachline/h/small", "reachline/h/frame"];
    let allow: Vec<String> = names.iter().map(|n| n.to_string()).collect();
    let (port_a, port_b) = (free_port(), free_port());
    let _la = LinkThread::spawn(
        a.clone(),
        Endpoints { listen: vec![port_a], connect: vec![port_b] },
        prefix.clone(),
        allow.clone(),
    )
    .unwrap();
    let _lb =
        LinkThread::spawn(b.clone(), Endpoints { listen: vec![port_b], connect: vec![port_a] }, prefix, allow).unwrap();
    let (node_a, node_b) = (node(&a), node(&b));
    let name = |n: &str| ServiceName::new(n).unwrap();
    let small_a = node_a.service_builder(&name(names[0])).publish_subscribe::<Message>().open_or_create().unwrap();
    let frame_a = node_a
        .service_builder(&name(names[1]))
        .publish_subscribe::<[u8]>()
        .user_header::<Header>()
        .open_or_create()
        .unwrap();
    let small_pub = small_a.publisher_builder().create().unwrap();
    let frame_pub = frame_a.publisher_builder().initial_max_slice_len(BIG_FRAME_BYTES).create().unwrap();
    let local_small = small_a.subscriber_builder().create().unwrap();
    let local_frame = frame_a.subscriber_builder().create().unwrap();
    let exists = |n: &str| {
        ipc::Service::does_exist(&name(n), &b, iceoryx2::service::messaging_pattern::MessagingPattern::PublishSubscribe)
            .unwrap()
    };
    until("mirrored", || (exists(names[0]) && exists(names[1])).then_some(()));
    let small_b = node_b.service_builder(&name(names[0])).publish_subscribe::<Message>().open().unwrap();
    let frame_b =
        node_b.service_builder(&name(names[1])).publish_subscribe::<[u8]>().user_header::<Header>().open().unwrap();
    let far_small = small_b.subscriber_builder().create().unwrap();
    let far_frame = frame_b.subscriber_builder().create().unwrap();
    let frame = vec![7u8; BIG_FRAME_BYTES];
    let send_small = |t: u64| small_pub.send_copy(Message { seq: t, values: [0.0; 7] }).map(|_| ()).unwrap();
    let send_frame = |t: u64| {
        let mut s = frame_pub.loan_slice_uninit(BIG_FRAME_BYTES).unwrap();
        *s.user_header_mut() = Header { seq: t, width: 1024, height: 512 };
        s.write_from_slice(&frame).send().unwrap();
    };
    // Until the far side is bridged end to end, sends may go nowhere.
    until("the link carries", || {
        send_small(0);
        std::thread::sleep(Duration::from_millis(20));
        far_small.receive().unwrap().map(|_| ())
    });
    let drain = || {
        while far_small.receive().unwrap().is_some() || far_frame.receive().unwrap().is_some() {}
        while local_small.receive().unwrap().is_some() || local_frame.receive().unwrap().is_some() {}
    };
    let mut rows = Vec::new();
    drain();
    rows.push((
        "iceoryx2, one domain",
        "64 B",
        one_way(clock, send_small, || local_small.receive().unwrap().map(|m| m.payload().seq)),
    ));
    drain();
    rows.push((
        "iceoryx2, one domain",
        "1.5 MB",
        one_way(clock, send_frame, || local_frame.receive().unwrap().map(|m| m.user_header().seq)),
    ));
    drain();
    rows.push((
        "iceoryx2 link over zenoh",
        "64 B",
        one_way(clock, send_small, || far_small.receive().unwrap().map(|m| m.payload().seq)),
    ));
    drain();
    rows.push((
        "iceoryx2 link over zenoh",
        "1.5 MB",
        one_way(clock, send_frame, || far_frame.receive().unwrap().map(|m| m.user_header().seq)),
    ));

    // zenoh alone: two peer sessions on 127.0.0.1, the carrier's publisher settings.
    use zenoh::Wait;
    let (port_c, port_d) = (free_port(), free_port());
    let from = reachline_link::open_session(&Endpoints { listen: vec![port_c], connect: vec![port_d] }).unwrap();
    let to = reachline_link::open_session(&Endpoints { listen: vec![port_d], connect: vec![port_c] }).unwrap();
    let key = format!("reachline/zenoh-hop/{}", std::process::id());
    let (tx, rx) = std::sync::mpsc::channel::<u64>();
    let _sub = to
        .declare_subscriber(key.clone())
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            let _ = tx.send(u64::from_le_bytes(bytes[..8].try_into().unwrap()));
        })
        .wait()
        .unwrap();
    let publisher = from
        .declare_publisher(key)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .express(true)
        .allowed_destination(zenoh::sample::Locality::Remote)
        .wait()
        .unwrap();
    let put = |t: u64, len: usize| {
        let mut bytes = vec![7u8; len];
        bytes[..8].copy_from_slice(&t.to_le_bytes());
        publisher.put(bytes).wait().unwrap();
    };
    until("zenoh carries", || {
        put(0, 64);
        std::thread::sleep(Duration::from_millis(20));
        rx.try_recv().ok().map(|_| ())
    });
    while rx.try_recv().is_ok() {}
    rows.push(("zenoh alone", "64 B", one_way(clock, |t| put(t, 64), || rx.try_recv().ok())));
    while rx.try_recv().is_ok() {}
    rows.push(("zenoh alone", "1.5 MB", one_way(clock, |t| put(t, BIG_FRAME_BYTES), || rx.try_recv().ok())));

    println!("| path | size | p50 | p99 |\n|---|---|---|---|");
    for (path, size, (p50, p99)) in rows {
        println!("| {path} | {size} | {p50:.0} us | {p99:.0} us |");
    }
}

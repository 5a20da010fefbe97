//! The transport floor: one-way latency between two processes for payloads from 64 B to 8 MB,
//! over iceoryx2 zero-copy (event-driven, and busy-polling for reference) and over a Unix
//! domain socket (the copying baseline), measured side by side in one run.
//!
//! `cargo bench -p reachline-wire --bench transport` (`REACHLINE_TRANSPORT_MESSAGES`, default
//! 2000 per cell). Prints a markdown table and writes `target/bench/transport.json`.
//!
//! The bench process sends; a second process (this binary, told by `REACHLINE_TRANSPORT_CHILD`)
//! receives, stamps the time it has the whole payload, and answers with that stamp. One way is
//! `receive stamp - send stamp` on the shared `CLOCK_MONOTONIC`. The sender fills an iceoryx2
//! payload in shared memory before its stamp (a producer writes its data there in place); the
//! socket's copy into the kernel and out again is what the baseline costs, so it is inside.
//! Messages go back to back: the next is sent once the answer to the last has arrived. A fourth
//! column sends event-driven messages 33 ms apart, as a 30 Hz camera does
//! (`REACHLINE_TRANSPORT_PACED`, default 150 per cell): the receiver has gone to sleep, its CPU
//! idle, before each one. That is the floor a pipeline hop at 30 Hz stands on. Its five sizes
//! take turns, a message each, so they are measured over the same 27 s.
//!
//! The iceoryx2 services here are the smallest that work (one publisher, one subscriber, a
//! queue of one): the floor under every hop of the pipeline, whose services are larger.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use reachline_wire::{FrameName, Header, StageId, create_node, monotonic_ns, service};

const CHILD_ENV: &str = "REACHLINE_TRANSPORT_CHILD";
const SIZES: [(&str, usize); 5] =
    [("64 B", 64), ("4 KiB", 4096), ("64 KiB", 65_536), ("1.5 MB", 1_536_000), ("8 MB", 8_388_608)];
const MODES: [&str; 4] =
    ["iceoryx2, event-driven", "iceoryx2, busy-polling", "Unix socket, copied", "iceoryx2, event-driven, 33 ms apart"];
/// The gap between messages of the paced column: a 30 Hz frame period.
const PACE: Duration = Duration::from_micros(33_333);
const STOP: u64 = u64::MAX;
const WATCHDOG: Duration = Duration::from_secs(30);

type Pings = iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], Header>;
type Pongs = iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Header, ()>;

fn services(node: &Node<ipc::Service>, instance: &str) -> (Pings, Pongs) {
    let name = |b: &str| service::service_name_raw(instance, b).unwrap();
    let pings = node
        .service_builder(&name("ping"))
        .publish_subscribe::<[u8]>()
        .user_header::<Header>()
        .max_publishers(1)
        .max_subscribers(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(1)
        .open_or_create()
        .unwrap();
    let pongs = node
        .service_builder(&name("pong"))
        .publish_subscribe::<Header>()
        .max_publishers(1)
        .max_subscribers(1)
        .subscriber_max_buffer_size(1)
        .open_or_create()
        .unwrap();
    (pings, pongs)
}

fn events(
    node: &Node<ipc::Service>,
    instance: &str,
    boundary: &str,
) -> (Notifier<ipc::Service>, Listener<ipc::Service>) {
    let event = reachline_wire::service::open_event_service_raw(node, instance, boundary).unwrap();
    (event.notifier_builder().create().unwrap(), event.listener_builder().create().unwrap())
}

fn header(seq: u64, ns: i64) -> Header {
    Header::new(seq, ns, FrameName::new("bench").unwrap())
}

fn percentile(sorted: &[i64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize] as f64 * 1e-3
}

/// The sender's end of a ping-pong with a receiver process: `len`-byte payloads over iceoryx2,
/// on an instance of its own (so several can run at once).
struct Link {
    instance: String,
    len: usize,
    poll: bool,
    publisher: Publisher<ipc::Service, [u8], Header>,
    subscriber: Subscriber<ipc::Service, Header, ()>,
    ping: Notifier<ipc::Service>,
    pong: Listener<ipc::Service>,
    child: Child,
    _node: Node<ipc::Service>, // last: dropped after the ports
}

impl Link {
    /// Starts the receiver and waits until it has answered a first ping.
    fn new(len: usize, poll: bool, tag: usize) -> Link {
        let instance = format!("bench-transport-{}-{tag}", std::process::id());
        let node = create_node(&instance, "sender").unwrap();
        let (pings, pongs) = services(&node, &instance);
        let publisher = pings.publisher_builder().initial_max_slice_len(len).create().unwrap();
        let subscriber = pongs.subscriber_builder().create().unwrap();
        let (ping, _) = events(&node, &instance, "ping_event");
        let (_, pong) = events(&node, &instance, "pong_event");
        let child = spawn(&format!("{}:{instance}:{len}", if poll { "poll" } else { "event" }));
        let link = Link { instance, len, poll, publisher, subscriber, ping, pong, child, _node: node };
        let start = Instant::now();
        loop {
            link.send(0);
            if let Some(s) = link.subscriber.receive().unwrap()
                && s.payload().seq == 0
            {
                break;
            }
            assert!(start.elapsed() < WATCHDOG, "the receiver never answered");
            std::thread::sleep(Duration::from_millis(5));
        }
        link
    }

    /// Fills a payload in shared memory, stamps it and sends it; returns the stamp.
    fn send(&self, seq: u64) -> i64 {
        let mut sample = self.publisher.loan_slice_uninit(self.len).unwrap().write_from_fn(|i| (i as u64 ^ seq) as u8);
        let ns = monotonic_ns();
        *sample.user_header_mut() = header(seq, ns);
        sample.send().unwrap();
        self.ping.notify().unwrap();
        ns
    }

    /// Message `seq`'s one-way latency, ns: sent, then the receiver's stamp from its answer.
    fn one_way(&self, seq: u64) -> i64 {
        let sent = self.send(seq);
        let start = Instant::now();
        loop {
            if let Some(s) = self.subscriber.receive().unwrap()
                && s.payload().seq == seq
            {
                return s.payload().trail.hops()[0].recv_ns - sent;
            }
            assert!(start.elapsed() < WATCHDOG, "no pong {seq}");
            if self.poll {
                core::hint::spin_loop();
            } else {
                self.pong.timed_wait(|_| {}, Duration::from_millis(100)).unwrap();
            }
        }
    }

    /// Stops the receiver and removes the instance's shared memory.
    fn finish(mut self) {
        self.send(STOP);
        reap(&mut self.child);
        let instance = self.instance.clone();
        drop(self);
        service::remove_instance_leftovers(&instance).unwrap();
    }
}

/// One cell: `n` one-way latencies (ns) of `len`-byte payloads back to back, busy-polling or
/// event-driven, after `n / 10` to warm up.
fn iceoryx2_cell(len: usize, poll: bool, n: usize) -> Vec<i64> {
    let link = Link::new(len, poll, 0);
    let out = (1..=(n + n / 10) as u64).map(|seq| link.one_way(seq)).skip(n / 10).collect();
    link.finish();
    out
}

/// The paced column, every size at once: round after round one event-driven message of each
/// size, each `gap` after the one before (of any size), so that all sizes sample the same
/// seconds of the machine. Measured one size after another, 5 s each, one size's floor once
/// came out at a third of the others' (23 µs against 71–83 µs, in a bench run on 2026-12-18).
fn paced_cells(lens: &[usize], n: usize, gap: Duration) -> Vec<Vec<i64>> {
    let links: Vec<Link> = lens.iter().enumerate().map(|(k, &len)| Link::new(len, false, k)).collect();
    let mut out = vec![Vec::with_capacity(n); links.len()];
    for seq in 1..=(n + n / 10) as u64 {
        for (link, out) in links.iter().zip(&mut out) {
            std::thread::sleep(gap);
            let ns = link.one_way(seq);
            if seq > (n / 10) as u64 {
                out.push(ns);
            }
        }
    }
    links.into_iter().for_each(Link::finish);
    out
}

fn iceoryx2_receiver(instance: &str, len: usize, poll: bool) {
    let node = create_node(instance, "receiver").unwrap();
    let (pings, pongs) = services(&node, instance);
    let subscriber = pings.subscriber_builder().create().unwrap();
    let publisher = pongs.publisher_builder().create().unwrap();
    let (_, ping_listener) = events(&node, instance, "ping_event");
    let (pong_notifier, _) = events(&node, instance, "pong_event");
    loop {
        let Some(sample) = subscriber.receive().unwrap() else {
            if poll {
                core::hint::spin_loop();
            } else {
                ping_listener.timed_wait(|_| {}, Duration::from_millis(100)).unwrap();
            }
            continue;
        };
        let recv = monotonic_ns();
        let mut h = *sample.user_header();
        assert_eq!(sample.payload().len(), len);
        if h.seq == STOP {
            return;
        }
        h.trail.push_hop(StageId::EXTERNAL, recv, recv).unwrap();
        publisher.send_copy(h).unwrap();
        pong_notifier.notify().unwrap();
    }
}

fn socket_path() -> PathBuf {
    std::env::temp_dir().join(format!("reachline-transport-{}.sock", std::process::id()))
}

fn socket_cell(len: usize, n: usize) -> Vec<i64> {
    let path = socket_path();
    let _ = std::fs::remove_file(&path);
    let listener = UnixListener::bind(&path).unwrap();
    let mut child = spawn(&format!("uds:{}:{len}", path.display()));
    let (mut stream, _) = listener.accept().unwrap();
    let mut payload = vec![0u8; len];
    let mut out = Vec::with_capacity(n);
    let mut answer = [0u8; 8];
    for seq in 0..=(n as u64 + n as u64 / 10) {
        for (i, b) in payload.iter_mut().enumerate() {
            *b = (i as u64 ^ seq) as u8;
        }
        let sent = monotonic_ns();
        stream.write_all(&seq.to_le_bytes()).unwrap();
        stream.write_all(&payload).unwrap();
        stream.read_exact(&mut answer).unwrap();
        if seq > n as u64 / 10 {
            out.push(i64::from_le_bytes(answer) - sent);
        }
    }
    stream.write_all(&STOP.to_le_bytes()).unwrap();
    reap(&mut child);
    let _ = std::fs::remove_file(&path);
    out
}

fn socket_receiver(path: &str, len: usize) {
    let mut stream = UnixStream::connect(path).unwrap();
    let mut seq = [0u8; 8];
    let mut payload = vec![0u8; len];
    loop {
        stream.read_exact(&mut seq).unwrap();
        if u64::from_le_bytes(seq) == STOP {
            return;
        }
        stream.read_exact(&mut payload).unwrap();
        let recv = monotonic_ns();
        stream.write_all(&recv.to_le_bytes()).unwrap();
    }
}

fn spawn(what: &str) -> Child {
    Command::new(std::env::current_exe().unwrap()).env(CHILD_ENV, what).stdin(Stdio::null()).spawn().unwrap()
}

fn reap(child: &mut Child) {
    let status = child.wait().unwrap();
    assert!(status.success(), "the receiver failed: {status}");
}

fn main() {
    if let Ok(what) = std::env::var(CHILD_ENV) {
        let mut parts = what.splitn(3, ':');
        let (mode, at, len) = (parts.next().unwrap(), parts.next().unwrap(), parts.next().unwrap());
        let len: usize = len.parse().unwrap();
        match mode {
            "uds" => socket_receiver(at, len),
            "poll" => iceoryx2_receiver(at, len, true),
            _ => iceoryx2_receiver(at, len, false),
        }
        return;
    }
    // `cargo bench` passes `--bench`; this harness takes no options.
    let var = |k: &str, d: usize| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let (n, paced) = (var("REACHLINE_TRANSPORT_MESSAGES", 2000), var("REACHLINE_TRANSPORT_PACED", 150));
    let mut rows = Vec::new();
    println!("one-way latency, {n} messages per cell back to back, {paced} paced (p50 / p99, us)\n");
    println!("| payload | {} | socket / iceoryx2 event-driven (p50) |", MODES.join(" | "));
    println!("|---|---|---|---|---|---|");
    let mut paced_ns = paced_cells(&SIZES.map(|(_, len)| len), paced, PACE).into_iter();
    for (name, len) in SIZES {
        let mut cells = Vec::new();
        for (k, mode) in MODES.iter().enumerate() {
            let mut ns = match k {
                0 => iceoryx2_cell(len, false, n),
                1 => iceoryx2_cell(len, true, n),
                2 => socket_cell(len, n),
                _ => paced_ns.next().unwrap(),
            };
            ns.sort_unstable();
            let (p50, p99) = (percentile(&ns, 0.5), percentile(&ns, 0.99));
            rows.push(format!(
                "{{\"payload_bytes\": {len}, \"transport\": \"{mode}\", \"messages\": {}, \"p50_us\": {p50:.2}, \"p99_us\": {p99:.2}, \"max_us\": {:.2}}}",
                ns.len(),
                percentile(&ns, 1.0)
            ));
            cells.push((p50, p99));
        }
        let cell = |(p50, p99): (f64, f64)| format!("{p50:.1} / {p99:.1}");
        println!(
            "| {name} | {} | {} | {} | {} | {:.1}x |",
            cell(cells[0]),
            cell(cells[1]),
            cell(cells[2]),
            cell(cells[3]),
            cells[2].0 / cells[0].0
        );
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/bench");
    std::fs::create_dir_all(&dir).unwrap();
    let json =
        format!("{{\"bench\": \"transport\", \"unit\": \"us, one way\", \"cells\": [\n  {}\n]}}\n", rows.join(",\n  "));
    std::fs::write(dir.join("transport.json"), json).unwrap();
    println!("\nwritten: target/bench/transport.json");
}

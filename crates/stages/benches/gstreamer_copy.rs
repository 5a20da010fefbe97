#![allow(missing_docs)] // criterion_group! generates undocumented items
//! The gstreamer source's cost per frame from a GStreamer buffer to a sent frame in shared memory,
//! at 640x480 and 1280x720 RGB, beside a plain memcpy of the same bytes (the memory-bandwidth
//! bound, measured in the same run).
//!
//! `cargo bench -p reachline-stages --features gstreamer --bench gstreamer_copy`
//!
//! - `memcpy`: `copy_from_slice` from one `Vec` into another;
//! - `vec_to_shm`: a `Vec` copied into an image loaned from real iceoryx2 shared memory
//!   (`Output::loan_copied`), its header written, and sent;
//! - `gst_buffer_to_shm`: what the source does with each colour sample: a real `gst::Buffer`
//!   mapped readable as a video frame of its caps (`VideoFrameRef`), its plane copied into the
//!   loan once (`CameraOutputs::loan_rows` with packed rows), the header written, and sent;
//! - `memcpy_cold`, `gst_buffer_to_shm_cold`: the same two from a new source frame each time,
//!   taken in turn from 64 MiB of them (twice the last-level cache here), as a camera's frames
//!   arrive: the source is read from memory, not from the cache;
//! - `gst_padded_rows_to_shm` (638x480 and 1278x720, rows padded to 4 bytes): the hot copy from a
//!   buffer whose rows GStreamer pads, so the loan is zeroed and filled row by row.
//!
//! No subscriber is connected, so a send hands the sample straight back to the publisher.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gstreamer as gst;
use gstreamer_video as gst_video;
use reachline_stages::Ports;
use reachline_stages::ports::ImageOutput;
use reachline_wire::service::FRAMES;
use reachline_wire::{Encoding, FrameName, Header, ImageHeader};

const SIZES: [(u32, u32); 2] = [(640, 480), (1280, 720)];

/// The cold source frames, together: more than this machine's last-level cache (32 MiB).
const COLD_BYTES: usize = 64 << 20;

/// A gst buffer holding an RGB frame of `w`x`h` (rows padded as GStreamer pads them), and its layout.
fn gst_frame(w: u32, h: u32) -> (gst::Buffer, gst_video::VideoInfo) {
    let info = gst_video::VideoInfo::builder(gst_video::VideoFormat::Rgb, w, h).build().expect("video info");
    let bytes: Vec<u8> = (0..info.size()).map(|i| (i % 251) as u8).collect();
    (gst::Buffer::from_mut_slice(bytes), info)
}

/// Sends `bytes` as a `w`x`h` RGB frame, copied once into the loan.
fn send_copied(out: &ImageOutput, bytes: &[u8], header: Header, w: u32, h: u32) {
    let mut loan = out.loan_copied(bytes).expect("loan");
    *loan.header_mut() = ImageHeader::packed(header, w, h, Encoding::Rgb8, 0.0);
    loan.send().expect("send");
}

fn buffer_to_shm(c: &mut Criterion) {
    gst::init().expect("GStreamer");
    let instance = format!("bench-gst-copy-{}", std::process::id());
    let ports = Ports::new(&instance, "bench").expect("ports");
    let out = ports.image_output(&FRAMES, 1280 * 720 * 3).expect("image output");
    let header = Header::new(0, 0, FrameName::new("camera_optical").expect("frame name"));

    for (w, h) in SIZES {
        let len = w as usize * h as usize * 3;
        let mut g = c.benchmark_group(format!("gstreamer_copy_{w}x{h}"));
        g.throughput(Throughput::Bytes(len as u64));
        let source: Vec<u8> = (0..len).map(|i| (i % 251) as u8).collect();
        let mut target = vec![0u8; len];
        g.bench_function("memcpy", |b| b.iter(|| black_box(&mut target).copy_from_slice(black_box(&source))));
        g.bench_function("vec_to_shm", |b| b.iter(|| send_copied(&out, black_box(&source), header, w, h)));
        let (buffer, info) = gst_frame(w, h);
        assert_eq!(info.stride()[0] as usize, w as usize * 3, "{w}x{h} rows are packed");
        g.bench_function("gst_buffer_to_shm", |b| {
            b.iter(|| {
                let frame =
                    gst_video::VideoFrameRef::from_buffer_ref_readable(black_box(buffer.as_ref()), &info).expect("map");
                send_copied(&out, frame.plane_data(0).expect("plane"), header, w, h);
            })
        });
        drop((source, buffer));
        let count = COLD_BYTES.div_ceil(len);
        let sources: Vec<Vec<u8>> = (0..count).map(|k| (0..len).map(|i| ((i + k) % 251) as u8).collect()).collect();
        let mut k = 0;
        g.bench_function("memcpy_cold", |b| {
            b.iter(|| {
                k = (k + 1) % count;
                black_box(&mut target).copy_from_slice(black_box(&sources[k]));
            })
        });
        drop(sources);
        let buffers: Vec<gst::Buffer> = (0..count).map(|_| gst_frame(w, h).0).collect();
        g.bench_function("gst_buffer_to_shm_cold", |b| {
            b.iter(|| {
                k = (k + 1) % count;
                let frame = gst_video::VideoFrameRef::from_buffer_ref_readable(black_box(buffers[k].as_ref()), &info)
                    .expect("map");
                send_copied(&out, frame.plane_data(0).expect("plane"), header, w, h);
            })
        });
        g.finish();
    }

    // Rows GStreamer pads: 2 px narrower, so each row is 6 B short of a multiple of 4 and padded by 2.
    for (w, h) in SIZES.map(|(w, h)| (w - 2, h)) {
        let row = w as usize * 3;
        let mut g = c.benchmark_group(format!("gstreamer_copy_{w}x{h}"));
        g.throughput(Throughput::Bytes((row * h as usize) as u64));
        let (buffer, info) = gst_frame(w, h);
        let stride = info.stride()[0] as usize;
        assert!(stride > row, "{w}x{h} rows are padded");
        g.bench_function("gst_padded_rows_to_shm", |b| {
            b.iter(|| {
                let frame =
                    gst_video::VideoFrameRef::from_buffer_ref_readable(black_box(buffer.as_ref()), &info).expect("map");
                let bytes = frame.plane_data(0).expect("plane");
                let mut loan = out.loan_zeroed(row * h as usize).expect("loan");
                for (to, from) in loan.payload_mut().chunks_exact_mut(row).zip(bytes.chunks(stride)) {
                    to.copy_from_slice(&from[..row]);
                }
                *loan.header_mut() = ImageHeader::packed(header, w, h, Encoding::Rgb8, 0.0);
                loan.send().expect("send");
            })
        });
        g.finish();
    }
    drop((out, ports));
    let _ = reachline_wire::service::remove_instance_leftovers(&instance);
}

criterion_group!(benches, buffer_to_shm);
criterion_main!(benches);

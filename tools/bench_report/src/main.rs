//! `reachline-bench-report RESULTS DOC`: the generated results of `docs/performance.md`.
//!
//! `tools/bench` runs the benchmarks, copies what they wrote (`target/bench/transport.json`,
//! `target/bench/pipeline.json`, criterion's `estimates.json` of the component benches) into
//! RESULTS (`tools/bench_report/results/`, committed, so every figure in the docs can be traced
//! to its raw numbers) and runs this with DOC `docs/performance.md`. It writes
//! RESULTS/performance.md and the plots beside it, and replaces DOC between `<!-- bench:begin -->`
//! and `<!-- bench:end -->` with the same text, its plot links made relative to DOC's folder.
//! Medians and ratios come from one run of the harness on one machine, which it names.

mod plots;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::Value;

const BEGIN: &str = "<!-- bench:begin -->";
const END: &str = "<!-- bench:end -->";

fn read(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn us(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x >= 100.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}

/// The median of the finite values; of an even count, the mean of the middle two (with two
/// rounds, taking the lower one would quote the better round as "the median").
/// Each round's p99 change from variant `a` to `b`, %: the two run minutes apart within a
/// round, so a slow minute of the machine tends to fall on both, where pooling lets it weigh on one.
fn round_changes(a: &Value, b: &Value) -> Vec<f64> {
    let runs = |e: &Value| e["runs"].as_array().cloned().unwrap_or_default();
    runs(a)
        .iter()
        .zip(&runs(b))
        .map(|(x, y)| change_pct(num(&x["pipeline_us"]["p99"]), num(&y["pipeline_us"]["p99"])))
        .collect()
}

fn change_pct(from: f64, to: f64) -> f64 {
    to / from * 100.0 - 100.0
}

/// "+5 % (rounds: +9, −3, …)": the median of [`round_changes`] and the rounds' own.
fn paired(changes: &[f64]) -> (f64, String) {
    let m = median(changes.to_vec());
    let list: Vec<String> = changes.iter().map(|c| format!("{c:+.0}")).collect();
    (m, format!("{m:+.0} % (rounds: {})", list.join(", ")))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// A figure over an e2e entry's rounds: median, smallest, largest.
fn over_runs(entry: &Value, f: impl Fn(&Value) -> f64) -> (f64, f64, f64) {
    let v: Vec<f64> = entry["runs"].as_array().into_iter().flatten().map(f).filter(|x| x.is_finite()).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (median(v), lo, hi)
}

/// The pipeline's `q` (`p50`, `p99`) of an e2e entry, pooled over its rounds' targets; in results
/// from before the bench pooled, the median of the rounds' own.
fn pooled(e: &Value, q: &str) -> f64 {
    e["pooled"]["pipeline_us"][q].as_f64().unwrap_or_else(|| over_runs(e, |r| num(&r["pipeline_us"][q])).0)
}

/// The pooled pipeline p99's 95 % rank interval (the pooled value itself when there is none).
fn pooled_p99_interval(e: &Value) -> (f64, f64) {
    let i = &e["pooled"]["pipeline_us"]["p99_interval"];
    match (i[0].as_f64(), i[1].as_f64()) {
        (Some(lo), Some(hi)) => (lo, hi),
        _ => (pooled(e, "p99"), pooled(e, "p99")),
    }
}

/// A hop's p99, pooled over the rounds (or the median of the rounds' own).
fn pooled_hop_p99(e: &Value, stage: &str) -> f64 {
    e["pooled"]["hops"][stage]["p99"].as_f64().unwrap_or_else(|| over_runs(e, |r| num(&r["hops"][stage]["p99"])).0)
}

/// The pooled `q` with the rounds' own smallest and largest in brackets.
fn pooled_with_rounds(e: &Value, q: &str) -> String {
    let (_, lo, hi) = over_runs(e, |r| num(&r["pipeline_us"][q]));
    let p = pooled(e, q);
    if lo < hi { format!("{} [{}, {}]", us(p), us(lo), us(hi)) } else { us(p) }
}

/// `b / a - 1` and its interval from the two values' intervals, as per cent.
fn change((a, a_lo, a_hi): (f64, f64, f64), (b, b_lo, b_hi): (f64, f64, f64)) -> (f64, f64, f64) {
    ((b / a - 1.0) * 100.0, (b_lo / a_hi - 1.0) * 100.0, (b_hi / a_lo - 1.0) * 100.0)
}

/// Whether a change (per cent, with its interval) is within `limit` (per cent, either way when
/// `both_ways`); "undecided" when the point and the interval disagree.
fn verdict((c, lo, hi): (f64, f64, f64), limit: f64, both_ways: bool) -> &'static str {
    let within = |x: f64| x <= limit && (!both_ways || x >= -limit);
    match (within(c), within(lo) && within(hi)) {
        (true, true) => "yes",
        (false, _) if within(lo) || within(hi) || (both_ways && lo < -limit && hi > limit) => {
            "no (the interval reaches within it)"
        }
        (false, _) => "no",
        (true, false) => "yes (the interval reaches past it)",
    }
}

/// Criterion's median estimate of `group/id`, ns.
fn criterion(dir: &Path, group: &str, id: &str) -> Option<f64> {
    let v = read(&dir.join(group).join(id).join("estimates.json")).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// The transport floor for a payload of `bytes`: the p50 of the smallest measured payload that
/// holds it, in `column` (the transport's name in transport.json).
fn floor(transport: &Value, column: &str, bytes: f64) -> f64 {
    floor_at(transport, column, bytes, "p50_us")
}

/// [`floor`] at the quantile `key` of transport.json (`p50_us`, `p99_us`).
fn floor_at(transport: &Value, column: &str, bytes: f64, key: &str) -> f64 {
    let mut cells: Vec<(f64, f64)> = transport["cells"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|c| c["transport"] == column)
        .map(|c| (num(&c["payload_bytes"]), num(&c[key])))
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    cells.iter().find(|(b, _)| *b >= bytes).or(cells.last()).map_or(f64::NAN, |c| c.1)
}

const EVENT: &str = "iceoryx2, event-driven";
const PACED: &str = "iceoryx2, event-driven, 33 ms apart";
const HOPS: [&str; 4] = ["detect", "backproject", "reach", "publish"];

/// Each hop's message size, bytes: an RGB frame into detect, then detections, points, verdicts.
fn hop_bytes(w: f64, h: f64) -> [f64; 4] {
    [w * h * 3.0, 7424.0, 14656.0, 504.0]
}

/// The generated section, its plot links prefixed with `plots` (the results folder as seen from
/// the file the section goes into, ending in `/`, or empty beside the plots).
fn section(results: &Path, transport: &Value, pipeline: &Value, plots: &str) -> Result<String> {
    let crit = results.join("criterion");
    let mut md = String::new();
    let m = &pipeline["machine"];
    writeln!(
        md,
        "Generated by `tools/bench` on {} from the results in `tools/bench_report/results/`: {} ({} CPUs), {} GiB, Linux {}. \
         Whole-process figures are runs of the real binaries ({} frames per run, {} interleaved rounds of the end-to-end \
         matrix: pipeline percentiles pooled over all the rounds' targets, with the rounds' own [min, max] in brackets; \
         other figures the median over the rounds); micro figures are criterion medians. Compare ratios within this \
         run, not absolute times across machines.\n",
        m["date"].as_str().unwrap_or("?"),
        m["cpu"].as_str().unwrap_or("?"),
        m["cpus"],
        m["memory_gib"],
        m["kernel"].as_str().unwrap_or("?"),
        pipeline["frames_per_run"],
        pipeline["rounds"],
    )?;

    // The transport floor.
    writeln!(
        md,
        "**Transport floor**, one way between two processes, p50 / p99 µs (`cargo bench -p reachline-wire --bench transport`):\n"
    )?;
    let columns = [EVENT, "iceoryx2, busy-polling", "Unix socket, copied", PACED];
    writeln!(md, "| payload | {} | socket / iceoryx2 event-driven |", columns.join(" | "))?;
    writeln!(md, "|---|---|---|---|---|---|")?;
    let mut sizes: Vec<f64> =
        transport["cells"].as_array().into_iter().flatten().map(|c| num(&c["payload_bytes"])).collect();
    sizes.sort_by(f64::total_cmp);
    sizes.dedup();
    for size in &sizes {
        let cell = |col: &str| {
            transport["cells"]
                .as_array()
                .into_iter()
                .flatten()
                .find(|c| c["transport"] == col && num(&c["payload_bytes"]) == *size)
        };
        let text = |col: &str| {
            cell(col).map_or("-".into(), |c| format!("{} / {}", us(num(&c["p50_us"])), us(num(&c["p99_us"]))))
        };
        let ratio = cell("Unix socket, copied")
            .zip(cell(EVENT))
            .map_or(f64::NAN, |(s, e)| num(&s["p50_us"]) / num(&e["p50_us"]));
        let name = if *size >= 1e6 {
            format!("{:.1} MB", size / 1e6)
        } else if *size >= 1024.0 {
            format!("{:.0} KiB", size / 1024.0)
        } else {
            format!("{size:.0} B")
        };
        writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {ratio:.1}x |",
            text(columns[0]),
            text(columns[1]),
            text(columns[2]),
            text(columns[3])
        )?;
    }

    // End to end.
    let e2e: Vec<&Value> = pipeline["e2e"].as_array().into_iter().flatten().collect();
    writeln!(
        md,
        "\n**End to end** (`cargo bench --bench pipeline`): ingest's send to publish's send, µs (without the camera's own latency); hops p50, µs; CPU per frame of the six stages after ingest, µs (their main threads' CPU time from READY on, divided by the frames):\n"
    )?;
    writeln!(
        md,
        "| frame | rate | recording | detector | frames processed | pipeline p50 | pipeline p99 | into detect | into backproject | into reach | into publish | sum of hops / sum of floors | CPU per frame |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|")?;
    for e in &e2e {
        let s = &e["setup"];
        let (w, h) = (num(&s["width"]), num(&s["height"]));
        let rate = num(&s["rate_hz"]);
        let column = if rate <= 30.0 { PACED } else { EVENT };
        let floors: f64 = hop_bytes(w, h).iter().map(|b| floor(transport, column, *b)).sum();
        let hop = |st: &str| over_runs(e, |r| num(&r["hops"][st]["p50"]));
        let sum_hops: f64 = HOPS.iter().map(|st| hop(st).0).sum();
        writeln!(
            md,
            "| {w}x{h} | {rate:.0} Hz | {} | {} | {:.0} of {:.0} | {} | {} | {} | {} | {} | {} | {:.1}x | {} |",
            if s["recording"] == true { "on" } else { "off" },
            if s["stride_2_detector"] == true { "stride 2" } else { "320 across" },
            over_runs(e, |r| num(&r["processed"])).0,
            over_runs(e, |r| num(&r["frames"])).0,
            pooled_with_rounds(e, "p50"),
            pooled_with_rounds(e, "p99"),
            us(hop("detect").0),
            us(hop("backproject").0),
            us(hop("reach").0),
            us(hop("publish").0),
            sum_hops / floors,
            us(over_runs(e, |r| num(&r["cpu_us_per_frame"]["pipeline"])).0),
        )?;
    }
    writeln!(
        md,
        "\nThe floors summed are the transport bench's event-driven p50 for each hop's message size (an RGB frame, detections, points, a verdict): 33 ms apart for the 30 Hz rows, back to back for the faster ones.\n"
    )?;
    if e2e.iter().any(|e| e["pooled"]["pipeline_us"]["tail"].is_array()) {
        writeln!(
            md,
            "The tail at 30 Hz, every round's targets pooled: for each latency, the share of targets slower (log scale). Where the lines of the three frame sizes lie together, the p99 does not depend on the size:\n\n![latency tail]({plots}tail.png)\n"
        )?;
    }

    // Where the hop time goes.
    // The shipped detector (320 across), or with `stride_2` the one at a fixed stride 2.
    let at_with = |w: f64, rate: f64, rec: bool, stride_2: bool| {
        e2e.iter().copied().find(|e| {
            num(&e["setup"]["width"]) == w
                && (num(&e["setup"]["rate_hz"]) - rate).abs() < 0.5
                && (e["setup"]["recording"] == true) == rec
                && (e["setup"]["stride_2_detector"] == true) == stride_2
        })
    };
    let at = |w: f64, rate: f64, rec: bool| at_with(w, rate, rec, false);
    if let Some(e) = at(640.0, 30.0, false) {
        writeln!(
            md,
            "**Where a hop's time goes**, 640x480 at 30 Hz, p50 µs. Each stage records on the trail when its wait set woke it; the hop splits into the time until then (the notification and the scheduler) and after (the wait set's dispatch, other inputs drained first):\n"
        )?;
        writeln!(
            md,
            "| hop | total | until the stage woke | after waking | stage's work | floor, 33 ms apart | floor, back to back | total / floor 33 ms apart |"
        )?;
        writeln!(md, "|---|---|---|---|---|---|---|---|")?;
        for (st, bytes) in HOPS.iter().zip(hop_bytes(640.0, 480.0)) {
            let f = |k: &str| over_runs(e, |r| num(&r["hops"][*st][k])).0;
            let paced = floor(transport, PACED, bytes);
            writeln!(
                md,
                "| into {st} | {} | {} | {} | {} | {} | {} | {:.1}x |",
                us(f("p50")),
                us(f("wake_p50")),
                us(f("after_wake_p50")),
                us(f("work_p50")),
                us(paced),
                us(floor(transport, EVENT, bytes)),
                f("p50") / paced
            )?;
        }
        writeln!(md, "\n![per hop]({plots}hops.png)\n")?;
    }

    // Maximum rate.
    writeln!(
        md,
        "**Maximum sustainable rate** without the recorder: the fastest replay at which every frame was processed, no stage's queue lost or skipped a message and no target went stale (doubling from 30 Hz, then three bisections; a rate that fell behind is run once more and counts only if it falls behind again; the replay tops out at 1000 Hz):\n"
    )?;
    writeln!(md, "| frame | max rate | rates tried (sustained ✓ / fell behind ✗) | CPU per frame at the max, µs |")?;
    writeln!(md, "|---|---|---|---|")?;
    for (w, h) in [(320, 240), (640, 480), (1280, 720)] {
        let r = &pipeline[format!("max_rate_{w}x{h}")];
        let tried: Vec<String> = r["tried"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|t| format!("{:.0} {}", num(&t["rate_hz"]), if t["sustained"] == true { "✓" } else { "✗" }))
            .collect();
        let best = r["tried"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|t| num(&t["rate_hz"]) == num(&r["rate_hz"]) && t["sustained"] == true);
        let cpu = best.map_or(f64::NAN, |t| num(&t["figures"]["cpu_us_per_frame"]["pipeline"]));
        writeln!(md, "| {w}x{h} | {:.0} Hz | {} | {} |", num(&r["rate_hz"]), tried.join(", "), us(cpu))?;
    }

    // Scaling.
    writeln!(
        md,
        "\n**Detections per frame**: a parked camera over a grid of 1 to 100 balls, 640x480 at 30 Hz, no recorder; p50 µs, CPU per frame µs. The balls lie outside the arm's reach, so publish sends no target and the figure end to end is ingest's send to reach's verdicts (the hops and work of detect, backproject and reach, p50s summed):\n"
    )?;
    writeln!(
        md,
        "| balls | detections per frame | ingest to verdicts | detect work | backproject work | reach work | CPU per frame |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|")?;
    for d in pipeline["detections"].as_array().into_iter().flatten() {
        let f = &d["figures"];
        let work = |st: &str| us(num(&f["hops"][st]["work_p50"]));
        let through: f64 = ["detect", "backproject", "reach"]
            .iter()
            .map(|st| num(&f["hops"][*st]["p50"]) + num(&f["hops"][*st]["work_p50"]))
            .sum();
        writeln!(
            md,
            "| {} | {:.1} | {} | {} | {} | {} | {} |",
            d["balls"],
            num(&f["detections"]) / num(&f["processed"]).max(1.0),
            us(through),
            work("detect"),
            work("backproject"),
            work("reach"),
            us(num(&f["cpu_us_per_frame"]["pipeline"])),
        )?;
    }
    writeln!(
        md,
        "\n**Subscribers on the target service**: 1 to 8 `reachline targets` processes, 640x480 at 30 Hz, no recorder; µs:\n"
    )?;
    writeln!(
        md,
        "| subscribers | targets | received by each | publish's send to a subscriber's receive, p50 / p99 (median over subscribers) | pipeline p50 | pipeline p99 | publish work p50 | CPU per frame: stages / all subscribers |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for s in pipeline["subscribers"].as_array().into_iter().flatten() {
        let f = &s["figures"];
        let subs: Vec<&Value> = f["subscribers"].as_array().into_iter().flatten().collect();
        let received: Vec<String> = subs.iter().map(|c| c["received"].to_string()).collect();
        let p50 = median(subs.iter().map(|c| num(&c["p50"])).collect());
        let p99 = median(subs.iter().map(|c| num(&c["p99"])).collect());
        let sub_cpu: f64 = subs.iter().map(|c| num(&c["cpu_us_per_frame"])).sum();
        writeln!(
            md,
            "| {} | {} | {} | {} / {} | {} | {} | {} | {} / {} |",
            s["subscribers"],
            f["targets"],
            received.join(", "),
            us(p50),
            us(p99),
            us(num(&f["pipeline_us"]["p50"])),
            us(num(&f["pipeline_us"]["p99"])),
            us(num(&f["hops"]["publish"]["work_p50"])),
            us(num(&f["cpu_us_per_frame"]["pipeline"])),
            us(sub_cpu)
        )?;
    }
    writeln!(md, "\n![scaling]({plots}scaling.png)\n")?;

    // Components.
    writeln!(md, "**Components** (criterion medians):\n")?;
    writeln!(md, "| component | median | against |")?;
    writeln!(md, "|---|---|---|")?;
    let copy = criterion(&crit, "unproject_image_640x480", "memcpy_cloud_bytes");
    for (id, what) in [
        ("u16_tum_scale", "640x480 u16 depth → organised cloud"),
        ("f32_metres", "640x480 f32 depth → organised cloud"),
    ] {
        if let Some(t) = criterion(&crit, "unproject_image_640x480", id) {
            let against = copy
                .map_or("-".into(), |c| format!("{:.1}x a memcpy of the cloud's 3.7 MB ({} µs)", t / c, us(c * 1e-3)));
            writeln!(md, "| {what} | {} µs | {against} |", us(t * 1e-3))?;
        }
    }
    for pairs in ["10", "30", "60", "120", "240"] {
        if let Some(t) = criterion(&crit, "calibrate_default_by_pairs", pairs) {
            writeln!(md, "| hand-eye calibration, default method, {pairs} pairs | {:.2} ms | |", t * 1e-6)?;
        }
    }
    for (group, id, what) in [
        ("primitive_workspace", "mixed_points", "reachability, primitive workspace, 4096 mixed points"),
        (
            "mesh_envelope_5120_triangles",
            "mixed_points",
            "reachability, 5120-triangle mesh envelope, 4096 mixed points",
        ),
    ] {
        if let Some(t) = criterion(&crit, group, id) {
            writeln!(md, "| {what} | {} µs | {:.2} M queries/s |", us(t * 1e-3), 4096.0 / (t * 1e-9) * 1e-6)?;
        }
    }

    let aims_composed = composition(&mut md, transport, pipeline)?;

    // The aims.
    writeln!(md, "\n**The aims, measured in this run:**\n")?;
    writeln!(md, "| aim | measured | met |")?;
    writeln!(md, "|---|---|---|")?;
    let yes = |ok: bool| if ok { "yes" } else { "no" };
    md += &aims_composed;
    if let Some(e) = at(640.0, 30.0, false) {
        let ratios: Vec<f64> = HOPS
            .iter()
            .zip(hop_bytes(640.0, 480.0))
            .map(|(st, b)| over_runs(e, |r| num(&r["hops"][*st]["p50"])).0 / floor(transport, PACED, b))
            .collect();
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        let list: Vec<String> = ratios.iter().map(|r| format!("{r:.1}x")).collect();
        writeln!(
            md,
            "| per-hop cost under 2x the event-driven floor (640x480, 30 Hz, floor 33 ms apart) | {} (detect, backproject, reach, publish) | {} |",
            list.join(", "),
            yes(worst < 2.0)
        )?;
    }
    // From 320x240 to 1280x720 at 30 Hz: the pooled p99's growth against the 20 % aim, with its
    // interval from the two p99s' rank intervals, and detect's work p50 beside it.
    let work = |e: &Value| over_runs(e, |r| num(&r["hops"]["detect"]["work_p50"])).0;
    let p99 = |e: &Value| {
        let (lo, hi) = pooled_p99_interval(e);
        (pooled(e, "p99"), lo, hi)
    };
    let growth_row = |aim: &str, (a, b): (&Value, &Value)| {
        let c = change(p99(a), p99(b));
        format!(
            "| {aim} | {} → {} µs ({:+.0} %; 95 % interval {:+.0} to {:+.0} %); detect's work {} → {} µs | {} |",
            us(p99(a).0),
            us(p99(b).0),
            c.0,
            c.1,
            c.2,
            us(work(a)),
            us(work(b)),
            verdict(c, 20.0, true)
        )
    };
    if let (Some(a), Some(b)) = (at(320.0, 30.0, false), at(1280.0, 30.0, false)) {
        let aim = "end-to-end p99 within 20 % from 320x240 to 1280x720 (30 Hz; pooled over the rounds)";
        writeln!(md, "{}", growth_row(aim, (a, b)))?;
        let (m, text) = paired(&round_changes(a, b));
        writeln!(
            md,
            "| (the same paired by round: the median of each round's p99 change) | {text} | {} |",
            yes(m.abs() <= 20.0)
        )?;
        // What of it is the graph and what the detector: the hops' pooled p99s summed.
        let hops99 = |e: &Value| HOPS.iter().map(|st| pooled_hop_p99(e, st)).sum::<f64>();
        let c = hops99(b) / hops99(a) * 100.0 - 100.0;
        writeln!(
            md,
            "| (the same for the four hops alone, their pooled p99s summed) | {} → {} µs ({c:+.0} %) | {} |",
            us(hops99(a)),
            us(hops99(b)),
            verdict((c, c, c), 20.0, true)
        )?;
    }
    if let (Some(a), Some(b)) = (at_with(320.0, 30.0, false, true), at_with(1280.0, 30.0, false, true)) {
        let aim = "(for reference: the detector at a fixed stride 2, its work growing with the pixels)";
        writeln!(md, "{}", growth_row(aim, (a, b)))?;
    }
    if let (Some(t), Some(c)) = (criterion(&crit, "unproject_image_640x480", "u16_tum_scale"), copy) {
        writeln!(md, "| whole-image back-projection within 2x of memcpy | {:.1}x | {} |", t / c, yes(t / c <= 2.0))?;
    }
    // Recording, at every size at 30 Hz: the pooled p99 with the recorder against without.
    let mut parts = Vec::new();
    let mut verdicts = Vec::new();
    for w in [320.0, 640.0, 1280.0] {
        if let (Some(off), Some(on)) = (at(w, 30.0, false), at(w, 30.0, true)) {
            let c = change(p99(off), p99(on));
            let v = verdict(c, 10.0, false);
            parts.push(format!(
                "{w}: {} → {} µs ({:+.0} %; 95 % interval {:+.0} to {:+.0} %): {v}",
                us(p99(off).0),
                us(p99(on).0),
                c.0,
                c.1,
                c.2
            ));
            verdicts.push(v);
        }
    }
    if !parts.is_empty() {
        let all = if verdicts.iter().all(|v| v.starts_with("yes")) { "yes" } else { "no" };
        writeln!(
            md,
            "| recording costs under 10 % of end-to-end p99 (30 Hz, by frame width; pooled over the rounds) | {} | {all} |",
            parts.join("; "),
        )?;
        let mut texts = Vec::new();
        let mut ok = true;
        for w in [320.0, 640.0, 1280.0] {
            if let (Some(off), Some(on)) = (at(w, 30.0, false), at(w, 30.0, true)) {
                let (m, text) = paired(&round_changes(off, on));
                ok &= m < 10.0;
                texts.push(format!("{w}: {text}"));
            }
        }
        writeln!(
            md,
            "| (the same paired by round: the median of each round's p99 change) | {} | {} |",
            texts.join("; "),
            yes(ok)
        )?;
    }
    writeln!(
        md,
        "\nThe intervals are the pooled p99s' 95 % rank intervals combined; they take the targets as independent, and \
         targets of one frame, or of one slow second, are not, so the truth is somewhat wider. The paired rows \
         compare the two variants within each round, where they ran seconds (recording) or about two minutes \
         (frame sizes) apart, so a slow minute of the machine weighs on both; their median sets one bad round \
         aside. The verdict in the aims' own rows stays the pooled p99's.\n"
    )?;

    Ok(md)
}

/// dora-rs's bare five-hop relay at 1.5 MB, p50 µs: measured on this machine in an earlier
/// round (docs/performance.md's comparison), not by `tools/bench`.
const DORA_RELAY_P50_US: f64 = 3600.0;

/// Each run's share of the machine's CPU time the hypervisor stole (`steal_share`), as per
/// cent by round; "-" for results from before it was recorded.
fn stolen(runs: &Value) -> String {
    let shares: Vec<String> = runs
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|r| r["steal_share"].as_f64())
        .map(|s| format!("{:.0} %", s * 100.0))
        .collect();
    if shares.is_empty() { "-".into() } else { shares.join(", ") }
}

/// The composed-stages and main-job tables (`composition` and `main_job` in `pipeline.json`,
/// docs/composition.md) into `md`; their rows of the aims table, returned.
fn composition(md: &mut String, transport: &Value, pipeline: &Value) -> Result<String> {
    let mut aims = String::new();
    let c = &pipeline["composition"];
    if c.is_object() {
        writeln!(
            md,
            "\n**Composed stages** (`process = \"perception\"` on detect, backproject, reach and publish; 640x480 replayed at 30 Hz, no recorder; docs/composition.md), µs:\n"
        )?;
        writeln!(
            md,
            "| variant | pipeline p50 | pipeline p99 | stages' work on the path, p50 / p99 | into backproject | into reach | into publish | CPU per frame | CPU stolen by the host, by round |"
        )?;
        writeln!(md, "|---|---|---|---|---|---|---|---|---|")?;
        for (name, key) in [("separate processes", "separate"), ("composed", "composed")] {
            let e = &c[key];
            let hop = |st: &str| us(over_runs(e, |r| num(&r["hops"][st]["p50"])).0);
            let work = |q: &str| e["pooled"]["pipeline_work_us"][q].as_f64().map_or("-".into(), us);
            writeln!(
                md,
                "| {name} | {} | {} | {} / {} | {} | {} | {} | {} | {} |",
                pooled_with_rounds(e, "p50"),
                pooled_with_rounds(e, "p99"),
                work("p50"),
                work("p99"),
                hop("backproject"),
                hop("reach"),
                hop("publish"),
                us(over_runs(e, |r| num(&r["cpu_us_per_frame"]["pipeline"])).0),
                stolen(&e["runs"]),
            )?;
        }
        // The floor is one paced wake-up plus the stages' work on the same targets' paths: the
        // pooled quantile of each target's summed work (results from before that sum was
        // recorded: the stages' work p50s, summed).
        let composed = &c["composed"];
        let frame = hop_bytes(640.0, 480.0)[0];
        let work = |q: &str| {
            composed["pooled"]["pipeline_work_us"][q].as_f64().or_else(|| {
                (q == "p50")
                    .then(|| HOPS.iter().map(|st| over_runs(composed, |r| num(&r["hops"][st]["work_p50"])).0).sum())
            })
        };
        for (q, key) in [("p50", "p50_us"), ("p99", "p99_us")] {
            let Some(work) = work(q) else { continue };
            let paced = floor_at(transport, PACED, frame, key);
            let got = pooled(composed, q);
            let ratio = got / (paced + work);
            writeln!(
                aims,
                "| composed {q} within 1.2x of one paced wake-up's {q} plus the stages' work's (640x480, 30 Hz) | {} µs against {} + {} µs: {ratio:.2}x | {} |",
                us(got),
                us(paced),
                us(work),
                if ratio <= 1.2 { "yes" } else { "no" }
            )?;
        }
        let p50 = pooled(composed, "p50");
        writeln!(
            aims,
            "| composed p50 10x below dora-rs's bare five-hop relay at 1.5 MB ({} µs, an earlier measurement) | {:.2}x | {} |",
            us(DORA_RELAY_P50_US),
            DORA_RELAY_P50_US / p50,
            if DORA_RELAY_P50_US / p50 >= 10.0 { "yes" } else { "no" }
        )?;
    }
    let m = &pipeline["main_job"];
    if m.is_object() {
        writeln!(
            md,
            "\n**The main job live** (`reachline run pipelines/default.toml`, the synthetic camera rendering beside the stages) against the same frames replayed through it at 30 Hz, µs by round:\n"
        )?;
        writeln!(md, "| variant | pipeline p50 | pipeline p99 | pooled p50 / p99 | CPU stolen by the host |")?;
        writeln!(md, "|---|---|---|---|---|")?;
        let by_round = |runs: &Value, q: &str| -> Vec<f64> {
            runs.as_array().into_iter().flatten().map(|r| num(&r["pipeline_us"][q])).collect()
        };
        let list = |v: &[f64]| v.iter().map(|x| us(*x)).collect::<Vec<_>>().join(", ");
        for (name, key) in [
            ("live, render threads at nice 10 (shipped)", "live-render-nice-10"),
            ("live, render threads at nice 0", "live-render-nice-0"),
            ("replay", "replay"),
        ] {
            writeln!(
                md,
                "| {name} | {} | {} | {} / {} | {} |",
                list(&by_round(&m[key], "p50")),
                list(&by_round(&m[key], "p99")),
                m["pooled"][key]["pipeline_us"]["p50"].as_f64().map_or("-".into(), us),
                m["pooled"][key]["pipeline_us"]["p99"].as_f64().map_or("-".into(), us),
                stolen(&m[key])
            )?;
        }
        let ratios: Vec<f64> = by_round(&m["live-render-nice-10"], "p99")
            .iter()
            .zip(by_round(&m["replay"], "p99"))
            .map(|(live, replay)| live / replay)
            .collect();
        let text: Vec<String> = ratios.iter().map(|r| format!("{r:.2}x")).collect();
        let pooled_p99 = |key: &str| m["pooled"][key]["pipeline_us"]["p99"].as_f64();
        if let (Some(live), Some(replay)) = (pooled_p99("live-render-nice-10"), pooled_p99("replay")) {
            // A run's p99 is its 4th-slowest target or so, and two runs of the same variant
            // differ by a third: the aim is judged on the rounds' targets pooled, a p99 of
            // three to five times as many.
            let ratio = live / replay;
            writeln!(
                aims,
                "| the live main job's p99 within 1.5x of a replay's (the interleaved rounds pooled) | {} against {} µs: {ratio:.2}x (by round {}) | {} |",
                us(live),
                us(replay),
                text.join(", "),
                if ratio <= 1.5 { "yes" } else { "no" }
            )?;
        } else if !ratios.is_empty() {
            let worst = ratios.iter().copied().fold(0.0, f64::max);
            writeln!(
                aims,
                "| the live main job's p99 within 1.5x of a replay's (each round) | {} | {} |",
                text.join(", "),
                if worst <= 1.5 { "yes" } else { "no" }
            )?;
        }
    }
    Ok(aims)
}

/// `to` as a relative link from the folder `from`, ending in `/` (empty when they are the same).
/// Both absolute, or both relative to the same folder.
fn relative(from: &Path, to: &Path) -> String {
    let (from, to): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    let mut link = String::new();
    for _ in common..from.len() {
        link += "../";
    }
    for part in &to[common..] {
        link += &part.as_os_str().to_string_lossy();
        link += "/";
    }
    link
}

/// `text` with everything between the markers replaced by `md`.
fn replace_section(text: &str, md: &str) -> Option<String> {
    let b = text.find(BEGIN)?;
    let e = b + text[b..].find(END)?;
    Some(format!("{}{BEGIN}\n{md}{}", &text[..b], &text[e..]))
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (results, doc, previous) = match args.as_slice() {
        [r, m] => (r, m, None),
        [r, m, p] => (r, m, Some(PathBuf::from(p))),
        _ => bail!("usage: reachline-bench-report RESULTS_DIR docs/performance.md [PREVIOUS_RESULTS_DIR]"),
    };
    let results = PathBuf::from(results);
    let transport = read(&results.join("transport.json"))?;
    let pipeline = read(&results.join("pipeline.json"))?;
    // The plots as the doc's folder sees them: absolute paths, so `..` and symlinks resolve.
    let doc_dir = Path::new(doc).parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let (Ok(from), Ok(to)) = (doc_dir.canonicalize(), results.canonicalize()) else {
        bail!("cannot resolve {} or {}", doc_dir.display(), results.display());
    };
    let md = section(&results, &transport, &pipeline, &relative(&from, &to))?;
    plots::tail(&results.join("tail.png"), &pipeline)?;
    plots::hops(&results.join("hops.png"), &pipeline, &transport)?;
    plots::scaling(&results.join("scaling.png"), &pipeline)?;
    // Against the results this run replaces: what got slower, so a regression is seen in review.
    let mut full = section(&results, &transport, &pipeline, "")?;
    if let Some(previous) = previous.filter(|p| p.join("pipeline.json").is_file()) {
        let changes = regressions(&headline(&previous)?, &headline(&results)?);
        print!("{changes}");
        full += &changes;
    }
    std::fs::write(results.join("performance.md"), &full)?;

    let text = std::fs::read_to_string(doc).with_context(|| format!("cannot read {doc}"))?;
    let Some(updated) = replace_section(&text, &md) else {
        bail!("{doc}: no {BEGIN} … {END} section to replace");
    };
    std::fs::write(doc, updated).with_context(|| format!("cannot write {doc}"))?;
    println!("written: {} and the section of {doc}", results.join("performance.md").display());
    Ok(())
}

/// The figures a regression check compares: name, value, and whether higher is better.
fn headline(dir: &Path) -> Result<Vec<(String, f64, bool)>> {
    let (transport, pipeline) = (read(&dir.join("transport.json"))?, read(&dir.join("pipeline.json"))?);
    let mut out = Vec::new();
    for c in transport["cells"].as_array().into_iter().flatten() {
        let name = format!("transport {} B, {}: p50 µs", c["payload_bytes"], c["transport"].as_str().unwrap_or("?"));
        out.push((name, num(&c["p50_us"]), false));
    }
    for e in pipeline["e2e"].as_array().into_iter().flatten() {
        let name = e["name"].as_str().unwrap_or("?");
        for q in ["p50", "p99"] {
            out.push((format!("{name}: pipeline {q} µs"), pooled(e, q), false));
        }
    }
    for (w, h) in [(320, 240), (640, 480), (1280, 720)] {
        out.push((format!("{w}x{h}: maximum rate Hz"), num(&pipeline[format!("max_rate_{w}x{h}")]["rate_hz"]), true));
    }
    let crit = dir.join("criterion");
    for (group, ids) in [
        ("unproject_image_640x480", &["u16_tum_scale", "f32_metres"][..]),
        ("calibrate_default_by_pairs", &["10", "60", "240"][..]),
        ("primitive_workspace", &["mixed_points"][..]),
        ("mesh_envelope_5120_triangles", &["mixed_points"][..]),
    ] {
        for id in ids {
            if let Some(ns) = criterion(&crit, group, id) {
                out.push((format!("{group}/{id}: µs"), ns * 1e-3, false));
            }
        }
    }
    Ok(out)
}

/// Every figure that moved by more than 20 % for the worse, and how many moved at all.
fn regressions(before: &[(String, f64, bool)], after: &[(String, f64, bool)]) -> String {
    let mut worse = Vec::new();
    let mut compared = 0;
    for (name, now, higher_better) in after {
        let Some((_, was, _)) = before.iter().find(|(n, _, _)| n == name) else { continue };
        if !(was.is_finite() && now.is_finite() && *was > 0.0) {
            continue;
        }
        compared += 1;
        let change = now / was - 1.0;
        let bad = if *higher_better { change < -0.2 } else { change > 0.2 };
        if bad {
            worse.push(format!("| {name} | {} | {} | {:+.0} % |", us(*was), us(*now), change * 100.0));
        }
    }
    let mut md =
        format!("\n**Against the previous results** ({compared} figures compared; a figure 20 % worse is listed):\n\n");
    if worse.is_empty() {
        md += "None is 20 % worse.\n";
    } else {
        md += "| figure | before | now | change |\n|---|---|---|---|\n";
        md += &worse.join("\n");
        md += "\n";
    }
    md
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    #[test]
    fn paired_rounds_take_the_median_of_each_rounds_change() {
        let runs = |p99s: &[f64]| json!({ "runs": p99s.iter().map(|p| json!({ "pipeline_us": { "p99": p } })).collect::<Vec<_>>() });
        // One slow round (the third) doubles both variants; the median sets the 4000 aside.
        let (off, on) = (runs(&[1000.0, 800.0, 2000.0]), runs(&[1100.0, 760.0, 4000.0]));
        let changes = round_changes(&off, &on);
        assert_eq!(changes.len(), 3);
        let (m, text) = paired(&changes);
        assert!((m - 10.0).abs() < 1e-9, "{m}");
        assert_eq!(text, "+10 % (rounds: +10, -5, +100)");
    }

    #[test]
    fn plot_links_are_relative_to_the_doc() {
        let results = Path::new("/repo/tools/bench_report/results");
        assert_eq!(relative(Path::new("/repo/docs"), results), "../tools/bench_report/results/");
        assert_eq!(relative(Path::new("/repo"), results), "tools/bench_report/results/");
        assert_eq!(relative(results, results), "");
    }

    #[test]
    fn only_the_text_between_the_markers_is_replaced() {
        let doc = format!("# Performance\n\nby hand\n\n{BEGIN}\nold figures\n{END}\n\nalso by hand\n");
        let updated = replace_section(&doc, "new figures\n").unwrap();
        assert_eq!(updated, format!("# Performance\n\nby hand\n\n{BEGIN}\nnew figures\n{END}\n\nalso by hand\n"));
        assert_eq!(replace_section(&updated, "new figures\n").unwrap(), updated);
        assert!(replace_section("no markers", "x").is_none());
        // An end marker before the begin marker is not a section.
        assert!(replace_section(&format!("{END}\n{BEGIN}\n"), "x").is_none());
    }

    /// The committed doc has its markers, and its plot links resolve from `docs/`.
    #[test]
    fn the_performance_doc_has_the_section_and_its_plots() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let doc = std::fs::read_to_string(root.join("docs/performance.md")).unwrap();
        assert!(replace_section(&doc, "").is_some(), "docs/performance.md has no {BEGIN} … {END}");
        for plot in ["tail.png", "hops.png", "scaling.png"] {
            let link = format!("](../tools/bench_report/results/{plot})");
            if doc.contains(&link) {
                assert!(root.join("tools/bench_report/results").join(plot).is_file(), "{plot}");
            }
        }
    }
}

//! One host of a split pipeline (`reachline run PIPELINE --host NAME`): its iceoryx2 domain, the
//! link that carries the boundaries crossing to the other hosts, and the watch on the boundaries
//! it reads from them.

use std::time::{Duration, Instant};

use reachline_pipeline::Pipeline;
use reachline_summary::HostLink;
use reachline_wire::service::{self, BoundaryId};

use crate::LaunchError;

/// A host's part of a run: the link (with the `link` feature) and what its watch saw.
pub(crate) struct HostRun {
    name: String,
    crossing: Vec<BoundaryId>,
    arriving: Vec<BoundaryId>,
    others: Vec<String>,
    #[cfg_attr(not(feature = "link"), allow(dead_code))]
    ready_prefix: String,
    #[cfg(feature = "link")]
    link: Option<(reachline_link::LinkThread, reachline_link::PeerWatch)>,
    announced: bool,
    /// The host whose clock the stages read (the one that captures), and this one's offset to
    /// it with the round trip it was measured over.
    reference: Option<String>,
    clock: Option<(i64, i64)>,
    waited: Duration,
    lost: u64,
    resumed: u64,
    ended: u64,
    /// When another host last said it ended, and whether this launcher then ended the arriving
    /// streams itself.
    ended_at: Option<Instant>,
    ended_here: Vec<BoundaryId>,
}

/// Refuses `--host HOST` before anything starts: a host the pipeline does not name, or boundaries
/// that cross in a build without the link.
pub(crate) fn check(pipeline: &Pipeline, host: &str) -> Result<(), LaunchError> {
    if pipeline.host(host).is_none() {
        let names: Vec<&str> = pipeline.hosts.iter().map(|h| h.name.as_str()).collect();
        return Err(LaunchError::Host(if names.is_empty() {
            format!("--host {host}: {} names no [[host]]", pipeline.path.display())
        } else {
            format!("--host {host}: not a [[host]] of {} (accepted: {})", pipeline.path.display(), names.join(", "))
        }));
    }
    let crossing = pipeline.crossing(host);
    if cfg!(not(feature = "link")) && !crossing.is_empty() {
        return Err(LaunchError::Host(format!(
            "host {host}'s boundaries {} cross to another host, and this build has no link: build with --features link",
            crossing.iter().map(|b| b.name()).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(())
}

/// How long after another host says it ended this one waits for the end of its streams.
const END_GRACE: Duration = Duration::from_secs(3);

/// How long a link may take to bridge the crossing boundaries once they exist.
const BRIDGE_TIMEOUT: Duration = Duration::from_secs(20);

/// Where the reference host answers what its clock reads.
#[cfg(feature = "link")]
fn clock_key(instance: &str, host: &str) -> String {
    format!("reachline/{instance}/clock/{host}")
}

/// Where each host's launcher says its stages are ready: `<prefix>/<host>`.
fn ready_prefix(instance: &str) -> String {
    format!("reachline/{instance}/ready")
}

impl HostRun {
    /// Joins `host`'s iceoryx2 domain and starts the link for the boundaries that cross. Call it
    /// once the launcher holds every boundary's service, each crossing one with a publisher more
    /// for the link (it carries both ways), alike on every host.
    pub(crate) fn start(pipeline: &Pipeline, host: &str, instance: &str) -> Result<HostRun, LaunchError> {
        check(pipeline, host)?;
        // `check` refused a host the file does not name; this says so again rather than panic.
        let endpoints = pipeline.endpoints(host).ok_or_else(|| {
            LaunchError::Host(format!("--host {host}: not a [[host]] of {}", pipeline.path.display()))
        })?;
        service::set_host(host)?;
        let crossing = pipeline.crossing(host);
        let arriving = pipeline.arriving(host);
        let reference = pipeline.stages.iter().find(|s| s.kind.is_source()).and_then(|s| s.host.clone());
        #[cfg(feature = "link")]
        let link = if crossing.is_empty() {
            None
        } else {
            // Each boundary is a publish-subscribe service and the event service of the same name
            // that wakes its subscribers; the link carries both, by name.
            let allow = crossing
                .iter()
                .map(|b| service::service_name(instance, *b).map(|n| n.as_str().to_string()))
                .collect::<Result<Vec<_>, _>>()?;
            let config = reachline_wire::instance_config(instance)?;
            let prefix = format!("reachline/{instance}");
            let failed =
                |e: reachline_link::LinkError| LaunchError::Host(format!("start the link of host {host}: {e}"));
            let link = reachline_link::LinkThread::spawn(config, endpoints, prefix, allow).map_err(failed)?;
            let watch = link.watch(&ready_prefix(instance)).map_err(failed)?;
            if reference.as_deref() == Some(host) {
                link.serve_clock(&clock_key(instance, host), reachline_wire::raw_monotonic_ns).map_err(failed)?;
            }
            Some((link, watch))
        };
        #[cfg(not(feature = "link"))]
        let _ = (endpoints, instance);
        Ok(HostRun {
            name: host.to_string(),
            others: pipeline.hosts.iter().filter(|h| h.name != host).map(|h| h.name.clone()).collect(),
            ready_prefix: ready_prefix(instance),
            crossing,
            arriving,
            #[cfg(feature = "link")]
            link,
            announced: false,
            reference: reference.clone(),
            clock: None,
            waited: Duration::ZERO,
            lost: 0,
            resumed: 0,
            ended: 0,
            ended_at: None,
            ended_here: Vec::new(),
        })
    }

    /// Waits until the link bridges every crossing boundary's publish-subscribe service and the
    /// event service of each one read here (its stages' listeners), so what the other hosts send
    /// from now on arrives.
    fn wait_bridged(
        &mut self,
        instance: &str,
        timeout: Duration,
        interrupted: &dyn Fn() -> bool,
    ) -> Result<(), LaunchError> {
        #[cfg(feature = "link")]
        if let Some((link, _)) = &self.link {
            let start = Instant::now();
            loop {
                let c = link.counts();
                let mut missing = Vec::new();
                for b in &self.crossing {
                    let name = service::service_name(instance, *b)?.as_str().to_string();
                    if !c.bridges(&name, false) {
                        missing.push(b.name().to_string());
                    }
                    if self.arriving.contains(b) && !c.bridges(&name, true) {
                        missing.push(format!("{} (event)", b.name()));
                    }
                }
                if missing.is_empty() {
                    break;
                }
                if interrupted() || start.elapsed() >= timeout {
                    return Err(LaunchError::Host(format!(
                        "host {}: the link did not bridge {} within {} s",
                        self.name,
                        missing.join(", "),
                        timeout.as_secs()
                    )));
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            self.waited += start.elapsed();
        }
        let _ = (instance, timeout, interrupted);
        Ok(())
    }

    /// On a host that does not capture: measures the offset to the capturing host's clock and
    /// makes it this process's, so every stamp here reads that host's clock; returns it for the
    /// stages ([`reachline_wire::CLOCK_OFFSET_ENV`]). Waits for that host to answer.
    pub(crate) fn read_reference_clock(
        &mut self,
        instance: &str,
        timeout: Duration,
        verbose: bool,
        interrupted: &dyn Fn() -> bool,
    ) -> Result<Option<i64>, LaunchError> {
        #[cfg(feature = "link")]
        if let (Some((link, _)), Some(reference)) = (&self.link, &self.reference)
            && reference != &self.name
        {
            let key = clock_key(instance, reference);
            let start = Instant::now();
            if verbose {
                eprintln!("reachline run: host {}: reading host {reference}'s clock", self.name);
            }
            let measured = loop {
                let best = link
                    .clock_offset(&key, reachline_wire::raw_monotonic_ns, 16, Duration::from_millis(500))
                    .map_err(|e| LaunchError::Host(format!("host {}: {e}", self.name)))?;
                if let Some(b) = best {
                    break b;
                }
                if interrupted() || start.elapsed() >= timeout {
                    return Err(LaunchError::Host(format!(
                        "host {}: host {reference} did not say what its clock reads within {} s; is its `reachline run \
                         --host {reference}` running, and its address reachable?",
                        self.name,
                        timeout.as_secs()
                    )));
                }
            };
            reachline_wire::set_clock_offset(measured.offset_ns).map_err(LaunchError::Host)?;
            self.clock = Some((measured.offset_ns, measured.round_trip_ns));
            self.waited += start.elapsed();
            return Ok(Some(measured.offset_ns));
        }
        let _ = (instance, timeout, verbose, interrupted);
        Ok(None)
    }

    /// Once the link bridges what crosses, tells the other hosts this one's stages are ready
    /// (once). Declared on the link's session after its bridges' own declarations, the token
    /// reaches a peer after them: a peer that sees it has this host's subscribers too.
    pub(crate) fn announce_ready(&mut self, instance: &str, interrupted: &dyn Fn() -> bool) -> Result<(), LaunchError> {
        if self.announced {
            return Ok(());
        }
        self.wait_bridged(instance, BRIDGE_TIMEOUT, interrupted)?;
        self.announced = true;
        #[cfg(feature = "link")]
        if let Some((link, _)) = &self.link {
            let key = format!("{}/{}", self.ready_prefix, self.name);
            link.announce(&key).map_err(|e| LaunchError::Host(format!("host {}: {e}", self.name)))?;
        }
        Ok(())
    }

    /// The other hosts whose stages are ready and still there.
    fn ready_hosts(&self) -> Vec<String> {
        #[cfg(feature = "link")]
        if let Some((_, watch)) = &self.link {
            let alive = watch.counts().alive;
            return self
                .others
                .iter()
                .filter(|h| alive.contains(&format!("{}/{h}", self.ready_prefix)))
                .cloned()
                .collect();
        }
        Vec::new()
    }

    /// Before a source starts: announces this host ready and waits until every other host is,
    /// so no frame is published before the stages that read it on another host can.
    pub(crate) fn wait_for_hosts_ready(
        &mut self,
        instance: &str,
        timeout: Duration,
        verbose: bool,
        interrupted: &dyn Fn() -> bool,
    ) -> Result<(), LaunchError> {
        self.announce_ready(instance, interrupted)?;
        if self.crossing.is_empty() {
            return Ok(());
        }
        let start = Instant::now();
        let mut said = false;
        while self.ready_hosts().len() < self.others.len() {
            if verbose && !said {
                said = true;
                eprintln!(
                    "reachline run: host {}: waiting until hosts {} are ready",
                    self.name,
                    self.others.join(", ")
                );
            }
            if interrupted() || start.elapsed() >= timeout {
                return Err(LaunchError::Host(format!(
                    "host {}: hosts {} did not say they were ready within {} s",
                    self.name,
                    self.others.join(", "),
                    timeout.as_secs()
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.waited += start.elapsed();
        Ok(())
    }

    /// Counts another host that went away (its link's token went: the host, its launcher or the
    /// network is gone) and one that came back; the stages here keep running either way.
    pub(crate) fn watch(&mut self, verbose: bool) {
        #[cfg(feature = "link")]
        if let Some((_, watch)) = &self.link {
            let seen = watch.counts();
            if verbose && seen.lost > self.lost {
                eprintln!("reachline run: host {}: another host went away; the stages here keep running", self.name);
            }
            if verbose && seen.resumed > self.resumed {
                eprintln!("reachline run: host {}: a host that went away is back", self.name);
            }
            if seen.ended > self.ended {
                self.ended_at = Some(Instant::now());
            }
            self.lost = seen.lost;
            self.resumed = seen.resumed;
            self.ended = seen.ended;
        }
        let _ = verbose;
    }

    /// Ends the arriving streams here, once [`END_GRACE`] after another host said it ended,
    /// should its end of stream not have crossed (a notification the link did not carry before
    /// that host's session closed): what it sent before saying so has crossed by then, since one
    /// session delivers in order.
    pub(crate) fn end_streams_after_peer(
        &mut self,
        node: &iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
        instance: &str,
        verbose: bool,
    ) {
        use iceoryx2::prelude::EventId;
        let due = self.ended_at.is_some_and(|t| t.elapsed() >= END_GRACE);
        if !due || !self.ended_here.is_empty() || self.arriving.is_empty() {
            return;
        }
        for &b in &self.arriving {
            let notified = reachline_wire::open_event_service(node, instance, b).ok().and_then(|events| {
                let notifier = events.notifier_builder().create().ok()?;
                notifier.notify_with_custom_event_id(EventId::new(service::END_OF_STREAM)).ok()
            });
            match notified {
                Some(_) => self.ended_here.push(b),
                None => eprintln!("reachline run: host {}: cannot end {b} after its host ended", self.name),
            }
        }
        if verbose {
            eprintln!("reachline run: host {}: the other host ended; ended its streams here", self.name);
        }
    }

    /// Stops the link (its node goes, so the instance's files can be cleaned up); `finished`: the
    /// run ended as planned, and the other hosts are told so before this one goes.
    pub(crate) fn stop(&mut self, finished: bool) {
        #[cfg(feature = "link")]
        if let Some((link, _)) = self.link.take() {
            if finished && self.announced {
                let key = format!("{}/{}/{}", self.ready_prefix, self.name, reachline_link::ENDED);
                // Best effort: a peer that misses it counts this host as lost, not as ended.
                if link.announce(&key).is_ok() {
                    std::thread::sleep(Duration::from_millis(50));
                }
            }
            drop(link);
        }
        let _ = finished;
    }

    /// The summary's `host` part.
    pub(crate) fn report(&self) -> HostLink {
        let names = |v: &[BoundaryId]| v.iter().map(|b| b.name().to_string()).collect();
        #[allow(unused_mut)]
        let mut out = HostLink {
            name: self.name.clone(),
            crossing: names(&self.crossing),
            arriving: names(&self.arriving),
            waited_for_peers_s: self.waited.as_secs_f64(),
            peers_lost: self.lost,
            peers_resumed: self.resumed,
            peers_ended: self.ended,
            streams_ended_here: names(&self.ended_here),
            clock_reference: self.reference.clone(),
            clock_offset_ns: self.clock.map(|c| c.0),
            clock_round_trip_ns: self.clock.map(|c| c.1),
            ..HostLink::default()
        };
        #[cfg(feature = "link")]
        if let Some((l, _)) = &self.link {
            use std::sync::atomic::Ordering::Relaxed;
            let c = l.counts();
            out.link_cycles = c.cycles.load(Relaxed);
            out.link_discovery_errors = c.discovery_errors.load(Relaxed);
            out.link_propagation_errors = c.propagation_errors.load(Relaxed);
        }
        out
    }
}

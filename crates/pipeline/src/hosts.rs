//! Hosts: which computer runs which stage, and the boundaries that cross between them.
//!
//! ```toml
//! [[host]]
//! name = "camera"                      # [a-z0-9_-]{1,32}, unique
//! address = "tcp/192.168.1.10:7447"    # where this host's link listens; every other host connects here
//!
//! [[stage]]
//! name = "detect"
//! host = "camera"                      # required on every stage once the file names a host
//! ```
//!
//! `reachline run PIPELINE --host camera` starts the stages on `camera` and a link
//! (`reachline-link`) for the boundaries [`Pipeline::crossing`] finds: those produced on one host
//! and read on another. Nothing else leaves the host.

use std::collections::BTreeSet;
use std::net::SocketAddr;

use reachline_link::Endpoints;
use reachline_wire::BoundaryId;
use serde::Deserialize;

use crate::{Pipeline, StageSpec};

/// One computer of a pipeline.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostSpec {
    /// Its name in the file and on `--host`.
    pub name: String,
    /// Where its link listens; the other hosts connect to it.
    pub address: SocketAddr,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct HostDoc {
    name: String,
    address: String,
}

/// Checks the `[[host]]` entries: the entry, the key and what was wrong, on a refusal.
pub(crate) fn parse(docs: Vec<HostDoc>) -> Result<Vec<HostSpec>, (String, &'static str, String)> {
    let mut hosts: Vec<HostSpec> = Vec::new();
    for (i, h) in docs.into_iter().enumerate() {
        let entry = format!("host[{i}] {:?}", h.name);
        if reachline_wire::service::validate_name("host", &h.name).is_err() {
            return Err((entry, "name", format!("{:?}: expected 1 to 32 of [a-z0-9_-]", h.name)));
        }
        if hosts.iter().any(|o| o.name == h.name) {
            return Err((entry, "name", format!("{:?} is used by an earlier host", h.name)));
        }
        let address = match Endpoints::parse(&[&h.address], &[]) {
            Ok(e) if e.listen[0].port() != 0 => e.listen[0],
            Ok(_) => return Err((entry, "address", format!("{:?}: port 0 cannot be connected to", h.address))),
            Err(e) => return Err((entry, "address", e.to_string())),
        };
        if let Some(o) = hosts.iter().find(|o| o.address == address) {
            return Err((entry, "address", format!("{address} is host {:?}'s too", o.name)));
        }
        hosts.push(HostSpec { name: h.name, address });
    }
    Ok(hosts)
}

/// Checks every stage's `host` against the hosts: all name one once any host is given, none
/// otherwise.
pub(crate) fn check_stages(hosts: &[HostSpec], stages: &[StageSpec]) -> Result<(), (usize, String)> {
    for (i, s) in stages.iter().enumerate() {
        match (&s.host, hosts.is_empty()) {
            (None, true) => {}
            (Some(h), true) => return Err((i, format!("{h:?}: the file has no [[host]] entries"))),
            (None, false) => {
                return Err((
                    i,
                    format!("missing: the file names hosts, so every stage says which runs it ({})", names(hosts)),
                ));
            }
            (Some(h), false) if !hosts.iter().any(|o| &o.name == h) => {
                return Err((i, format!("{h:?} is not a [[host]] (accepted: {})", names(hosts))));
            }
            _ => {}
        }
    }
    Ok(())
}

fn names(hosts: &[HostSpec]) -> String {
    hosts.iter().map(|h| h.name.as_str()).collect::<Vec<_>>().join(", ")
}

impl Pipeline {
    /// The host named `name`.
    pub fn host(&self, name: &str) -> Option<&HostSpec> {
        self.hosts.iter().find(|h| h.name == name)
    }

    /// The boundaries that cross into or out of `host`: published by a stage on one host and read
    /// by a stage on another, in data-flow order. Empty when the file names no hosts.
    pub fn crossing(&self, host: &str) -> Vec<BoundaryId> {
        let on = |s: &StageSpec| s.host.as_deref() == Some(host);
        let mut out = BTreeSet::new();
        for producer in &self.stages {
            for b in &producer.outputs {
                for consumer in self.stages.iter().filter(|c| c.inputs.contains(b)) {
                    if on(producer) != on(consumer) {
                        out.insert(*b);
                    }
                }
            }
        }
        out.into_iter().collect()
    }

    /// Of [`Pipeline::crossing`], the boundaries `host` reads from another host: its link mirrors
    /// them, and its stages wait for the mirrors.
    pub fn arriving(&self, host: &str) -> Vec<BoundaryId> {
        self.crossing(host)
            .into_iter()
            .filter(|b| !self.stages.iter().any(|s| s.host.as_deref() == Some(host) && s.outputs.contains(b)))
            .collect()
    }

    /// The part of the pipeline `host` runs: its stages and processes (every stage, when the
    /// file names no hosts).
    pub fn on_host(&self, host: &str) -> Pipeline {
        let on = |s: &StageSpec| s.host.is_none() || s.host.as_deref() == Some(host);
        Pipeline {
            stages: self.stages.iter().filter(|s| on(s)).cloned().collect(),
            processes: self.processes.iter().filter(|p| on(p.lead())).cloned().collect(),
            ..self.clone()
        }
    }

    /// The link endpoints of `host`: it listens on its address and connects to every other host's.
    pub fn endpoints(&self, host: &str) -> Option<Endpoints> {
        let me = self.host(host)?;
        Some(Endpoints {
            listen: vec![me.address],
            connect: self.hosts.iter().filter(|h| h.name != host).map(|h| h.address).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use super::*;

    fn shipped() -> (String, PathBuf) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines/two_hosts.toml");
        (std::fs::read_to_string(&path).unwrap(), path)
    }

    /// The shipped split: ingest and detect on the camera host, the rest on the arm host. What
    /// crosses is what one host publishes and the other reads, and only that.
    #[test]
    fn the_boundaries_that_cross_are_those_one_host_publishes_and_another_reads() {
        let (text, path) = shipped();
        let p = Pipeline::parse(&text, &path).unwrap();
        let names = |v: Vec<BoundaryId>| v.into_iter().map(|b| b.name()).collect::<Vec<_>>();
        assert_eq!(names(p.crossing("camera")), ["frames", "depth", "state", "detections", "truth"]);
        assert_eq!(p.crossing("camera"), p.crossing("arm"));
        assert!(p.arriving("camera").is_empty(), "the camera host reads nothing from the arm host");
        assert_eq!(p.arriving("arm"), p.crossing("arm"));
        let e = p.endpoints("arm").unwrap();
        assert_eq!(
            (e.listen, e.connect),
            (vec![p.host("arm").unwrap().address], vec![p.host("camera").unwrap().address])
        );
        assert!(p.endpoints("nowhere").is_none());
    }

    /// A stage without a host once hosts are named, an unknown host, a bad or shared address and
    /// composed stages on two hosts are refused with the entry and the key named.
    #[test]
    fn a_stage_on_no_host_or_an_unknown_one_and_a_bad_address_are_refused() {
        let (text, path) = shipped();
        let refused = |text: String, entry: &str, key: &str, says: &str| {
            let e = Pipeline::parse(&text, &path).unwrap_err().to_string();
            assert!(e.contains(entry) && e.contains(&format!("key `{key}`")) && e.contains(says), "{e}");
        };
        refused(text.replacen("host = \"arm\"\n", "", 1), "\"backproject\"", "host", "every stage says");
        refused(
            text.replacen("host = \"arm\"\n", "host = \"gpu\"\n", 1),
            "\"backproject\"",
            "host",
            "accepted: camera, arm",
        );
        refused(
            text.replace("tcp/127.0.0.1:7448", "udp/127.0.0.1:7448"),
            "host[1] \"arm\"",
            "address",
            "tcp/<ip>:<port>",
        );
        refused(
            text.replace("tcp/127.0.0.1:7448", "tcp/127.0.0.1:7447"),
            "host[1] \"arm\"",
            "address",
            "\"camera\"'s too",
        );
        refused(text.replace("tcp/127.0.0.1:7448", "tcp/127.0.0.1:0"), "host[1] \"arm\"", "address", "port 0");
        refused(text.replacen("name = \"arm\"", "name = \"camera\"", 1), "host[1] \"camera\"", "name", "earlier host");
        let composed = text
            .replacen("name = \"detect\"\n", "name = \"detect\"\nprocess = \"perception\"\n", 1)
            .replacen("name = \"backproject\"\n", "name = \"backproject\"\nprocess = \"perception\"\n", 1);
        refused(composed, "\"backproject\"", "host", "differs from stage \"detect\"");
        let one_host = text.split("[[host]]").next().unwrap().to_string()
            + &text[text.find("[[stage]]").unwrap()..]
                .replace("host = \"camera\"\n", "")
                .replace("host = \"arm\"\n", "");
        assert!(Pipeline::parse(&one_host, &path).unwrap().crossing("camera").is_empty());
        let stray = one_host.replacen("name = \"detect\"\n", "name = \"detect\"\nhost = \"camera\"\n", 1);
        refused(stray, "\"detect\"", "host", "no [[host]] entries");
    }
}

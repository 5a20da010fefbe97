//! [`Endpoints`]: where a link's zenoh session listens and whom it connects to, named explicitly.

use std::net::SocketAddr;

use crate::LinkError;

/// A link's zenoh endpoints: `tcp/<ip>:<port>` each, validated.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Endpoints {
    /// Where this side listens (port 0: any free port).
    pub listen: Vec<SocketAddr>,
    /// The peers it connects to.
    pub connect: Vec<SocketAddr>,
}

impl Endpoints {
    /// Parses `tcp/<ip>:<port>` endpoints.
    pub fn parse(listen: &[&str], connect: &[&str]) -> Result<Endpoints, LinkError> {
        let one = |e: &&str| -> Result<SocketAddr, LinkError> {
            e.strip_prefix("tcp/").and_then(|a| a.parse().ok()).ok_or_else(|| LinkError::Endpoint(e.to_string()))
        };
        Ok(Endpoints {
            listen: listen.iter().map(one).collect::<Result<_, _>>()?,
            connect: connect.iter().map(one).collect::<Result<_, _>>()?,
        })
    }

    /// The zenoh locators, `tcp/<ip>:<port>`.
    pub fn locators(addresses: &[SocketAddr]) -> Vec<String> {
        addresses.iter().map(|a| format!("tcp/{a}")).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_tcp_with_an_ip_and_a_port_is_an_endpoint() {
        let e = Endpoints::parse(&["tcp/127.0.0.1:0"], &["tcp/[::1]:7447"]).unwrap();
        assert_eq!(Endpoints::locators(&e.listen), ["tcp/127.0.0.1:0"]);
        assert_eq!(Endpoints::locators(&e.connect), ["tcp/[::1]:7447"]);
        for bad in ["udp/127.0.0.1:1", "tcp/localhost:7447", "tcp/127.0.0.1", "127.0.0.1:7447"] {
            let err = Endpoints::parse(&[bad], &[]).unwrap_err().to_string();
            assert!(err.contains(bad), "{bad}: {err}");
        }
    }
}

//! One DDS domain participant, the factory of writers and readers.

use std::net::Ipv4Addr;

use rustdds::{DomainParticipant, DomainParticipantBuilder, Publisher, Subscriber, Topic, TopicKind};

use super::{DdsError, Qos, Reader, Writer, names};

/// Where a [`Participant`] talks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Network {
    /// The DDS domain (`ROS_DOMAIN_ID`); its UDP ports are `7400 + 250 * domain_id + ..`.
    pub domain_id: u16,
    /// Only this host, through 127.0.0.1: rustdds advertises, joins and sends multicast only on
    /// 127.0.0.1 (`lo` carries no multicast on Linux, so in effect none) and announces itself
    /// (SPDP) by unicast to 127.0.0.1 at the ports of participant indexes 0 to 11. That is the
    /// whole of it: its UDP sockets still bind 0.0.0.0, so a packet from elsewhere that reaches
    /// one is still read. A peer must be configured to match (Cyclone: interface 127.0.0.1,
    /// `AllowMulticast` false, peer 127.0.0.1).
    ///
    /// `false`: every interface, with multicast discovery (239.255.0.1), as rustdds does by default.
    pub loopback_only: bool,
}

/// A DDS participant on one domain. Its writers and readers keep it alive, so it may be dropped
/// before them.
pub struct Participant {
    inner: DomainParticipant,
    publisher: Publisher,
    subscriber: Subscriber,
    domain_id: u16,
}

impl std::fmt::Debug for Participant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Participant")
            .field("domain_id", &self.domain_id)
            .field("participant_id", &self.inner.participant_id())
            .finish_non_exhaustive()
    }
}

impl Participant {
    /// Starts a participant (its discovery and event threads, its UDP ports) on `net`.
    pub fn new(net: &Network) -> Result<Participant, DdsError> {
        let domain_id = net.domain_id;
        let failed = |source| DdsError::Participant { domain_id, source };
        let mut builder = DomainParticipantBuilder::new(domain_id);
        if net.loopback_only {
            builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]).same_host_loopback(true);
        }
        let inner = builder.build().map_err(failed)?;
        // Publisher and subscriber QoS stay empty: each writer and reader carries its own.
        let none = rustdds::QosPolicies::qos_none();
        let publisher = inner.create_publisher(&none).map_err(failed)?;
        let subscriber = inner.create_subscriber(&none).map_err(failed)?;
        Ok(Participant { inner, publisher, subscriber, domain_id })
    }

    /// The domain.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// A writer of `ros_type` messages on the ROS topic `topic`.
    ///
    /// topic: the ROS name (`"/reachline/target"`), becomes the DDS topic `"rt/reachline/target"`;
    /// ros_type: `"geometry_msgs/msg/PoseStamped"`, becomes `"geometry_msgs::msg::dds_::PoseStamped_"`.
    pub fn writer(&self, topic: &str, ros_type: &str, qos: Qos) -> Result<Writer, DdsError> {
        let dds_topic = self.topic(topic, ros_type, qos)?;
        let inner = self
            .publisher
            .create_datawriter_no_key(&dds_topic, Some(qos.policies()))
            .map_err(|source| DdsError::Create { topic: topic.to_owned(), what: "data writer", source })?;
        Ok(Writer::new(topic, inner, self.inner.clone()))
    }

    /// A reader of `ros_type` messages on the ROS topic `topic` (named as for [`Self::writer`]).
    pub fn reader(&self, topic: &str, ros_type: &str, qos: Qos) -> Result<Reader, DdsError> {
        let dds_topic = self.topic(topic, ros_type, qos)?;
        let inner = self
            .subscriber
            .create_datareader_no_key(&dds_topic, Some(qos.policies()))
            .map_err(|source| DdsError::Create { topic: topic.to_owned(), what: "data reader", source })?;
        Ok(Reader::new(topic, inner, self.inner.clone()))
    }

    fn topic(&self, topic: &str, ros_type: &str, qos: Qos) -> Result<Topic, DdsError> {
        let name = names::dds_topic(topic)?;
        let type_name = names::dds_type(ros_type)?;
        if qos.depth() < 1 {
            return Err(DdsError::BadDepth { topic: topic.to_owned(), depth: qos.depth() });
        }
        self.inner.create_topic(name, type_name, &qos.policies(), TopicKind::NoKey).map_err(|source| DdsError::Create {
            topic: topic.to_owned(),
            what: "topic",
            source,
        })
    }
}

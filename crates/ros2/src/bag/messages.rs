//! [`Messages`]: a bag's messages streamed in file order.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::vec;

use reachline_record::{ChannelInfo, Event, Reader};

use crate::bag::BagError;

/// One message of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    /// Its topic.
    pub topic: Arc<str>,
    /// Its type (`sensor_msgs/msg/Image`).
    pub msgtype: Arc<str>,
    /// Its position among all the bag's messages in file order, from 0.
    pub ordinal: u64,
    /// When the recorder received it, ns (the MCAP log time).
    pub log_time_ns: u64,
    /// Its CDR bytes.
    pub data: Vec<u8>,
}

/// The message encoding of ROS 2 channels.
const CDR: &str = "cdr";

pub(crate) fn check_cdr(file: &Path, channel: &ChannelInfo) -> Result<(), BagError> {
    if channel.message_encoding != CDR {
        return Err(BagError::NotCdr {
            path: file.to_owned(),
            topic: channel.topic.clone(),
            encoding: channel.message_encoding.clone(),
        });
    }
    Ok(())
}

/// Iterates a bag's messages; from [`super::Bag::messages`]. An error ends it.
pub struct Messages {
    files: vec::IntoIter<PathBuf>,
    current: Option<(PathBuf, Reader)>,
    /// Topic and type per channel id of the current file, shared by its messages.
    channels: HashMap<u16, (Arc<str>, Arc<str>)>,
    ordinal: u64,
    done: bool,
}

impl Messages {
    pub(crate) fn new(files: Vec<PathBuf>) -> Result<Messages, BagError> {
        let mut messages =
            Messages { files: files.into_iter(), current: None, channels: HashMap::new(), ordinal: 0, done: false };
        messages.next_file()?;
        Ok(messages)
    }

    fn next_file(&mut self) -> Result<(), BagError> {
        self.channels.clear();
        self.current = match self.files.next() {
            Some(file) => Some((file.clone(), Reader::open(&file).map_err(BagError::mcap)?)),
            None => None,
        };
        Ok(())
    }

    fn next_message(&mut self) -> Result<Option<BagMessage>, BagError> {
        loop {
            let Some((file, reader)) = &mut self.current else { return Ok(None) };
            match reader.next().transpose().map_err(BagError::mcap)? {
                None => self.next_file()?,
                Some(Event::Channel(channel)) => {
                    check_cdr(file, &channel)?;
                    let names = (Arc::from(channel.topic.as_str()), Arc::from(channel.schema_name.as_str()));
                    self.channels.insert(channel.id, names);
                }
                Some(Event::Message(m)) => {
                    let (topic, msgtype) = match self.channels.get(&m.channel.id) {
                        Some((t, ty)) => (t.clone(), ty.clone()),
                        None => (Arc::from(m.channel.topic.as_str()), Arc::from(m.channel.schema_name.as_str())),
                    };
                    let ordinal = self.ordinal;
                    self.ordinal += 1;
                    return Ok(Some(BagMessage { topic, msgtype, ordinal, log_time_ns: m.log_time_ns, data: m.data }));
                }
                Some(Event::Metadata(_)) => {}
            }
        }
    }
}

impl Iterator for Messages {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = self.next_message().transpose();
        if !matches!(item, Some(Ok(_))) {
            self.done = true;
        }
        item
    }
}

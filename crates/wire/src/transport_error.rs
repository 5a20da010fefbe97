//! What can go wrong setting up or using the transport: which operation failed, and iceoryx2's
//! own error (or the file system's) as the cause.

use core::fmt;

use iceoryx2::node::{NodeCleanupFailure, NodeCreationFailure, NodeListFailure};
use iceoryx2::port::listener::{ListenerCreateError, ListenerWaitError};
use iceoryx2::port::notifier::{NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::reader::{EntryHandleError, ReaderCreateError};
use iceoryx2::port::subscriber::SubscriberCreateError;
use iceoryx2::port::writer::WriterCreateError;
use iceoryx2::port::{LoanError, ReceiveError, SendError};
use iceoryx2::prelude::SemanticStringError;
use iceoryx2::service::ServiceDetailsError;
use iceoryx2::service::builder::blackboard::{BlackboardCreateError, BlackboardOpenError};
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError};
use iceoryx2::service::service_name::ServiceNameError;
use iceoryx2::waitset::{WaitSetAttachmentError, WaitSetCreateError, WaitSetRunError};

use crate::WireError;

/// A transport call failed: a node, service or port could not be set up, or a loan, send,
/// receive, notification or wait failed.
///
/// [`std::error::Error::source`] is the cause itself (iceoryx2's error, an I/O error, or the
/// [`WireError`] of a name that failed its check), so it can be downcast; [`TransportError::source`]
/// is the same as a [`TransportCause`] to match on.
#[derive(Debug)]
pub struct TransportError {
    /// What was being done, e.g. `open image service reachline/a/frames`.
    pub op: String,
    /// Why it failed.
    pub source: TransportCause,
}

impl TransportError {
    /// `op` failed because of `source` (any iceoryx2 error in [`TransportCause`], an
    /// [`std::io::Error`] or a name's [`WireError`]).
    pub fn new(op: impl Into<String>, source: impl Into<TransportCause>) -> TransportError {
        TransportError { op: op.into(), source: source.into() }
    }

    /// True when a publish-subscribe service exists with another payload or user-header type:
    /// a build of another [`crate::LAYOUT_VERSION`], or a program with types of its own.
    pub fn is_incompatible_types(&self) -> bool {
        matches!(self.publish_subscribe_open(), Some(PublishSubscribeOpenError::IncompatibleTypes))
    }

    /// True when a service was to be opened (not created) and does not exist.
    pub fn does_not_exist(&self) -> bool {
        use PublishSubscribeOpenError as P;
        matches!(self.publish_subscribe_open(), Some(P::DoesNotExist))
            || matches!(
                self.source,
                TransportCause::EventOpen(EventOpenOrCreateError::EventOpenError(EventOpenError::DoesNotExist))
                    | TransportCause::BlackboardOpen(BlackboardOpenError::DoesNotExist)
            )
    }

    /// Why opening a publish-subscribe service failed, when that is what failed and it existed
    /// (or was thought not to).
    pub fn publish_subscribe_open(&self) -> Option<PublishSubscribeOpenError> {
        match self.source {
            TransportCause::PublishSubscribeOpen(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(e)) => {
                Some(e)
            }
            _ => None,
        }
    }
}

impl fmt::Display for TransportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.source {
            TransportCause::Io(e) => write!(f, "{} failed: {e}", self.op),
            TransportCause::Name(e) => write!(f, "{} failed: {e}", self.op),
            other => write!(f, "iceoryx2 {} failed: {other}", self.op),
        }
    }
}

impl std::error::Error for TransportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.source.as_error())
    }
}

macro_rules! causes {
    ($($(#[$doc:meta])* $variant:ident($error:ty),)*) => {
        /// Why a transport call failed: iceoryx2's own error for the call, kept as it is.
        #[derive(Debug)]
        pub enum TransportCause {
            $($(#[$doc])* $variant($error),)*
        }

        impl TransportCause {
            /// The error itself, e.g. to downcast to iceoryx2's type.
            pub fn as_error(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
                match self {
                    $(TransportCause::$variant(e) => e,)*
                }
            }
        }

        $(impl From<$error> for TransportCause {
            fn from(e: $error) -> TransportCause {
                TransportCause::$variant(e)
            }
        })*
    };
}

causes! {
    /// A reachline name (instance, boundary, stage) failed its check ([`WireError::BadName`]).
    Name(WireError),
    /// iceoryx2 refused a service name.
    ServiceName(ServiceNameError),
    /// iceoryx2 refused a node name, file prefix or path.
    IceoryxName(SemanticStringError),
    /// A file or directory could not be read or removed.
    Io(std::io::Error),
    /// A node could not be created.
    NodeCreate(NodeCreationFailure),
    /// The nodes of an instance could not be listed.
    NodeList(NodeListFailure),
    /// Whether a service exists could not be found out.
    ServiceDetails(ServiceDetailsError),
    /// A dead node's resources could not be removed.
    NodeCleanup(NodeCleanupFailure),
    /// A publish-subscribe service could not be opened or created.
    PublishSubscribeOpen(PublishSubscribeOpenOrCreateError),
    /// An event service could not be opened or created.
    EventOpen(EventOpenOrCreateError),
    /// A blackboard service could not be created.
    BlackboardCreate(BlackboardCreateError),
    /// A blackboard service could not be opened.
    BlackboardOpen(BlackboardOpenError),
    /// A publisher could not be created.
    Publisher(PublisherCreateError),
    /// A subscriber could not be created.
    Subscriber(SubscriberCreateError),
    /// A notifier could not be created.
    Notifier(NotifierCreateError),
    /// A listener could not be created.
    Listener(ListenerCreateError),
    /// A blackboard reader could not be created.
    Reader(ReaderCreateError),
    /// A blackboard writer could not be created.
    Writer(WriterCreateError),
    /// A blackboard entry could not be read.
    Entry(EntryHandleError),
    /// A sample could not be loaned.
    Loan(LoanError),
    /// A sample could not be sent.
    Send(SendError),
    /// A sample could not be received.
    Receive(ReceiveError),
    /// A notification could not be sent.
    Notify(NotifierNotifyError),
    /// Waiting on a listener failed.
    Listen(ListenerWaitError),
    /// A wait set could not be created.
    WaitSetCreate(WaitSetCreateError),
    /// A listener could not be attached to a wait set.
    WaitSetAttach(WaitSetAttachmentError),
    /// Waiting on a wait set failed.
    WaitSetRun(WaitSetRunError),
}

impl fmt::Display for TransportCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self.as_error(), f)
    }
}

#[cfg(test)]
mod tests {
    use std::error::Error;

    use super::*;

    #[test]
    fn keeps_iceoryx2_error_as_the_source_and_tells_incompatible_types_apart() {
        let open = |e| {
            TransportError::new(
                "open image service reachline/a/frames",
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(e),
            )
        };
        let wrong = open(PublishSubscribeOpenError::IncompatibleTypes);
        assert!(wrong.is_incompatible_types() && !wrong.does_not_exist());
        let missing = open(PublishSubscribeOpenError::DoesNotExist);
        assert!(missing.does_not_exist() && !missing.is_incompatible_types());
        let source = wrong.source().expect("a source");
        assert_eq!(
            source.downcast_ref::<PublishSubscribeOpenOrCreateError>(),
            Some(&PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                PublishSubscribeOpenError::IncompatibleTypes
            ))
        );
        assert_eq!(
            wrong.to_string(),
            "iceoryx2 open image service reachline/a/frames failed: \
             PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(IncompatibleTypes)"
        );
        let io = TransportError::new("remove /x", std::io::Error::from(std::io::ErrorKind::PermissionDenied));
        assert!(io.to_string().starts_with("remove /x failed: "), "{io}");
        assert!(io.source().unwrap().downcast_ref::<std::io::Error>().is_some());
    }

    #[test]
    fn is_send_and_sync() {
        fn check<T: Send + Sync + 'static>() {}
        check::<TransportError>();
    }
}

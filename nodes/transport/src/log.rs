//! Every node's tracing: where it goes, the filter a user gets by default, and the one message
//! of a dependency that says nothing and is dropped.

use std::fmt::Debug;

use tracing::field::{Field, Visit};
use tracing::{Event, Subscriber};
use tracing_subscriber::fmt::MakeWriter;
use tracing_subscriber::layer::{Context, Layer, SubscriberExt};
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::EnvFilter;

/// The tracing filter when `RUST_LOG` is unset or invalid: our own information, RustDDS's
/// warnings and errors. RustDDS's information lines (a locator update or a match, per remote
/// entity) came to about 35 000 an hour in each node of the 1 h soak; `RUST_LOG=info` shows them.
pub const DEFAULT_LOG_FILTER: &str = "info,rustdds=warn";

/// Target of the ros2-client events [`QuietUnmatchedCounts`] looks at. ros2-client logs through
/// the `log` crate, whose records reach tracing (tracing-log) with target `log` and their own
/// target in the field [`LOG_TARGET_FIELD`].
const ROS2_CLIENT_NODE_TARGET: &str = "ros2_client::node";
/// The field of a `log` record's event that holds the record's target.
const LOG_TARGET_FIELD: &str = "log.target";
/// How those messages end: ros2-client 0.12's `get_subscription_count` (`get_publisher_count`)
/// logs "… Publisher GUID {…} not known to node." at ERROR and answers 0 — rightly — whenever
/// it is asked about a writer (reader) that no remote reader (writer) has matched yet.
const UNMATCHED_COUNT_SUFFIX: &str = "not known to node.";

/// Drops the ros2-client error [`UNMATCHED_COUNT_SUFFIX`] describes. Our DDS threads ask each
/// port's match count every `MATCH_REFRESH_MS`, so a topic nobody reads over ROS 2 printed it
/// ten times a second per port: 317 000 lines, 76 MB, in the sim's log of the 1 h soak. Every
/// other event passes; the count it comes with (0) is what we use.
struct QuietUnmatchedCounts;

/// What [`QuietUnmatchedCounts`] reads of an event: a `log` record's target, and whether its
/// message ends with [`UNMATCHED_COUNT_SUFFIX`].
#[derive(Default)]
struct UnmatchedCountMessage {
    log_target: Option<String>,
    unmatched: bool,
}

impl Visit for UnmatchedCountMessage {
    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == LOG_TARGET_FIELD {
            self.log_target = Some(value.to_string());
        } else {
            self.record_debug(field, &value);
        }
    }

    fn record_debug(&mut self, field: &Field, value: &dyn Debug) {
        if field.name() == "message" {
            self.unmatched = format!("{value:?}").ends_with(UNMATCHED_COUNT_SUFFIX);
        }
    }
}

impl<S: Subscriber> Layer<S> for QuietUnmatchedCounts {
    fn event_enabled(&self, event: &Event<'_>, _ctx: Context<'_, S>) -> bool {
        let mut seen = UnmatchedCountMessage::default();
        event.record(&mut seen);
        let target = seen.log_target.as_deref().unwrap_or(event.metadata().target());
        !(seen.unmatched && target == ROS2_CLIENT_NODE_TARGET)
    }
}

/// The subscriber [`init_tracing_to`] installs: `writer`, coloured when `colours`, filtered by
/// `RUST_LOG` (default [`DEFAULT_LOG_FILTER`]) and without [`QuietUnmatchedCounts`]'s message.
fn subscriber<W>(writer: W, colours: bool) -> impl Subscriber + Send + Sync
where
    W: for<'a> MakeWriter<'a> + Send + Sync + 'static,
{
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(DEFAULT_LOG_FILTER));
    tracing_subscriber::fmt()
        .with_writer(writer)
        .with_ansi(colours)
        .with_env_filter(filter)
        .finish()
        .with(QuietUnmatchedCounts)
}

/// Sends this process's tracing to `writer`, coloured when `colours`, filtered by `RUST_LOG`
/// (default [`DEFAULT_LOG_FILTER`]) and without [`QuietUnmatchedCounts`]'s message. Does
/// nothing when the process already has a subscriber.
pub fn init_tracing_to<W>(writer: W, colours: bool)
where
    W: for<'a> MakeWriter<'a> + Send + Sync + 'static,
{
    let _ = subscriber(writer, colours).try_init();
}

/// Logs to stderr (see [`init_tracing_to`]); stdout stays for the ready line and summaries.
/// Call once, first thing in `main`.
pub fn init_tracing() {
    init_tracing_to(std::io::stderr, true);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A writer into a shared buffer.
    #[derive(Clone, Default)]
    struct Buffer(Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Buffer {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            self.0.lock().expect("buffer lock").extend_from_slice(bytes);
            Ok(bytes.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_unmatched_count_error_is_dropped_and_every_other_event_passes() {
        let buffer = Buffer::default();
        let writer = buffer.clone();
        // ros2-client logs through the `log` crate, as here (the bridge fmt's init installs).
        let _ = tracing_log::LogTracer::init();
        tracing::subscriber::with_default(subscriber(move || writer.clone(), false), || {
            log::error!(
                target: "ros2_client::node",
                "get_subscription_count: Publisher GUID GUID {{ 0102 }} not known to node."
            );
            tracing::error!(
                target: "ros2_client::node",
                "get_publisher_count: Subscription GUID GUID {{ 0304 }} not known to node."
            );
            log::error!(target: "ros2_client::node", "a real ros2-client error");
            log::error!(target: "fracsim_sim", "ours via log, ending not known to node.");
            tracing::error!(target: "fracsim_sim", "ours, ending not known to node.");
        });
        let text = String::from_utf8(buffer.0.lock().expect("buffer lock").clone()).expect("utf-8");
        assert!(!text.contains("GUID"), "{text}");
        assert!(text.contains("a real ros2-client error"), "{text}");
        assert!(text.contains("ours via log, ending not known to node."), "{text}");
        assert!(text.contains("ours, ending not known to node."), "{text}");
    }
}

//! The measured state (`[faults.state]`): the state as the controller's sensors report it. The
//! sim publishes it every tick on the model's measured-state topic
//! ([`fracsim_msgs::MEASURED_STATE_TOPICS`]), with the seq and stamp of the tick, beside the
//! true state, so a lockstep controller still answers every tick and the recording keeps both.
//! The faults act on the state fields the controller reads (its x); the other fields
//! (accelerations, the applied inputs) are copied as they are.

use fracsim_msgs::ControlledState;
use fracsim_scenario::InputFaults;
use fracsim_transport::ports::{FanoutPublisher, PortMessage, PortOpener, Transports};
use fracsim_transport::{Publisher, TransportError};

use crate::faults::{FaultCounts, FaultedInput};

/// Stream constant mixed into `faults.seed` for the state's faults.
const STATE_STREAM: u64 = 0x7374_6174;

/// The measured-state publisher with the state's faults.
pub struct MeasuredState<M: PortMessage + ControlledState<N>, const N: usize> {
    faults: FaultedInput<N>,
    port: FanoutPublisher<M>,
    topic: &'static str,
}

impl<M: PortMessage + ControlledState<N>, const N: usize> MeasuredState<M, N> {
    /// Opens `topic` with the faults `spec` at tick length `step_s`, drawing from `seed`'s
    /// state stream.
    pub fn open<R: PortOpener>(
        transports: &Transports<R>,
        topic: &'static str,
        spec: InputFaults,
        step_s: f64,
        seed: u64,
    ) -> Result<Self, TransportError> {
        let faults = FaultedInput::new(spec, step_s, seed ^ STATE_STREAM);
        Ok(Self { faults, port: transports.publisher(topic)?, topic })
    }

    /// The measured state of the tick of `truth` (its seq), published.
    pub fn publish(&mut self, truth: &M) -> Result<(), TransportError> {
        let applied = self.faults.apply(truth.seq(), Some(truth.seq()), truth.x());
        self.port.publish(&truth.with_x(applied.value))
    }

    /// What the faults did so far.
    pub fn counts(&self) -> FaultCounts {
        self.faults.counts()
    }

    /// Samples the publisher dropped.
    pub fn dropped(&self) -> u64 {
        self.port.dropped()
    }

    /// The topic and the port (for the wait for matched subscribers).
    pub fn port(&self) -> (&'static str, &FanoutPublisher<M>) {
        (self.topic, &self.port)
    }
}

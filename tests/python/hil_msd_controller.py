"""A controller written outside fracsim, on ROS 2 topics with Eclipse Cyclone DDS.

It joins a running mass-spring-damper rig whose nodes talk ROS 2 (docs/hil.md):

    ROS_DOMAIN_ID=7 run.sh msd-state-feedback --set sim.mode=realtime \\
        --set 'transport.transports=["ros2"]' --set transport.ros2.stream_delivery=reliable \\
        --external controller
    python3 hil_msd_controller.py --domain 7 --namespace run_123_4 --msg-dir msgs/msg

and closes the loop with full-state feedback u = -K x + N r, K = [99, 18], N = 100 (poles -10,
-10 for m = 1, k = 1, d = 2: seed 001), r a unit step at t = 0. The contract it follows:

- reads ``/<ns>/fracsim/msd/state`` (fracsim_msgs/msg/MsdState) and ``/<ns>/fracsim/status``
  (SimStatus: a FINISHED, STOPPED, DIVERGED or FAILED flag ends the run);
- for each state k writes ``/<ns>/fracsim/reference`` (Reference k) then ``/<ns>/fracsim/command``
  (Command k), stamped as state k, before the sim's next tick;
- QoS: states and status reliable here (the rig's ``stream_delivery = "reliable"``: a best-effort
  state 0 could be lost while discovery completes), commands and references reliable keep-last 10,
  all volatile;
- it answers nothing until its writers have matched the rig's readers (sim and recorder): a
  command sent before that would be lost (volatile), and the sim waits for its first one.

The IDL types are built from the shipped ``msgs/msg/*.msg`` (fracsim_dds.py), as rosidl would.
Prints ``ANSWERED n`` at the end; exit 2 if the rig never appeared.
"""

import argparse
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import fracsim_dds as fd

K = (99.0, 18.0)
N_BAR = 100.0
STEP = 1.0
FINAL_FLAGS = 2 | 4 | 8 | 64  # DIVERGED | FINISHED | FAILED | STOPPED (SimStatus.msg)
# The rig's readers of the command: the sim and the recorder.
RIG_READERS = 2


def qos(depth):
    return Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--namespace", required=True)
    ap.add_argument("--msg-dir", required=True)
    ap.add_argument("--join-timeout-s", type=float, default=60.0)
    a = ap.parse_args()

    ns = "/" + a.namespace.strip("/") if a.namespace else ""
    state_t, _ = fd.make_type(a.msg_dir, "fracsim_msgs/msg/MsdState")
    status_t, _ = fd.make_type(a.msg_dir, "fracsim_msgs/msg/SimStatus")
    command_t, _ = fd.make_type(a.msg_dir, "fracsim_msgs/msg/Command")
    reference_t, _ = fd.make_type(a.msg_dir, "fracsim_msgs/msg/Reference")
    dp = DomainParticipant(a.domain)
    topic = lambda name, cls: Topic(dp, f"rt{ns}/fracsim/{name}", cls)  # noqa: E731
    states = DataReader(dp, topic("msd/state", state_t), qos=qos(1000))
    status = DataReader(dp, topic("status", status_t), qos=qos(100))
    references = DataWriter(dp, topic("reference", reference_t), qos=qos(10))
    commands = DataWriter(dp, topic("command", command_t), qos=qos(10))

    deadline = time.monotonic() + a.join_timeout_s
    while min(len(w.get_matched_subscriptions()) for w in (references, commands)) < RIG_READERS:
        if time.monotonic() > deadline:
            fd.log(f"hil_msd_controller: the rig's readers never matched in {a.join_timeout_s} s")
            return 2
        time.sleep(0.005)
    fd.log(f"hil_msd_controller: joined {ns or '/'}: answering states")

    answered, last = 0, -1
    while True:
        for s in status.take(N=100):
            if not isinstance(s, InvalidSample) and s.flags & FINAL_FLAGS:
                for st in states.take(N=1000):
                    if not isinstance(st, InvalidSample) and st.seq > last:
                        answer(st, reference_t, command_t, references, commands)
                        answered += 1
                print(f"ANSWERED {answered}", flush=True)
                fd.log(f"hil_msd_controller: the run ended at tick {s.seq}")
                return 0
        got = states.take(N=1000)
        for st in got:
            if isinstance(st, InvalidSample) or st.seq <= last:
                continue
            answer(st, reference_t, command_t, references, commands)
            last = st.seq
            answered += 1
        if not got:
            time.sleep(0.0001)


def answer(state, reference_t, command_t, references, commands):
    """Reference k, then Command k, for state k."""
    u = -K[0] * state.y - K[1] * state.dy + N_BAR * STEP
    references.write(reference_t(stamp=state.stamp, seq=state.seq, r=STEP))
    commands.write(command_t(stamp=state.stamp, seq=state.seq, u1=u, u2=0.0))


if __name__ == "__main__":
    sys.exit(main())

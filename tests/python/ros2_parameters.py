"""A ROS 2 parameter client on Eclipse Cyclone DDS with the rcl_interfaces types: what
``ros2 param list/get/set`` sends, from an implementation independent of ros2-client.

Usage: ros2_parameters.py --domain D --node /NAMESPACE/NODE STEP...
STEP: ``list`` | ``get:NAME`` | ``set:NAME=VALUE`` (VALUE: a number, or numbers in brackets:
``[-1.0,-2.0]``) | ``sleep:S`` | ``nodes`` (the ROS 2 nodes of the domain as ``ros2 node list``
shows them, from ``ros_discovery_info``: rmw_dds_common's ParticipantEntitiesInfo, Jazzy's
16-byte GIDs).

The services are the node's ``rq/<node>/<service>Request`` and ``rr/<node>/<service>Reply``
topics with the types ``rcl_interfaces::srv::dds_::<Service>_Request_`` / ``_Response_``,
payloads without a request header (the RPC-over-DDS "enhanced" mapping ros2-client serves, as
rmw_fastrtps does). Prints one JSON line per step: ``{"step": ..., "result": ...}``; a request
without a reply within ``--timeout-s`` is sent again, then fails the script (exit 1).
"""

import argparse
import json
import sys
import time
from dataclasses import dataclass

import cyclonedds.idl.types as t
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

# rcl_interfaces/msg/ParameterType
PARAMETER_DOUBLE = 3
PARAMETER_DOUBLE_ARRAY = 8


@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: t.uint8
    bool_value: bool
    integer_value: t.int64
    double_value: t.float64
    string_value: str
    byte_array_value: t.sequence[t.uint8]
    bool_array_value: t.sequence[bool]
    integer_array_value: t.sequence[t.int64]
    double_array_value: t.sequence[t.float64]
    string_array_value: t.sequence[str]


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str
    value: ParameterValue


@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
class ListParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::ListParametersResult_"):
    names: t.sequence[str]
    prefixes: t.sequence[str]


@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    parameters: t.sequence[Parameter]


@dataclass
class SetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    results: t.sequence[SetParametersResult]


@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    names: t.sequence[str]


@dataclass
class GetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    values: t.sequence[ParameterValue]


@dataclass
class ListParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    prefixes: t.sequence[str]
    depth: t.uint64


@dataclass
class ListParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"):
    result: ListParametersResult


@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: t.array[t.uint8, 16]


@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: str
    node_name: str
    reader_gid_seq: t.sequence[Gid]
    writer_gid_seq: t.sequence[Gid]


@dataclass
class ParticipantEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
    gid: Gid
    node_entities_info_seq: t.sequence[NodeEntitiesInfo]


def node_list(reader, listen_s=2.0):
    """Fully qualified names of the nodes the domain's participants announce (latest per participant)."""
    latest = {}
    end = time.monotonic() + listen_s
    while time.monotonic() < end:
        for info in reader.take(N=100):
            if isinstance(info, ParticipantEntitiesInfo):
                latest[bytes(info.gid.data)] = info
        time.sleep(0.05)
    names = set()
    for info in latest.values():
        for node in info.node_entities_info_seq:
            ns = node.node_namespace.rstrip("/")
            names.add(f"{ns}/{node.node_name}")
    return sorted(names)


SERVICES = {
    "set_parameters": (SetParametersRequest, SetParametersResponse),
    "get_parameters": (GetParametersRequest, GetParametersResponse),
    "list_parameters": (ListParametersRequest, ListParametersResponse),
}

QOS = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.Durability.Volatile,
    Policy.History.KeepLast(10),
)


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def value_of(text):
    """A ParameterValue from ``1.5`` or ``[1.0,2.0]``."""
    empty = dict(bool_value=False, integer_value=0, double_value=0.0, string_value="",
                 byte_array_value=[], bool_array_value=[], integer_array_value=[],
                 double_array_value=[], string_array_value=[])
    text = text.strip()
    if text.startswith("["):
        numbers = [float(x) for x in text.strip("[]").split(",") if x.strip()]
        return ParameterValue(type=PARAMETER_DOUBLE_ARRAY, **{**empty, "double_array_value": numbers})
    return ParameterValue(type=PARAMETER_DOUBLE, **{**empty, "double_value": float(text)})


def plain(value):
    """A ParameterValue as JSON: its type and the value of that type."""
    if value.type == PARAMETER_DOUBLE:
        return {"type": value.type, "value": value.double_value}
    if value.type == PARAMETER_DOUBLE_ARRAY:
        return {"type": value.type, "value": list(value.double_array_value)}
    return {"type": value.type}


class Service:
    """One service of the node: a request writer and a reply reader."""

    def __init__(self, dp, node, name):
        req_cls, rep_cls = SERVICES[name]
        self.name = name
        self.writer = DataWriter(dp, Topic(dp, f"rq{node}/{name}Request", req_cls), qos=QOS)
        self.reader = DataReader(dp, Topic(dp, f"rr{node}/{name}Reply", rep_cls), qos=QOS)

    def matched(self):
        return self.writer.get_matched_subscriptions() and self.reader.get_matched_publications()

    def call(self, request, timeout_s):
        for attempt in range(2):
            self.writer.write(request)
            end = time.monotonic() + timeout_s
            while time.monotonic() < end:
                replies = self.reader.take(N=1)
                if replies:
                    return replies[0]
                time.sleep(0.01)
            log(f"{self.name}: no reply within {timeout_s} s (attempt {attempt + 1})")
        raise TimeoutError(f"{self.name}: no reply")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--node", required=True, help="fully qualified node name, /ns/name")
    ap.add_argument("--timeout-s", type=float, default=5.0)
    ap.add_argument("--discovery-s", type=float, default=30.0)
    ap.add_argument("steps", nargs="+")
    args = ap.parse_args()
    dp = DomainParticipant(args.domain)
    discovery = DataReader(
        dp,
        Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo),
        qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal,
                Policy.History.KeepLast(100)),
    )
    services = {name: Service(dp, args.node, name) for name in SERVICES}
    end = time.monotonic() + args.discovery_s
    while not all(s.matched() for s in services.values()):
        if time.monotonic() > end:
            log(f"the parameter services of {args.node} were not discovered within {args.discovery_s} s")
            return 1
        time.sleep(0.05)
    # Both sides must have seen each other's endpoints (volatile replies).
    time.sleep(0.5)
    for step in args.steps:
        kind, _, arg = step.partition(":")
        if kind == "list":
            rep = services["list_parameters"].call(ListParametersRequest(prefixes=[], depth=0), args.timeout_s)
            result = sorted(rep.result.names)
        elif kind == "get":
            rep = services["get_parameters"].call(GetParametersRequest(names=[arg]), args.timeout_s)
            result = [plain(v) for v in rep.values]
        elif kind == "set":
            name, _, text = arg.partition("=")
            request = SetParametersRequest(parameters=[Parameter(name=name, value=value_of(text))])
            rep = services["set_parameters"].call(request, args.timeout_s)
            result = [{"successful": r.successful, "reason": r.reason} for r in rep.results]
        elif kind == "nodes":
            result = node_list(discovery)
        elif kind == "sleep":
            time.sleep(float(arg))
            result = None
        else:
            log(f"unknown step {step!r}")
            return 2
        print(json.dumps({"step": step, "result": result}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

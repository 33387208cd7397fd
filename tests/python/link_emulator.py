"""A lossy, slow Ethernet link between two interfaces, for the two-host tests.

    link_emulator.py IF_A IF_B --loss P --delay-ms D --seed S --ready FILE --stats FILE

Run inside a network namespace of its own that holds the two ends IF_A and IF_B (veth pairs
whose other ends are the two "hosts"), it forwards every Ethernet frame from one interface to
the other, dropping each with probability P and sending the rest D ms after it arrived, in
order. It stands in for `tc qdisc ... netem loss P delay D`, which needs sch_netem in the
kernel (this VM's kernel is built without it, CONFIG_NET_SCH_NETEM unset).

veth hands frames on with their UDP checksum left to the receiver (checksum offload), which
a frame re-sent from a packet socket no longer gets: the UDP checksum of every unfragmented
IPv4 datagram is therefore recomputed before sending.

It writes FILE (--ready) once both sockets are bound, and on SIGTERM the counts per
direction (frames forwarded, dropped) as JSON to --stats, then exits 0.
"""

import argparse
import heapq
import json
import random
import select
import signal
import socket
import struct
import sys
import threading
import time

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4
ETH_HEADER = 14


def checksum16(data: bytes) -> int:
    """The Internet checksum (RFC 1071) of `data`."""
    if len(data) % 2:
        data += b"\0"
    total = sum(struct.unpack(f"!{len(data) // 2}H", data))
    while total >> 16:
        total = (total & 0xFFFF) + (total >> 16)
    return ~total & 0xFFFF


def fix_udp_checksum(frame: bytes) -> bytes:
    """`frame` with the UDP checksum of an unfragmented IPv4 datagram recomputed."""
    if len(frame) < ETH_HEADER + 20 or frame[12:14] != b"\x08\x00":
        return frame
    ip = ETH_HEADER
    ihl = (frame[ip] & 0x0F) * 4
    proto = frame[ip + 9]
    flags_frag = struct.unpack("!H", frame[ip + 6 : ip + 8])[0]
    if proto != 17 or flags_frag & 0x3FFF:  # not UDP, or a fragment (MF set or an offset)
        return frame
    total_len = struct.unpack("!H", frame[ip + 2 : ip + 4])[0]
    udp = ip + ihl
    segment = bytearray(frame[udp : ip + total_len])
    if len(segment) < 8:
        return frame
    segment[6:8] = b"\0\0"
    pseudo = frame[ip + 12 : ip + 20] + struct.pack("!BBH", 0, 17, len(segment))
    value = checksum16(bytes(pseudo) + bytes(segment)) or 0xFFFF
    segment[6:8] = struct.pack("!H", value)
    return frame[:udp] + bytes(segment) + frame[ip + total_len :]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("if_a")
    p.add_argument("if_b")
    p.add_argument("--loss", type=float, default=0.0)
    p.add_argument("--delay-ms", type=float, default=0.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--ready", required=True)
    p.add_argument("--stats", required=True)
    args = p.parse_args()
    if not 0.0 <= args.loss < 1.0 or args.delay_ms < 0.0:
        print("link_emulator: --loss must be in [0, 1) and --delay-ms >= 0", file=sys.stderr)
        return 2

    socks = {}
    for name in (args.if_a, args.if_b):
        s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        s.bind((name, 0))
        s.setblocking(False)
        socks[name] = s
    peer = {args.if_a: args.if_b, args.if_b: args.if_a}
    rng = random.Random(args.seed)
    stats = {f"{a}->{peer[a]}": {"forwarded": 0, "dropped": 0} for a in socks}
    queue = []  # (due, order, out interface, frame)
    order = 0
    lock = threading.Condition()
    stop = threading.Event()

    def sender():
        while not stop.is_set():
            with lock:
                while not queue and not stop.is_set():
                    lock.wait(0.05)
                if stop.is_set():
                    return
                due = queue[0][0]
                wait = due - time.monotonic()
                if wait > 0:
                    lock.wait(wait)
                    continue
                _, _, out, frame = heapq.heappop(queue)
            try:
                socks[out].send(frame)
            except OSError:
                pass

    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    thread = threading.Thread(target=sender, daemon=True)
    thread.start()
    with open(args.ready, "w") as f:
        f.write("ready\n")
    by_fd = {s.fileno(): name for name, s in socks.items()}
    delay_s = args.delay_ms / 1000.0
    while not stop.is_set():
        try:
            ready, _, _ = select.select(list(by_fd), [], [], 0.1)
        except InterruptedError:
            continue
        for fd in ready:
            name = by_fd[fd]
            while True:
                try:
                    frame, addr = socks[name].recvfrom(65535)
                except BlockingIOError:
                    break
                if addr[2] == PACKET_OUTGOING:  # our own send on this interface
                    continue
                key = f"{name}->{peer[name]}"
                if rng.random() < args.loss:
                    stats[key]["dropped"] += 1
                    continue
                stats[key]["forwarded"] += 1
                with lock:
                    order += 1
                    heapq.heappush(queue, (time.monotonic() + delay_s, order, peer[name], fix_udp_checksum(frame)))
                    lock.notify()
    with lock:
        lock.notify()
    with open(args.stats, "w") as f:
        json.dump(stats, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())

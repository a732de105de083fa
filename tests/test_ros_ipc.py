"""Messages of ampsphere_msgs pass between separate rclpy node processes over Fast DDS."""

import json
import os
import socket
import struct
import threading
import time

from graphtools import AMPSPHERE, wait_for
import pytest


class OffHostUdpWatch:
    """Count UDP packets this machine sends on non-loopback interfaces to or from DDS ports.

    DDS uses ports 7400 + 250 * domain_id ... + 249 (RTPS well-known ports). Needs a raw packet
    socket (root); unavailable elsewhere.
    """

    def __init__(self, domain_id):
        self.low = 7400 + 250 * domain_id
        self.high = self.low + 250
        self.hits = []
        self._stop = threading.Event()
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
        self.sock.settimeout(0.1)
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.is_set():
            try:
                pkt, addr = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            ifname, _, pkttype = addr[0], addr[1], addr[2]
            if ifname == 'lo' or pkttype != socket.PACKET_OUTGOING:
                continue
            if len(pkt) < 42 or pkt[12:14] != b'\x08\x00' or pkt[23] != 17:
                continue
            ihl = (pkt[14] & 0x0F) * 4
            sport, dport = struct.unpack('!HH', pkt[14 + ihl:14 + ihl + 4])
            if self.low <= sport < self.high or self.low <= dport < self.high:
                self.hits.append((ifname, socket.inet_ntoa(pkt[30:34]), dport))

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self.thread.join()
        self.sock.close()


def _watch_or_none():
    try:
        return OffHostUdpWatch(int(os.environ['ROS_DOMAIN_ID']))
    except PermissionError:
        return None


@pytest.mark.graph
def test_rcframe_passes_between_two_node_processes(processes):
    """If one process publishes RcFrames, then another receives them with every field intact.

    While they talk, no DDS packet of this test's domain leaves on a non-loopback interface.
    """
    watch = _watch_or_none()
    with watch or _NullContext():
        listener = processes.start([AMPSPHERE, 'exec', 'python3', 'tests/helpers/rc_listener.py',
                                    '--count', '5'])
        hello = json.loads(listener.stdout.readline())
        assert hello['domain_id'] == int(os.environ['ROS_DOMAIN_ID'])
        assert hello['discovery_range'] == 'LOCALHOST'
        processes.start([AMPSPHERE, 'exec', 'python3', 'tests/helpers/rc_talker.py'])
        frames = []

        def five_frames():
            line = listener.stdout.readline()
            if line:
                frames.append(json.loads(line))
            return len(frames) >= 5 or listener.poll() is not None

        wait_for(five_frames, timeout=60, message='five RcFrames at the listener')
        listener.wait(timeout=30)
        time.sleep(0.2)  # let the packet watch see the tail of the exchange
    assert len(frames) == 5
    sequences = [f['sequence'] for f in frames]
    assert sequences == sorted(sequences) and len(set(sequences)) == 5
    for f in frames:
        assert f['transmitter_id'] == 0x5A17
        assert f['frame_id'] == 'transmitter'
        assert f['channels_us'] == [1000 + 100 * i + f['sequence'] % 7 for i in range(9)]
        assert f['stamp_ns'] > 0
    if watch is not None:
        assert watch.hits == [], f'DDS traffic left loopback: {watch.hits[:5]}'


class _NullContext:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False

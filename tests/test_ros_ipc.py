"""Messages of ampsphere_msgs pass between separate rclpy node processes over Fast DDS."""

import json
import os
import socket
import struct
import threading
import time

from graphtools import AMPSPHERE, wait_for
import pytest


class DdsUdpWatch:
    """Watch the UDP packets of this test's DDS domain on every interface, IPv4 and IPv6.

    DDS uses ports 7400 + 250 * domain_id ... + 249 (RTPS well-known ports). ``hits``: packets
    this machine sends on a non-loopback interface; ``loopback``: those seen on ``lo`` (the
    proof that the capture works). Needs a raw packet socket (root or CAP_NET_RAW); a test
    that cannot open one fails rather than passing unchecked.
    """

    def __init__(self, domain_id):
        self.low = 7400 + 250 * domain_id
        self.high = self.low + 250
        self.hits = []
        self.loopback = 0
        self._stop = threading.Event()
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
        self.sock.settimeout(0.1)
        self.thread = threading.Thread(target=self._run, daemon=True)

    @staticmethod
    def udp_ports(pkt):
        """Return (source address, destination address, sport, dport) of a UDP frame or None."""
        ethertype = pkt[12:14]
        if ethertype == b'\x08\x00' and len(pkt) >= 42 and pkt[23] == 17:  # IPv4, UDP
            ihl = (pkt[14] & 0x0F) * 4
            sport, dport = struct.unpack('!HH', pkt[14 + ihl:18 + ihl])
            return (socket.inet_ntop(socket.AF_INET, pkt[26:30]),
                    socket.inet_ntop(socket.AF_INET, pkt[30:34]), sport, dport)
        if ethertype == b'\x86\xdd' and len(pkt) >= 62 and pkt[20] == 17:  # IPv6, UDP
            sport, dport = struct.unpack('!HH', pkt[54:58])
            return (socket.inet_ntop(socket.AF_INET6, pkt[22:38]),
                    socket.inet_ntop(socket.AF_INET6, pkt[38:54]), sport, dport)
        return None

    def _run(self):
        while not self._stop.is_set():
            try:
                pkt, addr = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            ifname, pkttype = addr[0], addr[2]
            udp = self.udp_ports(pkt)
            if udp is None or not (self.low <= udp[2] < self.high or
                                   self.low <= udp[3] < self.high):
                continue
            if ifname == 'lo':
                self.loopback += 1
            elif pkttype == socket.PACKET_OUTGOING:
                self.hits.append((ifname, *udp))

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self.thread.join()
        self.sock.close()


def _watch():
    try:
        return DdsUdpWatch(int(os.environ['ROS_DOMAIN_ID']))
    except (PermissionError, OSError) as err:
        pytest.fail(f'cannot capture packets to check that DDS stays on loopback ({err}); '
                    'run as root or give python CAP_NET_RAW')


def test_the_packet_watch_parses_ipv4_and_ipv6_udp():
    eth = b'\x00' * 12
    ip4 = bytes([0x45, 0, 0, 0, 0, 0, 0, 0, 64, 17, 0, 0, 192, 0, 2, 2, 239, 255, 0, 1])
    v4 = eth + b'\x08\x00' + ip4 + struct.pack('!HHHH', 7650, 7400, 8, 0)
    assert DdsUdpWatch.udp_ports(v4) == ('192.0.2.2', '239.255.0.1', 7650, 7400)
    ip6 = bytes([0x60, 0, 0, 0, 0, 8, 17, 64]) + socket.inet_pton(socket.AF_INET6, 'fd00::2') \
        + socket.inet_pton(socket.AF_INET6, 'ff02::1')
    v6 = eth + b'\x86\xdd' + ip6 + struct.pack('!HHHH', 7651, 7401, 8, 0)
    assert DdsUdpWatch.udp_ports(v6) == ('fd00::2', 'ff02::1', 7651, 7401)
    tcp6 = v6[:20] + b'\x06' + v6[21:]
    assert DdsUdpWatch.udp_ports(tcp6) is None


@pytest.mark.graph
def test_rcframe_passes_between_two_node_processes(processes):
    """If one process publishes RcFrames, then another receives them with every field intact.

    While they talk, no DDS packet of this test's domain leaves on a non-loopback interface
    (IPv4 or IPv6), and the watch saw the exchange on lo (else it could not have seen a leak).
    """
    watch = _watch()
    with watch:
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
    assert watch.loopback > 0, 'the packet watch saw no DDS packet even on lo: capture broken'
    assert watch.hits == [], f'DDS traffic left loopback: {watch.hits[:5]}'


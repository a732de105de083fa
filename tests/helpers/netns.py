"""Test helper: a private network of Linux network namespaces, and a watch on the host's links.

:class:`Lab` makes a few network namespaces of its own (names carry the test's PID) on one
link-local subnet, 169.254.N.0/24: the first namespace, the hub, holds a bridge ``br0``
(address .1); every other namespace is joined to the bridge by a veth pair whose ends are
created directly inside the namespaces (``ip link add ... peer ... netns``), so that no
interface of the lab ever exists in the host's namespace. :meth:`Lab.destroy` deletes the
namespaces, and with them every veth and the bridge. Nothing here starts a process.

:class:`HostWatch` watches the host namespace's own interfaces while a test runs: an
``AF_PACKET`` socket sees every frame sent or received on them (outgoing frames included) and
counts those attributable to the lab -- IPv4 with an address in the lab's subnet or to the
RTPS multicast group 239.255.0.1, or UDP (IPv4 or IPv6) from or to a DDS port of the test's
domain id -- besides
the host interfaces' ``tx_packets`` counters (which include unrelated background traffic).
"""

import ipaddress
import os
from pathlib import Path
import select
import shutil
import socket
import struct
import subprocess
import threading

ETH_P_ALL = 0x0003
ETH_P_IP = 0x0800
ETH_P_IPV6 = 0x86DD
RTPS_MULTICAST = ipaddress.IPv4Address('239.255.0.1')
HUB_BRIDGE = 'br0'
LINK = 'link0'  # a spoke's end of its veth pair


def netns_unavailable():
    """Return why network namespaces cannot be made here, or '' if they can."""
    if os.geteuid() != 0:
        return 'needs root: ip netns add needs CAP_SYS_ADMIN and CAP_NET_ADMIN'
    if shutil.which('ip') is None:
        return 'iproute2 (ip) is not installed'
    probe = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True, check=False)
    if probe.returncode != 0:
        return f'ip netns is unavailable: {probe.stderr.strip()}'
    return ''


def dds_ports(domain_id):
    """UDP ports of a ROS domain (RTPS 2.x defaults: PB 7400, DG 250, PG 2, d0..d3 0, 10, 1, 11).

    Discovery multicast 7400 + 250 d, user multicast + 1; unicast of participant p at
    7400 + 250 d + 10 + 2 p (discovery) and + 11 + 2 p (user), p in 0-119 (Fast DDS' limit).
    """
    base = 7400 + 250 * domain_id
    return set(range(base, base + 2)) | set(range(base + 10, base + 12 + 2 * 119))


def _ip(*args):
    proc = subprocess.run(['ip', *args], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f'ip {" ".join(args)}: {proc.stderr.strip()}')
    return proc.stdout


class Lab:
    """Network namespaces ``amp<pid><role>`` on the link-local subnet 169.254.N.0/24."""

    def __init__(self, roles, subnet_octet=None):
        tag = f'amp{os.getpid()}'
        self.namespaces = {role: f'{tag}{role}'[:15] for role in roles}
        octet = subnet_octet if subnet_octet is not None else 1 + os.getpid() % 254
        self.subnet = ipaddress.IPv4Network(f'169.254.{octet}.0/24')
        hosts = list(self.subnet.hosts())
        self.address = {role: str(hosts[i]) for i, role in enumerate(roles)}
        self.hub = roles[0]
        self.made = []

    def interface(self, role):
        return HUB_BRIDGE if role == self.hub else LINK

    def create(self):
        """Make the namespaces, the bridge and the veth pairs, and bring every link up."""
        for role, ns in self.namespaces.items():
            _ip('netns', 'add', ns)
            self.made.append(ns)
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
        hub = self.namespaces[self.hub]
        _ip('-n', hub, 'link', 'add', HUB_BRIDGE, 'type', 'bridge', 'mcast_snooping', '0')
        _ip('-n', hub, 'link', 'set', HUB_BRIDGE, 'up')
        for role, ns in self.namespaces.items():
            if role != self.hub:
                port = f'to_{role}'[:15]
                _ip('-n', hub, 'link', 'add', port, 'type', 'veth', 'peer', 'name', LINK,
                    'netns', ns)
                _ip('-n', hub, 'link', 'set', port, 'master', HUB_BRIDGE, 'up')
            dev = self.interface(role)
            _ip('-n', ns, 'addr', 'add', f'{self.address[role]}/{self.subnet.prefixlen}',
                'dev', dev)
            _ip('-n', ns, 'link', 'set', dev, 'up')
            # No default route: multicast (DDS discovery) needs a route of its own.
            _ip('-n', ns, 'route', 'replace', '224.0.0.0/4', 'dev', dev)

    def command(self, role, argv):
        """``argv`` run inside the namespace of ``role`` (ip netns exec execs it: same pid)."""
        return ['ip', 'netns', 'exec', self.namespaces[role], *argv]

    def arm_cut(self, role):
        """Start an ``ip -batch`` in the namespace of ``role`` that waits for :meth:`cut`.

        So that the cut is one line written to a running process, not a process start (which
        takes tens of ms on a loaded machine) after the time taken as the cut's.
        """
        self._cutter = subprocess.Popen(['ip', '-n', self.namespaces[role], '-batch', '-'],
                                        stdin=subprocess.PIPE, text=True)
        self._cut_line = f'link set dev {self.interface(role)} down\n'

    def cut(self):
        """Take the armed link down (its veth end): that namespace is cut off."""
        self._cutter.stdin.write(self._cut_line)
        self._cutter.stdin.flush()

    def _disarm(self):
        cutter, self._cutter = getattr(self, '_cutter', None), None
        if cutter is not None:
            cutter.stdin.close()
            try:
                return cutter.wait(timeout=10)
            except subprocess.TimeoutExpired:
                cutter.kill()
                return cutter.wait()
        return 0

    def restore(self, role):
        """Bring the link of ``role`` up again, with its multicast route (a down link lost it)."""
        assert self._disarm() == 0, 'ip -batch failed to take the link down'
        ns, dev = self.namespaces[role], self.interface(role)
        _ip('-n', ns, 'link', 'set', dev, 'up')
        _ip('-n', ns, 'route', 'replace', '224.0.0.0/4', 'dev', dev)

    def destroy(self):
        """Delete every namespace this lab made (their veths and bridge go with them)."""
        errors = []
        self._disarm()
        for ns in reversed(self.made):
            proc = subprocess.run(['ip', 'netns', 'del', ns], capture_output=True, text=True,
                                  check=False)
            if proc.returncode != 0:
                errors.append(f'{ns}: {proc.stderr.strip()}')
        self.made = []
        return errors

    def leftovers(self):
        """Names of this lab's namespaces that still exist."""
        listed = _ip('netns', 'list')
        present = {line.split()[0] for line in listed.splitlines() if line.strip()}
        return sorted(present & set(self.namespaces.values()))


def host_interfaces():
    """{name: tx_packets} of the host namespace's interfaces other than loopback."""
    out = {}
    for entry in Path('/sys/class/net').iterdir():
        if entry.name == 'lo':
            continue
        try:
            out[entry.name] = int((entry / 'statistics' / 'tx_packets').read_text())
        except (OSError, ValueError):
            continue
    return out


def host_addresses():
    """Every IPv4 address of the host namespace's interfaces (``ip -4 -o addr``)."""
    return [line.split()[3] for line in _ip('-4', '-o', 'addr').splitlines() if line.strip()]


class HostWatch:
    """Count the frames on the host namespace's interfaces, and those attributable to a lab."""

    def __init__(self, subnet, ports):
        self.subnet, self.ports = subnet, set(ports)
        self.frames = {}  # interface -> frames seen
        self.attributable = []  # (interface, src, dst, dst port) of the lab's or domain's
        self.marker_seen = False
        self.marker = b'ampsphere-hostwatch-' + os.urandom(8).hex().encode()
        self._stop = threading.Event()
        self._sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self):
        self.tx_before = host_interfaces()
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(timeout=5)
        self._sock.close()
        self.tx_after = host_interfaces()

    def send_marker(self):
        """Send one UDP datagram to 127.0.0.1 (it never leaves the host) that the watch must see.

        A check that the capture works: it has to see this frame on ``lo``.
        """
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(self.marker, ('127.0.0.1', 9))

    def tx_delta(self):
        return {name: self.tx_after.get(name, 0) - count
                for name, count in self.tx_before.items()}

    def _run(self):
        while not self._stop.is_set():
            ready, _, _ = select.select([self._sock], [], [], 0.1)
            if not ready:
                continue
            try:
                frame, addr = self._sock.recvfrom(65535)
            except OSError:
                return
            self._classify(addr[0], frame)

    def _classify(self, interface, frame):
        if interface == 'lo':
            if self.marker in frame:
                self.marker_seen = True
            return
        self.frames[interface] = self.frames.get(interface, 0) + 1
        parsed = parse_ip(frame)
        if parsed is None:
            return
        src, dst, ports = parsed
        if any(a.version == 4 and (a in self.subnet or a == RTPS_MULTICAST) for a in (src, dst)) \
                or self.ports & set(ports):
            self.attributable.append((interface, str(src), str(dst), ports))


def parse_ip(frame):
    """(source, destination, (sport, dport) if UDP else ()) of an Ethernet IPv4/IPv6 frame."""
    ethertype = struct.unpack('!H', frame[12:14])[0] if len(frame) >= 14 else None
    if ethertype == ETH_P_IP and len(frame) >= 34:
        ihl = (frame[14] & 0x0F) * 4
        src, dst = ipaddress.IPv4Address(frame[26:30]), ipaddress.IPv4Address(frame[30:34])
        proto, udp = frame[23], 14 + ihl
    elif ethertype == ETH_P_IPV6 and len(frame) >= 54:
        src, dst = ipaddress.IPv6Address(frame[22:38]), ipaddress.IPv6Address(frame[38:54])
        proto, udp = frame[20], 54
    else:
        return None
    ports = struct.unpack('!HH', frame[udp:udp + 4]) if proto == 17 \
        and len(frame) >= udp + 4 else ()
    return src, dst, tuple(ports)

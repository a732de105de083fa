"""An independent Foxglove WebSocket client for tests (``websockets``, protobuf, mcap_ros2).

It speaks the Foxglove WebSocket protocol (subprotocol ``foxglove.sdk.v1``) itself: JSON
control messages (serverInfo, advertise, subscribe, client advertise) and the binary frames
(opcode 1 message data: subscription id u32 LE, log time u64 LE, payload; opcode 2 time: u64
LE). Messages are decoded with the schema each channel advertises -- protobuf channels with
the FileDescriptorSet they publish (``google.protobuf``), ``ros2msg`` / ``cdr`` channels with
``mcap_ros2``'s dynamic decoder -- never with the SDK's own classes.
"""

import base64
import json
import re
import struct
import threading
import time

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap_ros2._dynamic import generate_dynamic
from websockets.sync.client import connect

SUBPROTOCOL = 'foxglove.sdk.v1'
VIEW_URL = re.compile(r'view: listening on (ws://127\.0\.0\.1:\d+)')


def view_url_in(lines):
    """Return the URL the view printed among ``lines`` ("view: listening on ws://..."), or None."""
    for line in list(lines):
        m = VIEW_URL.search(line)
        if m:
            return m.group(1)
    return None


def protobuf_class(schema_name, schema_b64):
    """Return the message class of ``schema_name`` from a base64 FileDescriptorSet."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


def twist_cdr(linear_x=0.0, angular_z=0.0):
    """CDR (little endian) of a geometry_msgs/Twist: encapsulation header + six float64."""
    return bytes([0, 1, 0, 0]) + struct.pack('<6d', linear_x, 0.0, 0.0, 0.0, 0.0, angular_z)


class FoxgloveClient:
    """Connect, keep the advertised channels, subscribe, and collect decoded messages."""

    def __init__(self, url, timeout=30.0, decode=True):
        self.decode = decode
        self._connection = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=timeout,
                                   max_size=None)
        self.ws = self._connection.__enter__()
        assert self.ws.subprotocol == SUBPROTOCOL
        self.server_info = None
        self.channels = {}      # channel id -> advertised channel (JSON)
        self.by_topic = {}      # topic -> channel id
        self.decoders = {}      # channel id -> callable(bytes) -> decoded
        self.subs = {}          # subscription id -> channel id
        self.messages = {}      # topic -> [(log_time_ns, decoded)]
        self.times = []         # server times [ns]
        self.services = {}
        self.replies = {}       # request id -> parameterValues reply
        self.service_replies = {}  # call id -> (encoding, payload) or failure message
        self.lock = threading.Lock()
        self.closed = False
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()
        deadline = time.monotonic() + timeout
        while self.server_info is None and not self.closed and time.monotonic() < deadline:
            time.sleep(0.02)
        if self.server_info is None:
            self.close()
            raise AssertionError(f'no serverInfo from {url} within {timeout} s')

    def _read(self):
        try:
            while True:
                frame = self.ws.recv()
                if isinstance(frame, str):
                    self._control(json.loads(frame))
                else:
                    self._binary(frame)
        except Exception:  # noqa: BLE001 - connection closed
            pass
        self.closed = True

    def _control(self, msg):
        op = msg.get('op')
        with self.lock:
            if op == 'serverInfo':
                self.server_info = msg
            elif op == 'advertise':
                for ch in msg['channels']:
                    self.channels[ch['id']] = ch
                    self.by_topic[ch['topic']] = ch['id']
            elif op == 'unadvertise':
                for cid in msg['channelIds']:
                    ch = self.channels.pop(cid, None)
                    if ch:
                        self.by_topic.pop(ch['topic'], None)
            elif op == 'advertiseServices':
                for srv in msg['services']:
                    self.services[srv['name']] = srv
            elif op == 'parameterValues':
                self.replies[msg.get('id')] = msg['parameters']
            elif op == 'serviceCallFailure':
                self.service_replies[msg['callId']] = msg.get('message', 'failed')

    def _binary(self, frame):
        op = frame[0]
        if op == 1:
            sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
            payload = bytes(frame[13:])
            with self.lock:
                cid = self.subs.get(sub_id)
                decode = self.decoders.get(cid)
                topic = self.channels[cid]['topic'] if cid in self.channels else None
            if decode is None or topic is None:
                return
            decoded = decode(payload)
            with self.lock:
                self.messages.setdefault(topic, []).append((log_time, decoded))
        elif op == 2:
            (t,) = struct.unpack_from('<Q', frame, 1)
            with self.lock:
                self.times.append(t)
        elif op == 3:  # service call response
            _, call_id, n = struct.unpack_from('<III', frame, 1)
            encoding = bytes(frame[13:13 + n]).decode()
            with self.lock:
                self.service_replies[call_id] = (encoding, bytes(frame[13 + n:]))

    def _decoder(self, ch):
        if not self.decode:
            return len
        if ch['encoding'] == 'protobuf':
            cls = protobuf_class(ch['schemaName'], ch['schema'])
            return cls.FromString
        if ch['encoding'] == 'cdr' and ch.get('schemaEncoding') == 'ros2msg':
            return generate_dynamic(ch['schemaName'], ch['schema'])[ch['schemaName']]
        raise ValueError(f"cannot decode {ch['encoding']} / {ch.get('schemaEncoding')}")

    def wait_topics(self, topics, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                if all(t in self.by_topic for t in topics):
                    return
            time.sleep(0.05)
        raise AssertionError(f'not advertised within {timeout} s: '
                             f'{[t for t in topics if t not in self.by_topic]}; have '
                             f'{sorted(self.by_topic)}')

    def subscribe(self, *topics):
        subs = []
        with self.lock:
            for topic in topics:
                cid = self.by_topic[topic]
                sub_id = len(self.subs) + 1
                self.subs[sub_id] = cid
                self.decoders[cid] = self._decoder(self.channels[cid])
                subs.append({'id': sub_id, 'channelId': cid})
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))

    def received(self, topic):
        with self.lock:
            return list(self.messages.get(topic, []))

    def wait_message(self, topic, predicate=lambda m: True, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for t, m in reversed(self.received(topic)):
                if predicate(m):
                    return t, m
            time.sleep(0.05)
        raise AssertionError(f'no matching message on {topic} within {timeout} s '
                             f'({len(self.received(topic))} received)')

    def advertise(self, channel_id, topic, schema_name, encoding='cdr'):
        self.ws.send(json.dumps({'op': 'advertise', 'channels': [
            {'id': channel_id, 'topic': topic, 'encoding': encoding,
             'schemaName': schema_name}]}))

    def publish(self, channel_id, payload):
        self.ws.send(bytes([1]) + struct.pack('<I', channel_id) + payload)

    def _wait(self, table, key, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                if key in table:
                    return table.pop(key)
            time.sleep(0.05)
        raise AssertionError(f'no reply {key!r} within {timeout} s')

    def get_parameters(self, names, request_id, timeout=30.0):
        self.ws.send(json.dumps({'op': 'getParameters', 'parameterNames': list(names),
                                 'id': request_id}))
        return {p['name']: p.get('value') for p in self._wait(self.replies, request_id,
                                                               timeout)}

    def set_parameters(self, values, request_id, timeout=30.0):
        self.ws.send(json.dumps({'op': 'setParameters', 'id': request_id, 'parameters': [
            {'name': k, 'value': v} for k, v in values.items()]}))
        return {p['name']: p.get('value') for p in self._wait(self.replies, request_id,
                                                               timeout)}

    def call_service(self, name, payload, call_id, encoding='cdr', timeout=30.0):
        """Call service ``name``; return (encoding, payload) or raise on a failure."""
        service_id = self.services[name]['id']
        enc = encoding.encode()
        self.ws.send(bytes([2]) + struct.pack('<III', service_id, call_id, len(enc)) + enc
                     + payload)
        reply = self._wait(self.service_replies, call_id, timeout)
        if isinstance(reply, str):
            raise AssertionError(f'service {name} failed: {reply}')
        return reply

    def close(self):
        self._connection.__exit__(None, None, None)
        self.thread.join(timeout=5.0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

# A minimal RFC 6455 WebSocket client (text + binary, ping/pong, close) in the standard library
# of both Python 2.7 (the NAOqi SDK) and Python 3 (libqi-python), so the bridge needs nothing
# installed on the robot. Written for startle; see PROTOCOL.md.
import base64
import hashlib
import os
import socket
import struct
import threading

GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
OP_CONT, OP_TEXT, OP_BINARY, OP_CLOSE, OP_PING, OP_PONG = 0, 1, 2, 8, 9, 10


class WebSocketClosed(Exception):
    pass


def _xor(payload, mask):
    n = len(payload)
    if n == 0:
        return b""
    reps = (mask * (n // 4 + 1))[:n]
    if hasattr(int, "from_bytes"):
        return (int.from_bytes(payload, "little") ^ int.from_bytes(reps, "little")).to_bytes(n, "little")
    a, b = bytearray(payload), bytearray(reps)
    return bytes(bytearray(x ^ y for x, y in zip(a, b)))


class WebSocket(object):
    def __init__(self, url, timeout=10.0):
        if not url.startswith("ws://"):
            raise ValueError("only ws:// URLs are supported: %s" % url)
        rest = url[5:]
        hostport, _, path = rest.partition("/")
        host, _, port = hostport.partition(":")
        self.sock = socket.create_connection((host, int(port or 80)), timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        key = base64.b64encode(os.urandom(16))
        request = ("GET /%s HTTP/1.1\r\nHost: %s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n") % (path, hostport, key.decode("ascii"))
        self.sock.sendall(request.encode("ascii"))
        response = b""
        while b"\r\n\r\n" not in response:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise WebSocketClosed("connection closed during the handshake")
            response += chunk
        head, _, self._pending = response.partition(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        if " 101 " not in lines[0] + " ":
            raise WebSocketClosed("handshake refused: " + lines[0])
        expect = base64.b64encode(hashlib.sha1(key + GUID).digest()).decode("ascii")
        headers = dict((l.split(":", 1)[0].strip().lower(), l.split(":", 1)[1].strip()) for l in lines[1:] if ":" in l)
        if headers.get("sec-websocket-accept") != expect:
            raise WebSocketClosed("bad Sec-WebSocket-Accept")
        self.sock.settimeout(None)
        self._send_lock = threading.Lock()
        self.closed = False

    def _recv_exact(self, n):
        out = self._pending[:n]
        self._pending = self._pending[n:]
        while len(out) < n:
            chunk = self.sock.recv(max(65536, n - len(out)))
            if not chunk:
                raise WebSocketClosed("connection closed")
            out += chunk
        if len(out) > n:
            self._pending = out[n:] + self._pending
            out = out[:n]
        return out

    def send_frame(self, opcode, payload):
        if isinstance(payload, type(u"")):
            payload = payload.encode("utf-8")
        n = len(payload)
        header = struct.pack("!B", 0x80 | opcode)
        if n < 126:
            header += struct.pack("!B", 0x80 | n)
        elif n < 65536:
            header += struct.pack("!BH", 0x80 | 126, n)
        else:
            header += struct.pack("!BQ", 0x80 | 127, n)
        mask = os.urandom(4)
        with self._send_lock:
            if self.closed:
                raise WebSocketClosed("closed")
            self.sock.sendall(header + mask + _xor(payload, mask))

    def send_text(self, text):
        self.send_frame(OP_TEXT, text)

    def send_binary(self, data):
        self.send_frame(OP_BINARY, data)

    def recv(self):
        """Returns (is_text, payload) for the next data message; answers pings."""
        message, opcode = b"", None
        while True:
            b0, b1 = struct.unpack("!BB", self._recv_exact(2))
            fin, op, n = b0 & 0x80, b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._recv_exact(8))[0]
            if n > 64 * 1024 * 1024:
                raise WebSocketClosed("frame too large")
            mask = self._recv_exact(4) if b1 & 0x80 else None
            payload = self._recv_exact(n) if n else b""
            if mask:
                payload = _xor(payload, mask)
            if op == OP_PING:
                self.send_frame(OP_PONG, payload)
                continue
            if op == OP_PONG:
                continue
            if op == OP_CLOSE:
                self.close()
                raise WebSocketClosed("closed by peer")
            if op != OP_CONT:
                opcode = op
            message += payload
            if fin:
                return opcode == OP_TEXT, message

    def close(self):
        with self._send_lock:
            if self.closed:
                return
            self.closed = True
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except Exception:
            pass
        self.sock.close()

"""What answers at a `--scheduler` address, found with a plain socket before Dask connects.

Dask's client retries a refused port until its timeout, and takes whatever a listener sends as
its own framing: an HTTP server makes it wait without end, another service's first bytes read
as a frame length of exabytes (MemoryError). A Dask scheduler on TCP sends its handshake as soon
as it accepts a connection, so a short probe tells them apart: connection refused, no answer,
silence, another protocol (shown by its first line), or a Dask handshake.
"""

from __future__ import annotations

import re
import socket
import struct

from .errors import ConfigError

#: Seconds for the TCP connection, and for the listener's first bytes once connected.
CONNECT_S = 5.0
HANDSHAKE_S = 3.0
#: Dask's default scheduler port.
DEFAULT_PORT = 8786
#: Largest first frame a Dask handshake sends (it is a few hundred bytes).
MAX_HANDSHAKE_BYTES = 1 << 20
#: Keys of Dask's handshake message (msgpack strings), present in its first frame.
_HANDSHAKE_KEYS = (b"compression", b"pickle-protocol")

_TCP = re.compile(r"(?:tcp://)?(?:\[(?P<ipv6>[0-9a-fA-F:]+)\]|(?P<host>[^\s/:\[\]]+))(?::(?P<port>\d+))?")


def tcp_endpoint(address: str) -> tuple[str, int] | None:
    """(host, port) of a tcp:// (or scheme-less) address; None for other schemes (tls, ws)."""
    match = _TCP.fullmatch(address)
    if match is None:
        return None
    port = int(match["port"]) if match["port"] else DEFAULT_PORT
    return match["ipv6"] or match["host"], port


def probe_scheduler(address: str) -> None:
    """ConfigError (one line, saying what answered) unless a Dask scheduler answers at a TCP address.

    Other schemes (tls://, ws://) are left to Dask's own connection and its timeout.
    """
    endpoint = tcp_endpoint(address)
    if endpoint is None:
        return
    host, port = endpoint
    if not 0 < port < 65536:
        raise ConfigError("--scheduler", "", f"expected a port from 1 to 65535, got {port} in {address!r:.200}")
    try:
        connection = socket.create_connection((host, port), timeout=CONNECT_S)
    except ConnectionRefusedError:
        _fail(address, "connection refused: nothing listens on that port")
    except socket.gaierror as error:
        _fail(address, f"unknown host {host!r:.100} ({error.strerror})")
    except TimeoutError:
        _fail(address, f"no answer to a TCP connection within {CONNECT_S:g} s")
    except OSError as error:
        _fail(address, error.strerror or type(error).__name__)
    with connection:
        _expect_handshake(connection, address)


def _fail(address: str, what: str):
    raise ConfigError("--scheduler", "", f"no Dask scheduler at {address!r:.200}: {what}")


def _read(connection: socket.socket, count: int, seconds: float) -> bytes:
    """Up to `count` bytes, as many as arrive within `seconds` (b"" on silence or a close)."""
    connection.settimeout(seconds)
    data = b""
    try:
        while len(data) < count:
            chunk = connection.recv(count - len(data))
            if not chunk:
                break
            data += chunk
    except (TimeoutError, OSError):
        pass
    return data


def _expect_handshake(connection: socket.socket, address: str) -> None:
    head = _read(connection, 8, HANDSHAKE_S)
    if len(head) == 8:
        (length,) = struct.unpack("<Q", head)
        if 0 < length <= MAX_HANDSHAKE_BYTES:
            body = _read(connection, length, HANDSHAKE_S)
            if len(body) == length and all(key in body for key in _HANDSHAKE_KEYS):
                return
        _fail(
            address, f"the listener speaks another protocol; it sent {_first_line(head + _read(connection, 120, 0.2))}"
        )
    if head:
        _fail(address, f"the listener speaks another protocol; it sent {_first_line(head)}")
    # silence: a server that waits for the client to speak first, as HTTP does; ask it what it is
    try:
        connection.sendall(b"HEAD / HTTP/1.0\r\n\r\n")
    except OSError:
        _fail(address, "the listener accepted the connection, then closed it without a Dask handshake")
    reply = _read(connection, 200, HANDSHAKE_S)
    if reply.startswith(b"HTTP/"):
        _fail(address, f"an HTTP server answered ({_first_line(reply)})")
    if reply:
        _fail(address, f"the listener speaks another protocol; it sent {_first_line(reply)}")
    _fail(address, f"the listener accepted the connection but sent no Dask handshake within {HANDSHAKE_S:g} s")


def _first_line(data: bytes) -> str:
    line = data.split(b"\n", 1)[0].rstrip(b"\r")[:80]
    text = line.decode("ascii", errors="replace")
    return repr("".join(c if c.isprintable() else "?" for c in text))

"""What answers at a `--scheduler` address, found with a plain socket before Dask connects.

Dask's client retries a refused port until its timeout, and takes whatever a listener sends as
its own framing: an HTTP server makes it wait without end, another service's first bytes read
as a frame length of exabytes (MemoryError). A Dask scheduler on TCP sends its handshake as soon
as it accepts a connection, so a short probe tells them apart: connection refused, no answer,
silence, another protocol (shown by its first line), or a Dask handshake.

A tls:// address is probed the same way inside a TLS session opened with the client's security
from Dask's configuration (`distributed.comm.tls.ca-file`, `...client.cert`, `...client.key`, also
as DASK_DISTRIBUTED__COMM__TLS__* variables): missing certificates, a scheduler certificate the CA
does not sign, a client certificate the scheduler refuses, or a listener that does not speak TLS
is one line. A tcp:// address where a TLS scheduler listens (it waits, silent, for a TLS client
hello) is told apart by a TLS client hello of its own and named as such.
"""

from __future__ import annotations

import os
import re
import socket
import ssl
import struct

from ..errors import ConfigError

#: Seconds for the TCP connection, and for the listener's first bytes once connected.
CONNECT_S = 5.0
HANDSHAKE_S = 3.0
#: Dask's default scheduler port.
DEFAULT_PORT = 8786
#: Largest first frame a Dask handshake sends (it is a few hundred bytes).
MAX_HANDSHAKE_BYTES = 1 << 20
#: Keys of Dask's handshake message (msgpack strings), present in its first frame.
_HANDSHAKE_KEYS = (b"compression", b"pickle-protocol")

_ENDPOINT = re.compile(
    r"(?:(?P<scheme>tcp|tls)://)?(?:\[(?P<ipv6>[0-9a-fA-F:]+)\]|(?P<host>[^\s/:\[\]]+))(?::(?P<port>\d+))?"
)
#: Configuration keys (and their environment variables) a tls:// client needs.
TLS_KEYS = "distributed.comm.tls.ca-file, distributed.comm.tls.client.cert and .client.key"
TLS_VARIABLES = "DASK_DISTRIBUTED__COMM__TLS__CA_FILE, ..._TLS__CLIENT__CERT, ..._TLS__CLIENT__KEY"
_TLS_FILES = ("distributed.comm.tls.ca-file", "distributed.comm.tls.client.cert", "distributed.comm.tls.client.key")
#: Reasons OpenSSL gives when the other side sent something that is not TLS.
_NOT_TLS = ("WRONG_VERSION_NUMBER", "RECORD_LAYER_FAILURE", "PACKET_LENGTH_TOO_LONG", "UNEXPECTED_EOF")


def endpoint(address: str) -> tuple[str, str, int] | None:
    """(scheme, host, port) of a tcp://, tls:// or scheme-less (tcp) address; None for other schemes (ws)."""
    match = _ENDPOINT.fullmatch(address)
    if match is None:
        return None
    port = int(match["port"]) if match["port"] else DEFAULT_PORT
    return match["scheme"] or "tcp", match["ipv6"] or match["host"], port


def probe_scheduler(address: str) -> None:
    """ConfigError (one line, saying what answered) unless a Dask scheduler answers at a TCP or
    TLS address. Other schemes (ws://) are left to Dask's own connection and its timeout."""
    found = endpoint(address)
    if found is None:
        return
    scheme, host, port = found
    if not 0 < port < 65536:
        raise ConfigError("--scheduler", "", f"expected a port from 1 to 65535, got {port} in {address!r:.200}")
    context = client_tls_context(address) if scheme == "tls" else None  # no certificates: said before connecting
    with _connection(address, host, port) as connection:
        if context is None:
            _expect_handshake(connection, address, (host, port))
        else:
            _expect_tls_handshake(connection, context, address)


def client_tls_context(address: str) -> ssl.SSLContext:
    """The client's SSL context from Dask's security configuration; ConfigError (one line) when
    it names no certificates, a file it names is missing, or they cannot be loaded."""
    from ..records.results_file import optional_module

    dask = optional_module("dask", "cluster")
    security = optional_module("distributed.security", "cluster")
    for key in _TLS_FILES:
        path = dask.config.get(key, None)
        # a value with a newline is the PEM itself (Dask's in-memory certificates)
        if isinstance(path, str) and "\n" not in path and not os.path.isfile(path):
            raise ConfigError("--scheduler", "", f"{address!r:.200}: Dask's {key} names {path!r:.200}, not a file")
    try:
        context = security.Security().get_connection_args("client")["ssl_context"]
    except (OSError, ValueError) as error:  # a bad PEM or key (ssl.SSLError), a bad TLS version
        reason = (getattr(error, "strerror", None) or str(error) or type(error).__name__).splitlines()[0][:200]
        what = f"its certificates or key cannot be loaded ({reason})"
        raise ConfigError(
            "--scheduler", "", f"{address!r:.200}: Dask's TLS configuration ({TLS_KEYS}): {what}"
        ) from None
    if context is None:
        raise ConfigError(
            "--scheduler",
            "",
            f"{address!r:.200} is a TLS address but Dask's configuration names no certificates:"
            f" set {TLS_KEYS} (or {TLS_VARIABLES})",
        )
    return context


def _connection(address: str, host: str, port: int) -> socket.socket:
    try:
        return socket.create_connection((host, port), timeout=CONNECT_S)
    except ConnectionRefusedError:
        _fail(address, "connection refused: nothing listens on that port")
    except socket.gaierror as error:
        _fail(address, f"unknown host {host!r:.100} ({error.strerror})")
    except TimeoutError:
        _fail(address, f"no answer to a TCP connection within {CONNECT_S:g} s")
    except OSError as error:
        _fail(address, error.strerror or type(error).__name__)


def _fail(address: str, what: str):
    raise ConfigError("--scheduler", "", f"no Dask scheduler at {address!r:.200}: {what}")


def _read(connection: socket.socket, count: int, seconds: float) -> bytes:
    """Up to `count` bytes, as many as arrive within `seconds` (b"" on silence or a close).
    A TLS session's own error (ssl.SSLError: a refused certificate) is raised."""
    connection.settimeout(seconds)
    data = b""
    try:
        while len(data) < count:
            chunk = connection.recv(count - len(data))
            if not chunk:
                break
            data += chunk
    except ssl.SSLError:
        raise
    except (TimeoutError, OSError):
        pass
    return data


def _expect_tls_handshake(connection: socket.socket, context: ssl.SSLContext, address: str) -> None:
    """The TLS handshake with the client's certificates, then Dask's handshake inside it."""
    connection.settimeout(HANDSHAKE_S)
    try:
        with context.wrap_socket(connection) as secured:
            _expect_handshake(secured, address, None)
    except ssl.SSLError as error:
        reason = error.reason or str(error)
        if error.reason == "CERTIFICATE_VERIFY_FAILED":
            detail = getattr(error, "verify_message", "") or reason
            _tls_fail(address, f"its TLS certificate is not trusted by distributed.comm.tls.ca-file ({detail})")
        if any(word in reason for word in _NOT_TLS):
            _tls_fail(address, f"the listener does not speak TLS ({reason}); a plain scheduler is tcp://HOST:PORT")
        _tls_fail(
            address, f"the TLS handshake failed: {reason} (is this client's certificate one the scheduler trusts?)"
        )
    except TimeoutError:
        _tls_fail(address, f"no TLS handshake within {HANDSHAKE_S:g} s")
    except OSError as error:
        _tls_fail(address, f"the TLS handshake broke off ({error.strerror or type(error).__name__})")


def _tls_fail(address: str, what: str):
    raise ConfigError("--scheduler", "", f"no TLS connection to a Dask scheduler at {address!r:.200}: {what}")


def _speaks_tls(host: str, port: int) -> bool:
    """Whether the listener answers a TLS client hello with a TLS record (a handshake or an alert)."""
    incoming, outgoing = ssl.MemoryBIO(), ssl.MemoryBIO()
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    context.check_hostname, context.verify_mode = False, ssl.CERT_NONE  # only the hello is sent
    try:
        context.wrap_bio(incoming, outgoing).do_handshake()
    except ssl.SSLWantReadError:
        pass
    try:
        with socket.create_connection((host, port), timeout=CONNECT_S) as connection:
            connection.sendall(outgoing.read())
            reply = _read(connection, 3, HANDSHAKE_S)
    except OSError:
        return False
    # a TLS record: content type handshake (22) or alert (21), protocol major version 3
    return len(reply) == 3 and reply[0] in (21, 22) and reply[1] == 3


def _expect_handshake(connection: socket.socket, address: str, plain: tuple[str, int] | None) -> None:
    """Dask's handshake frame from `connection`; else one line saying what answered. plain: the
    (host, port) of a connection without TLS, whose silence is looked into (None inside TLS)."""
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
    if plain is None:
        _fail(address, f"the TLS listener sent no Dask handshake within {HANDSHAKE_S:g} s")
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
    if _speaks_tls(*plain):
        _fail(address, "the listener speaks TLS: a TLS scheduler is tls://HOST:PORT, with Dask's TLS configuration")
    _fail(address, f"the listener accepted the connection but sent no Dask handshake within {HANDSHAKE_S:g} s")


def _first_line(data: bytes) -> str:
    line = data.split(b"\n", 1)[0].rstrip(b"\r")[:80]
    text = line.decode("ascii", errors="replace")
    return repr("".join(c if c.isprintable() else "?" for c in text))

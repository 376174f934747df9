"""A real `shapebreeder serve`: it listens on loopback only, refuses a 100 MB body from
its Content-Length at once (without waiting for the body), and keeps serving."""

from __future__ import annotations

import json
import socket

from servers import Server, request


def _listening_addresses(port: int) -> set[str]:
    """Local addresses with a socket listening on ``port`` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            address, local_port = fields[1].split(":")
            if int(local_port, 16) == port and fields[3] == "0A":  # LISTEN
                found.add(address)
    return found


def _complete(reply: bytes) -> bool:
    head, separator, body = reply.partition(b"\r\n\r\n")
    if not separator:
        return False
    for line in head.split(b"\r\n"):
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            return len(body) >= int(value)
    return False


def test_serve_listens_on_loopback_and_refuses_a_huge_body_at_once(tmp_path):
    server = Server(f"sqlite:///{tmp_path / 'limits.sqlite3'}", tmp_path / "server.log")
    try:
        assert _listening_addresses(server.port) == {"0100007F"}  # 127.0.0.1, nothing else

        # Only 2 kB of the declared 100 MB are ever sent: a reply at all (within the
        # socket's timeout) means it was answered from the header.
        with socket.create_connection(("127.0.0.1", server.port), timeout=10) as connection:
            head = (f"POST /api/models HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                    f"Content-Length: {100 * 1024 * 1024}\r\n\r\n")
            connection.sendall(head.encode() + b'{"name": "big", "model": {"data": [' + b"0," * 1000)
            reply = b""
            while not _complete(reply):
                chunk = connection.recv(65536)
                if not chunk:
                    break
                reply += chunk
        status_line, _, rest = reply.partition(b"\r\n")
        assert b" 413 " in status_line, reply[:300]
        headers, _, body = rest.partition(b"\r\n\r\n")
        assert b"application/problem+json" in headers and b"Content-Security-Policy" in headers
        assert json.loads(body)["status"] == 413

        assert request(server.url + "/api/health") == (200, {"status": "ok"})
    finally:
        server.stop()

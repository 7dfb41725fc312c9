"""The listening TCP sockets of this host and of a process, read from Linux's /proc (the meshcat
server tests: which addresses and ports a server listens on, and that nothing is left after it)."""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

HAS_PROC_NET = Path("/proc/net/tcp").exists()


def tcp_listeners() -> dict[int, tuple[str, int]]:
    """{socket inode: (address, port)} of every TCP socket in LISTEN state, IPv4 and IPv6, read
    from /proc/net/tcp and /proc/net/tcp6 (addresses are 32-bit words in host byte order)."""
    out = {}
    for name, family in (("tcp", socket.AF_INET), ("tcp6", socket.AF_INET6)):
        table = Path("/proc/net") / name
        if not table.exists():
            continue
        for line in table.read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] != "0A":  # TCP_LISTEN
                continue
            address, port = fields[1].split(":")
            raw = bytes.fromhex(address)
            raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
            out[int(fields[9])] = (socket.inet_ntop(family, raw), int(port, 16))
    return out


def socket_inodes(pid: int) -> set[int]:
    """Inodes of the sockets a process holds open (its threads share them)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(int(target[8:-1]))
    return inodes


def listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process pid listens on."""
    listeners = tcp_listeners()
    return sorted(listeners[i] for i in socket_inodes(pid) if i in listeners)


def children(pid: int) -> list[int]:
    """The child processes of pid (of any of its threads)."""
    return [int(c) for task in Path(f"/proc/{pid}/task").iterdir() for c in (task / "children").read_text().split()]


def alive(pid: int) -> bool:
    """Whether process pid runs (a zombie, exited but not reaped yet, does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def gone(pid: int, timeout: float) -> bool:
    """Whether process pid has exited within timeout s."""
    deadline = time.monotonic() + timeout
    while alive(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def ports_free(ports, timeout: float) -> bool:
    """Whether no socket listens on any of ports within timeout s."""
    deadline = time.monotonic() + timeout
    while any(port in ports for _, port in tcp_listeners().values()):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True

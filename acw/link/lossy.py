"""A lossy UDP relay: a real socket between clients and a server that drops datagrams at
random (seeded), for tests, benchmarks and fault-injection runs of a bad radio link.

    relay = LossyRelay(server=("127.0.0.1", 14550), loss_up=0.3, loss_down=0.3, seed=1)
    host, port = await relay.start()       # point the clients here instead of the server
    ...
    relay.close()
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import Callable
from typing import Any

LOCAL = ("127.0.0.1", 0)


class LossyRelay:
    """A UDP relay between clients and one server that drops datagrams at random.

    Each client address gets its own upstream socket, so the server sees one address per
    client (as without the relay). `loss_up` applies client → server, `loss_down` back.
    """

    def __init__(self, server: tuple[str, int], loss_up: float, loss_down: float, seed: int = 1,
                 bind: tuple[str, int] = LOCAL) -> None:
        self.server = server
        self.bind = bind
        self.loss_up, self.loss_down = loss_up, loss_down
        self.rng = random.Random(seed)
        self.dropped = 0
        self.passed = 0
        self._down: asyncio.DatagramTransport | None = None
        self._up: dict[tuple[str, int], asyncio.DatagramTransport] = {}
        self._opening: dict[tuple[str, int], list[bytes]] = {}  # datagrams waiting for their upstream socket

    async def start(self) -> tuple[str, int]:
        loop = asyncio.get_running_loop()
        self._down, _ = await loop.create_datagram_endpoint(lambda: _Cb(self._from_client), local_addr=self.bind)
        return self._down.get_extra_info("sockname")[:2]

    def _drop(self, p: float) -> bool:
        if self.rng.random() < p:
            self.dropped += 1
            return True
        self.passed += 1
        return False

    def _from_client(self, data: bytes, addr: Any) -> None:
        if self._drop(self.loss_up):
            return
        up = self._up.get(addr)
        if up is not None:
            up.sendto(data)
        elif addr in self._opening:
            self._opening[addr].append(data)
        else:
            self._opening[addr] = [data]
            asyncio.ensure_future(self._open_up(addr))

    async def _open_up(self, addr: Any) -> None:
        loop = asyncio.get_running_loop()
        up, _ = await loop.create_datagram_endpoint(
            lambda: _Cb(lambda d, _a: self._from_server(d, addr)), local_addr=LOCAL, remote_addr=self.server)
        self._up[addr] = up
        for data in self._opening.pop(addr):
            up.sendto(data)

    def _from_server(self, data: bytes, client: Any) -> None:
        if self._down and not self._drop(self.loss_down):
            self._down.sendto(data, client)

    def close(self) -> None:
        if self._down:
            self._down.close()
        for t in self._up.values():
            t.close()


class _Cb(asyncio.DatagramProtocol):
    def __init__(self, fn: Callable[[bytes, Any], None]) -> None:
        self.fn = fn

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.fn(data, addr)

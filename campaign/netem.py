"""A small network emulator between each companion and the GCS: loss, cuts, a start gate.

Why: the faults that matter to the protocol (30 % loss, a link cut longer than the beacon
time-out) are on the companion ↔ GCS radio, which in a real deployment is its own link.
Every companion of a run is given `--gcs 127.0.0.1:<its relay port>` instead of the GCS
port; the relay forwards its datagrams to the GCS from a socket of its own (so the GCS sees
one peer per companion and replies to it) and the replies back. Dropping there exercises the
real link layer and reliable transfer without touching their code.

The start gate keeps every companion's link closed until the run opens it, so agents that
finished booting at different wall times join the GCS together (thesis §5.2: "each Agent
Behaviour Manager was programmed to wait for ten seconds").
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class FlowStats:
    up: int = 0  # companion → GCS forwarded
    down: int = 0  # GCS → companion forwarded
    dropped_up: int = 0
    dropped_down: int = 0
    cut_dropped: int = 0


@dataclass
class Flow:
    agent: str
    loss: float = 0.0  # probability 0..1, each direction
    cut: bool = False
    gated: bool = True
    client: tuple[str, int] | None = None
    listen: asyncio.DatagramTransport | None = None
    upstream: asyncio.DatagramTransport | None = None
    port: int = 0
    spoke: asyncio.Event = field(default_factory=asyncio.Event)
    stats: FlowStats = field(default_factory=FlowStats)


class _Proto(asyncio.DatagramProtocol):
    def __init__(self, on_datagram: Callable[[bytes, tuple[str, int]], None]) -> None:
        self.on_datagram = on_datagram

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.on_datagram(data, addr)

    def error_received(self, exc: Exception) -> None:  # e.g. ICMP refused while the GCS is down
        pass


class Relay:
    """One UDP flow per agent between its companion and the GCS at `gcs_addr`."""

    def __init__(self, gcs_addr: tuple[str, int], seed: int = 0) -> None:
        self.gcs_addr = gcs_addr
        self.flows: dict[str, Flow] = {}
        self.rng = random.Random(seed)

    async def add(self, agent: str) -> int:
        """Create the agent's flow; returns the local port its companion must send to."""
        loop = asyncio.get_running_loop()
        flow = Flow(agent)
        flow.listen, _ = await loop.create_datagram_endpoint(
            lambda: _Proto(lambda d, a: self._from_companion(flow, d, a)), local_addr=("127.0.0.1", 0))
        flow.upstream, _ = await loop.create_datagram_endpoint(
            lambda: _Proto(lambda d, a: self._from_gcs(flow, d)), local_addr=("127.0.0.1", 0))
        flow.port = flow.listen.get_extra_info("sockname")[1]
        self.flows[agent] = flow
        return flow.port

    def _drop(self, flow: Flow) -> bool:
        return flow.loss > 0 and self.rng.random() < flow.loss

    def _from_companion(self, flow: Flow, data: bytes, addr: tuple[str, int]) -> None:
        flow.client = addr
        flow.spoke.set()
        if flow.gated or flow.cut:
            flow.stats.cut_dropped += 1
            return
        if self._drop(flow):
            flow.stats.dropped_up += 1
            return
        flow.stats.up += 1
        assert flow.upstream is not None
        flow.upstream.sendto(data, self.gcs_addr)

    def _from_gcs(self, flow: Flow, data: bytes) -> None:
        if flow.client is None or flow.gated or flow.cut:
            flow.stats.cut_dropped += 1
            return
        if self._drop(flow):
            flow.stats.dropped_down += 1
            return
        flow.stats.down += 1
        assert flow.listen is not None
        flow.listen.sendto(data, flow.client)

    # controls ----------------------------------------------------------------------------
    def open_gate(self, agents: list[str] | None = None) -> None:
        for a in agents or list(self.flows):
            self.flows[a].gated = False

    def set_loss(self, agents: list[str], percent: float) -> None:
        for a in agents:
            self.flows[a].loss = max(0.0, min(1.0, percent / 100.0))

    def set_cut(self, agents: list[str], cut: bool) -> None:
        for a in agents:
            self.flows[a].cut = cut

    async def wait_spoken(self, agents: list[str], timeout: float) -> list[str]:
        """Wait (wall seconds) until each agent's companion has sent something; the silent ones."""
        async def one(a: str) -> None:
            await self.flows[a].spoke.wait()
        try:
            await asyncio.wait_for(asyncio.gather(*(one(a) for a in agents)), timeout)
        except TimeoutError:
            pass
        return [a for a in agents if not self.flows[a].spoke.is_set()]

    def stats(self) -> dict[str, dict[str, int]]:
        return {a: vars(f.stats).copy() for a, f in self.flows.items()}

    def close(self) -> None:
        for f in self.flows.values():
            for t in (f.listen, f.upstream):
                if t is not None:
                    t.close()

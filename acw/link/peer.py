"""Who an endpoint talks to: peer keys and addresses, what it remembers of a peer, and the
two errors of talking to one.

A leaf of the link layer: the endpoint, acknowledged messages (acw.link.reliable) and list
transfers all speak of peers, and none of them needs the others to do so.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

PeerKey = tuple[int, int]
"""(sysid, compid) of a peer."""
Address = tuple[str, int]


@dataclass
class Peer:
    key: PeerKey
    address: Address
    first_seen: float  # sim time
    last_seen: float
    link_id: int  # signing link id of our frames towards this peer
    packer: Any = field(repr=False)  # pymavlink MAVLink object: our seq numbers towards it
    alive: bool = True


class UnknownPeer(KeyError):
    """send() to a peer the server has never heard from (no address to send to)."""


class PeerLost(ConnectionError):
    """The peer stayed silent for the loss time-out during an exchange."""

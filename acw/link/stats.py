"""The counters an endpoint keeps of everything it did or refused (`ep.stats`)."""

from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass
class LinkStats:
    """Counters of everything the endpoint did or refused."""

    datagrams_in: int = 0
    frames_in: int = 0  # accepted and dispatched
    frames_out: int = 0
    bytes_in: int = 0
    bytes_out: int = 0
    bad_frames: int = 0  # garbage, bad CRC, bad length
    unknown_msgid: int = 0
    unsigned: int = 0  # dropped: no signature while signing is on
    bad_signature: int = 0  # dropped: wrong key or forged
    replayed: int = 0  # dropped: timestamp not newer than the stream's last
    not_for_us: int = 0  # acw messages whose target is someone else
    duplicates: int = 0  # acknowledged messages seen before (acked again, not dispatched)
    retries: int = 0  # acknowledged messages and list-transfer frames re-sent
    address_changes: int = 0
    peers_lost: int = 0
    handler_errors: int = 0
    internal_errors: int = 0

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

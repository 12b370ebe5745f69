"""The MAVLink link layer shared by GCS, companions and tools (docs/protocol.md).

What to import for what:

    # the dialect (generated from acw/dialect/acw.xml on first import)
    from acw.dialect import mavlink                      # message classes, enums, MAVLink parser
    from acw.link import codec                           # make(), text(), fields(), entries⇄items, BT states

    # a server endpoint (the GCS port: many peers keyed by (sysid, compid))
    from acw.link import Endpoint, LinkTimings
    ep = await Endpoint.server(("0.0.0.0", 14550), sysid=GCS_SYSID, compid=GCS_COMPID,
                               signing_key=key, clock=clock, tlog="runs/gcs.tlog")
    # a client endpoint (a companion or a tool: one fixed remote)
    ep = await Endpoint.client(("127.0.0.1", 14550), sysid=3, compid=COMPANION_COMPID, signing_key=key)

    ep.subscribe("ACW_TASK_RESULT", handler)             # handler(msg), sync or async
    msg = await ep.wait_for("ACW_LIST_ACK", lambda m: m.version == 7, timeout=2.0)
    ep.send(codec.make("ACW_AGENT_BEACON", agent_id="uav_1", ...), peer)   # peer=(sysid, compid)
    ep.every(1.0, send_beacon)                           # beacons, in sim seconds
    ep.on_peer_lost(cb); ep.on_peer_found(cb); ep.stats  # link health and counters

    # an acknowledged message (retried with back-off, duplicates dropped on the other side)
    await ep.send_acked(codec.make("ACW_TASK_RESULT", task_id="t1", outcome=0), peer)

    # sending / receiving a task queue (and task intakes), whole or not at all
    from acw.link import ListTransfers
    xfer = ListTransfers(ep)
    await xfer.send_queue(peer, version, assignments)    # GCS
    xfer.on_queue(lambda peer, version, assignments: ...)  # companion
    xfer.held_version(gcs); xfer.forget(gcs)             # companion: take the same version again
    rid = await xfer.send_intake(gcs, task)              # tool; then await ACW_INTAKE_RESULT
    xfer.on_intake(lambda peer, request_id, task: ...)   # GCS

    # signing options for every command that talks to the GCS
    from acw.link.keys import add_signing_options, resolve_signing
    add_signing_options(parser); key = resolve_signing(args)   # bytes, or None with --insecure

    # tlogs (Endpoint(..., tlog=PATH) writes one); `python -m acw.link.dump FILE` = mavlogdump with our dialect
    from acw.link.tlog import TlogWriter, read_tlog, use_acw_dialect_in_mavutil

    # a bad radio for tests and fault injection: a real UDP relay dropping frames at random
    from acw.link.lossy import LossyRelay

Identities: GCS 255/190, autopilot of vehicle i: sysid i+1 compid 1, its companion: same
sysid, compid 191, operator tools: sysid 250 with a compid of their own.
Timings are sim seconds (LinkTimings; the endpoint's SimClock applies --speedup).
"""

from acw.link.endpoint import (
    AUTOPILOT_COMPID,
    COMPANION_COMPID,
    GCS_COMPID,
    GCS_SYSID,
    TOOL_SYSID,
    Endpoint,
)
from acw.link.peer import Peer, PeerKey, PeerLost, UnknownPeer
from acw.link.stats import LinkStats
from acw.link.timings import LinkTimings
from acw.link.transfer import ListTransfers, Superseded, TransferFailed

__all__ = [
    "AUTOPILOT_COMPID", "COMPANION_COMPID", "GCS_COMPID", "GCS_SYSID", "TOOL_SYSID",
    "Endpoint", "LinkStats", "LinkTimings", "Peer", "PeerKey", "PeerLost", "UnknownPeer",
    "ListTransfers", "Superseded", "TransferFailed",
]

<?xml version="1.0"?>
<!--
  The aerial co-workers (acw) dialect: the GCS <-> companion protocol (docs/design.md §3).
  The single source of truth for both sides; compiled by pymavlink's mavgen at import time
  (acw/dialect/__init__.py). Documented message by message in docs/protocol.md.

  Message ids: 46000-46099, a block no bundled pymavlink dialect uses (checked by
  tests/link/test_dialect.py). 46000-46039 are defined below; 46040-46099 are left for
  the GCS and companion to add messages without renumbering.
  Acknowledged messages carry `ack_seq` and are answered with ACW_ACK (acw/link/reliable.py).
-->
<mavlink>
  <include>common.xml</include>
  <version>3</version>
  <dialect>0</dialect>
  <enums>
    <enum name="ACW_TYPE">
      <description>The kind of aerial co-worker (thesis 3.1).</description>
      <entry value="0" name="ACW_TYPE_UNKNOWN"><description>Not told yet.</description></entry>
      <entry value="1" name="ACW_TYPE_PHYSICAL"><description>Physical-ACW: can carry and deliver tools.</description></entry>
      <entry value="2" name="ACW_TYPE_INSPECTION"><description>Inspection-ACW: camera for inspecting.</description></entry>
      <entry value="3" name="ACW_TYPE_SAFETY"><description>Safety-ACW: watches over workers.</description></entry>
    </enum>
    <enum name="ACW_TASK_TYPE">
      <description>Type of a task (acw.tasks.TaskType).</description>
      <entry value="1" name="ACW_TASK_TYPE_INSPECT"><description>Inspect a list of waypoints.</description></entry>
      <entry value="2" name="ACW_TASK_TYPE_MONITOR"><description>Monitor a human at a distance with a number of ACWs.</description></entry>
      <entry value="3" name="ACW_TASK_TYPE_DELIVER"><description>Deliver a tool to a human.</description></entry>
      <entry value="4" name="ACW_TASK_TYPE_RECHARGE"><description>Recharge at a pad (planner-made).</description></entry>
    </enum>
    <enum name="ACW_AGENT_STATE">
      <description>What a companion is doing, as told in its beacon.</description>
      <entry value="0" name="ACW_AGENT_STATE_IDLE"><description>Empty queue, waiting.</description></entry>
      <entry value="1" name="ACW_AGENT_STATE_WORKING"><description>Performing the first task of its queue.</description></entry>
      <entry value="2" name="ACW_AGENT_STATE_RECHARGING"><description>Going to or sitting on a charging pad.</description></entry>
      <entry value="3" name="ACW_AGENT_STATE_EMERGENCY"><description>Emergency protocol (battery or planner lost).</description></entry>
      <entry value="4" name="ACW_AGENT_STATE_MISSION_OVER"><description>Mission over: back to station.</description></entry>
    </enum>
    <enum name="ACW_AUTOPILOT_LINK">
      <description>The companion's link to its own autopilot (MAVSDK), as told in its beacon.</description>
      <entry value="0" name="ACW_AUTOPILOT_LINK_OK"><description>Usable: the companion hears the autopilot and flies it (also what a beacon without the field means).</description></entry>
      <entry value="1" name="ACW_AUTOPILOT_LINK_LOST"><description>MAVSDK does not see the vehicle (no heartbeat).</description></entry>
      <entry value="2" name="ACW_AUTOPILOT_LINK_TELEMETRY_FROZEN"><description>Telemetry frozen: the vehicle is seen, but no position came for the watchdog's time; the link is failed until positions return.</description></entry>
      <entry value="3" name="ACW_AUTOPILOT_LINK_FAILED"><description>Failed otherwise (a stuck MAVSDK call): no more commands until it recovers.</description></entry>
    </enum>
    <enum name="ACW_TASK_OUTCOME">
      <description>How a task ended on the companion (acw.tasks.TaskOutcome).</description>
      <entry value="0" name="ACW_TASK_OUTCOME_SUCCESS"><description>Done.</description></entry>
      <entry value="1" name="ACW_TASK_OUTCOME_FAILURE"><description>Could not be done; cause says why.</description></entry>
      <entry value="2" name="ACW_TASK_OUTCOME_HALTED"><description>Stopped by a replan or the emergency protocol; cause says which.</description></entry>
    </enum>
    <enum name="ACW_INTAKE_RESULT">
      <description>The GCS's answer to a task intake or cancel (acw.tasks.IntakeResult).</description>
      <entry value="0" name="ACW_INTAKE_RESULT_ACCEPTED"><description>New task accepted.</description></entry>
      <entry value="1" name="ACW_INTAKE_RESULT_UPDATED"><description>Same id and type: parameters updated.</description></entry>
      <entry value="2" name="ACW_INTAKE_RESULT_REPLACED"><description>Same id, other type: the old task was replaced.</description></entry>
      <entry value="3" name="ACW_INTAKE_RESULT_REJECTED"><description>Refused; reason says why.</description></entry>
      <entry value="4" name="ACW_INTAKE_RESULT_CANCELLED"><description>The task was cancelled.</description></entry>
    </enum>
    <enum name="ACW_LIST_KIND">
      <description>What a list transfer carries.</description>
      <entry value="0" name="ACW_LIST_KIND_QUEUE"><description>An agent's task queue, GCS to companion; version = queue version.</description></entry>
      <entry value="1" name="ACW_LIST_KIND_INTAKE"><description>One task, tool to GCS; version = request id.</description></entry>
    </enum>
    <enum name="ACW_LIST_RESULT">
      <description>End of a list transfer (ACW_LIST_ACK).</description>
      <entry value="0" name="ACW_LIST_RESULT_ACCEPTED"><description>Every item arrived and the list decoded.</description></entry>
      <entry value="1" name="ACW_LIST_RESULT_INVALID"><description>The items arrived but do not make a valid list.</description></entry>
      <entry value="2" name="ACW_LIST_RESULT_NOT_SERVING"><description>The sender no longer serves this version (superseded).</description></entry>
      <entry value="3" name="ACW_LIST_RESULT_ABORTED"><description>The receiver gave up or a newer version replaced it.</description></entry>
    </enum>
    <enum name="ACW_WP_SET">
      <description>Which waypoint list of a list entry an ACW_LIST_WAYPOINTS item belongs to.</description>
      <entry value="0" name="ACW_WP_SET_TASK"><description>The task's own waypoints.</description></entry>
      <entry value="1" name="ACW_WP_SET_ASSIGNED"><description>This agent's subset, in flying order.</description></entry>
    </enum>
    <enum name="ACW_MOVE_STATE">
      <description>What a vehicle's announced set-point means for separation (docs/companion.md, "Separation").</description>
      <entry value="0" name="ACW_MOVE_STATE_MOVING"><description>Flying to the set-point: a move judged clear on a picture the GCS built after its request arrived.</description></entry>
      <entry value="1" name="ACW_MOVE_STATE_HOLDING"><description>Holding where it is (the set-point is its own position) for another vehicle to pass.</description></entry>
      <entry value="2" name="ACW_MOVE_STATE_REQUESTING"><description>Wants to fly to the set-point; does not move until a picture that echoes the request (built after the GCS had it, so shown to everyone from then on) shows no path of another vehicle crossing it.</description></entry>
      <entry value="3" name="ACW_MOVE_STATE_NO_COMPANION"><description>Relay only: an airborne vehicle whose companion is silent (dead, restarting, not yet connected): an obstacle going where it was last sent.</description></entry>
      <entry value="4" name="ACW_MOVE_STATE_LANDED"><description>Relay only: a vehicle standing on the ground (its autopilot's landed state), companion or not: below every transit layer, so no cruise meets it, but in the way of a descent onto where it stands (a pad it occupies). No set-point.</description></entry>
    </enum>
    <enum name="ACW_BLOCKED_REASON">
      <description>Why a companion reports a hold (ACW_BLOCKED).</description>
      <entry value="0" name="ACW_BLOCKED_REASON_SEPARATION"><description>Another vehicle's path is in the way of a move (also what a report without the field means).</description></entry>
      <entry value="1" name="ACW_BLOCKED_REASON_PAD_OCCUPIED"><description>The pad it is to land on (pad) is taken by another vehicle (blocker): it holds beside the pad at its transit layer, and keeps holding.</description></entry>
      <entry value="2" name="ACW_BLOCKED_REASON_NO_FREE_PAD"><description>Battery not enough and no pad free: it landed at its parking station (x, y, z), where it is safe but does not charge, and waits for a pad (pad: the one it could not have).</description></entry>
    </enum>
    <enum name="ACW_BT_NODE_STATUS">
      <description>Groot's node states, 2 bits each in ACW_BT_STATUS.states.</description>
      <entry value="0" name="ACW_BT_NODE_STATUS_IDLE"><description>Not ticked.</description></entry>
      <entry value="1" name="ACW_BT_NODE_STATUS_RUNNING"><description>Running.</description></entry>
      <entry value="2" name="ACW_BT_NODE_STATUS_SUCCESS"><description>Succeeded.</description></entry>
      <entry value="3" name="ACW_BT_NODE_STATUS_FAILURE"><description>Failed.</description></entry>
    </enum>
  </enums>
  <messages>
    <!-- 46000-46009: link health -->
    <message id="46000" name="ACW_AGENT_BEACON">
      <description>Companion to GCS, 1 Hz: who I am and what I hold. Heartbeat of the agent (thesis Table 4.2 "Agent Beacon").</description>
      <field type="char[24]" name="agent_id">Unique agent id.</field>
      <field type="uint8_t" name="acw_type" enum="ACW_TYPE">ACW type.</field>
      <field type="uint8_t" name="state" enum="ACW_AGENT_STATE">What the agent is doing.</field>
      <field type="uint32_t" name="queue_version">Version of the task queue held (0 = none).</field>
      <field type="uint8_t" name="battery_enough">1 if the battery is enough for the current task, else 0.</field>
      <field type="char[24]" name="tool">Tool held, empty if none.</field>
      <field type="char[24]" name="current_task">Id of the task being performed, empty if none.</field>
      <field type="uint32_t" name="session">Random per companion start: a change means the agent restarted.</field>
      <field type="uint64_t" name="time_usec" units="us">Companion's sim time.</field>
      <extensions/>
      <field type="uint8_t" name="autopilot_link" enum="ACW_AUTOPILOT_LINK">MAVLink 2 extension: the companion's link to its autopilot (0 OK when absent).</field>
    </message>
    <message id="46001" name="ACW_PLANNER_BEACON">
      <description>GCS to each companion, 1 Hz: the planner is alive; plan version and mission-over flag (thesis "Planner Beacon").</description>
      <field type="uint8_t" name="target_system">Agent's system id (0 = all).</field>
      <field type="uint8_t" name="target_component">Agent's component id (0 = all).</field>
      <field type="uint64_t" name="time_usec" units="us">GCS sim time.</field>
      <field type="uint32_t" name="plan_version">Current plan version.</field>
      <field type="uint32_t" name="queue_version">Version of the queue the GCS wants this agent to hold (0 = not told).</field>
      <field type="uint8_t" name="mission_over">1 once the mission is over.</field>
      <field type="uint32_t" name="session">Random per GCS start: a change means the GCS restarted.</field>
    </message>
    <message id="46002" name="ACW_ACK">
      <description>Acknowledges one acknowledged message (any message with ack_seq). Sent for every copy received, so a lost ACK is repaired by the retry.</description>
      <field type="uint8_t" name="target_system">Sender of the acknowledged message.</field>
      <field type="uint8_t" name="target_component">Sender of the acknowledged message.</field>
      <field type="uint32_t" name="acked_msgid">Message id acknowledged.</field>
      <field type="uint32_t" name="ack_seq">Its ack_seq.</field>
    </message>
    <!-- 46010-46019: list transfer (task queue, task intake), modelled on the mission protocol -->
    <message id="46010" name="ACW_LIST_COUNT">
      <description>Sender to receiver: a list of `count` items is ready (mission protocol's MISSION_COUNT). Repeated until the receiver requests or acknowledges.</description>
      <field type="uint8_t" name="target_system">Receiver.</field>
      <field type="uint8_t" name="target_component">Receiver.</field>
      <field type="uint8_t" name="list_kind" enum="ACW_LIST_KIND">What the list is.</field>
      <field type="uint32_t" name="version">Queue version or intake request id; a newer one supersedes a transfer in progress.</field>
      <field type="uint16_t" name="count">Number of items (0 = empty list).</field>
    </message>
    <message id="46011" name="ACW_LIST_REQUEST">
      <description>Receiver to sender: send items first+i for every bit i set in mask (a selective MISSION_REQUEST_INT).</description>
      <field type="uint8_t" name="target_system">Sender of the list.</field>
      <field type="uint8_t" name="target_component">Sender of the list.</field>
      <field type="uint8_t" name="list_kind" enum="ACW_LIST_KIND">What the list is.</field>
      <field type="uint32_t" name="version">Version being transferred.</field>
      <field type="uint16_t" name="first">First item index of the mask.</field>
      <field type="uint64_t" name="mask">Bit i requests item first+i.</field>
    </message>
    <message id="46012" name="ACW_LIST_ENTRY">
      <description>List item: one entry (task fields and the planner's decisions); followed by its waypoint and agent items.</description>
      <field type="uint8_t" name="target_system">Receiver.</field>
      <field type="uint8_t" name="target_component">Receiver.</field>
      <field type="uint8_t" name="list_kind" enum="ACW_LIST_KIND">What the list is.</field>
      <field type="uint32_t" name="version">Version being transferred.</field>
      <field type="uint16_t" name="seq">Item index.</field>
      <field type="uint16_t" name="entry">Entry index in the list (queue order).</field>
      <field type="char[24]" name="task_id">Task id.</field>
      <field type="uint8_t" name="task_type" enum="ACW_TASK_TYPE">Task type.</field>
      <field type="char[24]" name="human">Monitor, deliver: human target id.</field>
      <field type="char[24]" name="tool">Deliver: tool id.</field>
      <field type="char[24]" name="pad">Recharge: charging pad id.</field>
      <field type="double" name="distance" units="m">Monitor: monitoring distance.</field>
      <field type="int32_t" name="number">Monitor: number of ACWs.</field>
      <field type="double" name="target_level">Recharge: battery level to reach (0..1).</field>
      <field type="char[16]" name="formation">Monitor: formation name.</field>
      <field type="uint16_t" name="slot">Monitor: this agent's slot.</field>
      <field type="uint16_t" name="task_wp_count">Number of task waypoints (in ACW_LIST_WAYPOINTS items, set TASK).</field>
      <field type="uint16_t" name="assigned_wp_count">Number of assigned waypoints (set ASSIGNED).</field>
      <field type="uint8_t" name="agent_count">Number of agent ids (in ACW_LIST_AGENTS items).</field>
    </message>
    <message id="46013" name="ACW_LIST_WAYPOINTS">
      <description>List item: up to 10 waypoints (x, y, z local ENU metres) of the entry before it.</description>
      <field type="uint8_t" name="target_system">Receiver.</field>
      <field type="uint8_t" name="target_component">Receiver.</field>
      <field type="uint8_t" name="list_kind" enum="ACW_LIST_KIND">What the list is.</field>
      <field type="uint32_t" name="version">Version being transferred.</field>
      <field type="uint16_t" name="seq">Item index.</field>
      <field type="uint8_t" name="wp_set" enum="ACW_WP_SET">Task waypoints or this agent's subset.</field>
      <field type="uint16_t" name="first">Index of the first waypoint here within its set.</field>
      <field type="uint8_t" name="n">Waypoints used in xyz (1..10).</field>
      <field type="double[30]" name="xyz" units="m">x0, y0, z0, x1, y1, z1, ...</field>
    </message>
    <message id="46014" name="ACW_LIST_AGENTS">
      <description>List item: agent ids chosen for the entry before it, newline-separated.</description>
      <field type="uint8_t" name="target_system">Receiver.</field>
      <field type="uint8_t" name="target_component">Receiver.</field>
      <field type="uint8_t" name="list_kind" enum="ACW_LIST_KIND">What the list is.</field>
      <field type="uint32_t" name="version">Version being transferred.</field>
      <field type="uint16_t" name="seq">Item index.</field>
      <field type="uint8_t" name="first">Index of the first agent id here.</field>
      <field type="uint8_t" name="n">Number of ids in names.</field>
      <field type="char[200]" name="names">Agent ids joined by newlines.</field>
    </message>
    <message id="46015" name="ACW_LIST_ACK">
      <description>Receiver to sender: the transfer ended (MISSION_ACK). Re-sent whenever a COUNT of a version already held arrives.</description>
      <field type="uint8_t" name="target_system">Sender of the list.</field>
      <field type="uint8_t" name="target_component">Sender of the list.</field>
      <field type="uint8_t" name="list_kind" enum="ACW_LIST_KIND">What the list is.</field>
      <field type="uint32_t" name="version">Version the ack is about.</field>
      <field type="uint8_t" name="result" enum="ACW_LIST_RESULT">Outcome.</field>
    </message>
    <!-- 46020-46039: tasks, feedback, operator -->
    <message id="46020" name="ACW_INTAKE_RESULT">
      <description>GCS to tool, acknowledged: the answer to a task intake (list kind INTAKE) or a task cancel.</description>
      <field type="uint8_t" name="target_system">Tool.</field>
      <field type="uint8_t" name="target_component">Tool.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="uint32_t" name="request_id">The intake's list version or the cancel's request_id.</field>
      <field type="char[24]" name="task_id">Task id.</field>
      <field type="uint8_t" name="result" enum="ACW_INTAKE_RESULT">Result.</field>
      <field type="char[200]" name="reason">Human-readable reason or warning (UTF-8).</field>
    </message>
    <message id="46021" name="ACW_TASK_CANCEL">
      <description>Tool to GCS, acknowledged: cancel a task. Answered with ACW_INTAKE_RESULT.</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="uint32_t" name="request_id">Echoed in the ACW_INTAKE_RESULT.</field>
      <field type="char[24]" name="task_id">Task to cancel.</field>
    </message>
    <message id="46022" name="ACW_TASK_RESULT">
      <description>Companion to GCS, acknowledged: a task ended (thesis "Task Result").</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="char[24]" name="task_id">Task id.</field>
      <field type="uint32_t" name="queue_version">Queue version the task was part of.</field>
      <field type="uint8_t" name="outcome" enum="ACW_TASK_OUTCOME">Outcome.</field>
      <field type="char[64]" name="cause">Why (e.g. "battery"), empty on success.</field>
    </message>
    <message id="46023" name="ACW_BATTERY_ENOUGH">
      <description>Companion to GCS, acknowledged: the battery-enough flag changed (thesis "BatteryEnough").</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="uint8_t" name="enough">1 if enough for the current task plus the trip to a pad.</field>
      <field type="char[24]" name="task_id">Current task, empty if none.</field>
      <field type="float" name="remaining">Battery remaining, 0..1.</field>
      <field type="float" name="required">Battery needed for the task and the trip to a pad, 0..1.</field>
    </message>
    <message id="46024" name="ACW_BT_STATUS">
      <description>Companion to GCS on change (at most a few Hz) and 1 Hz: states of the loaded tree's nodes, depth-first order, 2 bits each (ACW_BT_NODE_STATUS), node i in bits 2*(i%4) of byte i/4 counted from `first`.</description>
      <field type="uint64_t" name="time_usec" units="us">Companion's sim time of the tick.</field>
      <field type="uint32_t" name="tree_hash">Hash of the loaded tree's structure (acw.link.codec.tree_hash).</field>
      <field type="uint16_t" name="node_count">Nodes in the whole tree.</field>
      <field type="uint16_t" name="first">Index of the first node in this message (trees above 800 nodes use several).</field>
      <field type="uint8_t[200]" name="states">Packed node states.</field>
    </message>
    <message id="46025" name="ACW_HUMAN_POSE">
      <description>GCS to companions, periodic: a human target's pose (thesis "Humans' Pose"), local ENU.</description>
      <field type="uint64_t" name="time_usec" units="us">Sim time of the pose.</field>
      <field type="char[24]" name="human_id">Human id.</field>
      <field type="float" name="x" units="m">East.</field>
      <field type="float" name="y" units="m">North.</field>
      <field type="float" name="z" units="m">Up.</field>
      <field type="float" name="vx" units="m/s">Velocity east.</field>
      <field type="float" name="vy" units="m/s">Velocity north.</field>
      <field type="float" name="vz" units="m/s">Velocity up.</field>
      <field type="float" name="yaw" units="rad">Heading, ENU (0 = east, counter-clockwise).</field>
    </message>
    <message id="46026" name="ACW_PERMISSION_REQUEST">
      <description>Companion to GCS, acknowledged: at the human, asks the operator's permission to hand over the tool.</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="char[24]" name="task_id">Deliver task.</field>
      <field type="char[24]" name="agent_id">Agent asking.</field>
      <field type="char[24]" name="tool">Tool.</field>
      <field type="char[24]" name="human">Human.</field>
    </message>
    <message id="46027" name="ACW_PERMISSION_GRANT">
      <description>Operator tool to GCS, then GCS to companion, acknowledged: the operator's answer.</description>
      <field type="uint8_t" name="target_system">GCS or agent.</field>
      <field type="uint8_t" name="target_component">GCS or agent.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="char[24]" name="task_id">Deliver task.</field>
      <field type="char[24]" name="agent_id">Agent the answer is for (empty = the one asking for task_id).</field>
      <field type="uint8_t" name="granted">1 granted, 0 refused.</field>
    </message>
    <message id="46028" name="ACW_MISSION_OVER">
      <description>Operator tool to GCS, then GCS to every companion, acknowledged: the mission is over, back to station. The planner beacon's mission_over flag repeats it.</description>
      <field type="uint8_t" name="target_system">GCS or agent.</field>
      <field type="uint8_t" name="target_component">GCS or agent.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="char[64]" name="reason">Free text.</field>
    </message>
    <message id="46030" name="ACW_QUERY">
      <description>Tool to GCS: ask for a status document (acw status, dashboard). Answered with ACW_QUERY_REPLY parts; re-asked on time-out.</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="request_id">Echoed in the replies.</field>
      <field type="char[32]" name="topic">What to report, e.g. "status", "tasks", "agents".</field>
      <field type="char[64]" name="arg">Optional argument, e.g. a task id.</field>
    </message>
    <message id="46031" name="ACW_QUERY_REPLY">
      <description>GCS to tool: part `part` of `parts` of a UTF-8 (JSON) document answering ACW_QUERY.</description>
      <field type="uint8_t" name="target_system">Tool.</field>
      <field type="uint8_t" name="target_component">Tool.</field>
      <field type="uint32_t" name="request_id">The query's request_id.</field>
      <field type="uint16_t" name="part">Index of this part.</field>
      <field type="uint16_t" name="parts">Number of parts.</field>
      <field type="char[200]" name="text">Chunk of the document.</field>
    </message>
    <!-- 46040-46049: separation (docs/companion.md "Separation") -->
    <message id="46040" name="ACW_INTENT">
      <description>Companion to GCS, on every new set-point and 1 Hz: where this vehicle is going and whether it is flying there, holding or asking to, so the GCS can tell the others (ACW_TRAFFIC). Not acknowledged: the next one repeats it.</description>
      <field type="uint64_t" name="time_usec" units="us">Companion's sim time.</field>
      <field type="float" name="x" units="m">Set-point east, local ENU from the world origin (NaN: none).</field>
      <field type="float" name="y" units="m">Set-point north.</field>
      <field type="float" name="z" units="m">Set-point up.</field>
      <field type="uint8_t" name="state" enum="ACW_MOVE_STATE">Moving, holding or requesting.</field>
      <field type="uint16_t" name="seq">Counts the companion's set-points: the GCS echoes the last one it holds in ACW_TRAFFIC.echo_seq.</field>
      <field type="uint8_t" name="priority">Right of way: the priority of the task the vehicle performs (acw.tasks; 0 none).</field>
    </message>
    <message id="46041" name="ACW_TRAFFIC">
      <description>GCS to each companion, 1 Hz and at once to a companion that requests a move: up to 8 vehicles per message (several messages for larger fleets) — every airborne one and every one standing on the ground (state LANDED) — where each is (autopilot telemetry), its set-point and move state (its ACW_INTENT), local ENU. Sent even with no other vehicle, for its echo_seq.</description>
      <field type="uint8_t" name="target_system">Agent's system id.</field>
      <field type="uint8_t" name="target_component">Agent's component id.</field>
      <field type="uint64_t" name="time_usec" units="us">GCS sim time.</field>
      <field type="uint8_t" name="count">Entries used in the arrays below.</field>
      <field type="uint8_t[8]" name="sysid">Vehicle system ids.</field>
      <field type="float[8]" name="x" units="m">Positions east.</field>
      <field type="float[8]" name="y" units="m">Positions north.</field>
      <field type="float[8]" name="z" units="m">Positions up.</field>
      <field type="float[8]" name="goal_x" units="m">Set-points east (NaN: unknown).</field>
      <field type="float[8]" name="goal_y" units="m">Set-points north.</field>
      <field type="float[8]" name="goal_z" units="m">Set-points up.</field>
      <field type="uint8_t[8]" name="state" enum="ACW_MOVE_STATE">Move states.</field>
      <field type="uint8_t[8]" name="priority">Right of way: task priorities (ACW_INTENT.priority).</field>
      <field type="uint8_t" name="part">This message's index among the picture's messages (0-based).</field>
      <field type="uint8_t" name="parts">How many messages the picture has (a picture is judged only whole).</field>
      <field type="uint16_t" name="echo_seq">The recipient's last ACW_INTENT.seq the GCS had when it built this picture: the picture was built after that set-point reached the GCS, and every picture built since shows it to the others.</field>
    </message>
    <message id="46042" name="ACW_BLOCKED">
      <description>Companion to GCS, acknowledged: it has held for separation or for an occupied pad (reason) longer than flight.max_hold and will keep holding, or it could find no free pad and waits landed at its parking station; the GCS resolves the blockage (docs/gcs.md, "Blockages"). Repeated every max_hold while it lasts.</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="char[24]" name="task_id">The task the blocked move is for, empty if none (a flight home).</field>
      <field type="uint8_t" name="blocker">System id of the vehicle in the way (or on the pad; 0: none seen).</field>
      <field type="float" name="x" units="m">Where the blocked move goes (the pad for PAD_OCCUPIED, the parking station it waits at for NO_FREE_PAD), east.</field>
      <field type="float" name="y" units="m">North.</field>
      <field type="float" name="z" units="m">Up.</field>
      <field type="float" name="held" units="s">Sim seconds held so far.</field>
      <extensions/>
      <field type="uint8_t" name="reason" enum="ACW_BLOCKED_REASON">MAVLink 2 extension: what blocks it (0 SEPARATION when absent).</field>
      <field type="char[24]" name="pad">MAVLink 2 extension: the pad it waits for (PAD_OCCUPIED, NO_FREE_PAD), empty otherwise.</field>
    </message>
    <!-- 46043: inspection progress (docs/gcs.md, "Inspection progress") -->
    <message id="46043" name="ACW_IMAGE_TAKEN">
      <description>Companion to GCS, acknowledged: an inspection waypoint was imaged. Sent for every image, the last one before the task's ACW_TASK_RESULT; the GCS stores the waypoint done (docs/gcs.md, "Inspection progress"), so nobody images it again. A companion that lost the GCS before the acknowledgement sends it again (a new ack_seq) once it hears the GCS.</description>
      <field type="uint8_t" name="target_system">GCS.</field>
      <field type="uint8_t" name="target_component">GCS.</field>
      <field type="uint32_t" name="ack_seq">Acknowledged-message sequence number.</field>
      <field type="char[24]" name="task_id">Inspect task.</field>
      <field type="uint32_t" name="queue_version">The companion's queue version when it took the image.</field>
      <field type="float" name="wp_x" units="m">The planned waypoint as the task has it, east (float32: the GCS matches it to the task's nearest waypoint within 1 mm).</field>
      <field type="float" name="wp_y" units="m">Waypoint north.</field>
      <field type="float" name="wp_z" units="m">Waypoint up.</field>
      <field type="float" name="x" units="m">Where the vehicle was when it took the image, east (NaN: unknown).</field>
      <field type="float" name="y" units="m">Vehicle north.</field>
      <field type="float" name="z" units="m">Vehicle up.</field>
      <field type="uint64_t" name="time_usec" units="us">Companion's sim time of the image.</field>
    </message>
  </messages>
</mavlink>

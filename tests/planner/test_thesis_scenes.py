"""The thesis's allocations (chapter 5) reproduced by the `thesis` policy.

Each snapshot in missions/snapshots mirrors one scene of the thesis's logs: who is
connected, where, with which battery flag, which tasks exist. Code 5.12 is the corrected
allocation (two inspectors for four waypoints, round-robin split).
"""

from __future__ import annotations

import pytest

from gcs.planner import plan

ALL5 = {f"uav_{i}": ["task_3"] for i in range(1, 6)}

EXPECTED = {
    # Phase I, one Physical-ACW (§5.1)
    "phase1_code5_1": {"uav_1": ["task_1", "task_2", "task_3"]},
    "phase1_code5_2a": {"uav_1": ["task_2", "task_3"]},
    "phase1_code5_2b": {"uav_1": ["task_3"]},
    "phase1_code5_4": {"uav_1": ["task_4", "task_3"]},
    "phase1_code5_5": {"uav_1": ["task_4", "task_3"]},
    # Phase II, five ACWs (§5.2)
    "phase2_code5_12": {"uav_1": ["task_1"], "uav_2": ["task_2", "task_3"], "uav_3": ["task_2", "task_3"],
                        "uav_4": ["task_3"], "uav_5": ["task_3"]},
    "phase2_code5_14": {"uav_1": ["task_1"], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_4": ["task_3"],
                        "uav_5": ["task_3"]},
    "phase2_code5_15": {"uav_1": [], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_4": ["task_3"], "uav_5": ["task_3"]},
    "phase2_code5_16": {"uav_1": ["task_4"], "uav_2": ["task_5", "task_3"], "uav_3": ["task_5", "task_3"],
                        "uav_4": ["task_3"], "uav_5": ["task_3"]},
    "phase2_code5_18": ALL5,
    "phase2_code5_19": {"uav_1": ["task_3"], "uav_2": [], "uav_3": [], "uav_4": ["task_3"], "uav_5": ["task_3"]},
    "phase2_code5_20": ALL5,
    "phase2_code5_21": {"uav_1": ["task_3"], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_5": ["task_3"]},
    "phase2_code5_22": {"uav_1": ["task_3"], "uav_2": ["task_3"], "uav_3": ["task_3"], "uav_5": ["task_3"],
                        "uav_4": ["task_3"]},  # uav_4 reconnected last
}


@pytest.mark.parametrize("scene", sorted(EXPECTED))
def test_thesis_policy_reproduces_the_thesis(scene, load_scene):
    p = plan(load_scene(scene), "thesis")
    assert p.queue_ids() == EXPECTED[scene]
    assert p.pending == ()


def test_code_5_12_splits_round_robin_and_fills_a_square(load_scene):
    p = plan(load_scene("phase2_code5_12"), "thesis")
    insp = {aid: q[0] for aid, q in p.queues.items() if q and q[0].id == "task_2"}
    assert set(insp) == {"uav_2", "uav_3"}
    # Thesis §4.4: WP i to the i-th selected agent (uav_2 is the cheaper, so first).
    assert insp["uav_2"].waypoints == ((0, 0, 2), (0, 10, 2))
    assert insp["uav_3"].waypoints == ((10, 10, 2), (10, 0, 2))
    assert insp["uav_2"].agents == ("uav_2", "uav_3")
    mon = [e for q in p.queues.values() for e in q if e.id == "task_3"]
    assert {e.formation for e in mon} == {"square"}
    assert sorted(e.slot for e in mon) == [0, 1, 2, 3]


def test_phase1_monitoring_served_by_the_one_agent_available(load_scene):
    p = plan(load_scene("phase1_code5_1"), "thesis")
    assert ("task_3", "1 of 4 requested agents available") in p.warnings
    assert p.queues["uav_1"][2].formation == "line"


def test_no_agents_connected_leaves_everything_pending(load_scene):
    from dataclasses import replace

    snap = replace(load_scene("phase2_code5_12"), agents=())
    for policy in ("thesis", "default"):
        p = plan(snap, policy)
        assert p.queues == {}
        assert [t for t, _ in p.pending] == ["task_1", "task_2", "task_3"]
        assert all(r == "no agent connected" for _, r in p.pending)


@pytest.mark.parametrize("scene", sorted(EXPECTED))
def test_default_policy_serves_every_scene_at_least_as_well(scene, load_scene):
    snap = load_scene(scene)
    d, t = plan(snap, "default"), plan(snap, "thesis")
    assert d.objective <= t.objective + 1e-6
    assert not any(s.dropped for s in d.timeline)

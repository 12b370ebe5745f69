"""The XML loader: every shipped tree loads; bad files fail with file, line and node."""

from __future__ import annotations

from pathlib import Path

import py_trees
import pytest

from onboard.bt.loader import TreeLoadError, default_tree_path, load_tree
from onboard.bt.nodes import NODE_CLASSES, registry

TREES = sorted((Path(__file__).resolve().parents[2] / "onboard" / "trees").glob("*.xml"))

REQUIRED_NODES = {
    "MissionOver", "Idle", "IsBatteryEnough", "IsBatteryFull", "IsTaskMonitor", "IsTaskInspect",
    "IsTaskDeliverTool", "IsTaskRecharge", "IsNearWP", "IsNearHuman", "IsNearToolStation",
    "IsNearChargingPad", "HasTool", "NeedToDropTool", "GoNearWP", "GoNearHuman", "GoNearToolStation",
    "GoNearChargingPad", "TakeImage", "MonitorHumanTarget", "PickTool", "DropTool", "DeliverTool",
    "Recharge", "BackToStation",
}


def leaves():
    return registry(None)  # nodes are only built, never ticked, here


@pytest.mark.parametrize("path", TREES, ids=lambda p: p.name)
def test_every_tree_file_loads(path: Path) -> None:
    tree = load_tree(path, leaves())
    assert tree.nodes[0].uid == 1 and tree.root is tree.nodes[0].behaviour
    # Every custom node used is declared for Groot2.
    used = {n.tag for n in tree.nodes} & set(NODE_CLASSES)
    assert used <= set(tree.model)


def test_registry_has_every_node_of_the_issue() -> None:
    assert REQUIRED_NODES <= set(NODE_CLASSES)


def test_main_tree_has_the_design_structure() -> None:
    """docs/design.md §5: the main tree's shape, translated onto py_trees."""
    tree = load_tree(default_tree_path(), leaves())
    root = tree.root
    assert isinstance(root, py_trees.composites.Selector) and not root.memory  # ReactiveFallback
    mission_over, keep_running = root.children
    assert [c.name for c in mission_over.children] == ["MissionOver", "BackToStation"]
    assert type(keep_running).__name__ == "ForceRunning"
    work, rest = keep_running.children[0].children
    assert work.children[0].name == "IsBatteryEnough"
    drop_first, busy = work.children[1].children
    assert type(drop_first).__name__ == "ForceFailure"
    assert isinstance(busy.children[0], py_trees.decorators.Inverter)
    assert busy.children[0].children[0].name == "Idle"
    assert [c.name for c in rest.children] == ["IsBatteryFull", "RechargeTree"]
    by_tag = {}
    for n in tree.nodes:
        by_tag.setdefault(n.tag, []).append(n)
    # Reactive nodes have no memory, plain ones do.
    for n in by_tag["ReactiveSequence"]:
        assert isinstance(n.behaviour, py_trees.composites.Sequence) and not n.behaviour.memory
    for n in by_tag["Fallback"]:
        assert isinstance(n.behaviour, py_trees.composites.Selector) and n.behaviour.memory
    # The task sub-trees hang under PerformTaskTree in priority order.
    perform = next(n for n in tree.nodes if n.name == "PerformTaskTree").behaviour
    branches = perform.children[0].children
    assert [b.children[0].name for b in branches] == ["IsTaskDeliverTool", "IsTaskInspect", "IsTaskMonitor", "IsTaskRecharge"]
    # Instance names give the thesis's tags.
    assert {n.name for n in by_tag["GoNearToolStation"]} == {"GoNearStation"}
    assert {n.name for n in by_tag["GoNearHuman"]} == {"GoNearHumanTarget"}


def _write(tmp_path: Path, body: str, model: str = "") -> Path:
    decls = model or "".join(f'<Action ID="{n}"/>' for n in ("GoNearWP", "TakeImage")) + '<Condition ID="IsNearWP"/>'
    p = tmp_path / "bad.xml"
    p.write_text(
        '<?xml version="1.0"?>\n'
        '<root BTCPP_format="4" main_tree_to_execute="MainTree">\n'
        '  <BehaviorTree ID="MainTree">\n'
        f"{body}"
        "  </BehaviorTree>\n"
        f"  <TreeNodesModel>{decls}</TreeNodesModel>\n"
        "</root>\n"
    )
    return p


def test_unknown_node_names_file_line_and_node(tmp_path: Path) -> None:
    p = _write(tmp_path, "    <ReactiveSequence>\n      <IsNearWP/>\n      <GoNearMoon/>\n    </ReactiveSequence>\n")
    with pytest.raises(TreeLoadError) as e:
        load_tree(p, leaves())
    assert e.value.file == str(p) and e.value.line == 6 and e.value.node == "GoNearMoon"
    assert f"{p}:6:" in str(e.value) and "GoNearMoon" in str(e.value)


def test_malformed_xml_names_file_and_line(tmp_path: Path) -> None:
    p = _write(tmp_path, "    <ReactiveSequence>\n      <IsNearWP>\n    </ReactiveSequence>\n")
    with pytest.raises(TreeLoadError) as e:
        load_tree(p, leaves())
    assert e.value.line == 6 and str(p) in str(e.value) and "malformed XML" in str(e.value)


def test_undeclared_custom_node_fails(tmp_path: Path) -> None:
    p = _write(tmp_path, "    <Sequence>\n      <IsNearWP/>\n      <TakeImage/>\n    </Sequence>\n",
               model='<Condition ID="IsNearWP"/>')
    with pytest.raises(TreeLoadError) as e:
        load_tree(p, leaves())
    assert e.value.line == 6 and e.value.node == "TakeImage" and "TreeNodesModel" in str(e.value)


def test_decorator_with_two_children_fails(tmp_path: Path) -> None:
    p = _write(tmp_path, "    <Inverter>\n      <IsNearWP/>\n      <TakeImage/>\n    </Inverter>\n")
    with pytest.raises(TreeLoadError) as e:
        load_tree(p, leaves())
    assert e.value.line == 4 and e.value.node == "Inverter"


def test_unknown_and_recursive_subtrees_fail(tmp_path: Path) -> None:
    p = _write(tmp_path, '    <SubTree ID="Nowhere"/>\n')
    with pytest.raises(TreeLoadError) as e:
        load_tree(p, leaves())
    assert e.value.line == 4 and "Nowhere" in str(e.value)
    p = _write(tmp_path, '    <SubTree ID="MainTree"/>\n')
    with pytest.raises(TreeLoadError, match="includes itself"):
        load_tree(p, leaves())


def test_wrong_format_version_fails(tmp_path: Path) -> None:
    p = tmp_path / "v3.xml"
    p.write_text('<root BTCPP_format="3"><BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree></root>')
    with pytest.raises(TreeLoadError, match="BTCPP_format"):
        load_tree(p, leaves())


def test_explicit_action_spelling_and_includes(tmp_path: Path) -> None:
    (tmp_path / "sub.xml").write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="Sub"><Action ID="TakeImage" name="Snap"/></BehaviorTree>'
        '<TreeNodesModel><Action ID="TakeImage"/></TreeNodesModel></root>'
    )
    main = tmp_path / "main.xml"
    main.write_text(
        '<root BTCPP_format="4" main_tree_to_execute="M"><include path="sub.xml"/>'
        '<BehaviorTree ID="M"><ForceSuccess><SubTree ID="Sub"/></ForceSuccess></BehaviorTree></root>'
    )
    tree = load_tree(main, leaves())
    assert [n.name for n in tree.nodes] == ["ForceSuccess", "Sub", "Snap"]


def test_loader_builds_every_tag_of_the_shared_tables() -> None:
    """The loader has a behaviour for each control, decorator and built-in leaf acw.bt_xml knows."""
    from acw import bt_xml
    from onboard.bt import loader

    assert set(loader.CONTROLS) == bt_xml.CONTROL_TAGS
    assert set(loader.DECORATORS) == bt_xml.DECORATOR_TAGS
    assert set(loader.BUILTIN_LEAVES) == bt_xml.BUILTIN_LEAF_TAGS


def test_node_order_and_hash_come_from_the_shared_parser() -> None:
    from acw import bt_xml
    from onboard.bt.status import tree_hash

    tree = load_tree(default_tree_path(), leaves())
    parsed = bt_xml.load(default_tree_path())
    assert tree.structure() == bt_xml.structure(parsed)
    assert tree_hash(tree) == bt_xml.tree_hash(parsed)

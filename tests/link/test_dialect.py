"""The dialect: compiled from acw.xml, ids clear of the dialects it must coexist with."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import acw.dialect as dialect
from acw.dialect import MESSAGE_IDS, mavlink, pymavlink_xml_dir
from acw.tasks import IntakeResult, TaskOutcome


def message_ids(xml_name: str, seen: set[str] | None = None) -> dict[int, str]:
    """Every message id defined by a bundled pymavlink dialect and the files it includes."""
    seen = seen if seen is not None else set()
    if xml_name in seen:
        return {}
    seen.add(xml_name)
    root = ET.parse(pymavlink_xml_dir() / xml_name).getroot()
    ids = {int(m.get("id")): m.get("name") for m in root.iter("message")}
    for inc in root.iter("include"):
        ids.update(message_ids(inc.text.strip(), seen))
    return ids


def test_ids_collide_with_nothing_in_common_development_ardupilotmega():
    ours = {int(m.get("id")): m.get("name") for m in ET.parse(dialect.XML_PATH).getroot().iter("message")}
    assert ours and all(i in dialect.ID_RANGE for i in ours)
    for name in ("common.xml", "development.xml", "ardupilotmega.xml", "all.xml"):
        theirs = message_ids(name)
        assert not set(theirs) & set(ours), f"{name} uses {sorted(set(theirs) & set(ours))}"
        # Nothing of theirs in the whole block either, so later additions stay clear.
        assert not [i for i in theirs if i in dialect.ID_RANGE], name


def test_generated_module_has_common_and_acw_messages():
    assert mavlink.WIRE_PROTOCOL_VERSION == "2.0"
    assert "HEARTBEAT" in {c.msgname for c in mavlink.mavlink_map.values()}
    assert MESSAGE_IDS["ACW_AGENT_BEACON"] == 46000
    assert len(MESSAGE_IDS) == len({int(m.get("id")) for m in ET.parse(dialect.XML_PATH).getroot().iter("message")})


def test_enums_match_the_domain_model():
    for v in TaskOutcome:
        assert getattr(mavlink, f"ACW_TASK_OUTCOME_{v.name}") == v.value
    for v in IntakeResult:
        assert getattr(mavlink, f"ACW_INTAKE_RESULT_{v.name}") == v.value


def test_payloads_fit_mavlink2():
    for name, msgid in MESSAGE_IDS.items():
        assert mavlink.mavlink_map[msgid].unpacker.size <= 255, name


def test_fresh_cache_compiles_once_under_concurrent_imports(tmp_path: Path):
    """Four processes importing a cold cache at once all get a working dialect."""
    env = dict(os.environ, ACW_DIALECT_CACHE=str(tmp_path / "cache"))
    code = "from acw.dialect import mavlink, MESSAGE_IDS; assert len(MESSAGE_IDS) > 10; print(mavlink.__file__)"
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for _ in range(4)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    files = {o.strip() for o, _ in outs}
    assert len(files) == 1
    cached = list((tmp_path / "cache").iterdir())
    assert [f.name for f in cached if not f.name.startswith(".")] == [Path(files.pop()).name]
    assert not [f for f in cached if f.name.startswith(".partial")]


def test_changed_xml_recompiles(tmp_path: Path):
    cache = tmp_path / "cache"
    xml = tmp_path / "acw.xml"
    xml.write_text(dialect.XML_PATH.read_text())
    first = dialect.compiled(xml, cache)
    assert dialect.compiled(xml, cache) == first  # cached: same file, not rewritten
    xml.write_text(dialect.XML_PATH.read_text().replace("</messages>", """
    <message id="46099" name="ACW_TEST_EXTRA"><description>t</description>
      <field type="uint8_t" name="x">x</field></message>
  </messages>"""))
    second = dialect.compiled(xml, cache)
    assert second != first and "ACW_TEST_EXTRA" in second.read_text()
    assert list(cache.glob("acw_*.py")) == [second]  # the stale one is gone


def test_protocol_doc_lists_every_message_as_in_the_xml():
    from acw.dialect.doc import render

    doc = (Path(__file__).resolve().parents[2] / "docs" / "protocol.md").read_text()
    begin, end = "<!-- messages:begin -->\n", "<!-- messages:end -->"
    generated = doc[doc.index(begin) + len(begin):doc.index(end)]
    assert generated == render(), "docs/protocol.md is stale: regenerate with `python -m acw.dialect.doc`"
    for name in MESSAGE_IDS:
        assert f"`{name}`" in doc

"""The acw MAVLink dialect, compiled from `acw.xml` by pymavlink's mavgen on first import.

    from acw.dialect import mavlink        # the generated module (like pymavlink.dialects.v20.common)
    msg = mavlink.MAVLink_acw_ack_message(...)

No generated code is committed: a fresh clone compiles `acw.xml` (with the common.xml it
includes, taken from the installed pymavlink) into `acw/dialect/generated/` the first time
it is imported, and again whenever the XML or pymavlink changes (the file name carries a hash
of both). Several processes may import at once (a demo starts a dozen): each writes to its
own temporary file and renames it into place, and a rename is atomic, so nobody ever imports
a half-written module.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import io
import os
import shutil
import sys
import tempfile
from pathlib import Path
from types import ModuleType

import pymavlink

XML_PATH = Path(__file__).with_name("acw.xml")
# $ACW_DIALECT_CACHE moves the cache (tests use it to watch a fresh compile).
CACHE_DIR = Path(os.environ.get("ACW_DIALECT_CACHE") or Path(__file__).with_name("generated"))
# The dialects our XML includes, shipped with pymavlink (common.xml includes standard.xml,
# which includes minimal.xml).
_INCLUDES = ("common.xml", "standard.xml", "minimal.xml")
ID_RANGE = range(46000, 46100)


def pymavlink_xml_dir() -> Path:
    """Where the installed pymavlink keeps its MAVLink 2 XML definitions."""
    return Path(pymavlink.__file__).resolve().parent / "dialects" / "v20"


def _fingerprint(xml: Path) -> str:
    h = hashlib.sha256(xml.read_bytes())
    for name in _INCLUDES:
        h.update((pymavlink_xml_dir() / name).read_bytes())
    h.update(getattr(pymavlink, "__version__", "").encode())
    return h.hexdigest()[:16]


def _generate(xml: Path, cache: Path, target: Path) -> None:
    """Run mavgen (Python, wire protocol 2.0) on a private copy of the XML files."""
    from pymavlink.generator import mavgen, mavparse

    with tempfile.TemporaryDirectory(prefix="acw-mavgen-") as tmp:
        work = Path(tmp)
        shutil.copy(xml, work / "acw.xml")
        for name in _INCLUDES:
            shutil.copy(pymavlink_xml_dir() / name, work / name)
        out = work / "acw_generated.py"
        opts = mavgen.Opts(str(out), wire_protocol=mavparse.PROTOCOL_2_0, language="Python3", validate=False)
        with contextlib.redirect_stdout(io.StringIO()) as log:  # mavgen prints a page per run
            ok = mavgen.mavgen(opts, [str(work / "acw.xml")])
        if not ok or not out.exists():
            raise RuntimeError(f"mavgen failed on {xml}:\n{log.getvalue()}")
        cache.mkdir(parents=True, exist_ok=True)
        fd, partial = tempfile.mkstemp(dir=cache, prefix=".partial-", suffix=".py")
        with os.fdopen(fd, "wb") as f:
            f.write(out.read_bytes())
        os.replace(partial, target)
    for stale in cache.glob("acw_*.py"):  # older XML versions; importers already loaded them
        if stale != target:
            with contextlib.suppress(OSError):
                stale.unlink()


def compiled(xml: Path = XML_PATH, cache: Path = CACHE_DIR) -> Path:
    """The generated module for `xml`, compiling it into `cache` unless already there."""
    target = cache / f"acw_{_fingerprint(xml)}.py"
    if not target.exists():
        _generate(xml, cache, target)
    return target


def _user_cache() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "acw" / "dialect"


def _load() -> ModuleType:
    try:
        target = compiled()
    except PermissionError:  # installed read-only (not editable): compile into the user's cache
        target = compiled(XML_PATH, _user_cache())
    spec = importlib.util.spec_from_file_location("acw.dialect.generated_acw", target)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


mavlink: ModuleType = _load()
"""The generated dialect module: message classes, enums, MAVLink parser/packer."""

MESSAGE_IDS: dict[str, int] = {
    cls.msgname: msgid for msgid, cls in mavlink.mavlink_map.items() if msgid in ID_RANGE
}
"""Our messages, by name (e.g. "ACW_AGENT_BEACON") → id."""

"""Where the bundled files live.

The project is installed in editable mode (see the README), so the bundled `config/`,
`missions/` and key locations are found relative to the source tree.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = ROOT / "config"
MISSIONS_DIR = ROOT / "missions"

DEFAULT_WORLD = CONFIG_DIR / "world.yaml"
DEFAULT_FLEET = CONFIG_DIR / "fleet.yaml"
DEFAULT_PLANNER = CONFIG_DIR / "planner.yaml"


def default_key_path() -> Path:
    """The signing key every acw process reads unless given `--key` (docs/protocol.md).

    `$ACW_KEY` overrides it; otherwise `~/.config/acw/signing.key`.
    """
    env = os.environ.get("ACW_KEY")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "acw" / "signing.key"

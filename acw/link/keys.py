"""The MAVLink 2 signing key: a file of 32 random bytes (DESIGN §3, issue 4).

Every acw process reads the key from `--key FILE` or the default path
(`acw.paths.default_key_path()`); `acw keygen` writes it.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from acw import paths

KEY_BYTES = 32


class KeyError_(RuntimeError):
    """The key file is missing or malformed; the message says how to fix it."""


def generate_key(path: Path | None = None, *, overwrite: bool = False) -> Path:
    path = Path(path or paths.default_key_path())
    if path.exists() and not overwrite:
        raise KeyError_(f"{path} already exists (use --force to replace it)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(secrets.token_bytes(KEY_BYTES))
    return path


def ensure_key(path: Path | None = None) -> Path:
    """The key at `path`, created if absent (`acw demo` and `acw campaign` do this)."""
    path = Path(path or paths.default_key_path())
    if not path.exists():
        generate_key(path)
    return path


def load_key(path: Path | None = None) -> bytes:
    path = Path(path or paths.default_key_path())
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise KeyError_(
            f"no signing key at {path}: create one with `acw keygen` (or `acw keygen --key {path}`), "
            "or run with --insecure to turn MAVLink signing off"
        ) from None
    except OSError as e:
        raise KeyError_(f"cannot read signing key {path}: {e.strerror or e}") from None
    if len(data) != KEY_BYTES:
        raise KeyError_(f"signing key {path} must be exactly {KEY_BYTES} bytes, it has {len(data)}")
    return data

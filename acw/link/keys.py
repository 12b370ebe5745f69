"""The MAVLink 2 signing key: a file of 32 random bytes (docs/design.md §3).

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
    os.fchmod(fd, 0o600)  # also when replacing a file that had looser permissions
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


# ---------------------------------------------------------------- command-line options


def add_signing_options(parser) -> None:
    """Add `--key FILE` and `--insecure` to an argparse parser (every acw command that talks
    MAVLink to the GCS calls this, then `resolve_signing(args)`)."""
    parser.add_argument("--key", type=Path, default=None, metavar="FILE",
                        help=f"MAVLink 2 signing key (default: $ACW_KEY or {paths.default_key_path()}; "
                             "create it with `acw keygen`)")
    parser.add_argument("--insecure", action="store_true",
                        help="turn MAVLink signing off: send unsigned, accept unsigned (for tools that "
                             "cannot sign, e.g. a stock PX4 or QGroundControl)")


def resolve_signing(args) -> bytes | None:
    """The signing key to use, or None under --insecure. Without a key file, exits (status 2)
    with a message saying how to make one: no acw process talks to the GCS unsigned by accident."""
    if getattr(args, "insecure", False):
        return None
    try:
        return load_key(getattr(args, "key", None))
    except KeyError_ as e:
        import sys

        print(f"acw: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None

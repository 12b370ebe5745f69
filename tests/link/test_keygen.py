"""`acw keygen` and the --key / --insecure options every command shares."""

from __future__ import annotations

import argparse
import stat

import pytest

from acw.link.keys import add_signing_options, load_key, resolve_signing
from acw_cli import main


def test_keygen_writes_a_private_32_byte_key(tmp_path, capsys):
    path = tmp_path / "dir" / "k.key"
    assert main(["keygen", "--key", str(path)]) == 0
    assert len(path.read_bytes()) == 32
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert str(path) in capsys.readouterr().out
    first = path.read_bytes()
    assert main(["keygen", "--key", str(path)]) == 1  # never overwrites by accident
    assert "--force" in capsys.readouterr().err and path.read_bytes() == first
    path.chmod(0o644)
    assert main(["keygen", "--key", str(path), "--force"]) == 0
    assert path.read_bytes() != first and stat.S_IMODE(path.stat().st_mode) == 0o600


def test_keygen_default_path_follows_acw_key(tmp_path, monkeypatch):
    monkeypatch.setenv("ACW_KEY", str(tmp_path / "env.key"))
    assert main(["keygen"]) == 0
    assert load_key() == (tmp_path / "env.key").read_bytes()


def parse(argv):
    p = argparse.ArgumentParser()
    add_signing_options(p)
    return p.parse_args(argv)


def test_resolve_signing(tmp_path, monkeypatch, capsys, key_file):
    monkeypatch.setenv("ACW_KEY", str(tmp_path / "missing.key"))
    assert resolve_signing(parse(["--insecure"])) is None
    assert resolve_signing(parse(["--key", str(key_file)])) == key_file.read_bytes()
    with pytest.raises(SystemExit) as e:
        resolve_signing(parse([]))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "acw keygen" in err and "--insecure" in err and "missing.key" in err
    bad = tmp_path / "short.key"
    bad.write_bytes(b"123")
    with pytest.raises(SystemExit):
        resolve_signing(parse(["--key", str(bad)]))
    assert "32 bytes" in capsys.readouterr().err

"""Key files: 0600, never overwritten, refused when others can read them, listed without keys;
and `oos keys` as a thin wrapper over them."""

from __future__ import annotations

import argparse
import json
import os
import stat
from pathlib import Path

import pytest

from oos.cli import keys as keys_cli
from oos.security import SecretFileError, list_keys, load_key_file, load_key_files, new_key_file
from oos.security.keys import parse_time


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_new_key_file_is_private_and_reads_back(tmp_path: Path) -> None:
    path = tmp_path / "k" / "op.key.json"
    written = new_key_file(path, 7, "operator", label="ground-1", retire_at=2e9)
    assert _mode(path) == 0o600
    assert [p.name for p in path.parent.iterdir()] == ["op.key.json"]  # no temporary left
    loaded = load_key_file(path)
    assert loaded == written and len(loaded.key) == 32
    doc = json.loads(path.read_text())
    assert doc["retire_at"] == "2033-05-18T03:33:20Z" and doc["valid_from"] is None


def test_a_key_file_is_never_overwritten(tmp_path: Path) -> None:
    path = tmp_path / "op.key.json"
    first = new_key_file(path, 1, "operator")
    with pytest.raises(SecretFileError, match="already exists"):
        new_key_file(path, 2, "observer")
    assert load_key_file(path) == first


def test_the_umask_does_not_widen_the_mode(tmp_path: Path) -> None:
    old = os.umask(0)
    try:
        new_key_file(tmp_path / "op.key.json", 1, "operator")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "op.key.json") == 0o600


@pytest.mark.parametrize("mode", [0o640, 0o604, 0o660, 0o644])
def test_a_key_readable_by_others_is_refused_naming_the_file(tmp_path: Path, mode: int) -> None:
    path = tmp_path / "op.key.json"
    new_key_file(path, 1, "operator")
    path.chmod(mode)
    with pytest.raises(SecretFileError, match=rf"{path}: key file is accessible .*mode {mode:04o}"):
        load_key_file(path)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"spi": 0}, "spi"),
        ({"spi": "1"}, "spi"),
        ({"role": "admin"}, "role"),
        ({"key": "00" * 31}, "key"),
        ({"key": "AB" * 32}, "key"),
        ({"algorithm": "HMAC-MD5"}, "algorithm"),
        ({"valid_from": "2026-01-01T00:00:00"}, "valid_from"),
        ({"retire_at": 5}, "retire_at"),
        ({"format": "oos.key/9"}, "format"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_a_bad_field_is_named(tmp_path: Path, change: dict[str, object], field: str) -> None:
    path = tmp_path / "op.key.json"
    new_key_file(path, 1, "operator")
    doc = json.loads(path.read_text())
    doc.update(change)
    path.write_text(json.dumps(doc))
    with pytest.raises(SecretFileError, match=rf"{path}: field `{field}`"):
        load_key_file(path)


def test_retire_at_must_follow_valid_from(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="retire_at must be after valid_from"):
        new_key_file(tmp_path / "k.key.json", 1, "operator", valid_from=10.0, retire_at=5.0)
    assert not (tmp_path / "k.key.json").exists()


def test_two_files_with_one_spi_are_refused(tmp_path: Path) -> None:
    new_key_file(tmp_path / "a.key.json", 1, "operator")
    new_key_file(tmp_path / "b.key.json", 1, "observer")
    with pytest.raises(SecretFileError, match="SPI 1 is also in"):
        load_key_files([tmp_path])


def test_the_listing_never_shows_a_key(tmp_path: Path) -> None:
    a = new_key_file(tmp_path / "a.key.json", 2, "observer", label="watcher")
    b = new_key_file(
        tmp_path / "b.key.json", 1, "operator", valid_from=parse_time("2026-01-01T00:00:00Z")
    )
    infos = list_keys([tmp_path])
    assert [i.spi for i in infos] == [1, 2]
    text = "\n".join(i.line() for i in infos) + repr(infos)
    for sa in (a, b):
        assert sa.key.hex() not in text and sa.key.hex()[:16] not in text
        assert sa.check_value in text
    assert "valid_from=2026-01-01T00:00:00Z" in infos[0].line()
    assert "label=watcher" in infos[1].line()
    assert a.key.hex() not in repr(a)  # the SA's repr hides the key too


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="oos")
    keys_cli.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    code: int = args.run(args)
    return code


def test_oos_keys_new_list_and_certs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "keys" / "op.key.json"
    argv = ["keys", "new", "--spi", "3", "--role", "operator", "--out", str(out)]
    assert _run([*argv, "--retire-at", "2030-01-01T00:00:00Z"]) == 0
    sa = load_key_file(out)
    assert f"check={sa.check_value}" in capsys.readouterr().out
    assert _run(["keys", "list", str(out.parent)]) == 0
    listing = capsys.readouterr().out
    assert "spi=3 role=operator" in listing and "retire_at=2030-01-01T00:00:00Z" in listing
    assert sa.key.hex() not in listing
    with pytest.raises(SecretFileError, match="already exists"):
        _run(argv)
    with pytest.raises(ValueError, match="--valid-from"):
        _run([*argv[:-1], str(tmp_path / "x.key.json"), "--valid-from", "tomorrow"])
    assert _run(["keys", "certs", "--out", str(tmp_path / "tls"), "--node", "executive"]) == 0
    assert (tmp_path / "tls" / "executive.pem").exists()

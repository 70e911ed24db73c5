"""The workspace model from Python: cache reuse, stale and damaged caches, queries, check."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import yaml

from oos import kin_core
from oos.data import ARMS
from oos.kin_core import workspace
from oos.kin_core.workspace_check import check_agreement

ARMS = ARMS
LWR = kin_core.load_arm(ARMS / "lwr4.yaml")


@pytest.fixture(scope="module")
def cached(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, kin_core.WorkspaceModel]:
    db = tmp_path_factory.mktemp("ws") / "workspace.sqlite"
    model, info = workspace.load_or_build(LWR, db)
    assert info.built and info.reason == "not in cache"
    return db, model


def test_second_load_comes_from_the_cache(cached: tuple[Path, kin_core.WorkspaceModel]) -> None:
    db, model = cached
    again, info = workspace.load_or_build(LWR, db)
    assert not info.built
    np.testing.assert_array_equal(again.classes, model.classes)


def test_changed_arm_file_never_reads_a_stale_model(
    cached: tuple[Path, kin_core.WorkspaceModel], tmp_path: Path
) -> None:
    db, model = cached
    raw = yaml.safe_load((ARMS / "lwr4.yaml").read_text())
    raw["tool"]["translation"] = [0, 0, 0.20]  # a longer adapter reaches differently
    changed = tmp_path / "lwr4-long-tool.yaml"
    changed.write_text(yaml.safe_dump(raw))
    other = kin_core.load_arm(changed)
    assert workspace.cache_key(other, workspace.BuildSettings()) != workspace.cache_key(
        LWR, workspace.BuildSettings()
    )
    rebuilt, info = workspace.load_or_build(other, db)
    assert info.built
    assert not np.array_equal(rebuilt.classes, model.classes)
    # Both now live side by side in one file.
    with sqlite3.connect(db) as con:
        assert con.execute(f"SELECT COUNT(*) FROM {workspace.TABLE}").fetchone()[0] == 2


def _copy(src: Path, dst: Path) -> Path:
    dst.write_bytes(src.read_bytes())
    return dst


@pytest.mark.parametrize("damage", ["garbage", "truncated", "checksum"])
def test_damaged_cache_is_reported_and_rebuilt(
    cached: tuple[Path, kin_core.WorkspaceModel],
    tmp_path: Path,
    damage: str,
    caplog: pytest.LogCaptureFixture,
) -> None:
    db, model = cached
    bad = _copy(db, tmp_path / "workspace.sqlite")
    if damage == "garbage":
        bad.write_bytes(b"this is not a database" * 100)
    elif damage == "truncated":
        bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 3])
    else:
        with sqlite3.connect(bad) as con:
            table = workspace.TABLE
            blob = bytearray(con.execute(f"SELECT classes FROM {table}").fetchone()[0])
            blob[100:104] = np.float32(0.9).tobytes()
            con.execute(f"UPDATE {table} SET classes = ?", (bytes(blob),))
    with caplog.at_level("WARNING", logger="oos.workspace"):
        rebuilt, info = workspace.load_or_build(LWR, bad)
    assert info.built
    assert "rebuilding" in info.reason
    assert str(bad) in caplog.text
    np.testing.assert_array_equal(rebuilt.classes, model.classes)  # never a wrong answer
    assert list(tmp_path.glob("workspace.sqlite.corrupt-*"))
    assert not workspace.load_or_build(LWR, bad)[1].built  # the new file is good


def test_queries_forward_inverse_and_vectorised(
    cached: tuple[Path, kin_core.WorkspaceModel],
) -> None:
    _, model = cached
    poses = model.poses_reaching((2, 0, 0), workspace.FACES.index("-y"))
    assert poses
    qualities = [q for _, q in poses]
    assert qualities == sorted(qualities, reverse=True)
    (cell, offset, orientation), _ = poses[0]
    assert model.reaches(cell, offset, orientation, (2, 0, 0), 3)
    faces = model.faces_reachable(cell, offset, orientation)
    assert ((2, 0, 0), 3) in [(c, f) for c, f, _ in faces]
    rows = np.array([[*cell, offset, orientation, f, *c] for c, f, _ in faces[:50]])
    assert model.reaches_batch(rows).all()
    bad = rows[:1].copy()
    bad[0, 4] = 8  # an orientation out of range must not read another offset's table
    with pytest.raises(ValueError, match="orientation"):
        model.reaches_batch(bad)
    both, quality = model.poses_reaching_all([((2, 0, 0), 3), ((3, 0, 0), 3)])
    assert both.shape == (len(quality), 5) and len(quality) > 0
    assert {((x, y, z), o, n) for x, y, z, o, n in both.tolist()} <= {p for p, _ in poses}
    seed = model.seed_joints(8 * offset + orientation, np.subtract((2, 0, 0), cell), 3)
    assert seed is not None and seed.shape == (7,)


def test_rotated_client_gives_the_rotated_answer(
    cached: tuple[Path, kin_core.WorkspaceModel],
) -> None:
    """Turning client and servicer by a half turn about x (a cube rotation) keeps every answer."""
    _, model = cached
    for (cell, offset, orientation), _ in model.poses_reaching((1, 2, 0), 4)[:40]:
        o = workspace.offset_vector(offset)
        # Rx(180): (x, y, z) -> (x, -y, -z); base at cell + o/2 -> (cx, -cy - oy, -cz - oz) + o/2.
        turned_cell = (cell[0], -cell[1] - o[1], -cell[2] - o[2])
        assert model.reaches(turned_cell, offset, (orientation + 4) % 8, (1, -2, 0), 5)


def test_model_agrees_with_direct_ik(cached: tuple[Path, kin_core.WorkspaceModel]) -> None:
    _, model = cached
    report = check_agreement(model, LWR.model, samples=600, seed=5)
    assert report.samples == 600
    assert report.reachable > 30
    assert report.agreement >= 0.99


def test_cli_check_and_show(
    cached: tuple[Path, kin_core.WorkspaceModel], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from oos.cli.main import main

    db, _ = cached
    assert main(["workspace", "check", "--db", str(db), "--samples", "200", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["samples"] == 200 and report["agreement"] >= 0.98
    out = tmp_path / "reach.png"
    assert main(["workspace", "show", "--db", str(db), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["workspace", "build", "--db", str(db), "--edge", "-1"]) == 2

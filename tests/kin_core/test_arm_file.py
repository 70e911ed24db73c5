"""Arm files: both shipped arms load; malformed files name the file and the field."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from oos import kin_core
from oos.data import ARMS

ARMS = ARMS


@pytest.mark.parametrize(
    ("name", "reach", "j7"), [("lwr4", 1.2985, 170.0), ("iiwa7", 1.386, 175.0)]
)
def test_shipped_arms_load(name: str, reach: float, j7: float) -> None:
    arm = kin_core.load_arm(ARMS / f"{name}.yaml")
    assert arm.model.dof == 7
    assert arm.model.reach == pytest.approx(reach)
    assert np.degrees(arm.model.upper[6]) == pytest.approx(j7)
    assert len(arm.content_hash) == 64


def test_content_hash_follows_meaning_not_bytes(tmp_path: Path) -> None:
    raw = yaml.safe_load((ARMS / "lwr4.yaml").read_text())
    a = tmp_path / "a.yaml"
    a.write_text(yaml.safe_dump(raw))
    b = tmp_path / "b.yaml"
    raw["segments"][1]["upper"] = 110
    b.write_text(yaml.safe_dump(raw))
    original = kin_core.load_arm(ARMS / "lwr4.yaml").content_hash
    assert kin_core.load_arm(a).content_hash == original
    assert kin_core.load_arm(b).content_hash != original


def _broken(tmp_path: Path, edit: str) -> Path:
    raw = yaml.safe_load((ARMS / "lwr4.yaml").read_text())
    exec(edit, {"raw": raw})
    p = tmp_path / "broken.yaml"
    p.write_text(yaml.safe_dump(raw))
    return p


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ("raw['segments'][2]['lower'] = 'x'", "segments[2].lower"),
        ("raw['segments'][0]['axis'] = [0, 0.6, 0.8]", "segments[0].axis"),
        ("raw['segments'][3]['upper'] = -130", "segments[3].lower/upper"),
        ("del raw['tool']['radius']", "tool.radius"),
        ("raw['servicer_body']['size'] = [1, 2]", "servicer_body.size"),
        ("raw['segments'][1]['colour'] = 'red'", "segments[1].colour"),
        ("raw['segments'] = []", "segments"),
        ("del raw['stow']", "arm.stow"),
        ("raw['stow'] = [0, 0, 0]", "stow"),
        ("raw['stow'][3] = 'x'", "stow[3]"),
        ("raw['stow'][1] = 150", "stow[1]"),
        ("raw['stow'] = [0, 120, 0, -120, 0, 0, 0]", "stow: the stowed arm collides"),
    ],
)
def test_malformed_file_names_file_and_field(tmp_path: Path, edit: str, field: str) -> None:
    path = _broken(tmp_path, edit)
    with pytest.raises(kin_core.ArmFileError) as e:
        kin_core.load_arm(path)
    assert str(path) in str(e.value)
    assert field in str(e.value)


def test_missing_and_unparsable_files(tmp_path: Path) -> None:
    with pytest.raises(kin_core.ArmFileError, match="cannot read"):
        kin_core.load_arm(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("segments: [unclosed")
    with pytest.raises(kin_core.ArmFileError, match="not valid YAML"):
        kin_core.load_arm(bad)


@pytest.mark.parametrize("name", ["lwr4", "iiwa7"])
def test_shipped_stow_is_free_and_within_limits(name: str) -> None:
    arm = kin_core.load_arm(ARMS / f"{name}.yaml")
    assert arm.stow.shape == (7,) and arm.model.within_limits(arm.stow)
    scene = kin_core.CollisionScene(arm.model)
    assert scene.first_collision(np.eye(4), arm.stow) is None


def test_colliding_stow_names_the_link(tmp_path: Path) -> None:
    path = _broken(tmp_path, "raw['stow'] = [0, 120, 0, -120, 0, 0, 0]")
    with pytest.raises(kin_core.ArmFileError, match=r"stow: .*link a4 hits servicer body"):
        kin_core.load_arm(path)

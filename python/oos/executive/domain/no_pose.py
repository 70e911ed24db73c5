"""The no-pose memo: targets Get Servicer Position found no servicer pose for, per scene.

A search that finds no pose for a first target costs a scan of every pose the workspace
model proposes (often a thousand, each a body check and many an IK + collision check), and
backtracking asks the same question again in the same surroundings. The answer depends only
on the scene around the target (`Kinematics.search_scene`, relative to the target cell), so
a failure is remembered under that key, and the passes of one plan share the memo.

The full key lists every module in the box the poses and their checks reach: hundreds on a
large client, worked out in about half a millisecond. Most questions have never failed in
a scene like theirs, so each key is filed under a small one first (`search_scene_near`: the
modules in the 3 x 3 x 3 cells around the target, which the full key also lists), and the
full key is worked out only when the small one matches a failure. Equal full keys imply
equal small ones, so the memo answers exactly as a memo of full keys would.
"""

from __future__ import annotations

from collections.abc import Hashable

from oos.executive.domain.kinematics import Kinematics, SearchScene, Target, optional_part
from oos.executive.world.state import WorldState

__all__ = ["NoPoseMemo"]


class NoPoseMemo:
    """Failed first targets per (face, small scene key, full scene key); empty and inert for
    kinematics without a `search_scene`."""

    def __init__(self, kin: Kinematics) -> None:
        self._scene: SearchScene | None = optional_part(kin, "search_scene")
        self._near: SearchScene | None = optional_part(kin, "search_scene_near")
        self._failed: dict[int, dict[Hashable, set[Hashable]]] = {}

    def __bool__(self) -> bool:
        """Whether any search has failed yet (nothing is known blocked before)."""
        return bool(self._failed)

    def known(self, state: WorldState, target: Target, held: str | None) -> bool:
        """A search for `target` (with `held` carried) found no pose in this scene before."""
        scene = self._scene
        by_near = self._failed.get(target[1])
        if scene is None or by_near is None:
            return False
        full = by_near.get(self._near_key(state, target, held))
        return full is not None and scene(state, target[0], target[1], held) in full

    def add(self, state: WorldState, target: Target, held: str | None) -> None:
        """Remember that a search for `target` found no pose in this scene."""
        scene = self._scene
        if scene is None:
            return
        cell, face = target
        by_near = self._failed.setdefault(face, {})
        near = self._near_key(state, target, held)
        by_near.setdefault(near, set()).add(scene(state, cell, face, held))

    def _near_key(self, state: WorldState, target: Target, held: str | None) -> Hashable:
        near = self._near
        return None if near is None else near(state, target[0], target[1], held)

"""WorldState: rotations, predicates, undo log, support tree, invariants."""

from __future__ import annotations

import itertools
import random

import pytest

from oos.executive.scenario import exchange_scenario, parse_scenario, stack_scenario
from oos.executive.world import (
    FACE_NAMES,
    ROTATION_COUNT,
    WORKER_TOOL,
    ServicerPose,
    WorldState,
    check_invariants,
    rot_from_rpy,
    rpy_of,
    world_face,
)
from oos.executive.world.geometry import FACE_VECTORS, ROTATIONS, local_face_of, ring
from oos.executive.world.state import INTERFACE, SERVICER, ModuleSpec, block_of


def test_24_rotations_and_canonical_rpy_round_trip() -> None:
    assert ROTATION_COUNT == 24
    assert len(set(ROTATIONS)) == 24
    for r in range(24):
        assert rot_from_rpy(list(rpy_of(r))) == r
    for rpy in itertools.product((0, 90, 180, 270, -90, 360), repeat=3):
        assert 0 <= rot_from_rpy(list(rpy)) < 24


def test_rotation_convention_rz_ry_rx() -> None:
    yaw90 = rot_from_rpy([0, 0, 90])
    assert FACE_NAMES[world_face(yaw90, FACE_NAMES.index("+x"))] == "+y"
    pitch90 = rot_from_rpy([0, 90, 0])
    assert FACE_NAMES[world_face(pitch90, FACE_NAMES.index("+x"))] == "-z"
    # Rz(90) Rx(90): local +y -> Rx: +z -> Rz: +z
    r = rot_from_rpy([90, 0, 90])
    assert FACE_NAMES[world_face(r, FACE_NAMES.index("+y"))] == "+z"


@pytest.mark.parametrize("bad", [[45, 0, 0], [0, 0, 1], [0, 0], [0.0, 0, 90]])
def test_rotation_rejects_non_multiples_of_90(bad: list[int]) -> None:
    with pytest.raises(ValueError):
        rot_from_rpy(bad)


def test_pose_validates_offset_and_orientation() -> None:
    with pytest.raises(ValueError):
        ServicerPose((0, 0, 0), (2, 0, 0), 0)
    with pytest.raises(ValueError):
        ServicerPose((0, 0, 0), (0, 0, 0), 8)
    assert ServicerPose((1, 2, 3), (0, 1, 0), 3).doubled() == (2, 5, 6)


def _stack(n: int = 4) -> WorldState:
    return parse_scenario(stack_scenario(n, 1)).state


def test_predicates() -> None:
    s = _stack()
    assert s.occupied((2, 0, 0)) == "M2"
    assert s.occupied((9, 9, 9)) is None
    assert s.at("M3") == (3, 0, 0)
    assert s.taken() is None
    assert s.locked(("M0", "+x"), ("M1", "-x"))
    assert s.empty_neighbours((1, 0, 0)) == 4
    assert isinstance(s.occupant, dict)


def test_undo_restores_everything() -> None:
    s = _stack()
    before = (dict(s.cell_of), dict(s.partner), dict(s.parent), s.pose, dict(s.moved))
    m = s.mark()
    s.add_lock(WORKER_TOOL, ("M3", "+y"))
    assert s.remove_lock(("M3", "-x"), ("M2", "+x"))
    s.move_module("M3", (-1, 0, 0), 0)
    s.add_lock(("M3", "+x"), ("M0", "-x"))
    assert s.remove_lock(WORKER_TOOL, ("M3", "+y"))
    s.set_pose(ServicerPose((5, 5, 5)))
    assert check_invariants(s) == []
    s.undo_to(m)
    assert (dict(s.cell_of), dict(s.partner), dict(s.parent), s.pose, dict(s.moved)) == before
    assert check_invariants(s) == []


class _Copy:
    """An OccupancyWatcher that keeps a plain copy: cell -> (module, rotation)."""

    def __init__(self, s: WorldState) -> None:
        self.cells = _truth(s)

    def occupy(self, cell: tuple[int, int, int], module: str, rot: int) -> None:
        self.cells[cell] = (module, rot)

    def vacate(self, cell: tuple[int, int, int]) -> None:
        del self.cells[cell]


def _truth(s: WorldState) -> dict[tuple[int, int, int], tuple[str, int]]:
    return {c: (m, s.rot_of[m]) for c, m in s.occupant.items()}


def test_a_watcher_stays_in_step_through_moves_turns_and_undo() -> None:
    s = _stack()
    early = _Copy(s)
    s.watch(early)
    m = s.mark()
    s.move_module("M3", (-1, 0, 0), 5)
    late = _Copy(s)
    s.watch(late)
    s.move_module("M2", (2, 0, 0), 7)  # turned where it stands
    s.move_module("M3", (2, 1, 0), 9)
    assert early.cells == late.cells == _truth(s)
    s.undo_to(m)
    assert early.cells == late.cells == _truth(s)
    s.unwatch(late)
    s.move_module("M3", (3, 3, 3), 0)
    assert early.cells == _truth(s) != late.cells


def _links_from_partner(s: WorldState, node: str) -> tuple[str, ...]:
    """The lock-graph neighbours of `node` worked out afresh from the locks."""
    if node == SERVICER:
        held = s.partner.get(WORKER_TOOL)
        return (s.anchor,) if held is None else (s.anchor, held[0])
    out = [SERVICER] if node == s.anchor else []
    for face in ("+x", "-x", "+y", "-y", "+z", "-z"):
        p = s.partner.get((node, face))
        if p is not None:
            out.append(SERVICER if p == WORKER_TOOL else p[0])
    return tuple(out)


def test_lock_graph_neighbours_follow_every_lock_change_and_undo() -> None:
    s = _stack()
    nodes = [SERVICER, *s.specs]

    def same() -> None:
        for n in nodes:
            assert s.graph_neighbours(n) == _links_from_partner(s, n), n

    same()  # (asked once, so a kept answer could go stale below)
    m = s.mark()
    s.add_lock(WORKER_TOOL, ("M3", "+y"))
    same()
    assert s.remove_lock(("M3", "-x"), ("M2", "+x"))
    same()
    inner = s.mark()
    s.move_module("M3", (-1, 0, 0), 0)
    s.add_lock(("M3", "+x"), ("M0", "-x"))
    same()
    s.undo_to(inner)
    same()
    s.undo_to(m)
    same()


def test_unlock_refuses_to_leave_modules_floating() -> None:
    s = _stack()
    assert not s.remove_lock(("M1", "+x"), ("M2", "-x"))
    assert s.locked(("M1", "+x"), ("M2", "-x"))
    s.add_lock(WORKER_TOOL, ("M2", "+y"))
    assert s.remove_lock(("M1", "+x"), ("M2", "-x"))  # M2, M3 hang from the gripper now
    assert not s.remove_lock(WORKER_TOOL, ("M2", "+y"))
    assert check_invariants(s) == []


def test_dependents_are_what_hangs_from_a_module() -> None:
    s = _stack(5)
    assert s.dependents("M4") == []
    assert s.dependents("M2") == ["M3", "M4"]


def _random_client(rng: random.Random, n: int) -> WorldState:
    """A connected client of n modules grown cell by cell, every touching pair locked,
    then some locks opened at random (those that leave nothing floating), so the lock
    graph has cycles, bridges and branches."""
    cells = [(0, 0, 0)]
    for _ in range(1, n):
        frontier = sorted({n for c in cells for n in ring(c)} - set(cells))
        cells.append(rng.choice(frontier))
    doc = {
        "name": "random",
        "modules": [{"id": f"M{i}", "cell": list(c)} for i, c in enumerate(cells)],
        "locks": "all",
        "anchor": "M0",
        "servicer": {"cell": [0, 0, 40]},
        "goal": [],
    }
    s = parse_scenario(doc).state
    pairs = sorted((a, b) for a, b in s.partner.items() if a < b)
    for a, b in rng.sample(pairs, len(pairs) // 3):
        s.remove_lock(a, b)
    return s


@pytest.mark.parametrize("seed", range(40))
def test_carriers_are_the_dependents_with_dependents_of_their_own(seed: int) -> None:
    rng = random.Random(seed)
    s = _random_client(rng, rng.randint(3, 40))
    for m in s.specs:
        deps = s.dependents(m)
        assert s.carriers(m, deps) == {d for d in deps if s.has_dependents(d)}


def test_carriers_of_a_chain_are_all_but_its_free_end() -> None:
    s = _stack(6)
    assert s.carriers("M1", s.dependents("M1")) == {"M2", "M3", "M4"}
    assert s.carriers("M4", s.dependents("M4")) == set()


def test_check_invariants_reports_each_kind() -> None:
    s = _stack()
    s.partner.pop(("M1", "+x"))
    s.partner.pop(("M2", "-x"))
    msgs = check_invariants(s)
    assert any("invariant 2" in m and "M2" in m for m in msgs)
    s = _stack()
    s.partner[("M0", "+y")] = ("M3", "-y")
    s.partner[("M3", "-y")] = ("M0", "+y")
    assert any("invariant 3" in m for m in check_invariants(s))


def test_pose_tuple_helpers_check_like_the_constructor() -> None:
    p = ServicerPose((1, 2, 3), (0, 1, 0), 2)
    assert p._replace(orientation=3) == ServicerPose((1, 2, 3), (0, 1, 0), 3)
    with pytest.raises(ValueError, match="orientation"):
        p._replace(orientation=9)
    with pytest.raises(ValueError, match="offset"):
        ServicerPose._make([(0, 0, 0), (5, 5, 5), 0])
    assert hash(ServicerPose([1, 2, 3], [0, 1, 0], 2)) == hash(p)  # lists become tuples


def test_blocks_group_the_occupied_cells_through_moves_and_undo() -> None:
    s = parse_scenario(stack_scenario(40, 1)).state  # spans several blocks

    def grouped() -> dict[tuple[int, int, int], dict[tuple[int, int, int], str]]:
        out: dict[tuple[int, int, int], dict[tuple[int, int, int], str]] = {}
        for c, m in s.occupant.items():
            out.setdefault(block_of(c), {})[c] = m
        return out

    assert s.blocks == grouped()
    m = s.mark()
    s.move_module("M39", (-9, 3, -2), 0)  # into a new block, below zero
    s.move_module("M38", (-1, -1, -1), 0)  # the block just below the origin
    s.move_module("M20", (20, 0, 1), 0)  # within its block
    assert s.blocks == grouped() and (-2, 0, -1) in s.blocks and (-1, -1, -1) in s.blocks
    s.undo_to(m)
    assert s.blocks == grouped() and (-2, 0, -1) not in s.blocks  # emptied blocks go


def _touching_by_local_face(s: WorldState, module: str) -> list[tuple[object, object]]:
    """touching_interfaces written out the first way: over the six local faces in order."""
    out: list[tuple[object, object]] = []
    cell, rot, faces = s.cell_of[module], s.rot_of[module], s.specs[module].faces
    for local in range(6):
        w = world_face(rot, local)
        o = s.occupant.get(tuple(c + v for c, v in zip(cell, FACE_VECTORS[w], strict=True)))
        if faces[local] != INTERFACE or o is None or o == module:
            continue
        theirs = local_face_of(s.rot_of[o], w ^ 1)
        if s.specs[o].faces[theirs] == INTERFACE:
            out.append(((module, FACE_NAMES[local]), (o, FACE_NAMES[theirs])))
    return out


def test_touching_interfaces_come_in_local_face_order_for_any_rotation() -> None:
    s = parse_scenario(exchange_scenario()).state  # a plate with payloads
    for rot in range(ROTATION_COUNT):
        s.move_module("M4", s.cell_of["M4"], rot)  # the plate's centre, turned in place
        for m in s.specs:
            assert s.touching_interfaces(m) == _touching_by_local_face(s, m)


def test_touching_is_membership_of_touching_interfaces() -> None:
    s = parse_scenario(exchange_scenario()).state  # a plate with payloads
    ports = [(m, f) for m in s.specs for f in FACE_NAMES]
    for rot in (0, 5, 13, 22):
        s.move_module("M4", s.cell_of["M4"], rot)
        pairs = {p for m in s.specs for p in s.touching_interfaces(m)}
        assert pairs  # (the plate's modules touch)
        for a in ports:
            for b in ports:
                assert s.touching(a, b) == ((a, b) in pairs), (a, b)
    assert not s.touching(("M4", "+q"), ("M1", "-x"))


def test_around_follows_every_move_and_undo() -> None:
    rng = random.Random(7)
    s = _random_client(rng, 25)
    cells = sorted({n for c in s.occupant for n in (c, *ring(c))})

    def same() -> None:
        for c in cells:  # (asked each time, so a kept answer could go stale)
            assert s.around(c) == tuple(s.occupant.get(n) for n in ring(c)), c

    same()
    for _ in range(30):
        m = s.mark()
        module = rng.choice(sorted(s.specs))
        target = rng.choice(cells)
        if target not in s.occupant:
            s.move_module(module, target, rng.randrange(ROTATION_COUNT))
            same()
        if rng.random() < 0.5:
            s.undo_to(m)
            same()


def test_undoing_a_move_out_of_a_shared_cell_keeps_the_cell_listed_as_before() -> None:
    # A snapshot after a fault may put two modules in one cell; the one listed there
    # (the first in id order) must stay listed when the other moves out and back.
    specs = {m: ModuleSpec(m) for m in ("M0", "M1", "M2")}
    placements = {"M0": ((0, 0, 0), 0), "M1": ((1, 0, 0), 0), "M2": ((1, 0, 0), 0)}
    s = WorldState(specs, placements, [], "M0", ServicerPose((0, 0, 9)))
    assert s.occupant[(1, 0, 0)] == "M1"
    m = s.mark()
    s.move_module("M2", (2, 0, 0), 0)
    assert s.occupant[(1, 0, 0)] == "M1" and s.occupant[(2, 0, 0)] == "M2"
    s.undo_to(m)
    assert s.occupant == {(0, 0, 0): "M0", (1, 0, 0): "M1"}
    assert s.cell_of["M2"] == (1, 0, 0)
    s.move_module("M1", (2, 0, 0), 0)  # the listed one moves out and back
    s.undo_to(m)
    assert s.occupant == {(0, 0, 0): "M0", (1, 0, 0): "M1"}


def test_payloads_blocked_names_each_payload_face_that_would_face_a_module() -> None:
    camera_x = ("camera", *(INTERFACE,) * 5)  # local +x carries a camera
    specs = {"M0": ModuleSpec("M0"), "M1": ModuleSpec("M1", camera_x), "M2": ModuleSpec("M2")}
    placements = {"M0": ((0, 0, 0), 0), "M1": ((0, 0, 1), 0), "M2": ((2, 0, 0), 0)}
    s = WorldState(specs, placements, [], "M0", ServicerPose((0, 0, 9)))
    assert s.payloads_blocked("M1", (1, 0, 0), 0) == [(0, "M2")]  # its camera on M2
    turned = next(r for r in range(ROTATION_COUNT) if world_face(r, 0) == 1)  # camera to -x
    assert s.payloads_blocked("M1", (1, 0, 0), turned) == [(0, "M0")]
    assert s.payloads_blocked("M1", (1, 5, 0), 0) == []
    assert s.payloads_blocked("M0", (1, 0, 0), 0) == []  # no payload at all

"""`oos` with one rule of docs/domain.md broken on purpose in the executive's code.

The rule broken: "at least three of the module's six neighbour cells are empty" (pick's
accessibility, and the same count for a place's target). The executive is made to believe
that every cell has at least three empty neighbours, everywhere its domain code counts
them (operators, methods, heuristics all ask `WorldState.empty_neighbours`), so its
planner picks modules that are walled in. The arm stub judges with its own oracle and must
refuse such a pick, even when it runs under this launcher too (`oos sim` imports nothing
of the executive, so the patch cannot reach its judgement).

Used as the `prefix` of `oos.deploy.processes.Nodes.start`: it is given the command line
the node would have run (`PYTHON -m oos exec ...`), patches, and runs `oos`'s main on it
in this process.
"""

from __future__ import annotations

import sys

from oos.executive.world.state import WorldState

BELIEVED_EMPTY = 3
"""What the broken executive counts at least, however many neighbours are really empty."""


def break_three_free_sides() -> None:
    """Every neighbour count of the executive is at least BELIEVED_EMPTY from now on."""
    real = WorldState.empty_neighbours

    def believed(
        self: WorldState, cell: object, ignore: object = None, around: object = None
    ) -> int:
        return max(BELIEVED_EMPTY, real(self, cell, ignore, around))  # type: ignore[arg-type]

    WorldState.empty_neighbours = believed  # type: ignore[method-assign,assignment]


def oos_args(argv: list[str]) -> list[str]:
    """The `oos` arguments of `PYTHON -m oos ARGS` (or ARGS as given)."""
    if len(argv) >= 3 and argv[1:3] == ["-m", "oos"]:
        return argv[3:]
    return argv


if __name__ == "__main__":
    break_three_free_sides()
    from oos.cli.main import main

    sys.exit(main(oos_args(sys.argv[1:])))

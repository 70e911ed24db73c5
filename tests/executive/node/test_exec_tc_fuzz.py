"""The telecommand fuzzer (bench/fuzz_tc.py) on a small run, so that it cannot rot: 100
seeded malformed and mutated telecommands against a real `oos exec` and `oos sim`, each
answered with a code it may get, both nodes alive without a traceback, and a valid signed
goal done afterwards. The 10,000-case run is `make fuzz`, not a test."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

BENCH = Path(__file__).resolve().parents[3] / "bench"


def _bench(name: str) -> ModuleType:
    if str(BENCH) not in sys.path:
        sys.path.insert(0, str(BENCH))
    return importlib.import_module(name)


def test_the_cases_are_the_same_for_the_same_seed() -> None:
    cases = _bench("tc_cases")
    from oos.security import SecurityAssociation
    from oos.security.roles import Role

    def sa(spi: int, role: Role) -> SecurityAssociation:
        return SecurityAssociation(spi=spi, key=bytes([spi]) * 32, role=role)

    keys = cases.FuzzKeys(sa(1, Role.OPERATOR), sa(2, Role.OBSERVER), sa(101, Role.ONBOARD))
    placements = [{"module": "M9", "cell": [-1, 0, 0], "orientation": [0, 0, 0]}]
    runs = [list(cases.CaseMaker(5, keys, placements).cases(300)) for _ in range(2)]
    assert runs[0] == runs[1]
    assert {c.kind for c in runs[0]} >= {"byte_flip", "replay", "observer_role", "empty"}


def test_a_small_fuzz_run_is_answered_and_the_executive_survives(tmp_path: Path) -> None:
    fuzz = _bench("fuzz_tc")
    report = fuzz.run(100, 7, tmp_path)
    assert report.cases == 100
    assert report.clean, report.table()

"""The simulator shares no code with the executive: no module under oos/sim imports it.

Walks the syntax tree of every module of the `oos.sim` package (imports inside functions
and `TYPE_CHECKING` blocks included), and imports them all in a fresh process to see that
nothing they import pulls the executive in either, so the arm stub's judgement of a step
can never be the executive's own rules by a side door.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import oos.sim

SIM = Path(oos.sim.__file__).resolve().parent


def imported_modules(path: Path) -> list[str]:
    """Every module an `import` or `from ... import` in the file names."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module is not None:
            out.append(node.module)
            out += [f"{node.module}.{alias.name}" for alias in node.names]
    return out


def test_nothing_under_oos_sim_imports_the_executive() -> None:
    files = sorted(SIM.rglob("*.py"))
    assert SIM / "oracle" / "operators.py" in files  # the walk sees the oracle too
    found = [
        f"{path.relative_to(SIM)}: {name}"
        for path in files
        for name in imported_modules(path)
        if name == "oos.executive" or name.startswith("oos.executive.")
    ]
    assert found == []


def test_the_walk_would_see_an_import_of_the_executive(tmp_path: Path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text(
        "def f():\n    from oos.executive.domain import steps\n    import oos.executive\n"
    )
    assert imported_modules(probe) == [
        "oos.executive.domain",
        "oos.executive.domain.steps",
        "oos.executive",
    ]


def test_importing_every_sim_module_loads_no_executive_module() -> None:
    code = (
        "import importlib, pkgutil, sys, oos.sim\n"
        "for m in pkgutil.walk_packages(oos.sim.__path__, 'oos.sim.'):\n"
        "    importlib.import_module(m.name)\n"
        "print(sorted(n for n in sys.modules if n.startswith('oos.executive')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert out.stdout.strip() == "[]", out.stdout + out.stderr

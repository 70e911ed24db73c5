"""`pip install .` for real: a non-editable install into a new virtual environment, then the
commands a newcomer runs first, from an empty directory where no checkout can help.

Kept fast and offline: the new environment sees this environment's packages through a .pth
file (so `--no-deps --no-build-isolation` needs no download), and the wheel is built in the
checkout's own build folder, which `make setup` has just brought up to date (no C++ is
compiled again). The installed `oos` must still be the one in the new environment: checked.
"""

from __future__ import annotations

import os
import site
import subprocess
import sys
from pathlib import Path

import oos

ROOT = Path(__file__).resolve().parent.parent


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float) -> str:
    """Runs `cmd`; its standard output, or a failed assertion showing all it printed."""
    done = subprocess.run(
        cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert done.returncode == 0, (
        f"{' '.join(cmd)} (in {cwd}) exited {done.returncode}\n"
        f"--- stdout\n{done.stdout}\n--- stderr\n{done.stderr}"
    )
    return done.stdout


def _new_venv(path: Path) -> Path:
    """A virtual environment without pip that sees this one's packages; its python."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(path)], check=True)
    python = path / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    (Path(purelib) / "project_venv.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    return python


def test_a_wheel_install_works_from_an_empty_directory(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    python = _new_venv(venv)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"PATH": f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"}
    env |= {"OOS_CACHE_DIR": str(tmp_path / "cache"), "PYTHONUNBUFFERED": "1"}
    pip = [sys.executable, "-m", "pip", "--python", str(python), "--disable-pip-version-check"]
    install = [*pip, "install", "--no-deps", "--no-build-isolation", "--no-index", str(ROOT)]
    _run(install, tmp_path, env, 600)

    empty = tmp_path / "empty"
    empty.mkdir()
    where = _run(
        [str(python), "-c", "import oos.data as d; print(d.__file__, d.ARMS)"], empty, env, 60
    )
    assert all(p.startswith(str(venv)) for p in where.split()), where  # not the checkout's
    assert _run(["oos", "--version"], empty, env, 60).strip() == f"oos {oos.__version__}"

    stack = ["oos", "scenario", "stack", "--blocks", "10", "--move", "9", "--reverse"]
    (empty / "s.yaml").write_text(_run(stack, empty, env, 60))  # `oos scenario stack > s.yaml`
    plan = _run(["oos", "plan", "s.yaml"], empty, env, 300)
    assert "stack-10-move-9-reversed" in plan and "pick" in plan, plan

    demo = ["oos", "demo", "--speed", "6", "--blackout-start", "2", "--blackout", "3"]
    _run(demo, empty, env, 300)
    for written in ("session.mcap", "client-before-after.png"):
        assert (empty / "out" / "demo" / written).is_file(), written  # beside the user, not oos

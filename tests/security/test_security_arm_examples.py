"""The signed arm requests shown in msgs/README.md ("The arm") verify with the key of the
README's worked example as SPI 101, role onboard, for `oos/servicer1`: a reader can check
them byte for byte, and an arm refuses each one changed by a byte or sent a second time."""

from __future__ import annotations

import json
import re
from importlib.resources import files
from pathlib import Path

from oos.msgs import ReplyCode
from oos.security import SecurityAssociation, SecurityAssociationDB
from oos.security.roles import Role

README = Path(str(files("oos.msgs") / "README.md"))
KEY = re.compile(r"<!-- example: key -->\n```text\n(?P<hex>[0-9a-f]{64})\n```")
BLOCK = re.compile(r"```json\n(.*?)```", re.DOTALL)


def arm_requests(text: str) -> list[bytes]:
    signed = []
    for block in BLOCK.findall(text):
        obj = json.loads(block)
        if str(obj["schema"]).startswith("oos.arm.") and "auth" in obj:
            signed.append(block.strip().encode())
    return signed


def test_the_readmes_signed_arm_requests_verify(tmp_path: Path) -> None:
    text = README.read_text("utf-8")
    found = KEY.search(text)
    assert found is not None
    sa = SecurityAssociation(spi=101, key=bytes.fromhex(found["hex"]), role=Role.ONBOARD)
    requests = arm_requests(text)
    schemas = {json.loads(r)["schema"] for r in requests}
    assert schemas == {"oos.arm.cmd/2", "oos.arm.stop/2", "oos.arm.state_request/2"}
    with SecurityAssociationDB({101: sa}, tmp_path / "windows.sqlite") as arm:
        for request in requests:
            changed = request.replace(b'"exec-', b'"exed-', 1)
            assert arm.verify(changed, "oos/servicer1").code is ReplyCode.UNAUTHENTICATED
            verdict = arm.verify(request, "oos/servicer1")
            assert verdict.ok, (verdict.message, request)
            assert arm.verify(request, "oos/servicer1").code is ReplyCode.REPLAYED

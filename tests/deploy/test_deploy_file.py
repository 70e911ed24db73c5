"""The deployment file: what is accepted, and the error for each mistake (file, entry and
field named). No process is started."""
# ruff: noqa: E501  (the table of mistakes: one line each)

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from deploy_helpers import EXCHANGE, fleet_doc

from oos.cli.main import main
from oos.deploy.deployment import DeploymentError, load_deployment
from oos.deploy.layout import command, place
from oos.security.certs import make_certs


def write(tmp_path: Path, doc: Any) -> Path:
    p = tmp_path / "d.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def error(tmp_path: Path, doc: Any) -> str:
    with pytest.raises(DeploymentError) as e:
        load_deployment(write(tmp_path, doc))
    return str(e.value)


def base() -> dict[str, Any]:
    return fleet_doc("t1", ("servicer1", "servicer2"))


def test_the_packaged_fleet_and_the_test_fleet_are_valid(tmp_path: Path) -> None:
    from oos.deploy.fleet_demo import FLEET

    dep = load_deployment(FLEET)
    assert dep.servicers == ("servicer1", "servicer2")
    assert {n.kind for n in dep.nodes} == {"router", "link", "executive", "arm", "recorder"}
    dep2 = load_deployment(write(tmp_path, base()))
    assert [n.name for n in dep2.of_kind("router")] == ["ground", "servicer1", "servicer2"]


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda d: d.pop("deployment"), r"top level: deployment: expected a name"),
        (lambda d: d.update(lease_ms=10), r"top level: lease_ms: expected an integer >= 100"),
        (lambda d: d.update(colour="red"), r"top level: colour: unknown field"),
        (lambda d: d.update(hosts={}), r"top level: hosts: expected a mapping"),
        (lambda d: d["hosts"].update({"Bad_Host": [{"kind": "router"}]}), r"host name 'Bad_Host'"),
        (lambda d: d["hosts"]["ground"][0].update(kind="switch"), r"hosts.ground\[0\]: kind: expected one of"),
        (lambda d: d["hosts"]["ground"][0].update(port=70000), r"hosts.ground\[0\] \(router ground\): port"),
        (lambda d: d["hosts"]["ground"][0].update(connect=["nowhere"]), r"\(router ground\): connect\[0\]: 'nowhere' is no other router or link"),
        (lambda d: d["hosts"]["ground"][1].update(target="mars"), r"\(link space-servicer1\): target: expected the name of a router"),
        (lambda d: d["hosts"]["ground"][1].update(schedule={"windows": [{"start": 5}]}), r"space-servicer1\): schedule"),
        (lambda d: d["hosts"]["ground"][1].update(latency="fast"), r"\(link space-servicer1\): latency: expected a number"),
        (lambda d: d["hosts"]["ground"][2].update(port=7447), r"\(link space-servicer2\): port: 7447 is also hosts.ground\[0\]"),
        (lambda d: d["hosts"]["servicer1-obc"][1].update(scenario="nope.yaml"), r"\(executive servicer1-exec\): scenario: .*nope.yaml: no such file"),
        (lambda d: d["hosts"]["servicer1-obc"][2].update(servicer="servicer9"), r"\(arm servicer9-arm\): servicer: no executive runs servicer servicer9"),
        (lambda d: d["hosts"]["servicer1-obc"][2].update(speed=-1), r"\(arm servicer1-arm\): speed: expected a number >= 0"),
        (lambda d: d["hosts"]["servicer1-obc"][2].update(wheels=4), r"\(arm servicer1-arm\): wheels: unknown field for a arm"),
        (lambda d: d["hosts"]["servicer1-obc"][1].update(router="ground2"), r"\(executive servicer1-exec\): router: no router called 'ground2'"),
        (lambda d: d["hosts"]["servicer1-obc"].insert(0, {"kind": "router", "name": "x", "port": 7999}), r"\(executive servicer1-exec\): router: host servicer1-obc has 2 routers: name one"),
        (lambda d: d["hosts"]["servicer2-obc"][1].update(servicer="servicer1"), r"hosts.servicer2-obc\[1\] \(executive servicer1-exec\): name: 'servicer1-exec' is also"),
        (lambda d: d["hosts"]["ground"][3].update(servicers=["servicer7"]), r"\(recorder recorder\): servicers\[0\]: no executive runs servicer servicer7"),
        (lambda d: d["hosts"]["ground"][3].update(file="x.txt"), r"\(recorder recorder\): file: expected a file name ending in .mcap"),
        (lambda d: d["hosts"]["ground"][0].update(connect=["space-servicer1"]), r"\(link space-servicer2\): no router connects to it"),
        (lambda d: d["hosts"]["ground"][0].update(tls="certs"), r"\(router ground\): tls: .*certs/ca.pem: missing \(make it: oos keys certs"),
    ],
)  # fmt: skip
def test_each_mistake_names_the_entry_and_the_field(
    tmp_path: Path, change: Any, expected: str
) -> None:
    doc = copy.deepcopy(base())
    change(doc)
    message = error(tmp_path, doc)
    assert message.startswith(str(tmp_path / "d.yaml")), message
    assert re.search(expected, message), message


def test_not_yaml_and_not_a_mapping(tmp_path: Path) -> None:
    p = tmp_path / "d.yaml"
    p.write_text("hosts: [")
    with pytest.raises(DeploymentError, match="not valid YAML"):
        load_deployment(p)
    assert "top level: expected a mapping" in error(tmp_path, ["a"])


def test_local_placement_needs_every_port_to_differ(tmp_path: Path) -> None:
    doc = base()
    doc["hosts"]["servicer1-obc"][0]["port"] = 7447  # fine across namespaces...
    dep = load_deployment(write(tmp_path, doc))
    place(dep, "netns", tmp_path)
    with pytest.raises(DeploymentError, match=r"port: 7447 is also .*on one machine"):
        place(dep, "local", tmp_path)  # ...not on one loopback


def test_netns_addresses_are_one_slash_30_per_pair_of_hosts(tmp_path: Path) -> None:
    dep = load_deployment(write(tmp_path, base()))
    layout = place(dep, "netns", tmp_path)
    assert [(v.ifname, v.a, v.b) for v in layout.veths] == [
        ("veth1", "ground", "servicer1-obc"),
        ("veth2", "ground", "servicer2-obc"),
    ]
    link = command(layout, dep.node("space-servicer2"))
    assert link[link.index("--target") + 1] == "10.77.2.2:7451"
    exe = command(layout, dep.node("servicer1-exec"))
    assert exe[exe.index("--connect") + 1] == "tcp/127.0.0.1:7450"
    assert exe[exe.index("--mode") + 1] == "client"


def test_tls_on_a_router_only_other_routers_reach(tmp_path: Path) -> None:
    make_certs(tmp_path / "tls", ["ground", "relay"])
    doc: dict[str, Any] = {
        "deployment": "tls",
        "hosts": {
            "a": [{"kind": "router", "name": "ground", "port": 7447, "tls": "tls",
                   "connect": ["relay"]}],
            "b": [{"kind": "router", "name": "relay", "port": 7448, "tls": "tls"}],
        },
    }  # fmt: skip
    dep = load_deployment(write(tmp_path, doc))
    cmd = command(place(dep, "local", tmp_path), dep.node("ground"))
    assert "tls/127.0.0.1:7447" in cmd and "tls/127.0.0.1:7448" in cmd
    assert cmd[cmd.index("--tls") + 1] == str(tmp_path / "tls")
    doc["hosts"]["b"].append(
        {"kind": "executive", "servicer": "servicer1", "scenario": str(EXCHANGE)}
    )
    assert "router relay speaks TLS only" in error(tmp_path, doc)


def test_check_draws_the_topology(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, base())
    png = tmp_path / "topology.png"
    assert main(["deploy", "check", str(path), "--figure", str(png)]) == 0
    out = capsys.readouterr().out
    assert "veth1 10.77.1.1/30" in out and "oos link --listen 0.0.0.0:7460" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_check_of_a_bad_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = base()
    doc["hosts"]["ground"][0]["port"] = "x"
    assert main(["deploy", "check", str(write(tmp_path, doc))]) == 2
    assert "(router ground): port: expected a TCP port" in capsys.readouterr().err

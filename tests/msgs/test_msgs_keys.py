"""Key expressions: the table of msgs/README.md, built from a namespace."""

from __future__ import annotations

import pytest

from oos.msgs import keys


def test_default_namespace_table() -> None:
    assert keys.DEFAULT_NS == "oos/servicer1"
    assert keys.tc() == "oos/servicer1/tc"
    assert keys.tm_status() == "oos/servicer1/tm/status"
    assert keys.tm_plan() == "oos/servicer1/tm/plan"
    assert keys.tm_event() == "oos/servicer1/tm/event"
    assert keys.tm_world() == "oos/servicer1/tm/world"
    assert keys.arm_cmd("worker") == "oos/servicer1/arm/worker/cmd"
    assert keys.arm_feedback("worker") == "oos/servicer1/arm/worker/feedback"
    assert keys.arm_state("worker") == "oos/servicer1/arm/worker/state"
    assert keys.alive("executive") == "oos/servicer1/alive/executive"


def test_other_namespace() -> None:
    ns = keys.namespace("servicer2")
    assert ns == "oos/servicer2"
    assert keys.tc(ns) == "oos/servicer2/tc"
    assert keys.arm_cmd("holder", ns) == "oos/servicer2/arm/holder/cmd"


def test_wildcards() -> None:
    assert keys.all_keys() == "oos/servicer1/**"
    assert keys.all_tm() == "oos/servicer1/tm/*"
    assert keys.all_arms() == "oos/servicer1/arm/**"
    assert keys.all_alive() == "oos/servicer1/alive/*"


@pytest.mark.parametrize("name", ["", "a/b", "*", "**", "a$", "x?", "#", " worker"])
def test_names_cannot_add_levels_or_wildcards(name: str) -> None:
    with pytest.raises(ValueError, match="key chunk"):
        keys.arm_cmd(name)
    with pytest.raises(ValueError, match="key chunk"):
        keys.alive(name)


@pytest.mark.parametrize("ns", ["", "oos/", "/oos", "oos//s1", "oos/*", "oos/**"])
def test_bad_namespace(ns: str) -> None:
    with pytest.raises(ValueError, match="namespace"):
        keys.tc(ns)


def test_alive_node_parses_back() -> None:
    assert keys.alive_node(keys.alive("worker")) == "worker"
    assert keys.alive_node("oos/servicer2/alive/worker") is None
    assert keys.alive_node("oos/servicer1/tm/status") is None

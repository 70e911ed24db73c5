"""The HTN engine on a toy domain: PyHop semantics, backtracking via undo, limits, explain."""

from __future__ import annotations

from typing import Any

from oos.executive.htn import Domain, Failure, Limits, Options, Success, Task, find_plan


class Counter:
    """A toy state: a list of numbers with an undo log."""

    def __init__(self) -> None:
        self.items: list[int] = []
        self.log: list[int] = []

    def mark(self) -> int:
        return len(self.log)

    def undo_to(self, mark: int) -> None:
        while len(self.log) > mark:
            self.log.pop()
            self.items.pop()


def op_push(s: Counter, n: int) -> Success | Failure:
    if n in s.items:
        return Failure(f"push {n}: already there")
    s.items.append(n)
    s.log.append(n)
    return Success((("n", n),))


def op_odd_only(s: Counter, n: int) -> Success | Failure:
    return Success() if n % 2 else Failure(f"{n} is even")


def _domain() -> Domain:
    d = Domain("toy")
    d.declare_operator("push", op_push)
    d.declare_operator("odd", op_odd_only)

    def m_pick_odd(s: Counter, options: tuple[int, ...]) -> Any:
        return Options(tuple([("push", n), ("odd", n)] for n in options))

    d.declare_methods("pick_odd", m_pick_odd)

    def m_first(s: Counter) -> Any:
        return Failure("first method never applies")

    def m_second(s: Counter) -> list[Task]:
        return [("push", 7)]

    d.declare_methods("two", m_first, m_second)

    def m_chain(s: Counter, n: int) -> list[Task]:
        return [] if n == 0 else [("push", n), ("chain", n - 1)]

    d.declare_methods("chain", m_chain)
    return d


def test_backtracks_over_options_and_undoes_effects() -> None:
    s = Counter()
    r = find_plan(_domain(), s, [("pick_odd", (2, 4, 5))])
    assert r.plan is not None
    assert [st.task for st in r.plan] == [("push", 5), ("odd", 5)]
    assert s.items == [5]  # pushes of 2 and 4 were undone
    assert r.plan[0].data == (("n", 5),)


def test_methods_tried_in_declaration_order() -> None:
    r = find_plan(_domain(), Counter(), [("two",)], keep_tree=True)
    assert r.plan is not None and r.tree is not None
    assert r.tree.children[0].method == "m_second"


def test_expansions_count_operators_applied_and_methods_asked() -> None:
    asked: list[str] = []
    d = _domain()

    def m_even_first(s: Counter) -> list[Task]:
        asked.append("even_first")
        return [("push", 1), ("odd", 2)]

    def m_odd(s: Counter) -> list[Task]:
        asked.append("odd")
        return [("push", 3)]

    d.declare_methods("both", m_even_first, m_odd)
    r = find_plan(d, Counter(), [("both",)])
    assert r.plan is not None and [st.task for st in r.plan] == [("push", 3)]
    # both (m_even_first), push 1, odd 2 (fails), both (m_odd, asked on backtracking), push 3
    assert asked == ["even_first", "odd"] and r.expansions == 5
    # m_first (a Failure), m_second, push 7; chain n: n + 1 methods and n pushes
    assert find_plan(d, Counter(), [("two",)]).expansions == 3
    assert find_plan(d, Counter(), [("chain", 4)]).expansions == 9


def test_failure_explains_deepest_reason_and_restores_state() -> None:
    s = Counter()
    s.items.append(1)
    s.log.append(1)
    r = find_plan(_domain(), s, [("push", 3), ("pick_odd", (2, 4))])
    assert r.plan is None
    # The first failure at the deepest point reached is the one reported.
    assert r.failure == "2 is even"
    assert r.failure_path == [("pick_odd", (2, 4)), ("odd", 2)]
    assert s.items == [1]


def test_deep_networks_do_not_recurse() -> None:
    r = find_plan(_domain(), Counter(), [("chain", 5000)], Limits(max_expansions=100_000))
    assert r.plan is not None and len(r.plan) == 5000


def test_expansion_limit_stops_search() -> None:
    r = find_plan(_domain(), Counter(), [("chain", 5000)], Limits(max_expansions=100))
    assert r.plan is None and r.failure is not None
    assert "100 expansions" in r.failure


def test_tree_lines_show_decomposition() -> None:
    r = find_plan(_domain(), Counter(), [("pick_odd", (3,))], keep_tree=True)
    assert r.tree is not None
    text = "\n".join(r.tree.lines())
    assert "pick_odd((3,))   [m_pick_odd#0]" in text
    assert "  push(3)" in text


def test_the_tree_is_kept_only_when_asked_and_failure_paths_need_none() -> None:
    """Without keep_tree no node keeps children (nothing for the cyclic collector to
    chase), the plan is the same, and a failure still names the chain of tasks above it."""
    import gc

    kept = find_plan(_domain(), Counter(), [("pick_odd", (2, 4, 5))], keep_tree=True)
    lean = find_plan(_domain(), Counter(), [("pick_odd", (2, 4, 5))])
    assert lean.tree is None and kept.tree is not None
    assert lean.plan == kept.plan
    failed = find_plan(_domain(), Counter(), [("push", 3), ("pick_odd", (2, 4))])
    assert failed.failure_path == [("pick_odd", (2, 4)), ("odd", 2)]
    gc.collect()
    was = gc.isenabled()
    gc.disable()
    try:
        find_plan(_domain(), Counter(), [("chain", 200)])
        assert gc.collect() == 0  # the search left no reference cycles behind
    finally:
        if was:
            gc.enable()


def test_unknown_task_is_an_error() -> None:
    import pytest

    with pytest.raises(ValueError, match="unknown task"):
        find_plan(_domain(), Counter(), [("nope",)])

"""Invariant 2, "nothing floats", kept with a support tree over the lock graph.

The support tree is a spanning tree of the lock graph rooted at the servicer. Removing a
lock that is not a tree edge is free; removing a tree edge searches only the part hanging
below it for another lock to hang from. So an unlock costs what hangs from the lock, not
the size of the satellite, and so does asking what would float if a module were lifted out
(`dependents`) and which of those carry others (`carriers`, a cut-vertex search).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from oos.executive.world.lock_graph import LockGraph
from oos.executive.world.ports import SERVICER, Port, node_of


class SupportTree(LockGraph):
    """The lock graph with its support tree: unlocks that keep every module supported."""

    def _build_support_tree(self) -> None:
        """Breadth-first spanning tree from SERVICER; floating modules stay outside it."""
        self.parent: dict[str, str] = {}
        self.children: dict[str, dict[str, None]] = {SERVICER: {}}
        frontier = [SERVICER]
        while frontier:
            nxt: list[str] = []
            for u in frontier:
                for v in self.graph_neighbours(u):
                    if v != SERVICER and v not in self.parent:
                        self.parent[v] = u
                        self.children.setdefault(u, {})[v] = None
                        self.children.setdefault(v, {})
                        nxt.append(v)
            frontier = nxt

    def remove_lock(self, a: Port, b: Port) -> bool:
        """Open the lock a-b unless that leaves a module floating; True if it was opened.

        If the lock is a support-tree edge, the part below it is searched for another lock
        (or the grasp, or the anchor) to hang from and re-hung there.
        """
        u, v = node_of(a), node_of(b)
        child = u if self.parent.get(u) == v else v if self.parent.get(v) == u else None
        hang: tuple[list[str], str] | None = None
        if child is not None:
            top = self.parent[child]
            below = self._subtree(child)
            inside = set(below)
            for x in below:
                for y in self.graph_neighbours(x):
                    if y not in inside and not (x == child and y == top):
                        hang = (self._path_up(x, child), y)
                        break
                if hang is not None:
                    break
            if hang is None:
                return False
        self._part(a, b)
        self._log.append((LockGraph._join, a, b))
        if hang is not None:
            path, outside = hang
            for i in range(len(path) - 1, 0, -1):
                self._set_parent(path[i], path[i - 1])
            self._set_parent(path[0], outside)
        return True

    def has_dependents(self, module: str) -> bool:
        """`bool(dependents(module))`."""
        return bool(self.dependents(module))

    def dependents(self, module: str) -> list[str]:
        """Modules that would float if `module` were lifted out with all its locks, sorted.

        Only the part of the support tree below `module` can lose support, so the cost is
        the size of that part.
        """
        if module not in self.parent or not self.children.get(module):
            return []
        below = self._subtree(module)[1:]
        inside = set(below)
        stack = []  # those held from outside the part below, not through `module`
        for x in below:
            for y in self.graph_neighbours(x):
                if y not in inside and y != module:
                    stack.append(x)
                    break
        supported = set(stack)
        while stack:
            x = stack.pop()
            for y in self.graph_neighbours(x):
                if y in inside and y not in supported:
                    supported.add(y)
                    stack.append(y)
        return sorted(inside - supported)

    def carriers(self, module: str, deps: list[str]) -> set[str]:
        """The modules of `deps` (= `dependents(module)`) that have dependents of their own:
        `{d for d in deps if has_dependents(d)}`, in one pass over what hangs from `module`
        instead of one per dependent.

        The dependents lock only to each other and to `module` (a lock to anything else
        would hold them up without it), and anything else stays held up without any one of
        them. So a dependent carries others exactly when taking it out cuts some of them off
        from `module`: the cut vertices of the lock graph on `module` and its dependents.
        """
        members = set(deps)
        members.add(module)
        return cut_vertices(module, members, self.graph_neighbours)

    def _subtree(self, root: str) -> list[str]:
        """`root` and everything that hangs from it in the support tree, breadth first."""
        out = [root]
        i = 0
        while i < len(out):
            out.extend(self.children.get(out[i], {}))
            i += 1
        return out

    def _path_up(self, x: str, top: str) -> list[str]:
        """The support-tree path from `x` up to `top` (an ancestor of `x`), both included."""
        path = [x]
        while path[-1] != top:
            path.append(self.parent[path[-1]])
        return path

    def _set_parent(self, node: str, new: str) -> None:
        """Re-hang `node` under `new`; logged."""
        old = self.parent[node]
        self._hang(node, old, new)
        self._log.append((SupportTree._hang, node, new, old))

    def _hang(self, node: str, old: str, new: str) -> None:
        """Move `node` in the support tree from under `old` to under `new`."""
        del self.children[old][node]
        self.children.setdefault(new, {})[node] = None
        self.parent[node] = new


def cut_vertices(
    root: str, members: set[str], neighbours: Callable[[str], tuple[str, ...]]
) -> set[str]:
    """The nodes other than `root` whose removal cuts some of `members` off from `root`, in
    the graph `neighbours` restricted to `members` (all reachable from `root`): one
    depth-first search from `root` (Hopcroft-Tarjan, iterative; two edges between the same
    two nodes change nothing)."""
    order = {root: 0}  # discovery order
    low = {root: 0}  # the earliest discovered node each subtree has an edge to
    above: dict[str, str | None] = {root: None}
    out: set[str] = set()
    stack: list[tuple[str, Iterator[str]]] = [(root, iter(neighbours(root)))]
    while stack:
        x, links = stack[-1]
        for y in links:
            if y not in members:
                continue
            if y not in order:
                order[y] = low[y] = len(order)
                above[y] = x
                stack.append((y, iter(neighbours(y))))
                break
            if y != above[x] and order[y] < low[x]:
                low[x] = order[y]
        else:
            stack.pop()
            p = above[x]
            if p is not None:
                if low[x] < low[p]:
                    low[p] = low[x]
                if p != root and low[x] >= order[p]:
                    out.add(p)
    return out

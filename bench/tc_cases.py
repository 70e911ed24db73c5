"""Malformed and mutated telecommands for the fuzz run (bench/fuzz_tc.py), seeded.

`CaseMaker(seed, keys, goal).cases(n)` yields `n` cases, each a payload for `<ns>/tc`, the
name of its mutation kind, and the reply codes it may get. The same seed and the same keys
give the same cases, and with the same executive the same answers. Every payload the
executive could mistake for a command it should run is a mutation of a signed command: a
changed byte, a missing or duplicated field, a value of another type or size, another
spelling, another namespace, an unknown key, a key of the wrong role, an old sequence
number, or no signature at all.

Three families:
- byte mutations of a signed goal (flip, truncate, duplicate a field, respell): the MAC no
  longer covers the bytes, so only UNAUTHENTICATED or FORMAT_ERROR may come back;
- content mutations signed afresh (delete a field, another type, huge values, deep
  nesting, oversized): the signature is good, and what comes back is whatever the decoder
  behind it says (any code: a goal without its optional `sender` is a valid goal);
- signature mutations (wrong namespace, unknown SPI, an observer's command, the onboard
  key, broken `auth`, `oos.tc/1`, replays, numbers below the window, reordered numbers).

Sequence numbers count 1, 2, 3, ... per SA, so that the cases are reproducible; `next_seq`
is the only place that hands them out (the cleanup abort of the run takes its number there
too).
"""

from __future__ import annotations

import copy
import json
import random
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from oos.msgs.codes import ReplyCode
from oos.security import SecurityAssociation, canonical_bytes, sign
from oos.security.roles import Role

NS = "oos/servicer1"
OTHER_NS = "oos/servicer2"
WINDOW = 64

REFUSED_AUTH = frozenset({"UNAUTHENTICATED", "FORMAT_ERROR"})
"""What a payload whose bytes the MAC does not cover may get."""
ANY = frozenset(code.name for code in ReplyCode)
"""Every reply code (the contract's table, `oos.msgs.codes`)."""
ACTED = ANY - {"UNAUTHENTICATED", "FORBIDDEN", "REPLAYED", "FORMAT_ERROR"}
"""What an authentic, fresh, well-formed operator command may get."""


@dataclass(frozen=True)
class Case:
    """One payload to send to `<ns>/tc`, its mutation kind, and the codes it may get."""

    n: int
    kind: str
    payload: bytes
    allowed: frozenset[str]
    goal: bool = False  # a goal an OK would start (the run aborts it again)


@dataclass(frozen=True)
class FuzzKeys:
    """The SAs the cases are signed with (the executive knows operator and observer)."""

    operator: SecurityAssociation
    observer: SecurityAssociation
    onboard: SecurityAssociation


@dataclass
class CaseMaker:
    """Makes the cases of one seeded run (see the module docstring)."""

    seed: int
    keys: FuzzKeys
    placements: list[dict[str, Any]]
    """The goal the byte and signature mutations start from (never accepted)."""
    in_place: list[dict[str, Any]] = field(default_factory=list)
    """The same modules where they stand: the goal the content mutations start from, so
    that one still valid after its mutation (no `sender`, say) moves nothing, or little."""
    ns: str = NS
    _seqs: dict[int, int] = field(default_factory=dict)
    _accepted: list[bytes] = field(default_factory=list)
    _highest_accepted: int = 0  # of the operator SA: the receiver's window is at least here

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)

    # -- sequence numbers and signed commands ------------------------------------------------

    def next_seq(self, sa: SecurityAssociation) -> int:
        """The next number of `sa` (1, 2, 3, ...): each one is handed out once."""
        self._seqs[sa.spi] = self._seqs.get(sa.spi, 0) + 1
        return self._seqs[sa.spi]

    def signed(
        self, command: dict[str, Any], sa: SecurityAssociation | None = None, ns: str | None = None
    ) -> bytes:
        sa = sa or self.keys.operator
        return canonical_bytes(sign(command, sa, ns or self.ns, self.next_seq(sa)))

    def goal(self, n: int, in_place: bool = False) -> dict[str, Any]:
        placements = (self.in_place or self.placements) if in_place else self.placements
        k = self.rng.randint(1, len(placements))
        return {
            "schema": "oos.tc/2",
            "kind": "goal",
            "id": f"fz-{n}",
            "sender": "fuzz",
            "placements": copy.deepcopy(placements[:k]),
        }

    def control(self, n: int, kind: str | None = None) -> dict[str, Any]:
        kind = kind or self.rng.choice(["pause", "resume", "abort"])
        return {"schema": "oos.tc/2", "kind": kind, "id": f"fz-{n}", "sender": "fuzz"}

    def command(self, n: int, in_place: bool = False) -> dict[str, Any]:
        return self.goal(n, in_place) if self.rng.random() < 0.6 else self.control(n)

    def abort(self, n: int) -> bytes:
        """A signed, valid abort (the run's cleanup after a goal was accepted)."""
        return self.signed(self.control(n, "abort") | {"id": f"fz-clean-{n}"})

    # -- the cases ----------------------------------------------------------------------------

    def cases(self, count: int) -> Iterator[Case]:
        kinds = list(KINDS)
        weights = [KINDS[k][0] for k in kinds]
        n = 0
        while n < count:
            kind = self.rng.choices(kinds, weights)[0]
            for case in KINDS[kind][1](self, n):
                if n < count:
                    yield case
                    n += 1

    def _one(self, n: int, kind: str, payload: bytes, allowed: frozenset[str]) -> list[Case]:
        goal = b'"kind":"goal"' in payload[:4096]
        return [Case(n, kind, payload, allowed, goal)]

    # byte mutations of a signed command: the MAC does not cover the result

    def byte_flip(self, n: int) -> list[Case]:
        data = bytearray(self.signed(self.command(n)))
        for _ in range(self.rng.choice([1, 1, 1, 2, 3])):
            i = self.rng.randrange(len(data))
            if self.rng.random() < 0.5:  # another printable character: reaches the MAC
                data[i] = self.rng.choice([c for c in range(0x20, 0x7F) if c != data[i]])
            else:  # any other byte: often not UTF-8 or not JSON any more
                data[i] ^= self.rng.randint(1, 255)
        return self._one(n, "byte_flip", bytes(data), REFUSED_AUTH)

    def truncate(self, n: int) -> list[Case]:
        data = self.signed(self.command(n))
        cut = self.rng.randrange(1, len(data))
        part = data[:cut] if self.rng.random() < 0.7 else data[cut:]
        return self._one(n, "truncate", part, REFUSED_AUTH)

    def duplicate_field(self, n: int) -> list[Case]:
        data = self.signed(self.command(n))
        obj = json.loads(data)
        key = self.rng.choice(sorted(obj))
        dup = canonical_bytes({key: obj[key]})[1:-1]
        return self._one(
            n, "duplicate_field", b"{" + dup + b"," + data[1:], frozenset({"UNAUTHENTICATED"})
        )

    def respell(self, n: int) -> list[Case]:
        obj = sign(self.command(n), self.keys.operator, self.ns, self.next_seq(self.keys.operator))
        data = canonical_bytes(obj)
        how = self.rng.choice(RESPELLINGS)
        return self._one(
            n,
            "non_canonical",
            how(data, obj, self.rng),
            frozenset({"UNAUTHENTICATED", "FORMAT_ERROR"}),
        )

    def delete_signed_field(self, n: int) -> list[Case]:
        obj = sign(self.command(n), self.keys.operator, self.ns, self.next_seq(self.keys.operator))
        paths = [p for p in _paths(obj) if p[0] != "auth" or len(p) > 1]
        _delete(obj, self.rng.choice(paths))
        return self._one(n, "field_delete_unsigned", canonical_bytes(obj), REFUSED_AUTH)

    # content mutations, signed afresh: what the decoder behind the signature says

    def delete_field(self, n: int) -> list[Case]:
        obj = self.command(n, True)
        _delete(obj, self.rng.choice(list(_paths(obj))))
        return self._one(n, "field_delete", self.signed(obj), ANY)

    def wrong_type(self, n: int) -> list[Case]:
        obj = self.command(n, True)
        path = self.rng.choice(list(_paths(obj)))
        _set(obj, path, self.rng.choice(OTHER_TYPES)(_get(obj, path)))
        return self._one(n, "wrong_type", self.signed(obj), ANY)

    def huge_value(self, n: int) -> list[Case]:
        obj = self.command(n, True)
        path = self.rng.choice(list(_paths(obj)))
        _set(obj, path, self.rng.choice(HUGE)(self.rng))
        return self._one(n, "huge_value", self.signed(obj), ANY)

    def deep_nesting(self, n: int) -> list[Case]:
        depth = self.rng.choice([33, 40, 100, 500])
        value: Any = "x"
        for _ in range(depth):
            value = [value] if self.rng.random() < 0.5 else {"a": value}
        obj = self.command(n, True) | {"sender": value}
        return self._one(n, "deep_nesting", self.signed(obj), frozenset({"FORMAT_ERROR"}))

    def deep_nesting_raw(self, n: int) -> list[Case]:
        depth = self.rng.choice([1000, 10_000, 100_000])
        data = b'{"a":' + b"[" * depth + b"]" * depth + b"}"
        return self._one(n, "deep_nesting_raw", data, REFUSED_AUTH)

    def oversized(self, n: int) -> list[Case]:
        if self.rng.random() < 0.5:  # signed, over the 64 KiB of a telecommand
            obj = self.goal(n, True) | {"sender": "s" * self.rng.choice([70_000, 200_000])}
            data = self.signed(obj)
            return self._one(n, "oversized_signed", data, frozenset({"VALIDATION_ERROR"}))
        pad = "p" * (1024 * 1024 + self.rng.randint(1, 4096))  # over verify's 1 MiB
        data = canonical_bytes(self.goal(n) | {"pad": pad})
        return self._one(n, "oversized_raw", data, frozenset({"FORMAT_ERROR"}))

    # signature mutations

    def wrong_namespace(self, n: int) -> list[Case]:
        data = self.signed(self.command(n), ns=self.rng.choice([OTHER_NS, "oos/servicer", "oos"]))
        return self._one(n, "wrong_namespace", data, frozenset({"UNAUTHENTICATED"}))

    def unknown_spi(self, n: int) -> list[Case]:
        spi = self.rng.choice([3, 7, 100, 102, 65535])
        key = bytes(self.rng.randrange(256) for _ in range(32))
        sa = SecurityAssociation(spi=spi, key=key, role=Role.OPERATOR)
        data = canonical_bytes(sign(self.command(n), sa, self.ns, self.rng.randint(1, 2**40)))
        return self._one(n, "unknown_spi", data, frozenset({"UNAUTHENTICATED"}))

    def known_spi_other_key(self, n: int) -> list[Case]:
        key = bytes(self.rng.randrange(256) for _ in range(32))
        sa = SecurityAssociation(spi=self.keys.operator.spi, key=key, role=Role.OPERATOR)
        data = canonical_bytes(sign(self.command(n), sa, self.ns, self.rng.randint(1, 2**40)))
        return self._one(n, "wrong_key", data, frozenset({"UNAUTHENTICATED"}))

    def observer(self, n: int) -> list[Case]:
        data = self.signed(self.command(n), sa=self.keys.observer)
        return self._one(n, "observer_role", data, frozenset({"FORBIDDEN"}))

    def onboard_key(self, n: int) -> list[Case]:
        data = self.signed(self.command(n), sa=self.keys.onboard)
        return self._one(n, "onboard_key", data, frozenset({"UNAUTHENTICATED", "FORBIDDEN"}))

    def broken_auth(self, n: int) -> list[Case]:
        obj = sign(self.command(n), self.keys.operator, self.ns, self.next_seq(self.keys.operator))
        self.rng.choice(AUTH_BREAKS)(obj["auth"], self.rng)
        if not obj["auth"]:
            del obj["auth"]
        return self._one(n, "broken_auth", canonical_bytes(obj), frozenset({"UNAUTHENTICATED"}))

    def unsigned_v1(self, n: int) -> list[Case]:
        obj = self.command(n) | {"schema": "oos.tc/1"}
        return self._one(n, "tc1_unsigned", canonical_bytes(obj), frozenset({"UNAUTHENTICATED"}))

    def valid(self, n: int) -> list[Case]:
        """A signed control command while idle: accepted by authentication, then answered
        for what it says; kept for the replays."""
        data = self.signed(self.control(n))
        self._accept(data)
        return self._one(n, "valid_control", data, ACTED)

    def _accept(self, data: bytes) -> None:
        self._accepted.append(data)
        seq = json.loads(data)["auth"]["seq"]
        self._highest_accepted = max(self._highest_accepted, seq)

    def replay(self, n: int) -> list[Case]:
        if not self._accepted:
            return self.valid(n)
        data = self.rng.choice(self._accepted)
        return self._one(n, "replay", data, frozenset({"REPLAYED"}))

    def replay_new_id(self, n: int) -> list[Case]:
        if not self._accepted:
            return self.valid(n)
        old = json.loads(self.rng.choice(self._accepted))
        obj = sign(old | {"id": f"fz-{n}"}, self.keys.operator, self.ns, old["auth"]["seq"])
        return self._one(n, "replay_seq", canonical_bytes(obj), frozenset({"REPLAYED"}))

    def below_window(self, n: int) -> list[Case]:
        top = self._highest_accepted  # the receiver's highest is at least this
        if top <= WINDOW + 1:
            return self.valid(n)
        seq = self.rng.randint(1, top - WINDOW)
        obj = sign(self.control(n), self.keys.operator, self.ns, seq)
        return self._one(n, "below_window", canonical_bytes(obj), frozenset({"REPLAYED"}))

    def reordered(self, n: int) -> list[Case]:
        """Two commands signed with numbers k and k+1, sent k+1 first: both accepted."""
        first, second = self.next_seq(self.keys.operator), self.next_seq(self.keys.operator)
        a = sign(self.control(n), self.keys.operator, self.ns, second)
        b = sign(self.control(n + 1), self.keys.operator, self.ns, first)
        pa, pb = canonical_bytes(a), canonical_bytes(b)
        self._accept(pa)
        self._accept(pb)
        return [Case(n, "reordered", pa, ACTED), Case(n + 1, "reordered", pb, ACTED)]

    def random_bytes(self, n: int) -> list[Case]:
        size = self.rng.choice([1, 2, 16, 256, 4096])
        data = bytes(self.rng.randrange(256) for _ in range(size))
        return self._one(n, "random_bytes", data, REFUSED_AUTH)

    def empty(self, n: int) -> list[Case]:
        return self._one(n, "empty", b"", REFUSED_AUTH)

    def json_not_object(self, n: int) -> list[Case]:
        data = self.rng.choice([b"[]", b"null", b"42", b'"goal"', b"[{}]", b"true"])
        return self._one(n, "not_an_object", data, REFUSED_AUTH)


# -- helpers -----------------------------------------------------------------------------------

Path_ = tuple[str | int, ...]


def _paths(value: Any, prefix: Path_ = ()) -> Iterator[Path_]:
    """Every path to a value inside `value` (objects and arrays), depth first."""
    items: list[tuple[str | int, Any]]
    if isinstance(value, dict):
        items = list(value.items())
    elif isinstance(value, list):
        items = list(enumerate(value))
    else:
        return
    for k, v in items:
        yield (*prefix, k)
        yield from _paths(v, (*prefix, k))


def _get(obj: Any, path: Path_) -> Any:
    for k in path:
        obj = obj[k]
    return obj


def _set(obj: Any, path: Path_, value: Any) -> None:
    _get(obj, path[:-1])[path[-1]] = value


def _delete(obj: Any, path: Path_) -> None:
    del _get(obj, path[:-1])[path[-1]]


OTHER_TYPES: list[Callable[[Any], Any]] = [
    lambda v: None,
    lambda v: str(v),
    lambda v: [v],
    lambda v: {"v": v},
    lambda v: 1.5,
    lambda v: -1,
    lambda v: True,
    lambda v: 90.0 if isinstance(v, int) else 0,
]

HUGE: list[Callable[[random.Random], Any]] = [
    lambda r: 10 ** r.choice([20, 100, 400]),
    lambda r: -(10**30),
    lambda r: 1.7e308,
    lambda r: 2**64,
    lambda r: "x" * r.choice([129, 1000, 50_000]),
    lambda r: [[0, 0, 0]] * r.choice([300, 5000]),
    lambda r: [{"module": f"M{i}", "cell": [i, 0, 0]} for i in range(r.choice([257, 3000]))],
]


def _spaced(data: bytes, obj: dict[str, Any], r: random.Random) -> bytes:
    return json.dumps(obj, sort_keys=True).encode()


def _unsorted(data: bytes, obj: dict[str, Any], r: random.Random) -> bytes:
    items = list(obj.items())
    r.shuffle(items)
    if [k for k, _ in items] == sorted(obj):
        items.reverse()
    return json.dumps(dict(items), separators=(",", ":")).encode()


def _escaped(data: bytes, obj: dict[str, Any], r: random.Random) -> bytes:
    i = data.index(b'"kind":"') + 8
    return data[:i] + b"\\u%04x" % data[i] + data[i + 1 :]


def _padded(data: bytes, obj: dict[str, Any], r: random.Random) -> bytes:
    return r.choice([b" ", b"\n", b"\xef\xbb\xbf", b"\t"]) + data + r.choice([b"", b" ", b"\n"])


def _exponent(data: bytes, obj: dict[str, Any], r: random.Random) -> bytes:
    seq = str(obj["auth"]["seq"]).encode()
    return data.replace(b'"seq":' + seq, b'"seq":' + seq + b".0", 1)


def _non_ascii(data: bytes, obj: dict[str, Any], r: random.Random) -> bytes:
    other = r.choice(["fuzz\u00eb".encode(), b"fu\\u007az", b"fuzz\\/"])
    return data.replace(b'"sender":"fuzz"', b'"sender":"' + other + b'"', 1)


RESPELLINGS = [_spaced, _unsorted, _escaped, _padded, _exponent, _non_ascii]


def _drop(key: str) -> Callable[[dict[str, Any], random.Random], None]:
    return lambda auth, r: auth.pop(key, None)


AUTH_BREAKS: list[Callable[[dict[str, Any], random.Random], None]] = [
    _drop("mac"),
    _drop("seq"),
    _drop("spi"),
    lambda a, r: a.clear(),
    lambda a, r: a.update(spi=str(a["spi"])),
    lambda a, r: a.update(seq=0),
    lambda a, r: a.update(seq=2**64),
    lambda a, r: a.update(seq=-a["seq"]),
    lambda a, r: a.update(seq=float(a["seq"])),
    lambda a, r: a.update(spi=0),
    lambda a, r: a.update(spi=65536),
    lambda a, r: a.update(mac=a["mac"].upper()),
    lambda a, r: a.update(mac=a["mac"][:-2]),
    lambda a, r: a.update(mac="0" * 64),
    lambda a, r: a.update(extra=1),
    lambda a, r: a.update(mac=None),
]

KINDS: dict[str, tuple[float, Callable[[CaseMaker, int], list[Case]]]] = {
    "byte_flip": (14, CaseMaker.byte_flip),
    "truncate": (6, CaseMaker.truncate),
    "duplicate_field": (4, CaseMaker.duplicate_field),
    "non_canonical": (6, CaseMaker.respell),
    "field_delete_unsigned": (4, CaseMaker.delete_signed_field),
    "field_delete": (6, CaseMaker.delete_field),
    "wrong_type": (8, CaseMaker.wrong_type),
    "huge_value": (5, CaseMaker.huge_value),
    "deep_nesting": (2, CaseMaker.deep_nesting),
    "deep_nesting_raw": (1, CaseMaker.deep_nesting_raw),
    "oversized": (0.6, CaseMaker.oversized),
    "wrong_namespace": (4, CaseMaker.wrong_namespace),
    "unknown_spi": (4, CaseMaker.unknown_spi),
    "wrong_key": (3, CaseMaker.known_spi_other_key),
    "observer_role": (4, CaseMaker.observer),
    "onboard_key": (2, CaseMaker.onboard_key),
    "broken_auth": (6, CaseMaker.broken_auth),
    "tc1_unsigned": (3, CaseMaker.unsigned_v1),
    "valid_control": (3, CaseMaker.valid),
    "replay": (4, CaseMaker.replay),
    "replay_seq": (3, CaseMaker.replay_new_id),
    "below_window": (2, CaseMaker.below_window),
    "reordered": (2, CaseMaker.reordered),
    "random_bytes": (4, CaseMaker.random_bytes),
    "empty": (1, CaseMaker.empty),
    "not_an_object": (2, CaseMaker.json_not_object),
}
"""Mutation kind -> (relative weight, maker)."""

"""Symbolic predicates of a scene, and the goal language of ``gentp plan --goal``.

The paper (Sec. III-A, IV-A) describes goals as conjunctions of known predicates: unary object
states (``Cooked``, ``Soaked``, ``InHand``) and binary relations (``OnTop``, ``Inside``). This
module grounds them in a simulator-free :class:`SceneState` (world axis-aligned boxes, contact
pairs, the held body and the semantic flags) so that labels are pure functions that test in
milliseconds. Distances are metres.

Rules (the tolerances are the module constants below):

* ``Cooked(x)`` / ``Soaked(x)``: the body's flag. ``InHand(x)``: ``state.held == x``.
* ``OnTop(x, y)``: x rests on one of y's *surfaces*: its top (``y.support`` if given, else
  ``y.box``; height = that box's ``hi.z``) or, for containers, its cavity floor (region =
  ``y.cavity``; height = ``cavity.lo.z``). For some surface: x's box centre lies in the surface's
  xy region (grown by ``XY_MARGIN``), the centre is above the surface height, and x is supported:
  ``{x, y}`` is a contact pair, or -- only when x touches no body at all, i.e. contacts are
  missing -- x's bottom is within ``SUPPORT_GAP`` above (or ``SUPPORT_PENETRATION`` below) the
  surface height (so food touching only its bowl is not also on the counter under the bowl).
  Also x's bottom is not below y's bottom by more than ``BOTTOM_EPS``, x is not held, x != y,
  and a fixture is never on top of an object.
* ``Inside(x, y)``: y has a cavity, x's box centre lies in the cavity box (closed), and at least
  ``INSIDE_MIN_XY_FRACTION`` of x's xy footprint lies within the cavity's xy footprint; x is not
  held, x != y, and a fixture is never inside an object.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

from gentp_cli.errors import UserError

UNARY = ("Cooked", "Soaked", "InHand")
BINARY = ("OnTop", "Inside")
PREDICATES = UNARY + BINARY
ARITY: dict[str, int] = {**{p: 1 for p in UNARY}, **{p: 2 for p in BINARY}}
KINDS = ("object", "fixture")

XY_MARGIN = 0.0  # m; the xy region test is on the closed region, neither shrunk nor grown
SUPPORT_GAP = 0.015  # m; largest air gap under x that still counts as resting on a surface
SUPPORT_PENETRATION = 0.01  # m; how far x's bottom may sink below a surface and still rest on it
BOTTOM_EPS = 0.005  # m; x's bottom may be at most this far below y's bottom
INSIDE_MIN_XY_FRACTION = 0.6  # share of x's xy footprint that must lie within y's cavity


def _vec3(values: Iterable[float], what: str) -> tuple[float, float, float]:
    out = tuple(float(v) for v in values)
    if len(out) != 3:
        raise ValueError(f"{what} needs 3 coordinates, got {len(out)}")
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class Box:
    """A world axis-aligned box; ``lo <= hi`` on every axis (accepts any 3-sequence, e.g. numpy)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo, hi = _vec3(self.lo, "Box.lo"), _vec3(self.hi, "Box.hi")
        if any(a > b for a, b in zip(lo, hi)):
            raise ValueError(f"Box needs lo <= hi on every axis, got lo={lo} hi={hi}")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @property
    def centre(self) -> tuple[float, float, float]:
        """The box centre."""
        return tuple((a + b) / 2 for a, b in zip(self.lo, self.hi))  # type: ignore[return-value]

    def contains(self, p: Sequence[float], margin: float = 0.0, xy_only: bool = False) -> bool:
        """Whether point ``p`` lies in the closed box (or its xy rectangle) grown by ``margin``."""
        axes = zip(p[:2] if xy_only else p, self.lo, self.hi)
        return all(lo - margin <= v <= hi + margin for v, lo, hi in axes)

    def xy_area(self) -> float:
        """Area of the xy footprint."""
        return (self.hi[0] - self.lo[0]) * (self.hi[1] - self.lo[1])

    def xy_overlap(self, other: Box) -> float:
        """Area of the intersection of the two xy footprints."""
        dx = min(self.hi[0], other.hi[0]) - max(self.lo[0], other.lo[0])
        dy = min(self.hi[1], other.hi[1]) - max(self.lo[1], other.lo[1])
        return max(dx, 0.0) * max(dy, 0.0)


@dataclass(frozen=True)
class Body:
    """One body: a task role ("food", "bowl", "A") or a fixture ("sink", "stove", ...)."""

    name: str
    box: Box  # world AABB of the whole body
    kind: str = "object"  # "object" (movable) or "fixture" (static)
    cavity: Box | None = None  # open interior volume of a container
    support: Box | None = None  # distinct top surface region (e.g. a burner); None = whole top
    cooked: bool = False
    soaked: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Body {self.name!r}: kind must be one of {KINDS}, got {self.kind!r}")


@dataclass(frozen=True)
class SceneState:
    """Everything the predicates read: bodies by name, touching pairs, the held body."""

    bodies: dict[str, Body]
    contacts: frozenset[frozenset[str]] = frozenset()
    held: str | None = None

    def __post_init__(self) -> None:
        for key, body in self.bodies.items():
            if key != body.name:
                raise ValueError(f"SceneState.bodies key {key!r} differs from its body's "
                                 f"name {body.name!r}")
        pairs = frozenset(frozenset(p) for p in self.contacts)
        bad = [sorted(p) for p in pairs if len(p) != 2]
        if bad:
            raise ValueError(f"contact pairs need two distinct names, got {bad}")
        object.__setattr__(self, "contacts", pairs)
        if self.held is not None and self.held not in self.bodies:
            raise ValueError(f"held body {self.held!r} is not one of {list(self.bodies)}")

    def touching(self, a: str, b: str) -> bool:
        """Whether ``a`` and ``b`` are a contact pair."""
        return frozenset((a, b)) in self.contacts

    def touches_any(self, a: str) -> bool:
        """Whether ``a`` touches any body of the scene (pairs with other names are ignored)."""
        return any(a in p and all(n in self.bodies for n in p) for p in self.contacts)


def atom_key(predicate: str, args: Sequence[str]) -> str:
    """The canonical key of a ground atom, without spaces: ``"OnTop(food,bowl)"``."""
    return f"{predicate}({','.join(args)})"


def _surfaces(y: Body) -> list[tuple[Box, float]]:
    """y's resting surfaces as (xy region, height): its top, then its cavity floor."""
    top = y.support if y.support is not None else y.box
    out = [(top, top.hi[2])]
    if y.cavity is not None:
        out.append((y.cavity, y.cavity.lo[2]))
    return out


def _on_top(state: SceneState, x: Body, y: Body) -> bool:
    if x.name == y.name or state.held == x.name or (x.kind == "fixture" and y.kind == "object"):
        return False
    if x.box.lo[2] < y.box.lo[2] - BOTTOM_EPS:
        return False
    centre, bottom = x.box.centre, x.box.lo[2]
    touching = state.touching(x.name, y.name)
    gap_ok = not touching and not state.touches_any(x.name)  # gap rule only for contact-free x
    for region, height in _surfaces(y):
        if not region.contains(centre, XY_MARGIN, xy_only=True) or centre[2] <= height:
            continue
        if touching or (gap_ok and -SUPPORT_PENETRATION <= bottom - height <= SUPPORT_GAP):
            return True
    return False


def _inside(state: SceneState, x: Body, y: Body) -> bool:
    cavity = y.cavity
    if cavity is None or x.name == y.name or state.held == x.name:
        return False
    if (x.kind == "fixture" and y.kind == "object") or not cavity.contains(x.box.centre):
        return False
    area = x.box.xy_area()
    return area <= 0.0 or x.box.xy_overlap(cavity) / area >= INSIDE_MIN_XY_FRACTION


def holds(state: SceneState, predicate: str, args: tuple[str, ...]) -> bool:
    """Whether the ground atom ``predicate(*args)`` is true in ``state``.

    Raises ValueError for an unknown predicate, a wrong number of arguments or an unknown body
    (these are programming errors; user text goes through :func:`parse_goal`).
    """
    if predicate not in ARITY:
        raise ValueError(f"unknown predicate {predicate!r}; valid: {_vocabulary(PREDICATES)}")
    if len(args) != ARITY[predicate]:
        raise ValueError(f"{predicate} takes {ARITY[predicate]} argument(s), got {len(args)}")
    missing = [a for a in args if a not in state.bodies]
    if missing:
        raise ValueError(f"unknown bodies {missing}; valid: {', '.join(state.bodies)}")
    x = state.bodies[args[0]]
    if predicate in UNARY:
        return {"Cooked": x.cooked, "Soaked": x.soaked, "InHand": state.held == x.name}[predicate]
    return (_on_top if predicate == "OnTop" else _inside)(state, x, state.bodies[args[1]])


def evaluate(state: SceneState, names: Sequence[str] | None = None) -> dict[str, bool]:
    """Truth of every unary atom of every name and every binary atom of every ordered pair.

    Keys are :func:`atom_key` strings; order: unary atoms name by name, then binary atoms by
    ordered pair. ``names`` defaults to all bodies (in dict order); repeats are dropped.
    """
    names = list(dict.fromkeys(state.bodies if names is None else names))
    atoms = [(p, (a,)) for a in names for p in UNARY]
    atoms += [(p, (a, b)) for a in names for b in names if a != b for p in BINARY]
    return {atom_key(p, args): holds(state, p, args) for p, args in atoms}


def _sort_key(key: str) -> tuple[int, str]:
    pred = key.split("(", 1)[0]
    return (PREDICATES.index(pred) if pred in PREDICATES else len(PREDICATES), key)


def format_state(truth: Mapping[str, bool], only_true: bool = True) -> str:
    """A compact line of atoms joined with `` & ``, sorted by predicate then key.

    With ``only_true=False`` false atoms are included as ``!Atom``. The line parses as a goal.
    """
    keys = sorted((k for k in truth if truth[k] or not only_true), key=_sort_key)
    if not keys:
        return "(no true atoms)" if only_true else "(no atoms)"
    return " & ".join(k if truth[k] else f"!{k}" for k in keys)


# ----------------------------------------------------------------------------- goal language


@dataclass(frozen=True)
class Literal:
    """A possibly negated ground atom."""

    predicate: str
    args: tuple[str, ...]
    positive: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "args", tuple(self.args))

    def key(self) -> str:
        """The atom's :func:`atom_key` (the same for the positive and the negated literal)."""
        return atom_key(self.predicate, self.args)

    def __str__(self) -> str:
        return f"{'' if self.positive else '!'}{self.predicate}({', '.join(self.args)})"


@dataclass(frozen=True)
class Goal:
    """A conjunction of literals."""

    literals: tuple[Literal, ...]

    def satisfied(self, truth: Mapping[str, bool]) -> bool:
        """Whether every literal agrees with ``truth`` (keyed by atom_key; missing = False)."""
        return all(bool(truth.get(lit.key(), False)) == lit.positive for lit in self.literals)

    def __str__(self) -> str:
        return " & ".join(str(lit) for lit in self.literals)


_GRAMMAR = ("write literals like 'Cooked(food)' or '!OnTop(food, bowl)' joined with '&' "
            "(or 'and', '∧'), negated with '!', '~', '¬' or 'not '")
_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z0-9_][A-Za-z0-9_.\-]*)|(?P<punct>[()&,!~¬∧|]))")
_PUNCT = {"(": "LP", ")": "RP", ",": "COMMA", "&": "AND", "∧": "AND", "!": "NOT", "~": "NOT",
          "¬": "NOT", "|": "OR"}
_WORDS = {"and": "AND", "or": "OR"}


def _vocabulary(predicates: Sequence[str]) -> str:
    return ", ".join(f"{p}/{ARITY[p]}" for p in predicates)


def _syntax_error(text: str, pos: int, expected: str) -> UserError:
    found = repr(text[pos:pos + 15]) if pos < len(text) else "the end of the goal"
    return UserError(f"bad goal syntax at character {pos + 1} of {text!r}: expected {expected}, "
                     f"found {found}; {_GRAMMAR}")


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens, pos = [], 0
    while text[pos:].strip():
        m = _TOKEN.match(text, pos)
        if m is None:
            bad = len(text) - len(text[pos:].lstrip())
            raise _syntax_error(text, bad, "a name, '(', ')', ',', '&' or a negation")
        word = m.group(m.lastgroup)
        kind = "NAME" if m.lastgroup == "name" else _PUNCT[word]
        tokens.append((kind, word, m.start(m.lastgroup)))
        pos = m.end()
    tokens.append(("END", "", len(text)))
    return tokens


def _parse_literal(text: str, toks: list, i: int) -> tuple[Literal, int]:
    positive = True
    kind, word, pos = toks[i]
    if kind == "NOT" or (kind == "NAME" and word == "not" and toks[i + 1][0] == "NAME"):
        positive, i = False, i + 1
        if toks[i][0] == "NOT":
            raise _syntax_error(text, toks[i][2], "a predicate name (one negation per literal)")
    kind, pred, pos = toks[i]
    if kind != "NAME":
        raise _syntax_error(text, pos, "a literal such as 'Cooked(food)'")
    if toks[i + 1][0] != "LP":
        raise _syntax_error(text, toks[i + 1][2], f"'(' after {pred!r}")
    args, i = [], i + 2
    while True:
        if toks[i][0] != "NAME":
            raise _syntax_error(text, toks[i][2], "an object name")
        args.append(toks[i][1])
        if toks[i + 1][0] == "RP":
            return Literal(pred, tuple(args), positive), i + 2
        if toks[i + 1][0] != "COMMA":
            raise _syntax_error(text, toks[i + 1][2], "',' or ')'")
        i += 2


def _parse_conjunction(text: str) -> list[Literal]:
    toks, i, literals = _tokenize(text), 0, []
    while True:
        lit, i = _parse_literal(text, toks, i)
        literals.append(lit)
        kind, word, pos = toks[i]
        kind = _WORDS.get(word, kind) if kind == "NAME" else kind
        if kind == "END":
            return literals
        if kind == "COMMA":
            raise UserError(f"',' between literals at character {pos + 1} of {text!r}: join "
                            "literals with '&' (or 'and', '∧'), "
                            "e.g. 'Cooked(food) & OnTop(food, bowl)'")
        if kind == "OR":
            raise UserError(f"disjunction {word!r} at character {pos + 1} of {text!r} is not "
                            "supported: a goal is a conjunction joined with '&' (or 'and', '∧')")
        if kind != "AND":
            raise _syntax_error(text, pos, "'&' (or 'and', '∧') between literals")
        i += 1


def _hint(word: str, valid: Sequence[str]) -> str:
    same_case = [v for v in valid if v.lower() == word.lower()]
    close = same_case or difflib.get_close_matches(word, list(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_literal(lit: Literal, names: Sequence[str], predicates: Sequence[str]) -> None:
    if lit.predicate not in predicates:
        hint = _hint(lit.predicate, predicates)
        raise UserError(f"unknown predicate {lit.predicate!r} in '{lit}'{hint}; "
                        f"valid predicates: {_vocabulary(predicates)}")
    n = ARITY[lit.predicate]
    if len(lit.args) != n:
        usage = f"{lit.predicate}({', '.join('xyz'[:n])})"
        raise UserError(f"{lit.predicate} takes {n} argument{'s' * (n > 1)}, e.g. '{usage}', but "
                        f"'{lit}' has {len(lit.args)}")
    valid = ", ".join(names) if names else "(none)"
    for arg in lit.args:
        if arg not in names:
            raise UserError(f"unknown object {arg!r} in '{lit}'{_hint(arg, names)}; "
                            f"valid names: {valid}")
    if len(set(lit.args)) != len(lit.args):
        raise UserError(f"'{lit}' names {lit.args[0]!r} twice; {lit.predicate} relates two "
                        f"different objects; valid names: {valid}")


def parse_goal(text: str, names: Sequence[str], predicates: Sequence[str] = PREDICATES) -> Goal:
    """Parse ``"Cooked(food) & !OnTop(food, bowl)"`` into a :class:`Goal`.

    Raises UserError (one line with the valid alternatives) for an empty goal, bad syntax, ','
    or 'or' between literals, an unknown predicate or object, a wrong arity, a binary literal
    naming one object twice, or an atom required both true and false. Repeated literals are merged,
    keeping first-occurrence order.
    """
    unknown = [p for p in predicates if p not in ARITY]
    if unknown:
        raise ValueError(f"predicates {unknown} have no known arity; "
                         f"known: {_vocabulary(PREDICATES)}")
    if not text or not text.strip():
        raise UserError("goal is empty; write e.g. 'Cooked(food) & OnTop(food, bowl)'")
    literals = _parse_conjunction(text)
    for lit in literals:
        _check_literal(lit, names, predicates)
    seen: dict[str, Literal] = {}
    merged: list[Literal] = []
    for lit in literals:
        other = seen.setdefault(lit.key(), lit)
        if other is lit:
            merged.append(lit)
        elif other.positive != lit.positive:
            pos, neg = (other, lit) if other.positive else (lit, other)
            raise UserError(f"contradictory goal: {lit.key()} is required both true and false; "
                            f"keep only one of '{pos}' and '{neg}'")
    return Goal(tuple(merged))

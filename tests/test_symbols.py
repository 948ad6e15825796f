"""Tests for gentp_cli.symbols: predicate grounding on hand-made scenes and the goal language."""

from __future__ import annotations

import re

import numpy as np
import pytest

from gentp_cli import symbols as S
from gentp_cli.errors import UserError
from gentp_cli.symbols import (BINARY, PREDICATES, UNARY, Body, Box, Goal, Literal, SceneState,
                               atom_key, evaluate, format_state, holds, parse_goal)


def box(cx: float, cy: float, z0: float, sx: float, sy: float, sz: float) -> Box:
    """A box centred at (cx, cy) in xy, with its bottom at z0 and sizes sx, sy, sz."""
    return Box((cx - sx / 2, cy - sy / 2, z0), (cx + sx / 2, cy + sy / 2, z0 + sz))


# Fixtures of a kitchen: the counter top is at z = 0.9.
COUNTER = Body("counter", Box((0, 0, 0), (2, 1, 0.9)), kind="fixture")
SINK = Body("sink", Box((0.8, 0.2, 0.7), (1.2, 0.8, 0.9)), kind="fixture",
            cavity=Box((0.82, 0.22, 0.72), (1.18, 0.78, 0.9)))
STOVE = Body("stove", Box((2.0, 0.0, 0.0), (2.6, 0.6, 0.9)), kind="fixture",
             support=Box((2.1, 0.1, 0.9), (2.3, 0.3, 0.92)))  # burner plate, 2 cm proud
MICROWAVE = Body("microwave", Box((0.1, 0.5, 0.9), (0.6, 0.9, 1.2)), kind="fixture",
                 cavity=Box((0.13, 0.53, 0.92), (0.57, 0.87, 1.17)))
TABLE = Body("table", Box((3, 0, 0), (4, 1, 0.75)), kind="fixture")
BOWL = Body("bowl", box(1.6, 0.2, 0.9, 0.2, 0.2, 0.08), cavity=box(1.6, 0.2, 0.91, 0.18, 0.18, 0.07))
PAN = Body("pan", box(2.2, 0.2, 0.92, 0.16, 0.16, 0.05), cavity=box(2.2, 0.2, 0.93, 0.14, 0.14, 0.04))
FIXTURES = (COUNTER, SINK, STOVE, MICROWAVE, TABLE)


def scene(*bodies: Body, contacts=(), held: str | None = None) -> SceneState:
    return SceneState({b.name: b for b in FIXTURES + bodies}, frozenset(map(frozenset, contacts)), held)


def food_at(z0: float, name: str = "food", cx: float = 1.6, cy: float = 0.2, **flags) -> Body:
    return Body(name, box(cx, cy, z0, 0.06, 0.06, 0.04), **flags)


def mug_at(cx: float, cy: float, z0: float, name: str = "mug") -> Body:
    return Body(name, box(cx, cy, z0, 0.08, 0.08, 0.1))


# ------------------------------------------------------------------------------ predicates


def test_food_resting_in_bowl_is_on_top_and_inside():
    s = scene(BOWL, food_at(0.91), contacts=[("food", "bowl"), ("bowl", "counter")])
    assert holds(s, "OnTop", ("food", "bowl")) and holds(s, "Inside", ("food", "bowl"))
    assert holds(s, "OnTop", ("bowl", "counter"))
    assert not holds(s, "OnTop", ("bowl", "food")) and not holds(s, "Inside", ("bowl", "food"))
    # food touches only the bowl, so it is not also on the counter 1 cm under its bottom
    assert not holds(s, "OnTop", ("food", "counter"))


def test_food_in_bowl_without_contacts_uses_the_gap_rule():
    s = scene(BOWL, food_at(0.915))
    assert holds(s, "OnTop", ("food", "bowl")) and holds(s, "Inside", ("food", "bowl"))


def test_food_lifted_above_bowl_is_neither():
    s = scene(BOWL, food_at(0.98 + 0.05))
    assert not holds(s, "OnTop", ("food", "bowl")) and not holds(s, "Inside", ("food", "bowl"))


def test_held_food_is_never_on_top_or_inside():
    s = scene(BOWL, food_at(0.91), contacts=[("food", "bowl")], held="food")
    assert holds(s, "InHand", ("food",)) and not holds(s, "InHand", ("bowl",))
    assert not holds(s, "OnTop", ("food", "bowl")) and not holds(s, "Inside", ("food", "bowl"))


def test_mug_on_burner_is_on_the_stove_not_the_sink():
    s = scene(mug_at(2.2, 0.2, 0.92), contacts=[("mug", "stove")])
    assert holds(s, "OnTop", ("mug", "stove"))
    assert not holds(s, "OnTop", ("mug", "sink")) and not holds(s, "OnTop", ("mug", "counter"))
    assert holds(scene(mug_at(2.2, 0.2, 0.92)), "OnTop", ("mug", "stove"))  # gap rule too


def test_mug_on_stove_but_off_the_burner_is_not_on_the_stove():
    s = scene(mug_at(2.5, 0.5, 0.9), contacts=[("mug", "stove")])
    assert not holds(s, "OnTop", ("mug", "stove"))


def test_mug_next_to_sink_is_on_the_counter():
    s = scene(mug_at(1.34, 0.44, 0.9), contacts=[("mug", "counter")])
    assert holds(s, "OnTop", ("mug", "counter"))
    assert not holds(s, "OnTop", ("mug", "sink")) and not holds(s, "Inside", ("mug", "sink"))


def test_mug_in_sink_basin_is_on_and_in_the_sink_not_the_counter():
    s = scene(mug_at(1.0, 0.5, 0.72), contacts=[("mug", "sink")])
    assert holds(s, "OnTop", ("mug", "sink")) and holds(s, "Inside", ("mug", "sink"))
    assert not holds(s, "OnTop", ("mug", "counter"))


def test_towel_in_and_on_the_microwave():
    towel_in = Body("towel", box(0.3, 0.7, 0.92, 0.2, 0.2, 0.02), soaked=True)
    s = scene(towel_in, contacts=[("towel", "microwave")])
    assert holds(s, "Inside", ("towel", "microwave")) and holds(s, "Soaked", ("towel",))
    assert holds(s, "OnTop", ("towel", "microwave"))  # resting on the cavity floor
    towel_on = Body("towel", box(0.3, 0.7, 1.2, 0.2, 0.2, 0.02))
    s = scene(towel_on, contacts=[("towel", "microwave")])
    assert holds(s, "OnTop", ("towel", "microwave")) and not holds(s, "Inside", ("towel", "microwave"))
    assert not holds(s, "Soaked", ("towel",))


def test_food_stacked_on_food_in_a_bowl():
    lower, upper = food_at(0.91, "food"), food_at(0.95, "B")
    contacts = [("food", "bowl"), ("B", "food")]
    s = scene(BOWL, lower, upper, contacts=contacts)
    assert holds(s, "OnTop", ("B", "food")) and not holds(s, "OnTop", ("food", "B"))
    assert not holds(s, "OnTop", ("B", "bowl"))
    assert holds(s, "Inside", ("B", "bowl"))  # its centre is below the rim
    s = scene(BOWL, lower, upper, contacts=contacts + [("B", "bowl")])
    assert holds(s, "OnTop", ("B", "bowl"))


def test_food_in_pan_on_burner():
    s = scene(PAN, food_at(0.93, cx=2.2, cooked=True), contacts=[("food", "pan"), ("pan", "stove")])
    assert holds(s, "OnTop", ("food", "pan")) and holds(s, "Inside", ("food", "pan"))
    assert holds(s, "OnTop", ("pan", "stove")) and holds(s, "Cooked", ("food",))
    assert not holds(s, "OnTop", ("food", "stove")) and not holds(s, "Cooked", ("pan",))


def test_never_on_itself_and_never_a_fixture_on_an_object():
    s = scene(BOWL, contacts=[("bowl", "counter")])
    assert not holds(s, "OnTop", ("bowl", "bowl")) and not holds(s, "Inside", ("bowl", "bowl"))
    shape = box(1.6, 0.2, 0.91, 0.05, 0.05, 0.03)
    for kind, expected in (("object", True), ("fixture", False)):
        s = scene(BOWL, Body("thing", shape, kind=kind), contacts=[("thing", "bowl")])
        assert holds(s, "OnTop", ("thing", "bowl")) is expected
        assert holds(s, "Inside", ("thing", "bowl")) is expected


def test_body_under_a_table_touching_it_is_not_on_it():
    s = scene(Body("crate", box(3.5, 0.5, 0.0, 0.2, 0.2, 0.2)), contacts=[("crate", "table")])
    assert not holds(s, "OnTop", ("crate", "table"))


def test_bottom_below_the_support_bottom_is_not_on_top():
    big = Body("big", box(1.6, 0.2, 0.9 - 2 * S.BOTTOM_EPS, 0.3, 0.3, 0.3))
    assert not holds(scene(BOWL, big, contacts=[("big", "bowl")]), "OnTop", ("big", "bowl"))


@pytest.mark.parametrize("cx, expected", [(2.0, True), (2.0 + S.XY_MARGIN + 0.001, False)])
def test_xy_region_edge(cx, expected):
    s = scene(mug_at(cx, 0.5, 0.9), contacts=[("mug", "counter")])
    assert holds(s, "OnTop", ("mug", "counter")) is expected


@pytest.mark.parametrize("dz, expected", [
    (0.0, True), (S.SUPPORT_GAP - 0.001, True), (S.SUPPORT_GAP + 0.001, False),
    (-S.SUPPORT_PENETRATION + 0.001, True), (-S.SUPPORT_PENETRATION - 0.001, False)])
def test_support_gap_without_contacts(dz, expected):
    assert holds(scene(mug_at(1.4, 0.5, 0.9 + dz)), "OnTop", ("mug", "counter")) is expected


def test_gap_rule_is_off_for_a_body_that_touches_something_else():
    s = scene(mug_at(1.4, 0.5, 0.905), mug_at(1.48, 0.5, 0.9, "B"), contacts=[("mug", "B")])
    assert not holds(s, "OnTop", ("mug", "counter"))
    s = scene(mug_at(1.4, 0.5, 0.905), contacts=[("mug", "robot_finger")])  # unknown names ignored
    assert holds(s, "OnTop", ("mug", "counter"))


@pytest.mark.parametrize("length, expected", [(0.25, True), (0.4, False)])
def test_inside_needs_most_of_the_footprint_in_the_cavity(length, expected):
    stick = Body("stick", box(1.6, 0.2, 0.92, length, 0.04, 0.04))
    s = scene(BOWL, stick, contacts=[("stick", "bowl")])
    assert holds(s, "Inside", ("stick", "bowl")) is expected
    assert holds(s, "OnTop", ("stick", "bowl"))


def test_evaluate_covers_every_atom_with_documented_keys():
    s = scene(BOWL, food_at(0.91, cooked=True), contacts=[("food", "bowl")])
    truth = evaluate(s)
    n = len(s.bodies)
    assert len(truth) == n * len(UNARY) + n * (n - 1) * len(BINARY) == n * 3 + n * (n - 1) * 2
    pattern = re.compile(r"^(Cooked|Soaked|InHand)\(\w+\)$|^(OnTop|Inside)\(\w+,\w+\)$")
    assert all(pattern.match(k) for k in truth)
    assert truth["Cooked(food)"] and truth["OnTop(food,bowl)"] and truth["Inside(food,bowl)"]
    assert "OnTop(food,food)" not in truth and not truth["OnTop(bowl,food)"]
    sub = evaluate(s, ["food", "bowl", "food"])
    assert list(sub)[:3] == ["Cooked(food)", "Soaked(food)", "InHand(food)"]
    assert len(sub) == 2 * 3 + 2 * 2 and all(sub[k] == truth[k] for k in sub)


def test_atom_key_and_format_state():
    assert atom_key("OnTop", ["food", "bowl"]) == "OnTop(food,bowl)"
    assert atom_key("Cooked", ("food",)) == "Cooked(food)"
    truth = {"OnTop(food,bowl)": True, "Soaked(food)": False, "Cooked(food)": True, "Inside(a,b)": False}
    assert format_state(truth) == "Cooked(food) & OnTop(food,bowl)"
    assert format_state(truth, only_true=False) == "Cooked(food) & !Soaked(food) & OnTop(food,bowl) & !Inside(a,b)"
    assert format_state({}) == "(no true atoms)"
    assert parse_goal(format_state(truth, False), ["food", "bowl", "a", "b"]).satisfied(truth)


def test_holds_rejects_bad_calls():
    s = scene(BOWL)
    with pytest.raises(ValueError, match="Cooked/1"):
        holds(s, "Dirty", ("bowl",))
    with pytest.raises(ValueError, match="2 argument"):
        holds(s, "OnTop", ("bowl",))
    with pytest.raises(ValueError, match="counter"):
        holds(s, "Cooked", ("plate",))


def test_data_classes_validate_and_normalise():
    b = Box(np.array([0, 0, 0]), np.array([1, 2, 3]))
    assert b.lo == (0.0, 0.0, 0.0) and b.hi == (1.0, 2.0, 3.0) and b.centre == (0.5, 1.0, 1.5)
    assert type(b.lo[0]) is float
    with pytest.raises(ValueError, match="lo <= hi"):
        Box((0, 0, 1), (1, 1, 0))
    with pytest.raises(ValueError, match="3 coordinates"):
        Box((0, 0), (1, 1))
    with pytest.raises(ValueError, match="kind"):
        Body("x", b, kind="robot")
    with pytest.raises(ValueError, match="held"):
        SceneState({"x": Body("x", b)}, frozenset(), held="y")
    with pytest.raises(ValueError, match="differs"):
        SceneState({"y": Body("x", b)}, frozenset())
    with pytest.raises(ValueError, match="two distinct"):
        SceneState({"x": Body("x", b)}, [("x", "x")])
    s = SceneState({"x": Body("x", b)}, [("x", "z")])
    assert s.contacts == frozenset({frozenset({"x", "z"})})


# ------------------------------------------------------------------------------ goal language

NAMES = ["A", "B", "food", "bowl", "towel", "sink", "stove", "microwave", "table"]


@pytest.mark.parametrize("text, expected", [
    ("OnTop(B, sink) & OnTop(A, stove)", "OnTop(B, sink) & OnTop(A, stove)"),
    ("Inside(towel, microwave) & Soaked(towel)", "Inside(towel, microwave) & Soaked(towel)"),
    ("Cooked(food) & OnTop(food, bowl)", "Cooked(food) & OnTop(food, bowl)"),
    ("  Cooked ( food )&OnTop(food,bowl)  ", "Cooked(food) & OnTop(food, bowl)"),
    ("Cooked(food)\tand\nOnTop( food ,bowl )", "Cooked(food) & OnTop(food, bowl)"),
    ("Cooked(food) ∧ OnTop(food, bowl)", "Cooked(food) & OnTop(food, bowl)"),
    ("!Cooked(food) & ~Soaked(towel) & not InHand(A) & ¬Inside(A, bowl)",
     "!Cooked(food) & !Soaked(towel) & !InHand(A) & !Inside(A, bowl)"),
    ("! Cooked(food)", "!Cooked(food)"),
    ("Cooked(food) & OnTop(food, bowl) & Cooked(food)", "Cooked(food) & OnTop(food, bowl)"),
])
def test_parse_goal_accepts(text, expected):
    goal = parse_goal(text, NAMES)
    assert str(goal) == expected
    assert str(parse_goal(str(goal), NAMES)) == str(goal)


def test_parse_goal_structure():
    goal = parse_goal("OnTop(B, sink) & !Cooked(food)", NAMES)
    assert goal.literals == (Literal("OnTop", ("B", "sink")), Literal("Cooked", ("food",), False))
    assert [lit.key() for lit in goal.literals] == ["OnTop(B,sink)", "Cooked(food)"]


@pytest.mark.parametrize("text, fragments", [
    ("", ["goal is empty", "Cooked(food) & OnTop(food, bowl)"]),
    ("   ", ["goal is empty"]),
    ("Cooked(food", ["character 12", "',' or ')'", "joined with '&'"]),
    ("Cooked food", ["character 8", "'('"]),
    ("Cooked()", ["character 8", "object name"]),
    ("Cooked(food) &", ["end of the goal", "literal"]),
    ("& Cooked(food)", ["character 1", "literal"]),
    ("Cooked(food) OnTop(food, bowl)", ["character 14", "'&'"]),
    ("!!Cooked(food)", ["one negation"]),
    ("Cooked(food) # x", ["character 14", "'#"]),
    ("Cooked(food), OnTop(food, bowl)", ["','", "join literals with '&'"]),
    ("Cooked(food) | OnTop(food, bowl)", ["disjunction", "conjunction"]),
    ("Cooked(food) or OnTop(food, bowl)", ["disjunction"]),
    ("Dirty(food)", ["unknown predicate 'Dirty'", "Cooked/1, Soaked/1, InHand/1, OnTop/2, Inside/2"]),
    ("InSide(towel, microwave)", ["did you mean 'Inside'?", "Inside/2"]),
    ("ontop(food, bowl)", ["did you mean 'OnTop'?"]),
    ("OnTop(food)", ["takes 2 arguments", "OnTop(x, y)"]),
    ("Cooked(food, bowl)", ["takes 1 argument,", "Cooked(x)"]),
    ("Cooked(plate)", ["unknown object 'plate'", "valid names: A, B, food, bowl"]),
    ("Cooked(Food)", ["did you mean 'food'?", "valid names:"]),
    ("OnTop(food, food)", ["'food' twice", "valid names:"]),
    ("Cooked(food) & !Cooked(food)", ["contradictory", "Cooked(food)", "!Cooked(food)"]),
])
def test_parse_goal_rejects(text, fragments):
    with pytest.raises(UserError) as info:
        parse_goal(text, NAMES)
    message = str(info.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_parse_goal_respects_the_predicate_vocabulary():
    with pytest.raises(UserError, match=r"valid predicates: OnTop/2$"):
        parse_goal("Cooked(food)", NAMES, predicates=["OnTop"])
    with pytest.raises(ValueError, match="no known arity"):
        parse_goal("Cooked(food)", NAMES, predicates=["Cooked", "Dirty"])
    with pytest.raises(UserError, match=r"valid names: \(none\)"):
        parse_goal("Cooked(food)", [])


def test_goal_satisfied():
    goal = parse_goal("Cooked(food) & OnTop(food, bowl) & !InHand(food)", NAMES)
    truth = {"Cooked(food)": True, "OnTop(food,bowl)": True, "InHand(food)": False}
    assert goal.satisfied(truth)
    assert goal.satisfied({"Cooked(food)": True, "OnTop(food,bowl)": True})  # missing = False
    assert not goal.satisfied({**truth, "InHand(food)": True})
    assert not goal.satisfied({**truth, "Cooked(food)": False})
    assert not goal.satisfied({})
    assert Goal(()).satisfied({})


def test_goal_against_an_evaluated_scene():
    goal = parse_goal("Cooked(food) & OnTop(food, bowl)", ["food", "bowl"])
    done = scene(BOWL, food_at(0.91, cooked=True), contacts=[("food", "bowl")])
    raw = scene(BOWL, food_at(0.91), contacts=[("food", "bowl")])
    assert goal.satisfied(evaluate(done)) and not goal.satisfied(evaluate(raw))
    assert set(PREDICATES) == set(UNARY) | set(BINARY)

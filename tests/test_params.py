"""The Params base model: frozen, no extra keys, no NaN/inf, one-line messages."""

from typing import Literal

import pytest
from pydantic import ValidationError

from brushwork import ParameterError
from brushwork.params import Params, param


class Demo(Params):
    radius: int = param(6, "Filter radius.", symbol="r", ge=1, le=32)
    strength: float = param(0.5, "Strength.", gt=0.0, le=1.0)
    sectors: Literal[4, 8] = param(8, "Number of sectors.", symbol="N")
    edges: bool = param(True, "Draw edges.")


def test_defaults_and_frozen():
    p = Demo()
    assert (p.radius, p.sectors, p.edges) == (6, 8, True)
    with pytest.raises(ValidationError, match="Instance is frozen"):
        p.radius = 3


def test_unknown_parameter_suggests_close_match():
    with pytest.raises(ParameterError, match=r"unknown parameter 'raduis' \(did you mean 'radius'\?\)"):
        Demo.parse({"raduis": 3})


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_nan_and_inf_refused(value):
    with pytest.raises(ParameterError, match="finite"):
        Demo.parse(strength=value)


def test_out_of_range_message_names_value_and_range():
    with pytest.raises(ParameterError, match=r"invalid value 40 for 'radius'") as info:
        Demo.parse(radius=40)
    msg = str(info.value)
    assert "'radius'" in msg and "40" in msg and "[1, 32]" in msg and "\n" not in msg


def test_choices_and_exclusive_bounds_in_description():
    infos = {i.name: i for i in Demo.describe()}
    assert infos["sectors"].allowed == "4, 8"
    assert infos["strength"].allowed == "(0, 1]"
    assert infos["radius"].symbol == "r"
    assert infos["edges"].allowed == "true, false"
    with pytest.raises(ParameterError, match="allowed: 4, 8"):
        Demo.parse(sectors=6)


def test_cli_spelling_and_replace():
    p = Demo.parse({"radius": 3})
    assert Demo.parse({"radius": "3"}).radius == 3  # strings from files/forms are coerced
    q = p.replace(strength=0.25)
    assert (q.radius, q.strength, p.strength) == (3, 0.25, 0.5)
    with pytest.raises(ParameterError, match=r"invalid value 0 for 'radius' .*allowed: \[1, 32\]"):
        p.replace(radius=0)


def test_from_call_combines_model_mapping_and_overrides():
    assert Demo.from_call(None, {"radius": 2}).radius == 2
    assert Demo.from_call(Demo(radius=3), {"edges": False}) == Demo(radius=3, edges=False)
    assert Demo.from_call({"radius": 4}, {}).radius == 4
    with pytest.raises(ParameterError, match="Demo: params must be Demo, a mapping or None"):
        Demo.from_call(42, {})


def test_json_schema_carries_symbol_and_bounds():
    schema = Demo.json_schema()
    props = schema["properties"]
    assert props["radius"]["symbol"] == "r"
    assert props["radius"]["minimum"] == 1 and props["radius"]["maximum"] == 32
    assert props["sectors"]["enum"] == [4, 8]

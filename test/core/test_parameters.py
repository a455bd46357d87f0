"""The parameter schemas parse strictly, without ROS: bad entries refused, types made exact."""

from pathlib import Path

import pytest
import yaml

from tref6_ros.parameters import parse_schema, schema_path

REPO = Path(__file__).resolve().parents[2]


def raw_schema(name: str) -> dict:
    return yaml.safe_load((REPO / "config" / "schema" / f"{name}.yaml").read_text())[name]


def test_the_chain_plans_with_dmp_node_defaults():
    from tref6_ros.pipeline.chain import PLAN

    schema = raw_schema("dmp_node")
    assert PLAN == {k: schema[k]["default_value"] for k in ("dt", "velocity_fraction",
                                                            "max_duration")}


@pytest.mark.parametrize(
    ("entry", "error"),
    [
        ({"type": "double", "default_value": "x", "description": "d"}, "is not a double"),
        ({"type": "float", "default_value": 1.0, "description": "d"}, "unknown type"),
        ({"type": "string", "default_value": "rel", "description": "d",
          "validation": {"absolute_topic": []}}, "must be an absolute topic name"),
        ({"type": "string", "default_value": "a", "description": "d",
          "validation": {"no_such_check": []}}, "unknown validation"),
        ({"type": "int", "default_value": 1, "description": "d", "min": 0}, "unknown keys"),
    ],
)
def test_a_bad_schema_is_refused(entry, error):
    with pytest.raises(ValueError, match=error):
        parse_schema("some_node", {"some_node": {"p": entry}})


def test_an_int_default_of_a_double_parameter_is_a_float():
    (spec,) = parse_schema("n", {"n": {"p": {"type": "double", "default_value": 1,
                                              "description": "d",
                                              "validation": {"bounds<>": [0, 2]}}}})
    assert type(spec.default) is float and type(spec.max_value) is float
    assert schema_path("dmp_node") == REPO / "config" / "schema" / "dmp_node.yaml"

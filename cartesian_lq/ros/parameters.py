"""ROS parameters declared from a settings dataclass: one parameter per field.

A field's default is the parameter's default; a tuple field is a string or double array
parameter (by its annotation), declared without a value, whose empty or unset value
reads as the field's default ``()``.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from rclpy.node import Node
from rclpy.parameter import Parameter

from ..errors import ParameterError

__all__ = ["declare_settings", "parameter_overrides"]

Settings = TypeVar("Settings")

_ARRAYS = {
    "tuple[str, ...]": Parameter.Type.STRING_ARRAY,
    "tuple[float, ...]": Parameter.Type.DOUBLE_ARRAY,
}


def declare_settings(node: Node, kind: type[Settings]) -> Settings:
    """Declare a parameter per field of the dataclass ``kind`` and build it from them.

    Args:
        node: the node whose parameters are declared.
        kind: the settings dataclass.

    Raises:
        ParameterError: a parameter of the wrong type, or what ``kind`` raises.
    """
    values: dict[str, Any] = {}
    value: Any
    for field in dataclasses.fields(kind):  # type: ignore[arg-type]
        annotation = str(field.type)
        array = _ARRAYS.get(annotation)
        try:
            if array is not None:
                value = node.declare_parameter(field.name, array).value
                values[field.name] = tuple(value) if value else ()
            else:
                values[field.name] = node.declare_parameter(field.name, field.default).value
        except Exception as error:  # rclpy's InvalidParameterTypeException and kin
            raise ParameterError(f"parameter {field.name!r}: {error}") from error
    return kind(**values)


def parameter_overrides(values: dict[str, Any]) -> list[Parameter]:
    """``rclpy`` parameters for a node's ``parameter_overrides`` from plain values.

    Tuples and lists become arrays (of floats unless they hold strings); empty ones are
    left out (the default).

    Args:
        values: parameter names and their plain values.
    """
    overrides = []
    for name, value in values.items():
        if isinstance(value, tuple | list):
            if not value:
                continue  # an empty array is the field's default; its type is unknown
            if value and all(isinstance(item, str) for item in value):
                value = [str(item) for item in value]
            else:
                value = [float(item) for item in value]
        overrides.append(Parameter(name, value=value))
    return overrides

"""Tiny builders for readable JSBSim XML (ElementTree, indented)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

__all__ = ["num", "el", "prop", "val", "term", "op", "function", "axis", "sum_of_terms", "to_text"]


def num(value: float) -> str:
    """A float as JSBSim text, exactly (repr)."""
    return repr(float(value))


def el(tag: str, *children, text: str | None = None, **attrs) -> ET.Element:
    """An element with children, optional text and attributes (a trailing _ is dropped from names)."""
    element = ET.Element(tag, {k.rstrip("_"): v for k, v in attrs.items()})
    if text is not None:
        element.text = text
    element.extend(children)
    return element


def prop(name: str) -> ET.Element:
    """<property>name</property>"""
    return el("property", text=name)


def val(value: float) -> ET.Element:
    """<value>value</value>"""
    return el("value", text=num(value))


def term(coefficient: float, *props: str) -> ET.Element:
    """coefficient * prop1 * prop2 ... (a bare value without properties)"""
    if not props:
        return val(coefficient)
    return el("product", val(coefficient), *(prop(p) for p in props))


def op(tag: str, *children: ET.Element) -> ET.Element:
    """A function operation: sum, product, difference, sin, ..."""
    return el(tag, *children)


def function(name: str, description: str, body: ET.Element) -> ET.Element:
    """A named JSBSim function with a description."""
    return el("function", el("description", text=description), body, name=name)


def axis(name: str, *functions: ET.Element) -> ET.Element:
    """An aerodynamic axis."""
    return el("axis", *functions, name=name)


def sum_of_terms(terms: list[tuple[float, tuple[str, ...]]]) -> ET.Element:
    """sum of coefficient * properties, zero coefficients left out."""
    return op("sum", *(term(c, *props) for c, props in terms if c != 0.0))


def to_text(root: ET.Element) -> str:
    """The indented document with an XML declaration."""
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"

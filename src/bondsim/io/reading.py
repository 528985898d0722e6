"""Reading model files: TOML (see ``docs/model-format.md``) or plain bond-list text.

TOML is decoded by the standard library's `tomllib`; every value is then checked against the
format, and the model is derived once, so that a mistake anywhere is reported as a
`ParseError` naming the file, the line and the column, and what was expected. `tomllib` does
not say where values are, so `_Locator` finds the line of every key by a light scan of the
text; errors inside the embedded bond-list text are shifted by the line where it starts.
"""

from __future__ import annotations

import re
import tomllib
from os import PathLike
from pathlib import Path
from typing import Any

from ..bondgraph.elements import KINDS, Sensor
from ..bondgraph.graph import BondGraph
from ..core.errors import BondsimError, ModelError, ParseError
from .model import SIMULATION_KEYS, Model

__all__ = ["load", "loads", "FORMAT_VERSION"]

#: the model-file format this version reads and writes
FORMAT_VERSION = 1

_TOP_KEYS = ("format", "name", "description", "bondgraph", "elements", "bonds", "extra_inputs",
             "parameters", "initial", "inputs", "outputs", "units", "simulation")
_TABLES = ("parameters", "initial", "inputs", "outputs", "units", "simulation")
_QUANTITY_KEYS = ("value", "unit")
_HEADER = re.compile(r"\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"""\s*((?:[A-Za-z0-9_-]+|"[^"]*"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_-]+|"[^"]*"|'[^']*'))*)\s*=\s*""")  # noqa: E501
_AT = re.compile(r"\s*\((?:at line (\d+), column (\d+)|at end of document)\)$")
_LABEL = re.compile(rf"\b({'|'.join(map(re.escape, KINDS))}):([A-Za-z_]\w*)")
_BOND_MESSAGE = re.compile(r"\bbond (\d+) \(")
_BOND_LINE = re.compile(r"([\w:.]+)\s*(?:\|->|->\||->)\s*([\w:.]+)")
_NUMBER = (int, float)


class _Locator:
    """Line and column of each key of a TOML text: (table path, key) -> (line, column).

    A table path is a tuple of names, with the 0-based index after the name of an array of
    tables: ``("bonds", 2)`` is the third ``[[bonds]]``; ``(path, None)`` is the header line.
    """

    def __init__(self, text: str):
        self.lines = text.splitlines()
        self.where: dict[tuple[tuple, str | None], tuple[int, int]] = {}
        counts: dict[str, int] = {}
        path: tuple = ()
        closing: str | None = None
        for number, line in enumerate(self.lines, start=1):
            if closing is not None:
                if closing in line:
                    closing = None
                continue
            header = _HEADER.match(line)
            if header and not _KEY.match(line):
                name = header[2].replace(" ", "").replace('"', "")
                if header[1] == "[[":
                    index = counts.get(name, -1) + 1
                    counts[name] = index
                    path = (*name.split("."), index)
                else:
                    path = tuple(name.split("."))
                self.where[(path, None)] = (number, 1)
                continue
            key = _KEY.match(line)
            if not key:
                continue
            name = re.sub(r"\s*\.\s*", ".", key[1]).replace('"', "").replace("'", "")
            self.where[(path, name)] = (number, key.end() + 1)
            rest = line[key.end():]
            for delimiter in ('"""', "'''"):
                if rest.startswith(delimiter) and rest.count(delimiter) == 1:
                    closing = delimiter

    def at(self, path: tuple, key: str | None = None) -> tuple[int | None, int | None]:
        return self.where.get((path, key), self.where.get((path, None), (None, None)))


class _Reader:
    def __init__(self, text: str, source: str | None):
        self.text = text
        self.source = source
        self.locator = _Locator(text)
        #: file line of bond-list line 1, minus one; 0 for the tables form
        self.offset = 0
        self.bond_lines: list[int | None] = []

    # -- errors ---------------------------------------------------------------------------
    def error(self, message: str, path: tuple = (), key: str | None = None,
              column: int | None = None) -> ParseError:
        line, where = self.locator.at(path, key)
        return ParseError(message, line=line, column=column or where, source=self.source)

    def shifted(self, error: BondsimError, graph: BondGraph) -> ParseError:
        """`error` from the graph or its derivation, with its line in the file."""
        message = getattr(error, "message", None) or str(error)
        line = getattr(error, "line", None)
        column = getattr(error, "column", None)
        if line is not None:
            return ParseError(message, line=line + self.offset, column=column,
                              source=self.source)
        output = re.match(r"output:(\w+):", message)
        if output:
            return self.error(message, ("outputs",), output[1])
        for kind, name in _LABEL.findall(message):
            element = graph.elements.get(name)
            if element is not None and element.kind == kind and element.line is not None:
                return ParseError(message, line=element.line + self.offset, source=self.source)
        bond = _BOND_MESSAGE.search(message)
        if bond and int(bond[1]) <= len(self.bond_lines) and self.bond_lines[int(bond[1]) - 1]:
            return ParseError(message, line=self.bond_lines[int(bond[1]) - 1],
                              source=self.source)
        return ParseError(message, source=self.source)

    # -- values ---------------------------------------------------------------------------
    def check_table(self, data: dict, path: tuple, allowed: tuple[str, ...], what: str) -> None:
        for key in data:
            if key not in allowed:
                raise self.error(f"unknown key {key!r} in {what}; expected one of "
                                 f"{', '.join(allowed)}", path, key)

    def quantity(self, table: str, key: str, value: Any, kinds: tuple[type, ...],
                 expected: str, units: dict[str, str]) -> Any:
        """A value, or the ``value`` of ``{ value = ..., unit = "..." }`` (unit kept)."""
        if isinstance(value, dict):
            for sub in value:
                if sub not in _QUANTITY_KEYS:
                    raise self.error(f"[{table}] {key}: unknown key {sub!r}; expected "
                                     "{ value = ..., unit = \"...\" }", (table,), key)
            if "unit" in value:
                units[key] = self.unit(table, key, value["unit"])
            if "value" not in value:
                raise self.error(f"[{table}] {key}: missing 'value'; expected {expected}",
                                 (table,), key)
            value = value["value"]
        if isinstance(value, bool) or not isinstance(value, kinds):
            raise self.error(f"[{table}] {key} = {value!r}: expected {expected}", (table,), key)
        return value

    def unit(self, table: str, key: str, unit: Any) -> str:
        if not isinstance(unit, str) or not unit.strip():
            raise self.error(f"[{table}] {key}: a unit is a text such as \"N/m\", got {unit!r}",
                             (table,), key)
        try:
            import pint
        except ImportError:  # units stay text; pint only checks them when it is installed
            return unit
        try:
            pint.UnitRegistry().parse_units(unit)
        except Exception as error:  # pint raises several kinds for a bad unit
            raise self.error(f"[{table}] {key}: unknown unit {unit!r} ({error})",
                             (table,), key) from None
        return unit

    # -- the model --------------------------------------------------------------------------
    def read(self, validate: bool) -> Model:
        try:
            data = tomllib.loads(self.text)
        except tomllib.TOMLDecodeError as error:
            raise _decode_error(error, self.source) from None
        self.check_table(data, (), _TOP_KEYS, "the model file")
        version = data.get("format", FORMAT_VERSION)
        if version != FORMAT_VERSION:
            raise self.error(f"format = {version!r}: this bondsim reads format "
                             f"{FORMAT_VERSION}", (), "format")
        for key in ("name", "description"):
            if key in data and not isinstance(data[key], str):
                raise self.error(f"{key} must be a text", (), key)
        for key in _TABLES:
            if key in data and not isinstance(data[key], dict):
                raise self.error(f"{key} must be a table: [{key}]", (), key)
        name = data.get("name") or (Path(self.source).stem if self.source else None)
        graph, text = self.graph(data, name)
        units: dict[str, str] = {}
        model = Model(graph, name=data.get("name"), description=data.get("description", ""),
                      text=text, source=self.source, units=units)
        model.parameters = {
            key: self.quantity("parameters", key, value, (*_NUMBER, str),
                               "a number or an expression text", units)
            for key, value in data.get("parameters", {}).items()
        }
        model.initial = {
            key: self.quantity("initial", key, value, _NUMBER, "a number", units)
            for key, value in data.get("initial", {}).items()
        }
        model.inputs = {
            key: self.quantity("inputs", key, value, (*_NUMBER, str),
                               "a number or a signal text such as \"step(1, t0=1)\"", units)
            for key, value in data.get("inputs", {}).items()
        }
        model.outputs = {
            key: self.quantity("outputs", key, value, (str,),
                               "an expression text such as \"e(k)\"", units)
            for key, value in data.get("outputs", {}).items()
        }
        for key, unit in data.get("units", {}).items():
            units[key] = self.unit("units", key, unit)
        model.simulation = self.simulation(data.get("simulation", {}))
        for key, value in model.inputs.items():
            if isinstance(value, str):
                self.signal(key, value)
        for key, value in (*model.parameters.items(), *model.outputs.items()):
            if isinstance(value, str):
                self.expression("parameters" if key in model.parameters else "outputs", key,
                                value)
        if validate:
            self.validate(model)
        return model

    def graph(self, data: dict, name: str | None) -> tuple[BondGraph, str | None]:
        has_text = "bondgraph" in data
        has_tables = "elements" in data or "bonds" in data
        if has_text == has_tables:
            raise self.error("expected the bond graph either as text (bondgraph = \"\"\"...\"\"\") "
                             "or as tables ([[elements]] and [[bonds]]), " +
                             ("not both" if has_text else "found neither"))
        if has_text:
            text = data["bondgraph"]
            if not isinstance(text, str):
                raise self.error("bondgraph must be a text in the bond-list syntax", (),
                                 "bondgraph")
            if "extra_inputs" in data:
                raise self.error("extra_inputs belongs to the tables form; in the text write "
                                 "'input NAME'", (), "extra_inputs")
            return self.text_graph(text, name), text
        return self.table_graph(data, name), None

    def text_graph(self, text: str, name: str | None) -> BondGraph:
        from ..bondgraph.text import parse_bond_graph

        line, column = self.locator.at((), "bondgraph")
        start = self.locator.lines[line - 1][column - 1:] if line else ""
        # TOML drops a newline right after the opening quotes: text line 1 is the next line
        self.offset = line if start in ('"""', "'''") else (line or 1) - 1
        graph = BondGraph(name=name)
        try:
            parse_bond_graph(text, graph)
        except ParseError as error:
            raise ParseError(error.message, line=(error.line or 1) + self.offset,
                             column=error.column, source=self.source) from None
        except ModelError as error:
            raise self.shifted(error, graph) from None
        graph.source = self.source
        number = 0
        for index, raw in enumerate(text.splitlines(), start=1):
            bond = _BOND_LINE.search(raw.split("#", 1)[0])
            if bond is None:
                continue
            ends = [graph.elements.get(end.split(":")[-1].split(".")[0]) for end in bond.groups()]
            if not any(isinstance(end, Sensor) for end in ends):
                number += 1
                self.bond_lines.append(index + self.offset)
        return graph

    def table_graph(self, data: dict, name: str | None) -> BondGraph:
        graph = BondGraph(name=name)
        elements, bonds = data.get("elements", []), data.get("bonds", [])
        for key, value in (("elements", elements), ("bonds", bonds)):
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                raise self.error(f"{key} must be an array of tables: [[{key}]]", (), key)
        for index, entry in enumerate(elements):
            path = ("elements", index)
            for key in ("kind", "name"):
                if not isinstance(entry.get(key), str):
                    raise self.error(f"[[elements]] number {index + 1}: expected {key} = "
                                     "\"...\"", path, key)
            kind, element_name = entry["kind"], entry["name"]
            if kind not in KINDS:
                raise self.error(f"unknown element kind {kind!r}; known kinds: "
                                 f"{', '.join(KINDS)}", path, "kind")
            try:
                element = (KINDS[kind](element_name, at=entry.get("at"))
                           if issubclass(KINDS[kind], Sensor) else KINDS[kind](element_name))
                for key, value in entry.items():
                    if key in ("kind", "name", "at"):
                        continue
                    if isinstance(value, bool) or not isinstance(value, (*_NUMBER, str)):
                        raise self.error(f"{kind}:{element_name}: {key} = {value!r}: expected "
                                         "a number or an expression text", path, key)
                    if isinstance(value, str) and key not in ("causality", "prefer"):
                        self.expression(path, key, value)
                    element.set(key, value)
                graph.add(element)
            except ModelError as error:
                if isinstance(error, ParseError) and error.line is not None:
                    raise
                raise self.error(str(error), path) from None
            element.line = self.locator.at(path)[0]
        for index, entry in enumerate(bonds):
            path = ("bonds", index)
            self.bond_lines.append(self.locator.at(path)[0])
            self.check_table(entry, path, ("from", "to", "stroke", "prefer"), "[[bonds]]")
            ends = []
            for key in ("from", "to"):
                end = entry.get(key)
                if not isinstance(end, str) or not re.fullmatch(r"\w+(\.[12])?", end):
                    raise self.error(f"[[bonds]] number {index + 1}: expected {key} = "
                                     "\"NAME\" or \"NAME.1\"/\"NAME.2\" (a two-port's port), "
                                     f"got {end!r}", path, key)
                element_name, _, port = end.partition(".")
                ends.append((element_name, int(port)) if port else element_name)
            try:
                graph.connect(*ends, causality=entry.get("stroke"), prefer=entry.get("prefer"))
            except ModelError as error:
                raise self.error(str(error), path) from None
        extra = data.get("extra_inputs", [])
        if not isinstance(extra, list) or not all(isinstance(x, str) for x in extra):
            raise self.error("extra_inputs must be a list of names", (), "extra_inputs")
        graph.inputs.extend(extra)
        graph.source = self.source
        return graph

    def simulation(self, settings: dict) -> dict:
        self.check_table(settings, ("simulation",), tuple(SIMULATION_KEYS), "[simulation]")
        for key, value in settings.items():
            if key == "method":
                from ..simulate.run import METHODS

                if value not in METHODS:
                    raise self.error(f"[simulation] method = {value!r}: expected one of "
                                     f"{', '.join(METHODS)}", ("simulation",), key)
            elif key == "points":
                if isinstance(value, bool) or not isinstance(value, int) or value < 2:
                    raise self.error(f"[simulation] points = {value!r}: expected an integer "
                                     ">= 2", ("simulation",), key)
            elif isinstance(value, bool) or not isinstance(value, _NUMBER):
                raise self.error(f"[simulation] {key} = {value!r}: expected a number",
                                 ("simulation",), key)
            elif key in ("rtol", "atol", "max_step") and not value > 0:
                raise self.error(f"[simulation] {key} = {value!r}: expected a positive number",
                                 ("simulation",), key)
        if settings.get("t_end", 1.0) <= settings.get("t_start", 0.0):
            raise self.error("[simulation] t_end must be later than t_start", ("simulation",),
                             "t_end")
        return dict(settings)

    def signal(self, key: str, text: str) -> None:
        from ..simulate.signals import parse_signal

        try:
            parse_signal(text)
        except ModelError as error:
            line, column = self.locator.at(("inputs",), key)
            message = getattr(error, "message", str(error))
            if isinstance(error, ParseError) and error.column and column is not None:
                column += error.column  # past the opening quote
            raise ParseError(f"[inputs] {key} = {text!r}: {message}", line=line, column=column,
                             source=self.source) from None

    def expression(self, table: str | tuple, key: str, text: str) -> None:
        from ..bondgraph.text import _ANY_REFERENCE
        from ..core.expressions import parse_expression

        path = (table,) if isinstance(table, str) else table
        try:
            parse_expression(text, references=_ANY_REFERENCE)
        except ParseError as error:
            line, column = self.locator.at(path, key)
            if error.column and column is not None and self.locator.at(path, key) != \
                    self.locator.at(path):
                column += error.column
            raise ParseError(f"{key} = {text!r}: {error.message}", line=line, column=column,
                             source=self.source) from None

    def validate(self, model: Model) -> None:
        """Derive the model once; check that every name the tables use exists."""
        graph = model.graph
        try:
            graph.assign_causality()
            system = graph.state_equations(outputs=model.outputs or None)
        except BondsimError as error:
            raise self.shifted(error, graph) from None
        names = {s.name for s in system.params}
        for key in model.parameters:
            if key not in names:
                raise self.error(f"[parameters] {key}: the model has no parameter {key!r}; "
                                 f"its parameters are {', '.join(sorted(names)) or 'none'}",
                                 ("parameters",), key)
        states = [s.name for s in system.states]
        dependent = {s.name for s in system.dependent}
        for key in model.initial:
            if key in dependent:
                raise self.error(f"[initial] {key}: that storage is in derivative causality; "
                                 "its value follows from the other states", ("initial",), key)
            if key not in states:
                raise self.error(f"[initial] {key}: no state {key!r}; the states are "
                                 f"{', '.join(states) or 'none'}", ("initial",), key)
        inputs = [s.name for s in system.inputs]
        for key in model.inputs:
            if key not in inputs:
                raise self.error(f"[inputs] {key}: no input {key!r}; the inputs are "
                                 f"{', '.join(inputs) or 'none'}", ("inputs",), key)
        known = names | set(states) | dependent | set(inputs) | {"t"}
        known |= {s.name for s in system.outputs}
        for key in model.units:
            if key not in known:
                line = self.locator.at(("units",), key)
                table = "units" if line != (None, None) else next(
                    t for t in ("parameters", "initial", "inputs", "outputs")
                    if self.locator.at((t,), key) != (None, None))
                raise self.error(f"[{table}] {key}: a unit for a name the model does not have",
                                 (table,), key)


def _decode_error(error: tomllib.TOMLDecodeError, source: str | None) -> ParseError:
    message = str(error)
    at = _AT.search(message)
    line = column = None
    if at:
        message = message[: at.start()]
        if at[1]:
            line, column = int(at[1]), int(at[2])
    return ParseError(f"not valid TOML: {message}; see docs/model-format.md", line=line,
                      column=column, source=source)


def loads(text: str, source: str | None = None, validate: bool = True) -> Model:
    """Read a model from TOML text.

    Parameters
    ----------
    text : str
    source : str, optional
        The file name, for messages.
    validate : bool, optional
        Derive the model once and check every name (default); errors then name the line.

    Returns
    -------
    Model

    Raises
    ------
    ParseError
        With the file, line and column and what was expected.

    Examples
    --------
    >>> model = loads('''
    ... bondgraph = 'Se:F -> 1:v'
    ... [parameters]
    ... m = { value = 2.0, unit = "kg" }
    ... [inputs]
    ... F = "step(1)"
    ... ''', validate=False)
    >>> model.parameters, model.units, model.inputs
    ({'m': 2.0}, {'m': 'kg'}, {'F': 'step(1)'})
    >>> loads('name = "broken"\\nbondgraph = \"\"\"\\nSe:F -> 1:v\\n1:v => I:m\\n\"\"\"',
    ...       source="broken.toml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ParseError: broken.toml, line 4, column 5: expected 'key = expression', ...
    """
    return _Reader(text, source).read(validate)


def load(path: str | PathLike, validate: bool = True) -> Model:
    """Read a model file: TOML (``.toml``) or, for any other name, bond-list text.

    Parameters
    ----------
    path : str or path-like
    validate : bool, optional
        Derive the model once and check every name the file uses (default).

    Returns
    -------
    Model

    Raises
    ------
    ParseError
        Naming the file, line and column, and what was expected.
    OSError
        When the file cannot be read.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rc.bg"
    >>> _ = path.write_text("Se:E -> 1:a\\n1:a -> R:R\\n1:a -> C:C\\n")
    >>> load(path).system().states
    [q_C]
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    if path.suffix.lower() == ".toml":
        return loads(text, source=str(path), validate=validate)
    reader = _Reader("", str(path))
    graph = reader.text_graph(text, path.stem)
    model = Model(graph, name=path.stem, text=text, source=str(path))
    if validate:
        reader.validate(model)
    return model

"""What the editor's server does with a model: the document the page edits, and the work on it.

The page holds a *document*, a JSON object (see docs/editor.md)::

    {"name": "msd",
     "elements": [{"name": "m", "kind": "I", "values": "inertia = 2", "x": 120, "y": 80}],
     "bonds": [{"tail": "v", "head": "m"}],
     "extra": "output x = q(k)",
     "parameters": {"m": 1.0}, "initial": {}, "inputs": {"F": "step(1)"},
     "outputs": {}, "units": {"m": "kg"}, "simulation": {"t_end": 10}}

Every request carries the whole document, so the server keeps no state between requests and
two tabs editing two models never share anything. A document becomes bond-list text and a
model file's tables (`document_model`), read by `bondsim.io.loads`: the same parser, the same
checks and the same error messages as a file.

A model file that is not a bond graph (an equation model, a component model) opens as a
*text document*, edited as its file text and read by the same `bondsim.io.loads`::

    {"name": "two_link_arm", "kind": "equations", "text": "format = 1\n...",
     "note": "... not a bond graph ..."}
"""

from __future__ import annotations

import math
import re
from typing import Any

from .. import config
from ..core.errors import BondsimError, ModelError
from ..io import Model, expression_mathml, graph_text, loads, to_latex, to_mathml
from ..io.bond_list import value_text
from ..io.writing import toml_value
from .grouping import flat_end, hierarchy, submodel_ports

__all__ = ["document_text", "toml_text", "document_model", "model_document", "causality",
           "analyse",
           "linearize", "simulate",
           "save_text", "bond_list_text", "svg_text", "load_text", "fault"]

_NAME = re.compile(r"^[A-Za-z_]\w*$")
_KIND = re.compile(r"^[A-Za-z0-9_]+$")
_TABLES = ("parameters", "initial", "inputs", "outputs", "units", "simulation")
_ARROWS = {None: "->", "head": "->|", "tail": "|->"}
_LINK_LINE = re.compile(r"([A-Za-z_]\w*)\s*~>\s*([A-Za-z_]\w*)")
_MODULATED = ("MSe", "MSf", "MTF", "MGY", "R")
_TEXT_KINDS = ("equations", "components")
_TEXT_NOTE = ("This model is {kind}, not a bond graph: there is nothing to draw. It is edited "
              "as its file text; the equations, linearization and simulation work as for a "
              "bond graph.")


def _is_text(document: Any) -> bool:
    """A text document: a model file that is not a bond graph, edited as its text."""
    return isinstance(document, dict) and document.get("kind") in _TEXT_KINDS


def _file_text(document: dict) -> str:
    text = document.get("text")
    if not isinstance(text, str):
        raise _request_error("document.text must be a text (the model file)")
    return text


def _text_document(model: Model, text: str) -> dict:
    words = {"equations": "an equation model", "components": "a component model"}
    return {"name": model.name or "model", "kind": model.kind, "text": text,
            "note": _TEXT_NOTE.format(kind=words.get(model.kind, model.kind)),
            "simulation": dict(model.simulation)}  # shown; the text is what is run


def _is_sensor(element: Any) -> bool:
    from ..bondgraph.elements import Sensor

    return isinstance(element, Sensor)


def _is_block(element: Any) -> bool:
    return bool(getattr(element, "is_block", False))


def _is_signal(bond: dict, graph: Any) -> bool:
    """A signal link, or the attachment of a sensor: no power bond, no stroke."""
    return bool(bond.get("link")) or any(_is_sensor(graph.elements.get(bond.get(end)))
                                         for end in ("tail", "head"))


def _request_error(message: str) -> ModelError:
    return ModelError(message)


def _text(value: Any, what: str, *, name: bool = False) -> str:
    if not isinstance(value, str):
        raise _request_error(f"{what} must be a text, got {type(value).__name__}")
    if "\n" in value or "#" in value:
        raise _request_error(f"{what} must be one line without '#', got {value!r}")
    if len(value) > config.MAX_EXPRESSION_LENGTH:
        raise _request_error(f"{what} is longer than {config.MAX_EXPRESSION_LENGTH} "
                             "characters (bondsim.config.MAX_EXPRESSION_LENGTH)")
    if name and not _NAME.match(value):
        raise _request_error(f"{what} {value!r} is not a name (letters, digits and _, not "
                             "starting with a digit)")
    return value.strip()


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _request_error(f"{what} must be a finite number, got {value!r}")
    return float(value)


def document_text(document: dict) -> str:
    """The bond-list text of a document's graph.

    Parameters
    ----------
    document : dict
        The page's document (see the module docstring).

    Returns
    -------
    str

    Raises
    ------
    ModelError
        For a malformed document: a missing or mistyped field, a bad name.

    Examples
    --------
    >>> print(document_text({"elements": [{"name": "F", "kind": "Se"},
    ...     {"name": "v", "kind": "1"}, {"name": "k", "kind": "C", "values": "compliance = 2"}],
    ...     "bonds": [{"tail": "F", "head": "v"}, {"tail": "v", "head": "k"}]}))
    Se:F
    1:v
    C:k  compliance = 2
    F -> v
    v -> k
    """
    if not isinstance(document, dict):
        raise _request_error("the document must be a JSON object")
    elements = document.get("elements", [])
    bonds = document.get("bonds", [])
    if not isinstance(elements, list) or not isinstance(bonds, list):
        raise _request_error("document.elements and document.bonds must be lists")
    lines = []
    names = set()
    submodels = document.get("submodels") or ""
    if not isinstance(submodels, str):
        raise _request_error("document.submodels must be a text")
    if "'''" in submodels:
        raise _request_error("document.submodels cannot hold '''")
    lines.extend(line for line in submodels.splitlines() if line.strip())
    models = submodel_ports(submodels)
    instances = {}
    for i, element in enumerate(elements):
        if not isinstance(element, dict):
            raise _request_error(f"document.elements[{i}] must be an object")
        name = _text(element.get("name"), f"elements[{i}].name", name=True)
        kind = _text(element.get("kind"), f"element {name}: kind")
        if not _KIND.match(kind):
            raise _request_error(f"element {name}: kind {kind!r} is not a kind")
        if name in names:
            raise _request_error(f"two elements are named {name!r}; names must be unique")
        names.add(name)
        if kind == "input":  # a declared input, drawn so that links can start at it
            lines.append(f"input {name}")
            continue
        if kind in models:
            instances[name] = kind
        values = _text(element.get("values", ""), f"element {name}: values")
        size = element.get("size")
        label = f"{kind}:{name}" + (f"[{int(size)}]" if isinstance(size, int)
                                    and not isinstance(size, bool) and size > 0 else "")
        lines.append(label + (f"  {values}" if values else ""))
    links = []
    for i, bond in enumerate(bonds):
        if not isinstance(bond, dict):
            raise _request_error(f"document.bonds[{i}] must be an object")
        if bond.get("link"):  # a signal link; its tail may be a declared input
            ends = [_text(bond.get(end), f"bonds[{i}].{end}", name=True)
                    for end in ("tail", "head")]
            if ends[1] not in names:
                raise _request_error(f"signal link {i + 1}: no element {ends[1]!r} at its "
                                     "head")
            links.append(f"{ends[0]} ~> {ends[1]}")
            continue
        ends = []
        for end in ("tail", "head"):
            name = _text(bond.get(end), f"bonds[{i}].{end}", name=True)
            if name not in names:
                raise _request_error(f"bond {i + 1}: no element {name!r} at its {end}")
            port = bond.get(f"{end}_port")
            if name in instances:  # a port of a submodel's instance, by its name
                model = instances[name]
                if port not in models[model]:
                    raise _request_error(f"bond {i + 1}: {end}_port must be a port of "
                                         f"{model} ({', '.join(models[model])}), got "
                                         f"{port!r}")
                name = f"{model}:{name}.{port}"
            elif port is not None:
                if isinstance(port, bool) or not isinstance(port, int) or port < 1:
                    raise _request_error(f"bond {i + 1}: {end}_port must be a port number")
                name = f"{name}.{port}"
            ends.append(name)
        causality = bond.get("causality")
        if causality not in _ARROWS:
            raise _request_error(f"bond {i + 1}: causality must be 'head', 'tail' or null")
        lines.append(f"{ends[0]} {_ARROWS[causality]} {ends[1]}")
    extra = document.get("extra", "")
    if not isinstance(extra, str):
        raise _request_error("document.extra must be a text")
    lines.extend(line for line in extra.splitlines() if line.strip())
    lines.extend(links)  # after the extra lines, which declare the inputs a link may read
    return "\n".join(lines)


def _table_lines(document: dict) -> list[str]:
    lines = []
    for table in _TABLES:
        values = document.get(table) or {}
        if not isinstance(values, dict):
            raise _request_error(f"document.{table} must be an object")
        if not values:
            continue
        lines.append(f"\n[{table}]")
        for key, value in values.items():
            _text(key, f"[{table}] key", name=True)
            if isinstance(value, str):
                _text(value, f"[{table}] {key}")
            elif table not in ("simulation", "units"):
                _number(value, f"[{table}] {key}")
            lines.append(f"{key} = {toml_value(value)}")
    return lines


def _layout_lines(document: dict) -> list[str]:
    rows = []
    for element in document.get("elements", []):
        x, y = element.get("x"), element.get("y")
        if x is None or y is None:
            continue
        rows.append(f"# at {element['name']} {_number(x, 'x'):.1f} {_number(y, 'y'):.1f}")
    return ["\n# bondsim edit: element positions (read back by the editor)", *rows] if rows else []


def document_model(document: dict, validate: bool = False) -> Model:
    """The `bondsim.io.Model` a document describes, read as a model file is read.

    Parameters
    ----------
    document : dict
    validate : bool
        Also derive the model and check the tables' names (`bondsim.io.loads`).

    Returns
    -------
    Model

    Raises
    ------
    ModelError
        For a malformed document or a model the reader refuses (a `ParseError` names the
        line of the generated text).

    Examples
    --------
    >>> model = document_model({"elements": [{"name": "E", "kind": "Se"},
    ...     {"name": "a", "kind": "1"}, {"name": "R", "kind": "R"}],
    ...     "bonds": [{"tail": "E", "head": "a"}, {"tail": "a", "head": "R"}],
    ...     "parameters": {"R": 2.0}})
    >>> model.graph, model.parameters
    (<BondGraph model with 3 elements, 2 bonds>, {'R': 2.0})
    """
    if _is_text(document):  # a model that is not a bond graph: its file text as it is
        return loads(_file_text(document), validate=validate)
    return loads(toml_text(document), validate=validate)


def toml_text(document: dict) -> str:
    """The model file of a document, with the element positions as comment lines.

    Parameters
    ----------
    document : dict

    Returns
    -------
    str

    Raises
    ------
    ModelError
        For a malformed document.

    Examples
    --------
    >>> print(toml_text({"name": "r", "elements": [{"name": "R", "kind": "R", "x": 1,
    ...                                               "y": 2}], "bonds": []}))
    format = 1
    name = "r"
    bondgraph = '''
    R:R
    '''
    <BLANKLINE>
    # bondsim edit: element positions (read back by the editor)
    # at R 1.0 2.0
    <BLANKLINE>
    """
    text = document_text(document)
    if "'''" in text:
        raise _request_error("the graph text cannot hold '''")
    name = document.get("name") or "model"
    _text(name, "document.name")
    lines = ["format = 1", f"name = {toml_value(name)}"]
    reactions = document.get("reactions")
    if isinstance(reactions, dict) and document.get("reactions_text") == text:
        # a reaction network, unchanged since it was read: its table keeps the mass-action
        # form of the rates (the expanded text would write exp(log(...)), undefined at 0)
        lines.append("\n[reactions]")
        for key, value in reactions.items():
            _text(key, "[reactions] key", name=True)
            lines.append(f"{key} = {toml_value(value)}")
    else:
        lines.append(f"bondgraph = '''\n{text}\n'''")
    lines += _table_lines(document)
    lines += _layout_lines(document)
    return "\n".join(lines) + "\n"


_AT = re.compile(r"^#\s*at\s+(\w+)\s+(-?[\d.]+)\s+(-?[\d.]+)\s*$", re.MULTILINE)


def model_document(model: Model, text: str = "") -> dict:
    """The document of a bond-graph model, positions from the file's ``# at`` lines or the
    drawing module's layout.

    Parameters
    ----------
    model : Model
    text : str
        The model file's text, for the positions a saved document holds.

    Returns
    -------
    dict

        A model that is not a bond graph gives a text document: ``kind``, ``text`` (the
        file text) and ``note`` (why there is no drawing).

    Examples
    --------
    >>> doc = model_document(loads('bondgraph = "Se:E -> 1:a"', validate=False))
    >>> [(e["kind"], e["name"]) for e in doc["elements"]], doc["bonds"][0]["head"]
    ([('Se', 'E'), ('1', 'a')], 'a')
    >>> text = '[equations]\\nlines = "der(x) = -x"\\nstates = ["x"]'
    >>> model_document(loads(text, validate=False), text)["kind"]
    'equations'
    """
    from ..viz.drawing import layout

    if model.kind != "graph":
        return _text_document(model, text)
    graph = model.graph
    saved = {m.group(1): (float(m.group(2)), float(m.group(3))) for m in _AT.finditer(text)}
    centres = layout(graph, "layered") if set(graph.elements) - set(saved) else {}
    elements = []
    for name, element in graph.elements.items():
        pairs = [f"{key} = {value_text(value)}" for key, value in element.given_values().items()]
        pairs.extend(f"{word} = {getattr(element, word)}" for word in ("causality", "prefer")
                     if getattr(element, word) is not None)
        label = element.label
        kind = label.split(":", 1)[0]
        size = re.search(r"\[(\d+)\]$", label)
        x, y = saved.get(name, centres.get(name, (0.0, 0.0)))
        item = {"name": name, "kind": kind, "values": ", ".join(pairs),
                "x": round(x, 1), "y": round(y, 1)}
        if size:
            item["size"] = int(size.group(1))
        elements.append(item)
    bonds = [{"tail": b.tail, "head": b.head, "tail_port": b.tail_port,
              "head_port": b.head_port, "causality": b.causality} for b in graph.bonds]
    sensors = [e for e in graph.elements.values() if _is_sensor(e) and e.at is not None]
    bonds += [{"tail": e.at, "head": e.name, "tail_port": None, "head_port": None,
               "causality": None, "signal": True} for e in sensors]
    full = graph_text(graph).splitlines()
    skip = len(graph.elements) + len(graph.bonds) + len(sensors) + int(graph.pseudo)
    rest = full[skip:]
    links = [_LINK_LINE.fullmatch(line.strip()) for line in rest]
    # a declared input that a link reads is drawn as an element the link starts at
    heads = {m[1]: m[2] for m in reversed(links) if m and m[1] not in graph.elements}
    drawn = [re.fullmatch(r"input\s+([A-Za-z_]\w*)", line.strip()) for line in rest]
    for match in drawn:
        if match and match[1] in heads:
            x, y = saved.get(match[1], centres.get(heads[match[1]], (100.0, 100.0)))
            if match[1] not in saved:
                x, y = x - 90.0, y - 50.0
            elements.append({"name": match[1], "kind": "input", "values": "",
                             "x": round(x, 1), "y": round(y, 1)})
    extra = "\n".join(line for line, link, match in zip(rest, links, drawn, strict=True)
                      if not link and not (match and match[1] in heads))
    bonds += [{"tail": m[1], "head": m[2], "link": True} for m in links if m]
    for item, element in zip(elements, graph.elements.values(), strict=False):
        # a modulated element whose value is a block's output: drawn as a link from the block
        source = element.value if element.key is not None else None
        if (element.kind in _MODULATED and isinstance(source, str)
                and _is_block(graph.elements.get(source.strip()))
                and item["values"] == f"{element.key} = {value_text(source)}"):
            item["values"] = ""
            bonds.append({"tail": source.strip(), "head": item["name"], "link": True})
    if graph.pseudo:
        extra = "pseudo = true\n" + extra
    document = {"name": model.name or "model", "elements": elements, "bonds": bonds,
                "extra": extra}
    params = {}
    if getattr(graph, "reactions", None):
        document["reactions"] = graph.reaction_table()
        document["reactions_text"] = document_text(document)
        params = {k: v for k, v in graph.params.items() if v is not None}
    return document | {
            "parameters": params | dict(model.parameters),
            "initial": dict(model.initial), "inputs": dict(model.inputs),
            "outputs": dict(model.outputs), "units": dict(model.units),
            "simulation": dict(model.simulation)}


def load_text(text: str, form: str = "toml") -> dict:
    """Read a model file (``form="toml"``) or bond-list text (``"bonds"``) into a document.

    Parameters
    ----------
    text : str
    form : {"toml", "bonds"}

    Returns
    -------
    dict

    Raises
    ------
    ModelError
        For text the reader refuses (`ParseError` with the line), or an unknown form.

    Examples
    --------
    >>> load_text("Se:F -> 1:v\\n1:v -> I:m", "bonds")["bonds"][1]["head"]
    'm'
    """
    if not isinstance(text, str):
        raise _request_error("text must be a text")
    if form == "bonds":
        from ..bondgraph import BondGraph

        model, graph_source = Model(BondGraph.from_text(text)), text
    elif form == "toml":
        import tomllib

        model = loads(text, validate=False)
        try:
            graph_source = tomllib.loads(text).get("bondgraph")
        except tomllib.TOMLDecodeError:
            graph_source = None
    else:
        raise _request_error(f"form must be 'toml' or 'bonds', got {form!r}")
    document = model_document(model, text)
    if isinstance(graph_source, str) and model.kind == "graph":
        # a graph with submodels is drawn as its instances
        drawn = hierarchy(document, graph_source, model.graph.paths)
        if drawn is not None:
            saved = {m.group(1): (float(m.group(2)), float(m.group(3)))
                     for m in _AT.finditer(text)}
            for element in drawn["elements"]:
                if element["name"] in saved:
                    element["x"], element["y"] = saved[element["name"]]
            return drawn
    return document


def fault(error: BaseException, document: dict) -> str | None:
    """The element an error message names, if any: its ``KIND:name`` label, a quoted name,
    or the name as a word.

    Parameters
    ----------
    error : BaseException
    document : dict

    Returns
    -------
    str or None

    Examples
    --------
    >>> doc = {"elements": [{"name": "k", "kind": "C"}, {"name": "m", "kind": "I"}]}
    >>> fault(ModelError("element I:m has two bonds"), doc)
    'm'
    """
    message = str(error)
    names = [e.get("name") for e in document.get("elements", []) if isinstance(e, dict)]
    names = [n for n in names if isinstance(n, str)]
    # KIND:name, 'name', the name as a word, or a name inside an instance (name_R)
    for pattern in (r"\b\w+:{}\b", r"'{}'", r"\b{}\b", r"\b{}_\w"):
        hits = [(m.start(), n) for n in names
                for m in [re.search(pattern.format(re.escape(n)), message)] if m]
        if hits:
            return min(hits)[1]
    return None


def _error(error: BaseException, document: dict) -> dict:
    return {"message": str(error), "kind": type(error).__name__,
            "element": fault(error, document)}


def causality(document: dict) -> dict:
    """The causal strokes of a document, without deriving its equations: the fast part of
    what the page shows after each edit.

    Parameters
    ----------
    document : dict

    Returns
    -------
    dict
        ``ok``; ``strokes`` (bond index from 0 -> ``"head"`` or ``"tail"``; signal links
        and sensor attachments have none), ``derivative`` and ``loops`` (element names); or
        ``error`` with ``message``, ``kind`` and ``element``.

    Raises
    ------
    ModelError
        For a malformed document (the request is wrong, not the model).

    Examples
    --------
    >>> out = causality({"elements": [{"name": "F", "kind": "Se"}, {"name": "v", "kind": "1"},
    ...     {"name": "m", "kind": "I"}], "bonds": [{"tail": "F", "head": "v"},
    ...     {"tail": "v", "head": "m"}]})
    >>> out["ok"], out["strokes"], out["derivative"]
    (True, {'0': 'head', '1': 'head'}, [])
    """
    out, _ = _causality(document)
    return out


def _causality(document: dict) -> tuple[dict, Any]:
    out: dict[str, Any] = {"ok": False, "strokes": {}, "derivative": [], "loops": []}
    if _is_text(document):  # no bonds, no strokes: only whether the file reads
        text = _file_text(document)
        try:
            model = loads(text, validate=False)
        except BondsimError as error:
            out["error"] = _error(error, document)
            return out, None
        if model.kind == "graph":
            out["error"] = {"message": "this text is a bond graph: open it as a file to draw "
                                       "it", "kind": "ModelError", "element": None}
            return out, None
        out["ok"] = True
        return out, model
    text = toml_text(document)  # malformed requests raise here
    try:
        model = loads(text, validate=False)
        graph = model.graph
        report = graph.assign_causality()
        # the document's bonds in order, less the signals, are the graph's bonds
        owners = _bond_owners(document, graph)
        for b in graph.bonds:
            i = owners.get(b.number)
            if i is not None and b.number in report.strokes and str(i) not in out["strokes"]:
                out["strokes"][str(i)] = ("head" if report.strokes[b.number] == b.head
                                          else "tail")
        shown = {e.get("name") for e in document.get("elements", [])}

        def drawn(name: str) -> str:  # inside an instance: the instance
            name = name.split(".")[0]
            return name if name in shown else graph.paths.get(name, name).split(".")[0]

        out["derivative"] = sorted({drawn(n) for n in report.derivative_causality})
        out["loops"] = sorted({drawn(n) for loop in report.algebraic_loops for n in loop})
        out["ok"] = True
        return out, model
    except BondsimError as error:
        out["error"] = _error(error, document)
        return out, None


def _bond_owners(document: dict, graph: Any) -> dict[int, int]:
    """The document's bond (index from 0) each bond of the graph (number) was written as.

    The power bonds of the document, in order, are the graph's bonds, unless vector elements
    were expanded: then a component bond ``F_1 -> v_1`` belongs to the document's ``F -> v``.
    """
    bonds = document.get("bonds", [])
    power = [i for i, b in enumerate(bonds) if not _is_signal(b, graph)]
    if len(power) == len(graph.bonds) and not document.get("submodels"):
        return {b.number: power[b.number - 1] for b in graph.bonds}
    sized = {e["name"] for e in document.get("elements", []) if e.get("size")}

    def base(name: str) -> str:
        stem = re.sub(r"_\d+$", "", name)
        return stem if stem in sized else name

    index = {}
    for i in power:  # an instance's end is the element inside behind its port
        ends = tuple(flat_end(document, bonds[i][end], bonds[i].get(f"{end}_port"))
                     for end in ("tail", "head"))
        index.setdefault(ends, i)
    return {b.number: index[(base(b.tail), base(b.head))] for b in graph.bonds
            if (base(b.tail), base(b.head)) in index}


def analyse(document: dict) -> dict:
    """Causality and equations of a document: what the page shows after each edit.

    Parameters
    ----------
    document : dict

    Returns
    -------
    dict
        What `causality` gives, and ``states``, ``inputs``, ``outputs``, ``params`` (name
        -> value text or None), ``latex`` and ``mathml`` (the state equations); or ``ok`` False with
        ``error`` (``message``, ``kind`` and ``element``, the element at fault when the
        message names one).

    Raises
    ------
    ModelError
        For a malformed document (the request is wrong, not the model).

    Examples
    --------
    >>> out = analyse({"elements": [{"name": "F", "kind": "Se"}, {"name": "v", "kind": "1"},
    ...     {"name": "m", "kind": "I"}], "bonds": [{"tail": "F", "head": "v"},
    ...     {"tail": "v", "head": "m"}]})
    >>> out["ok"], out["strokes"], out["states"]
    (True, {'0': 'head', '1': 'head'}, ['p_m'])
    """
    out, model = _causality(document)
    if model is None:
        return out
    out["ok"] = False
    try:
        system = model.system()
        out.update(ok=True, states=[s.name for s in system.states],
                   inputs=[s.name for s in system.inputs],
                   outputs=[s.name for s in system.outputs],
                   params={s.name: (None if v is None else value_text(v))
                           for s, v in system.params.items()},
                   latex=to_latex(system, "aligned"), mathml=to_mathml(system))
    except BondsimError as error:
        out["error"] = _error(error, document)
    return out


def _matrix(m: Any) -> list[list[float]]:
    import numpy as np

    return np.asarray(m, dtype=float).tolist()


def linearize(document: dict) -> dict:
    """A, B, C, D and the poles of the document's model at its initial state and inputs.

    Parameters
    ----------
    document : dict

    Returns
    -------
    dict
        ``A``, ``B``, ``C``, ``D`` (lists of rows), ``poles`` (``[re, im]`` pairs),
        ``transfer`` (``"y/u"`` -> ``text``, ``latex`` and ``mathml`` of the transfer function in
        ``s``), the names ``states``, ``inputs``, ``outputs``.

    Raises
    ------
    ModelError
        For a malformed document or a model that cannot be linearized numerically (a
        parameter without a value).

    Examples
    --------
    >>> out = linearize({"elements": [{"name": "E", "kind": "Se"}, {"name": "a", "kind": "1"},
    ...     {"name": "R", "kind": "R"}, {"name": "C", "kind": "C"}],
    ...     "bonds": [{"tail": "E", "head": "a"}, {"tail": "a", "head": "R"},
    ...               {"tail": "a", "head": "C"}], "parameters": {"R": 2, "C": 0.5}})
    >>> out["A"], out["poles"]
    ([[-1.0]], [[-1.0, 0.0]])
    """
    import numpy as np

    model = document_model(document)
    system = model.system()
    missing = [s.name for s, v in system.params.items() if v is None]
    if missing:
        raise ModelError(f"parameters without a value: {', '.join(missing)}; give them in "
                         "the parameters panel to linearize")
    x0 = {k: v for k, v in model.si("initial").items()}
    u0 = {k: v for k, v in model.si("inputs").items() if not isinstance(v, str)}
    lin = system.linearize(x0=x0 or None, u0=u0 or None).numeric()
    poles = np.linalg.eigvals(np.asarray(lin.A, dtype=float)) if len(system.states) else []
    transfer = {}
    if lin.outputs and lin.inputs:
        import sympy

        from ..analysis import transfer_function

        G = transfer_function(lin)
        transfer = {f"{y.name}/{u.name}": {"text": sympy.sstr(G[i, j]),
                                            "latex": sympy.latex(G[i, j]),
                                            "mathml": expression_mathml(G[i, j])}
                    for i, y in enumerate(lin.outputs) for j, u in enumerate(lin.inputs)}
    return {"A": _matrix(lin.A), "B": _matrix(lin.B), "C": _matrix(lin.C), "D": _matrix(lin.D),
            "poles": [[float(p.real), float(p.imag)] for p in poles], "transfer": transfer,
            "states": [s.name for s in system.states], "inputs": [s.name for s in system.inputs],
            "outputs": [s.name for s in system.outputs]}


def simulate(document: dict, request: dict) -> dict:
    """Simulate the document's model.

    Parameters
    ----------
    document : dict
    request : dict
        Optional ``inputs`` (name -> signal text or number), ``x0`` (state -> number),
        ``t_end`` (number > 0), ``points`` (int), ``method`` (a `SolverOptions` method);
        each overrides the document's tables.

    Returns
    -------
    dict
        ``t`` and ``series`` (name -> list of values: states, inputs, outputs),
        ``energy_residual`` (the relative residual of the energy balance, or None when the
        model has no energy audit) and ``message``.

    Raises
    ------
    ModelError
        For a malformed request or a model that cannot be simulated.

    Examples
    --------
    >>> doc = {"elements": [{"name": "E", "kind": "Se"}, {"name": "a", "kind": "1"},
    ...     {"name": "R", "kind": "R"}, {"name": "C", "kind": "C"}],
    ...     "bonds": [{"tail": "E", "head": "a"}, {"tail": "a", "head": "R"},
    ...               {"tail": "a", "head": "C"}], "parameters": {"R": 1, "C": 1}}
    >>> out = simulate(doc, {"inputs": {"E": 1}, "t_end": 1})
    >>> round(out["series"]["q_C"][-1], 4)  # 1 - exp(-1)
    0.6321
    """

    if not isinstance(request, dict):
        raise _request_error("the simulation request must be a JSON object")
    unknown = set(request) - {"inputs", "x0", "t_end", "points", "method"}
    if unknown:
        raise _request_error(f"unknown simulation fields: {', '.join(sorted(unknown))}")
    document = dict(document)
    if _is_text(document):
        return _simulate_text(document, request)
    inputs = dict(document.get("inputs") or {}) | dict(request.get("inputs") or {})
    initial = dict(document.get("initial") or {}) | dict(request.get("x0") or {})
    settings = dict(document.get("simulation") or {})
    if "t_end" in request:
        settings["t_end"] = _number(request["t_end"], "t_end")
    if "points" in request:
        points = request["points"]
        if isinstance(points, bool) or not isinstance(points, int) or points < 2:
            raise _request_error("points must be an integer of at least 2")
        settings["points"] = points
    if request.get("method"):
        settings["method"] = _text(request["method"], "method")
    document.update(inputs=inputs, initial=initial, simulation=settings)
    model = document_model(document, validate=True)
    return _simulation(model.simulate())


def _simulate_text(document: dict, request: dict) -> dict:
    """Simulate a text document: the file's tables, the request's fields over them."""
    from dataclasses import replace

    model = document_model(document, validate=True)
    settings = dict(model.simulation)
    if "t_end" in request:
        settings["t_end"] = _number(request["t_end"], "t_end")
    if "points" in request:
        points = request["points"]
        if isinstance(points, bool) or not isinstance(points, int) or points < 2:
            raise _request_error("points must be an integer of at least 2")
        settings["points"] = points
    if request.get("method"):
        settings["method"] = _text(request["method"], "method")
    for table in ("inputs", "x0"):
        given = request.get(table) or {}
        if not isinstance(given, dict):
            raise _request_error(f"the simulation request's {table} must be an object")
        for key, value in given.items():
            _text(key, f"{table} name", name=True)
            if table == "x0":
                _number(value, f"x0 of {key}")
            elif not isinstance(value, (int, float)) or isinstance(value, bool):
                _text(value, f"input {key}")
    inputs = dict(model.inputs) | dict(request.get("inputs") or {})
    initial = dict(model.initial) | dict(request.get("x0") or {})
    model = replace(model, inputs=inputs, initial=initial, simulation=settings)
    return _simulation(model.simulate())


def _simulation(result: Any) -> dict:
    import numpy as np

    series = {}
    system = result.system
    for symbol in (*system.states, *system.inputs, *system.outputs):
        series[symbol.name] = np.asarray(result[symbol.name], dtype=float).tolist()
    try:
        residual = float(result.energy_balance().relative_residual)
    except BondsimError:
        residual = None
    return {"t": np.asarray(result.t, dtype=float).tolist(), "series": series,
            "energy_residual": residual, "message": result.message}


def save_text(document: dict) -> str:
    """The document as a model file (TOML), positions kept as ``# at`` comment lines.

    Parameters
    ----------
    document : dict

    Returns
    -------
    str

    Raises
    ------
    ModelError
        For a malformed document or one the reader refuses.

    Examples
    --------
    >>> text = save_text({"elements": [{"name": "R", "kind": "R", "x": 5, "y": 6}],
    ...                   "bonds": []})
    >>> load_text(text)["elements"][0]["x"]
    5.0
    """
    text = _file_text(document) if _is_text(document) else toml_text(document)
    loads(text, validate=False)  # refuse what would not read back
    return text


def _graph_only(document: dict, what: str) -> None:
    if _is_text(document):
        raise ModelError(f"{what} needs a bond graph; this model is {document['kind']}, "
                         "edited as its file text")


def bond_list_text(document: dict) -> str:
    """The document's graph as bond-list text.

    Parameters
    ----------
    document : dict

    Returns
    -------
    str

    Raises
    ------
    ModelError
        For a malformed document or one the reader refuses.

    Examples
    --------
    >>> bond_list_text({"elements": [{"name": "R", "kind": "R"}], "bonds": []})
    'R:R'
    """
    _graph_only(document, "the bond-list text")
    return graph_text(document_model(document).graph)


def svg_text(document: dict) -> str:
    """The drawing of the document's graph (`bondsim.viz.draw`) as SVG.

    Parameters
    ----------
    document : dict

    Returns
    -------
    str

    Raises
    ------
    ModelError
        For a malformed document or one the reader refuses.

    Examples
    --------
    >>> svg_text({"elements": [{"name": "E", "kind": "Se"}, {"name": "R", "kind": "R"}],
    ...           "bonds": [{"tail": "E", "head": "R"}]})[:4]
    '<svg'
    """
    import warnings

    from ..viz.drawing import draw

    _graph_only(document, "a drawing")

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return draw(document_model(document).graph, engine="layered").svg()

"""Every public function and class documents itself in numpydoc form.

Walks the public API the way python-control's ``tests/docstrings_test.py`` does: every name in
``__all__`` of ``bondsim`` and of each of its modules and subpackages. A function, a class and
each public method of a class defined in bondsim must have

- a summary (the docstring's first paragraph, not a section heading);
- a ``Parameters`` section when it takes arguments other than ``self``/``cls``, naming every
  one of them (``*args``/``**kwargs`` may be written with or without their stars, and
  ``**kwargs`` may instead be documented by listing the keywords it takes; a class may
  document its constructor arguments in its own docstring or in ``__init__``'s, and a
  dataclass may list its fields under ``Attributes``);
- an ``Examples`` section holding at least one doctest (``>>>``).

Properties need a summary only, and a method without a docstring of its own that overrides a
documented one is checked where that one is defined. Each offender is reported once, under the
module that defines it, in one assertion that lists them all.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import pkgutil
import re
from collections.abc import Callable, Iterator
from types import ModuleType

import pytest

import bondsim
from bondsim.core.errors import MissingDependency

# Sections whose entries name arguments (numpydoc's "Other Parameters" included).
_ARGUMENT_SECTIONS = ("Parameters", "Other Parameters")
_HEADING = re.compile(r"^([A-Z][A-Za-z ]*)\n(-{3,})\s*$", re.M)


def public_modules() -> Iterator[ModuleType]:
    """``bondsim`` and every module under it that imports (optional front ends may be absent).

    A module that needs an optional package that is not installed is skipped; any other import
    failure is a defect and propagates.
    """
    yield bondsim
    for info in pkgutil.walk_packages(bondsim.__path__, "bondsim."):
        if info.name.rsplit(".", 1)[-1].startswith("_"):
            continue
        try:
            yield importlib.import_module(info.name)
        except MissingDependency:
            continue


def sections(doc: str) -> dict[str, str]:
    """Split a cleaned docstring into ``{"": summary and text, "Parameters": body, ...}``."""
    found: dict[str, str] = {}
    headings = list(_HEADING.finditer(doc))
    found[""] = doc[: headings[0].start()] if headings else doc
    for k, heading in enumerate(headings):
        end = headings[k + 1].start() if k + 1 < len(headings) else len(doc)
        if len(heading.group(2)) >= len(heading.group(1)):
            found[heading.group(1)] = doc[heading.end() : end]
    return found


def documented_names(body: str) -> set[str]:
    """Argument names listed in a Parameters-like section body (``a, b : float`` gives a, b)."""
    names: set[str] = set()
    for line in body.splitlines():
        if not line.strip() or line[0].isspace():
            continue
        for name in re.split(r"\s*:", line, maxsplit=1)[0].split(","):
            names.add(name.strip().lstrip("*"))
    return names


def arguments(func: Callable, *, drop_first: bool) -> list[str]:
    """The argument names of `func` a docstring must name (no ``self``, no private ones)."""
    try:
        signature = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    stars = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}
    names = [stars.get(p.kind, "") + p.name for p in signature.parameters.values()]
    if drop_first and names:
        names = names[1:]
    return [name for name in names if not name.lstrip("*").startswith("_")]


def constructor_arguments(cls: type) -> list[str]:
    """Arguments of calling `cls`, or none when its constructor is inherited from a builtin
    (or it is a `typing.Protocol`, which is not instantiated)."""
    if getattr(cls, "_is_protocol", False):
        return []
    own = [
        getattr(cls, special) for special in ("__init__", "__new__")
        if inspect.isfunction(getattr(cls, special, None))
    ]
    if not own:
        return []
    return arguments(cls, drop_first=False)


def problems(doc: str | None, args: list[str], *, extra_docs: tuple[str | None, ...] = (),
             attributes_count: bool = False, needs_example: bool = True) -> list[str]:
    """What a docstring lacks, as short phrases; empty when it is complete."""
    if not doc or not doc.strip():
        return ["no docstring"]
    found = sections(doc)
    missing = []
    summary = found[""].strip()
    if not summary:
        missing.append("no summary line")
    argument_sections = _ARGUMENT_SECTIONS + (("Attributes",) if attributes_count else ())
    documented: set[str] = set()
    has_section = False
    for text in (doc, *extra_docs):
        if not text:
            continue
        for title, body in sections(text).items():
            if title in argument_sections:
                has_section = True
                documented |= documented_names(body)
    if args and not has_section:
        missing.append("no Parameters section")
    elif args:
        plain = {name.lstrip("*") for name in args}
        # `**values` is documented by name, or by the keywords it takes listed one by one.
        undocumented = [
            name.lstrip("*") for name in args if name.lstrip("*") not in documented
            and not (name.startswith("**") and documented - plain)
        ]
        if undocumented:
            missing.append("Parameters lacks " + ", ".join(undocumented))
    if needs_example and ">>>" not in found.get("Examples", ""):
        missing.append("no Examples section with a doctest"
                       if "Examples" not in found else "Examples has no doctest")
    return missing


def _defined_in_bondsim(obj: object) -> bool:
    return (getattr(obj, "__module__", None) or "").split(".")[0] == "bondsim"


def public_objects() -> dict[str, object]:
    """``module.qualname`` -> object for every public function and class, each once."""
    seen: dict[int, str] = {}
    objects: dict[str, object] = {}
    for module in public_modules():
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name, None)
            if not (inspect.isfunction(inspect.unwrap(obj)) or inspect.isclass(obj)):
                continue
            if not _defined_in_bondsim(obj) or id(obj) in seen:
                continue
            key = f"{obj.__module__}.{obj.__qualname__}"
            seen[id(obj)] = key
            objects[key] = obj
    return objects


def _documented_in_a_base(cls: type, name: str) -> bool:
    return any(name in vars(base) and inspect.getdoc(vars(base)[name])
               for base in cls.__mro__[1:])


def _class_offences(key: str, cls: type) -> Iterator[tuple[str, list[str]]]:
    init = cls.__dict__.get("__init__")
    init_doc = init.__doc__ if inspect.isfunction(init) else None
    found = problems(inspect.getdoc(cls), constructor_arguments(cls), extra_docs=(init_doc,),
                     attributes_count=dataclasses.is_dataclass(cls))
    yield key, found
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        where = f"{key}.{name}"
        if isinstance(member, (property, functools.cached_property)):
            doc = inspect.getdoc(member)
            yield where, [] if doc and doc.strip() else ["no docstring"]
            continue
        drop_first = not isinstance(member, staticmethod)
        func = member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
        func = inspect.unwrap(func)
        if not inspect.isfunction(func):
            continue
        if not func.__doc__ and _documented_in_a_base(cls, name):
            continue  # an override reads its base's docstring, which is checked where it is
        yield where, problems(inspect.getdoc(func), arguments(func, drop_first=drop_first))


def offences() -> dict[str, list[str]]:
    """``module.qualname`` -> what its docstring lacks, for every incomplete public docstring."""
    report: dict[str, list[str]] = {}
    for key, obj in public_objects().items():
        if inspect.isclass(obj):
            found = dict(_class_offences(key, obj))
        else:
            found = {key: problems(inspect.getdoc(obj), arguments(inspect.unwrap(obj),
                                                                  drop_first=False))}
        report.update({where: what for where, what in found.items() if what})
    return report


def test_public_api_is_documented():
    report = offences()
    listing = "\n".join(f"{where}: {'; '.join(what)}" for where, what in sorted(report.items()))
    assert not report, f"{len(report)} public docstrings are incomplete:\n{listing}"


# --- the checker itself, on small hand-written cases ---------------------------------------------


def _complete(a, b=1, *args, **kwargs):
    """Add things.

    Parameters
    ----------
    a, b : int
        The numbers.
    *args
        More numbers.
    **kwargs : dict
        Ignored.

    Returns
    -------
    int

    Examples
    --------
    >>> _complete(1)
    1
    """
    return a


def _undocumented_argument(a, scale):
    """Scale a.

    Parameters
    ----------
    a : float
        The value.

    Examples
    --------
    >>> 1
    1
    """


def _no_sections(a):
    """Do a thing."""


@pytest.mark.parametrize(
    ("func", "expected"),
    [
        (_complete, []),
        (_undocumented_argument, ["Parameters lacks scale"]),
        (_no_sections, ["no Parameters section", "no Examples section with a doctest"]),
        (lambda: None, ["no docstring"]),
    ],
    ids=["complete", "undocumented-argument", "no-sections", "no-docstring"],
)
def test_checker_finds_what_is_missing(func, expected):
    assert problems(inspect.getdoc(func), arguments(func, drop_first=False)) == expected


def test_checker_reads_sections_and_names():
    doc = inspect.getdoc(_complete)
    assert set(sections(doc)) == {"", "Parameters", "Returns", "Examples"}
    assert documented_names(sections(doc)["Parameters"]) == {"a", "b", "args", "kwargs"}
    assert "Examples has no doctest" in problems("Do.\n\nExamples\n--------\nnone\n", [])


def test_checker_takes_constructor_arguments_from_the_class():
    class Plain(Exception):
        """An error without a constructor of its own."""

    @dataclasses.dataclass
    class Point:
        """A point.

        Attributes
        ----------
        x : float
            Abscissa.

        Examples
        --------
        >>> 1
        1
        """

        x: float
        y: float = 0.0

    class Mapping(dict):
        """A mapping that refuses changes."""

        def _refuse(self, *args):
            raise TypeError("read-only")

        clear = _refuse

    assert constructor_arguments(Plain) == []
    assert dict(_class_offences("Mapping", Mapping))["Mapping"] == [
        "no Examples section with a doctest"]
    assert "Mapping.clear" not in dict(_class_offences("Mapping", Mapping))
    assert constructor_arguments(Point) == ["x", "y"]
    keywords = "Make.\n\nParameters\n----------\nname : str\nc : float\n"
    assert problems(keywords, ["name", "**values"], needs_example=False) == []
    assert problems(keywords.replace("c : float\n", ""), ["name", "**values"],
                    needs_example=False) == ["Parameters lacks values"]
    assert problems(inspect.getdoc(Point), ["x", "y"], attributes_count=True) == [
        "Parameters lacks y"
    ]


def test_walk_reaches_subpackages_and_lazy_names():
    names = {module.__name__ for module in public_modules()}
    assert {"bondsim", "bondsim.core.system", "bondsim.components.planar.joints"} <= names
    objects = public_objects()
    assert "bondsim.core.system.System" in objects
    assert any(key.startswith("bondsim.control.") for key in objects)  # a lazy name in bondsim

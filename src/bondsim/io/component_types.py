"""The component classes a model file names: those of `bondsim.components.library` and
`bondsim.components.planar`, by class name (``"Resistor"``) or, where two domains share a
name, by domain and class name (``"rotational.Spring"``)."""

from __future__ import annotations

import functools
import inspect

from ..core.errors import ModelError

__all__ = ["component_class", "component_type", "component_types"]


@functools.cache
def component_types() -> dict[str, type]:
    """Every component class a model file can name, by its qualified type name.

    Returns
    -------
    dict
        ``"domain.Class"`` -> class, for the domains of the library and ``planar``.

    Examples
    --------
    >>> component_types()["electrical.Resistor"].__name__
    'Resistor'
    """
    from .. import components
    from ..components import library, planar

    base = (components.Component, components.ComponentModel)
    modules = {name: getattr(library, name) for name in library.__all__} | {"planar": planar}
    found: dict[str, type] = {}
    for domain, module in modules.items():
        for name, value in vars(module).items():
            if (inspect.isclass(value) and issubclass(value, base) and value not in base
                    and not name.startswith("_") and value.__module__.startswith(
                        f"{components.__name__}.{'library.' if domain != 'planar' else ''}"
                        f"{domain}")):
                found[f"{domain}.{name}"] = value
    return found


def component_class(name: str) -> type:
    """The component class a model file names.

    Parameters
    ----------
    name : str
        A class name (``"Mass"``) unique among the domains, or ``"domain.Class"``.

    Returns
    -------
    type

    Raises
    ------
    ModelError
        For an unknown name, or a bare name two domains share (the message lists both).

    Examples
    --------
    >>> component_class("Capacitor").__name__, component_class("rotational.Spring").__module__
    ('Capacitor', 'bondsim.components.library.rotational')
    >>> component_class("Spring")
    Traceback (most recent call last):
    ...
    bondsim.core.errors.ModelError: component type 'Spring' is in several domains; write one \
of planar.Spring, rotational.Spring, translational.Spring
    """
    types = component_types()
    if name in types:
        return types[name]
    matches = sorted(key for key in types if key.rpartition(".")[2] == name)
    if len(matches) == 1:
        return types[matches[0]]
    if matches:
        raise ModelError(f"component type {name!r} is in several domains; write one of "
                         f"{', '.join(matches)}")
    raise ModelError(f"unknown component type {name!r}; known types: "
                     f"{', '.join(sorted(_short(key) for key in types))}")


def component_type(component: object) -> str:
    """The type name a model file uses for `component`: its class name, qualified by its
    domain only where the bare name is ambiguous.

    Parameters
    ----------
    component : Component or ComponentModel
        An instance of a library class.

    Returns
    -------
    str

    Raises
    ------
    ModelError
        For a class that is not in the library (a model file cannot name it).

    Examples
    --------
    >>> from bondsim.components.library.translational import Mass, Spring
    >>> component_type(Mass("m")), component_type(Spring("k"))
    ('Mass', 'translational.Spring')
    """
    cls = type(component)
    for key, value in component_types().items():
        if value is cls:
            return _short(key)
    raise ModelError(f"{cls.__name__} {getattr(component, 'name', '')!r} is not a component "
                     "of bondsim.components.library or planar: a model file cannot name it")


def _short(key: str) -> str:
    bare = key.rpartition(".")[2]
    shared = sum(1 for other in component_types() if other.rpartition(".")[2] == bare)
    return bare if shared == 1 else key

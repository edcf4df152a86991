"""A faster ``__init__`` for the frozen, slotted dataclasses built several times a control cycle.

A frozen dataclass's generated ``__init__`` sets each field through ``object.__setattr__``,
which looks the slot up by name on every call: about 40 % of a message's construction, and
lockstep builds a dozen such objects per control cycle (messages, events, reports). This one
sets the fields through the slots' own descriptors, looked up once, and calls
``__post_init__`` as the generated one does; the class stays frozen (assignment still raises)
and keeps its equality, hash, repr and signature.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

__all__ = ["quick_init"]

T = TypeVar("T", bound=type)


def quick_init(cls: T) -> T:
    """Replace the generated ``__init__`` of ``cls``, a ``@dataclass(frozen=True,
    slots=True)`` whose fields are all plain init fields (defaults allowed, no factories)."""
    params: Any = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen or "__slots__" not in cls.__dict__:
        raise TypeError(f"{cls.__name__}: quick_init takes a frozen, slotted dataclass")
    names: dict[str, Any] = {}
    args: list[str] = []
    body: list[str] = []
    for f in dataclasses.fields(cls):
        if not f.init or f.kw_only or f.default_factory is not dataclasses.MISSING:
            raise TypeError(f"{cls.__name__}.{f.name}: quick_init takes plain init fields only")
        names[f"_set_{f.name}"] = getattr(cls, f.name).__set__  # the slot's member descriptor
        if f.default is dataclasses.MISSING:
            args.append(f.name)
        else:
            names[f"_default_{f.name}"] = f.default
            args.append(f"{f.name}=_default_{f.name}")
        body.append(f"    _set_{f.name}(self, {f.name})")
    if hasattr(cls, "__post_init__"):
        body.append("    self.__post_init__()")
    source = f"def __init__(self, {', '.join(args)}):\n" + "\n".join(body or ["    pass"])
    exec(source, names)  # as dataclasses itself builds __init__; only field names go in
    init = names["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__annotations__ = dict(vars(cls)["__init__"].__annotations__)  # the same signature
    setattr(cls, "__init__", init)  # noqa: B010  (mypy does not let a class's __init__ be set)
    return cls

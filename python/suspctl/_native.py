"""The public classes' base: each public object holds one object of the native module.

The native module (``suspctl._suspctl``) has no defaults and no docstrings
for users; the classes over it hold both. ``native`` unwraps an argument on
its way in, ``adopt`` wraps a native result on its way out.
"""

from typing import Any, ClassVar, Dict, Optional

_PUBLIC: Dict[type, type] = {}


class Native:
    """A read-only public object over one native object (``_native``)."""

    __slots__ = ("_native",)
    _native: Any
    _native_type: ClassVar[type]

    def __init_subclass__(cls, native: Optional[type] = None, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if native is not None:
            cls._native_type = native
            _PUBLIC[native] = cls

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} objects are read-only")

    def __repr__(self) -> str:
        if type(self._native).__repr__ is not object.__repr__:
            return repr(self._native)
        return f"{type(self).__name__}({self._summary()})"

    # Immutable (every native class but the table controller's is frozen): a copy is itself.
    def __copy__(self) -> "Native":
        return self

    def __deepcopy__(self, memo: Dict[int, Any]) -> "Native":
        return self

    def __reduce__(self) -> Any:
        raise TypeError(
            f"{type(self).__name__} cannot be pickled: pass its table (to_bytes) and suspctl.load_table it "
            "in the other process, or design it there"
        )

    def _summary(self) -> str:
        """What ``repr`` shows of an object whose native class has no repr."""
        return ""

    def _hold(self, obj: Any) -> None:
        """Holds the native object ``obj`` (for constructors)."""
        object.__setattr__(self, "_native", obj)


def adopt(obj: Any) -> Any:
    """The public object over the native ``obj``; anything else as it is."""
    cls = _PUBLIC.get(type(obj))
    if cls is None:
        return obj
    out: Any = object.__new__(cls)
    out._hold(obj)
    return out


def native(obj: Any) -> Any:
    """The native object under the public ``obj``; anything else as it is (the native module names it)."""
    return obj._native if isinstance(obj, Native) else obj


def forward(name: str, doc: str) -> property:
    """A read-only property that reads ``name`` of the native object (and adopts what it gives)."""
    return property(lambda self: adopt(getattr(self._native, name)), doc=doc)

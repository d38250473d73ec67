"""Compiled forms: a step and its data, declared by name and shape.

A controller, an observer or an adaptive law that runs compiled hands the
loops a :class:`CompiledForm`: its numba step and four named tuples of its
data, each a :class:`typing.NamedTuple` of its own:

- ``gains``: numbers (floats) or float arrays the step reads;
- ``tables``: integers, integer arrays, and the compiled functions it calls
  (an adaptive law's step, say);
- ``state``: float arrays that persist from tick to tick (the step updates them
  in place); their values are the start;
- ``work``: scratch, declared by shape only (``(m, n)``, or ``m`` for a vector):
  float arrays, zero at the start of a run and kept between ticks.

A field may itself be a named tuple (a sub-form's data, as the ADSC holds its
adaptive law's). The loops keep each of the four as one flat buffer and hand
the step views of it, carved by generated code into the very named tuples the
form declared, so the step reads ``work.G[i, j]`` and ``gains.c_1``, never an
offset. :class:`FormLayout` is that carving: where each leaf lies and its
shape, and the source of the function that carves it.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..exceptions import DffsmError

__all__ = [
    "PARTS",
    "Scratch",
    "CompiledForm",
    "FormError",
    "FormLayout",
    "Leaf",
    "check_step",
    "compile_error_summary",
    "is_named_tuple",
]

#: A field of a form's ``work``: its shape in the form, a float array in the step.
Scratch = Any
#: The data parts of a form, in the order the step takes them.
PARTS = ("gains", "tables", "state", "work")
#: Dimensions a leaf array may have.
MAX_NDIM = 3
#: Entries a form's buffers may hold in all (2^28 float64: 2 GiB).
MAX_ENTRIES = 1 << 28


class FormError(DffsmError):
    """A compiled form whose declaration cannot be laid out.

    Attributes:
        owner: The class whose form it is.
        where: The field at fault (``"work.G"``).
    """

    def __init__(self, owner: str, where: str, problem: str) -> None:
        """Name the class, the field and the problem."""
        super().__init__(f"{owner}.compiled(): {where}: {problem}")
        self.owner = owner
        self.where = where


def is_named_tuple(value: object) -> bool:
    """Whether ``value`` is an instance of a :class:`typing.NamedTuple` (or a namedtuple).

    Args:
        value: Anything.

    Returns:
        True for a named tuple.
    """
    return isinstance(value, tuple) and hasattr(type(value), "_fields")


@dataclass
class CompiledForm:
    """A step with its data for one run (see the module docstring).

    Attributes:
        step: The ``@numba.njit`` step,
            ``step(tick, gains, tables, state, work, out) -> int``.
        gains: A named tuple of floats and float arrays, or None.
        tables: A named tuple of ints, int arrays and compiled functions, or None.
        state: A named tuple of float arrays (their start values), or None.
        work: A named tuple of shapes (tuples of ints, or an int), or None.
        needs: What the loop computes for the step: ``"R"`` (the nominal body
            rotations), ``"J"`` (the nominal generalized Jacobian).
        outputs: Logged results, as names of state fields: ``{"theta_hat": "theta"}``
            for a controller (an observer's estimate is its first state field).
        failures: Message of each nonzero status the step returns.
    """

    step: Any
    gains: Any = None
    tables: Any = None
    state: Any = None
    work: Any = None
    needs: tuple[str, ...] = ()
    outputs: Mapping[str, str] = field(default_factory=dict)
    failures: Mapping[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Check what can be checked without the step: ``needs`` and the outputs' names.

        Raises:
            DffsmError: For ``needs`` that are not of :data:`~dffsm.control.tick.NEEDS`.
        """
        from .tick import NEEDS

        if isinstance(self.needs, str) or not all(isinstance(n, str) for n in self.needs):
            raise DffsmError(f"CompiledForm.needs={self.needs!r}: give a tuple such as ('J',)")
        unknown = [n for n in self.needs if n not in NEEDS]
        if unknown:
            raise DffsmError(f"compiled needs {unknown} are unknown; choose among {list(NEEDS)}")
        bad = [k for k, v in self.outputs.items() if not isinstance(v, str)]
        if bad:
            raise DffsmError(
                f"CompiledForm.outputs[{bad[0]!r}]={self.outputs[bad[0]]!r}: name a state "
                "field (outputs={'theta_hat': 'theta'})"
            )


class Leaf(NamedTuple):
    """One array or number of a form's part, where it lies in the part's flat buffer."""

    #: Its path in the part (``("law", "memo")``).
    path: tuple[str, ...]
    #: ``"float"``, ``"int"`` or ``"function"``.
    kind: str
    #: Its shape (``()`` for a number).
    shape: tuple[int, ...]
    #: Where it starts in the part's buffer.
    offset: int

    @property
    def size(self) -> int:
        """The product of :attr:`shape`: 1 for a number, 0 for an empty array."""
        return math.prod(self.shape)


def _shape_of(owner: str, where: str, declared: Any) -> tuple[int, ...]:
    shape = (declared,) if isinstance(declared, (int, np.integer)) else declared
    if (
        not isinstance(shape, tuple)
        or not 1 <= len(shape) <= MAX_NDIM
        or not all(isinstance(d, (int, np.integer)) and not isinstance(d, bool) for d in shape)
        or any(d < 0 for d in shape)
    ):
        raise FormError(
            owner, where, f"{declared!r} is not a shape; declare scratch as an int or a tuple of "
            f"1 to {MAX_NDIM} ints >= 0, e.g. (m, n)"
        )  # fmt: skip
    return tuple(int(d) for d in shape)


def _is_function(value: object) -> bool:
    return hasattr(value, "py_func")  # a numba dispatcher


class _Walk:
    """Flattens one part of a form into leaves and its flat buffer."""

    def __init__(self, owner: str, part: str) -> None:
        self.owner, self.part = owner, part
        self.leaves: list[Leaf] = []
        self.values: list[np.ndarray | None] = []
        self.functions: dict[tuple[str, ...], Any] = {}
        self.size = 0

    def add(self, path: tuple[str, ...], value: Any) -> None:
        where = ".".join((self.part, *path))
        if is_named_tuple(value):
            for name in type(value)._fields:
                self.add((*path, name), getattr(value, name))
            return
        if not path:
            raise FormError(self.owner, where, f"give a NamedTuple, not {type(value).__name__}")
        if self.part == "work":
            self._leaf(path, "float", _shape_of(self.owner, where, value), None)
            return
        if self.part == "tables" and _is_function(value):
            self.leaves.append(Leaf(path, "function", (), -1))
            self.functions[path] = value
            return
        kind = "int" if self.part == "tables" else "float"
        if isinstance(value, bool):
            value = int(value)
        try:
            arr = np.asarray(value, dtype=np.int64 if kind == "int" else np.float64)
        except (TypeError, ValueError) as exc:
            wanted = "ints or int arrays" if kind == "int" else "numbers or float arrays"
            raise FormError(self.owner, where, f"{value!r} is not {wanted}: {exc}") from exc
        if kind == "int" and not np.array_equal(arr, np.asarray(value)):
            raise FormError(self.owner, where, f"{value!r} is not an integer table")
        if arr.ndim > MAX_NDIM:
            raise FormError(self.owner, where, f"has {arr.ndim} dimensions; at most {MAX_NDIM}")
        if self.part == "state" and arr.ndim == 0:
            raise FormError(
                self.owner, where, "a state field must be an array (a number cannot be updated "
                "in place): give np.zeros(1) and read state.x[0]"
            )  # fmt: skip
        self._leaf(path, kind, arr.shape, arr)

    def _leaf(self, path: tuple[str, ...], kind: str, shape: tuple[int, ...], arr: Any) -> None:
        size = math.prod(shape)
        if self.size + size > MAX_ENTRIES:  # before anything is allocated
            where = ".".join((self.part, *path))
            raise FormError(
                self.owner, where, f"{shape} takes the form to {self.size + size} numbers "
                f"({8 * (self.size + size) / 2**30:.1f} GiB), beyond the {MAX_ENTRIES} "
                "(2 GiB) a form may hold"
            )  # fmt: skip
        self.leaves.append(Leaf(path, kind, shape, self.size))
        self.values.append(None if arr is None else np.ravel(arr))
        self.size += size


class FormLayout:
    """Where every leaf of a form lies in its four flat buffers, and the code that carves them.

    Args:
        owner: The class whose form it is (for messages).
        form: The form.

    Raises:
        FormError: A part that is not a named tuple, a field of the wrong kind,
            a shape that is no shape, or buffers beyond :data:`MAX_ENTRIES`.
    """

    def __init__(self, owner: str, form: CompiledForm) -> None:
        """Lay out every part now: a bad declaration fails before anything compiles."""
        self.owner = owner
        self.form = form
        self.walks: dict[str, _Walk] = {}
        for part in PARTS:
            walk = _Walk(owner, part)
            value = getattr(form, part)
            if value is not None:
                walk.add((), value)
            self.walks[part] = walk
        total = sum(w.size for w in self.walks.values())
        if total > MAX_ENTRIES:
            raise FormError(
                owner, "work", f"the form holds {total} numbers ({8 * total / 2**30:.1f} GiB), "
                f"beyond the {MAX_ENTRIES} (2 GiB) a form may hold"
            )  # fmt: skip
        for name, path in form.outputs.items():
            leaf = self.leaf("state", path)
            if leaf is None or leaf.kind != "float":
                fields = [".".join(lf.path) for lf in self.walks["state"].leaves]
                raise FormError(
                    owner, f"outputs[{name!r}]", f"{path!r} is not a state field; state has: "
                    f"{', '.join(fields) or 'none'}"
                )  # fmt: skip

    def leaf(self, part: str, path: str | tuple[str, ...]) -> Leaf | None:
        """The leaf at a dotted path of a part (``leaf("state", "theta")``), or None."""
        key = tuple(path.split(".")) if isinstance(path, str) else path
        return next((lf for lf in self.walks[part].leaves if lf.path == key), None)

    def buffer(self, part: str) -> np.ndarray:
        """The part's flat buffer (float64, or int64 for the tables), filled from the form.

        Returns:
            A new array, at least one entry long.
        """
        walk = self.walks[part]
        dtype = np.int64 if part == "tables" else np.float64
        out = np.zeros(max(walk.size, 1), dtype=dtype)
        for leaf, value in zip(
            (lf for lf in walk.leaves if lf.kind != "function"), walk.values, strict=True
        ):
            if value is not None:  # scratch starts at zero
                out[leaf.offset : leaf.offset + leaf.size] = value
        return out

    def signature(self) -> tuple[Any, ...]:
        """What the carving code depends on: the tuple classes, the leaves' kinds and ranks."""
        out: list[Any] = []
        for part in PARTS:
            value = getattr(self.form, part)
            out.append(_structure(value))
        return tuple(out)

    def carver(self, name: str, literal: bool = True) -> tuple[str, dict[str, Any]]:
        """Source of a numba function that carves the four parts, and the globals it needs.

        The function is ``name(gb, ib, sb, wb) -> (gains, tables, state, work)``:
        ``gb``, ``sb``, ``wb`` are the float buffers of the gains, the state and the
        work, ``ib`` the int buffer of the tables; a part the form leaves out is an
        empty tuple. With ``literal``, every offset and shape is a literal of the
        source, so the compiler knows the shapes of the step's arrays (a new robot
        shape is a new source: the fused loop's kernels compile per shape anyway);
        without, they are read from a last argument ``lay`` (:meth:`table`), so one
        source serves every robot (the object loop's). The source calls
        :func:`dffsm.numerics.views.view`, which the module it goes in imports.

        Args:
            name: The function's name.
            literal: Offsets and shapes as literals (else from ``lay``).

        Returns:
            ``(source, globals)``: the named-tuple classes and the compiled
            functions the source refers to, by the names it uses.
        """
        gen = _Carving(name, literal)
        parts = []
        for part, buf in zip(PARTS, ("gb", "ib", "sb", "wb"), strict=True):
            value = getattr(self.form, part)
            leaves = iter(self.walks[part].leaves)
            parts.append("()" if value is None else gen.expr(part, value, buf, leaves))
        args = "gb, ib, sb, wb" if literal else "gb, ib, sb, wb, lay"
        source = (
            f'@njit(inline="always")\ndef {name}({args}):\n'
            f"    return ({', '.join(parts)},)\n"
        )
        return source, gen.globals

    def table(self) -> np.ndarray:
        """The layout table a carver without literals reads: ``offset, d0, d1, d2`` per leaf.

        Returns:
            int64 array (4 per leaf, the parts in :data:`PARTS` order).
        """
        rows = [
            (leaf.offset, *(*leaf.shape, 0, 0, 0)[:MAX_NDIM])
            for part in PARTS
            for leaf in self.walks[part].leaves
        ]
        return np.array(rows, dtype=np.int64).reshape(-1) if rows else np.zeros(4, np.int64)

    def same_as(self, other: FormLayout) -> bool:
        """Whether another layout carves the same fields at the same places (a form reloaded)."""
        return self.signature() == other.signature() and all(
            self.walks[p].leaves == other.walks[p].leaves for p in PARTS
        )

    def views(self, buffers: Mapping[str, np.ndarray]) -> tuple[Any, Any, Any, Any]:
        """The four parts as named tuples of views of the buffers, carved in Python.

        Args:
            buffers: Part -> its flat buffer (as :meth:`buffer` makes them).

        Returns:
            ``(gains, tables, state, work)``; a part the form leaves out is ``()``.
        """
        return tuple(self.part_views(part, buffers[part]) for part in PARTS)

    def part_views(self, part: str, buffer: np.ndarray) -> Any:
        """One part as its named tuple of views of its flat buffer (``()`` if the form has none).

        Args:
            part: One of :data:`PARTS`.
            buffer: The part's flat buffer.

        Returns:
            The named tuple.
        """
        value = getattr(self.form, part)
        if value is None:
            return ()
        walk = self.walks[part]
        return _views(value, iter(walk.leaves), buffer, walk.functions)


def _structure(value: Any) -> Any:
    if is_named_tuple(value):
        cls = type(value)
        return (cls.__module__, cls.__qualname__, tuple(
            (name, _structure(getattr(value, name))) for name in cls._fields
        ))  # fmt: skip
    if _is_function(value):
        py = value.py_func
        return ("fn", py.__module__, py.__qualname__)
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return "n"  # a scalar, or (in the work) a vector's length
    if isinstance(value, tuple):
        return len(value)  # a work shape's rank
    return np.ndim(value)


class _Carving:
    """Writes the expressions that carve a form's parts, in the order :class:`_Walk` lays them."""

    def __init__(self, name: str, literal: bool) -> None:
        self.prefix, self.literal = name, literal
        self.globals: dict[str, Any] = {}
        self.row = 0

    def _name(self, obj: Any) -> str:
        own = getattr(obj, "__name__", "g")
        key = f"{self.prefix}_{own}_{len(self.globals)}"
        self.globals[key] = obj
        return key

    def expr(self, part: str, value: Any, buf: str, leaves: Iterator[Leaf]) -> str:
        """The expression of one field (a named tuple, recursively) of ``part``."""
        if is_named_tuple(value):
            args = [self.expr(part, getattr(value, n), buf, leaves) for n in type(value)._fields]
            return f"{self._name(type(value))}({', '.join(args)})"
        leaf = next(leaves)
        i = 4 * self.row  # the leaf's row in the layout table
        self.row += 1
        if leaf.kind == "function":
            return self._name(value)
        rank = len(leaf.shape)
        if self.literal:
            o, dims = str(leaf.offset), [str(d) for d in leaf.shape]
            end = str(leaf.offset + leaf.size)
        else:
            o, dims = f"lay[{i}]", [f"lay[{i + 1 + d}]" for d in range(rank)]
            end = f"{o} + {' * '.join(dims)}" if rank else ""
        if rank == 0:
            return f"{buf}[{o}]"
        sliced = f"{buf}[{o}:{end}]"
        return sliced if rank == 1 else f"view({sliced}, ({', '.join(dims)}))"


def _views(
    value: Any, leaves: Iterator[Leaf], buf: np.ndarray, functions: Mapping[tuple[str, ...], Any]
) -> Any:
    if is_named_tuple(value):
        return type(value)(*(
            _views(getattr(value, name), leaves, buf, functions) for name in type(value)._fields
        ))  # fmt: skip
    leaf = next(leaves)
    if leaf.kind == "function":
        return functions[leaf.path]
    view = buf[leaf.offset : leaf.offset + leaf.size]
    return view[0] if leaf.shape == () else view.reshape(leaf.shape)


def check_step(owner: str, step: Any, form: CompiledForm | None = None) -> None:
    """Refuse a compiled step that is not a numba function of the documented signature.

    When the step annotates its ``gains``, ``tables``, ``state`` or ``work``
    parameters with named-tuple classes, the form's parts must be instances of them.

    Args:
        owner: The class, for the message.
        step: The step.
        form: The form it comes with.

    Raises:
        DffsmError: Naming what is wrong and the signature wanted.
    """
    wanted = "step(tick, gains, tables, state, work, out) -> int"
    py_func = getattr(step, "py_func", None)
    if py_func is None:
        raise DffsmError(
            f"{owner}.compiled().step is {type(step).__name__}, not a numba function: "
            f"decorate it with @numba.njit; the signature is {wanted}"
        )
    params = [
        p
        for p in inspect.signature(py_func).parameters.values()
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
    ]
    if len(params) != 6:
        got = f"{py_func.__name__}({', '.join(p.name for p in params)})"
        raise DffsmError(f"{owner}.compiled().step is {got}; the signature is {wanted}")
    if form is None:
        return
    try:
        hints = inspect.get_annotations(py_func, eval_str=True)
    except Exception:  # an annotation that does not evaluate: nothing to hold the form to
        return
    for param, part in zip(params[1:5], PARTS, strict=True):
        cls = hints.get(param.name)
        value = getattr(form, part)
        if isinstance(cls, type) and hasattr(cls, "_fields") and not isinstance(value, cls):
            given = "nothing" if value is None else type(value).__name__
            raise FormError(
                owner, part, f"the step {py_func.__name__} takes {cls.__name__}, the form gives "
                f"{given}"
            )  # fmt: skip


def compile_error_summary(exc: BaseException) -> str:
    """The gist of a numba compile error: its first lines, without numba's help text.

    Args:
        exc: The error.

    Returns:
        One or a few lines.
    """
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    keep = [ln for ln in lines if not ln.startswith(("During:", "File ", "^", "<source"))]
    return " ".join(keep[:3])[:400]


"""The compiled-form hooks that controllers and observers share."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .forms import CompiledForm

__all__ = ["CompiledHooks"]


class CompiledHooks:
    """What the fused loop asks of a controller or an observer (a mixin of both interfaces)."""

    def compiled(self) -> CompiledForm | None:
        """The compiled form of the step for this run, or None (the object loop runs it).

        Define it, with :meth:`set_compiled_state`, to run on the fused loop; the
        signature of the step and the data it gets are in :mod:`dffsm.control.compiled`.
        A subclass that overrides the step but not this is run on the object loop.

        Returns:
            The form, or None.

        Raises:
            UnsupportedRunError: To say why there is none for this run (the reason
                goes to ``summary.json``'s ``loop``).
        """
        return None

    def set_compiled_state(self, state: Any) -> None:  # noqa: B027 - optional hook
        """Take back the state of :meth:`compiled` after a fused run.

        Args:
            state: The compiled step's state at the end of the run: the form's
                ``state`` named tuple, its arrays copies of the loop's.
        """

"""Pickling for envs that hold closures (the generic per-step code) and array views."""

from __future__ import annotations

from typing import Any, ClassVar


class RebuildOnUnpickle:
    """Pickle without the attributes named in ``_UNPICKLED`` (closures, views, windows);
    after unpickling they are set to None and ``_build()`` makes them anew, aliasing the
    unpickled arrays."""

    _UNPICKLED: ClassVar[tuple[str, ...]] = ()

    def _build(self) -> None:  # pragma: no cover - every env defines it
        raise NotImplementedError

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for k in self._UNPICKLED:
            state.pop(k, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        for k in self._UNPICKLED:
            setattr(self, k, None)
        self._build()

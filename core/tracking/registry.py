"""Named registries of interchangeable pieces (resampling schemes, β rules, diffusion strategies, ...).

A :class:`Registry` is a read-only mapping from a name to a function (or a
class) sharing one signature, as ``particles.resampling`` registers its
schemes. Looking up a name it does not hold raises :class:`UnknownName`, a
``ValueError`` (and a ``KeyError``, so ``in`` and ``.get`` work) whose
message lists the names it does hold.
"""

from __future__ import annotations

from collections.abc import Mapping


class UnknownName(ValueError, KeyError):
    """A name a registry does not hold; the message lists those it does."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class Registry(Mapping):
    """``name -> entry``, fixed at construction; ``what`` names the kind of entry in error messages."""

    def __init__(self, what: str, entries: dict):
        self.what = what
        self._entries = dict(entries)

    def __getitem__(self, name):
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise UnknownName(f"unknown {self.what} {name!r}; use one of {', '.join(self._entries)}") from None

    def __iter__(self):
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.what!r}: {', '.join(self._entries)})"

"""What a tracking run is asked to do: one frozen specification, validated once."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from core.app.modes import ADAPTATIONS, DEFAULT_ADAPTATION, DEFAULT_START, START_MODES
from core.model.body import Body
from core.tracking.params import FilterParams


@dataclass(frozen=True)
class RunSpec:
    """A tracking run: its volumes, frames, start, adaptation, parameters, output and resume.

    Checked when it is made (``ValueError``, ``TypeError`` for a wrong type of
    parameters): everything that can be known without reading the volumes. What
    needs them (the frame range against the sequence's length, the truth's
    frames and joints) is checked by :func:`core.app.prepare`.

    Parameters
    ----------
    volumes : path
        A scene folder, an ``.h5`` sequence or a plain volumes ``.npz``.
    out : path, optional
        The result file (``.npz``); with ``resume`` an unfinished one is continued.
        ``None``: no file (a run into memory, :class:`core.app.execute.MemorySink`).
    params : FilterParams
    body : Body, optional
        The model (default: the default model).
    truth : path, optional
        Joint truth ``.npz`` (default: the scene's ``truth.npz``), for ``init``/``adapt``.
    init : str
        A start mode of :data:`core.app.modes.START_MODES` (``truth``, ``gold``, ``rest``, ``auto``: from the
        volume alone).
    adapt : str
        An adaptation of :data:`core.app.modes.ADAPTATIONS` (``truth``, ``truth+shapes``, ``truth+sizes``,
        ``volume``: from the volume alone, ``none``). A run whose start and adaptation need no truth reads
        none (:attr:`needs_truth`).
    gold : dict, optional
        Gold poses ``{frame: state}`` (for ``init="gold"``).
    start, stop : int
        The frames ``start:stop`` (``stop`` exclusive; ``None``: to the end).
    resume : bool
        Continue the unfinished run in ``out`` (made with the same parameters).
    save_every : int
        Save the result file after this many frames (and at the end).
    clamp : bool
        A ``stop`` past the sequence's end is cut to it (a sweep over scenes of different
        lengths); ``False``: refused with ``ValueError`` (a command line's explicit range).
    """

    volumes: Path
    out: Path | None = None
    params: FilterParams = field(default_factory=FilterParams)
    body: Body | None = None
    truth: Path | None = None
    init: str = DEFAULT_START
    adapt: str = DEFAULT_ADAPTATION
    gold: Mapping | None = field(default=None, compare=False)
    start: int = 0
    stop: int | None = None
    resume: bool = False
    save_every: int = 10
    clamp: bool = True

    def __post_init__(self):
        if self.init not in START_MODES:
            raise ValueError(f"init must be one of {', '.join(START_MODES)}, got {self.init!r}")
        if self.adapt not in ADAPTATIONS:
            raise ValueError(f"adapt must be one of {', '.join(ADAPTATIONS)}, got {self.adapt!r}")
        if not isinstance(self.params, FilterParams):
            raise TypeError(f"params must be FilterParams, got {type(self.params).__name__}")
        if self.body is not None and not isinstance(self.body, Body):
            raise TypeError(f"body must be a Body, got {type(self.body).__name__}")
        set_ = object.__setattr__
        set_(self, "volumes", Path(self.volumes))
        set_(self, "out", None if self.out is None else Path(self.out))
        set_(self, "truth", None if self.truth is None else Path(self.truth))
        set_(self, "start", int(self.start))
        set_(self, "stop", None if self.stop is None else int(self.stop))
        set_(self, "resume", bool(self.resume))
        set_(self, "clamp", bool(self.clamp))
        if isinstance(self.save_every, bool) or not isinstance(self.save_every, int) or self.save_every < 1:
            raise ValueError(f"save_every must be a whole number of frames >= 1, got {self.save_every!r}")
        if self.resume and self.out is None:
            raise ValueError("resume needs the result file (out) of the run to continue")
        if self.gold is not None:
            set_(self, "gold", dict(self.gold))
        mode = START_MODES[self.init]
        if mode.check is not None:
            mode.check(self)

    @property
    def start_mode(self):
        """The :class:`~core.app.modes.StartMode` of ``init``."""
        return START_MODES[self.init]

    @property
    def adaptation(self):
        """The :class:`~core.app.modes.Adaptation` of ``adapt``."""
        return ADAPTATIONS[self.adapt]

    @property
    def needs_truth(self) -> bool:
        """Whether the start or the adaptation needs truth joints."""
        return self.start_mode.needs_truth or self.adaptation.needs_truth

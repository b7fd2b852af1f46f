"""The filter parameters of the open project and its named parameter sets."""

from __future__ import annotations

from core.errors import WombatError

#: the built-in parameter sets every project offers (names -> :func:`core.tracking.params.preset`)
PRESET_SETS = {"wombat (preset)": "wombat", "thesis (preset)": "thesis"}


class ParametersMixin:
    """The parameters' setters of :class:`~core.app.document.Document`."""

    def set_parameters(self, params) -> None:
        """Replace the project's filter parameters (a :class:`FilterParams`); unsaved until :meth:`save`."""
        self._replace_parameters(params, self.active_parameter_set)

    def _replace_parameters(self, params, base: str | None) -> None:
        """Set the parameters; ``base``: the set they come from or the edits start from (if not ``None``)."""
        if self.project is None:
            raise WombatError("no project is open")
        if base is not None:  # see :attr:`active_parameter_set` and :attr:`modified_from`
            self._set_base = (self.project, base)
        self.project.parameters = params
        self._scorer = None
        self._obs = None  # the region and the closing of the voxels are the weighting's
        self._set_dirty(True)
        self.parameters_changed.emit()
        self._update_pose()

    # -- named parameter sets --------------------------------------------------------
    @property
    def parameter_sets(self) -> list[str]:
        """Names of the project's parameter sets, sorted, then the built-in presets (:data:`PRESET_SETS`)."""
        return [] if self.project is None else sorted(self.project.parameter_sets) + list(PRESET_SETS)

    def _set_params(self, name: str):
        """The parameters of the set ``name`` (a stored set or a preset), ``None`` if there is none."""
        if self.project is None:
            return None
        if name in self.project.parameter_sets:
            return self.project.parameter_sets[name]
        if name in PRESET_SETS:
            from core.tracking.params import preset

            return preset(PRESET_SETS[name])
        return None

    @property
    def active_parameter_set(self) -> str | None:
        """The name of the set the current parameters equal, ``None`` when they equal none (or no project is
        open): the set last loaded or stored if it still does, else the first in :attr:`parameter_sets`."""
        if self.project is None:
            return None
        current = self.project.parameters
        base = getattr(self, "_set_base", None)
        if base is not None and base[0] is self.project and self._set_params(base[1]) == current:
            return base[1]  # the set loaded or stored, also when another set holds the same values
        return next((n for n in self.parameter_sets if self._set_params(n) == current), None)

    @property
    def modified_from(self) -> str | None:
        """The set the current parameters were loaded from, stored as or equal to before they were edited,
        while they equal no set and that set still exists; ``None`` otherwise."""
        base = getattr(self, "_set_base", None)
        if base is None or base[0] is not self.project or self.active_parameter_set is not None:
            return None
        return base[1] if self._set_params(base[1]) is not None else None

    @property
    def parameter_set_text(self) -> str:
        """What the current parameters are, in words: ``"wombat (preset)"``, ``"modified from my set"``,
        ``"not a stored set"`` (``""`` without a project)."""
        if self.project is None:
            return ""
        active = self.active_parameter_set
        if active is not None:
            return active
        base = self.modified_from
        return "not a stored set" if base is None else f"modified from {base}"

    def save_parameter_set(self, name: str) -> bool:
        """Store the current filter parameters as the set ``name``; the project file is written at once."""
        if self.project is None:
            return self._fail("There is no project to store parameters in.")
        if self.untitled:
            return self._fail("The project has no file yet: use Save As before storing parameter sets.")
        if name.strip() in PRESET_SETS:
            return self._fail(f"{name.strip()!r} is a built-in preset: store the parameters under another name.")
        try:
            self.project.set_parameter_set(name, self.project.parameters)
        except (WombatError, OSError, ValueError) as exc:
            return self._fail(f"Cannot store the parameter set: {exc}")
        self._set_base = (self.project, name.strip())
        self._set_dirty(False)  # the whole project was just written
        self.parameters_changed.emit()
        return True

    def load_parameter_set(self, name: str) -> bool:
        """Make the set ``name`` the current filter parameters (unsaved until :meth:`save`)."""
        if self.project is not None and name in PRESET_SETS:
            from core.tracking.params import preset

            self._replace_parameters(preset(PRESET_SETS[name]), name)
            return True
        if self.project is None or name not in self.project.parameter_sets:
            return self._fail(f"There is no parameter set {name!r}.")
        self._replace_parameters(self.project.parameter_sets[name], name)
        return True

    def delete_parameter_set(self, name: str) -> bool:
        """Remove the set ``name`` (saved at once); ``False`` if there is none."""
        if self.project is None or name not in self.project.parameter_sets:
            return False
        try:
            if self.untitled:
                del self.project.parameter_sets[name]
            else:
                self.project.delete_parameter_set(name)
                self._set_dirty(False)
        except (WombatError, OSError) as exc:
            return self._fail(f"Cannot save the project: {exc}")
        self.parameters_changed.emit()
        return True

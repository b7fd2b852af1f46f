"""The filter parameters of the open project and its named parameter sets."""

from __future__ import annotations

from core.errors import WombatError

#: the built-in parameter sets every project offers (names -> :func:`core.tracking.params.preset`)
PRESET_SETS = {"wombat (preset)": "wombat", "thesis (preset)": "thesis"}


class ParametersMixin:
    """The parameters' setters of :class:`~core.app.document.Document`."""

    def set_parameters(self, params) -> None:
        """Replace the project's filter parameters (a :class:`FilterParams`); unsaved until :meth:`save`."""
        if self.project is None:
            raise WombatError("no project is open")
        self.project.parameters = params
        self._scorer = None
        self._set_dirty(True)
        self.parameters_changed.emit()
        self._update_pose()

    # -- named parameter sets --------------------------------------------------------
    @property
    def parameter_sets(self) -> list[str]:
        """Names of the project's parameter sets, sorted, then the built-in presets (:data:`PRESET_SETS`)."""
        return [] if self.project is None else sorted(self.project.parameter_sets) + list(PRESET_SETS)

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
        self._set_dirty(False)  # the whole project was just written
        self.parameters_changed.emit()
        return True

    def load_parameter_set(self, name: str) -> bool:
        """Make the set ``name`` the current filter parameters (unsaved until :meth:`save`)."""
        if self.project is not None and name in PRESET_SETS:
            from core.tracking.params import preset

            self.set_parameters(preset(PRESET_SETS[name]))
            return True
        if self.project is None or name not in self.project.parameter_sets:
            return self._fail(f"There is no parameter set {name!r}.")
        self.set_parameters(self.project.parameter_sets[name])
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

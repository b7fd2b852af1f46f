"""The display flags of the 3-D view's layers, the voxel style and the model colouring."""

from __future__ import annotations

from dataclasses import dataclass, replace

from core.errors import WombatError

#: The layers of the 3-D view, in drawing order.
LAYERS = ("voxels", "model", "points", "truth", "cameras", "floor")
VOXEL_STYLES = ("cubes", "surface")
MODEL_COLOURINGS = ("parts", "fit")


@dataclass(frozen=True)
class LayerState:
    """Display flags of one layer: shown or not, opacity in [0, 1]."""

    visible: bool = True
    opacity: float = 1.0


DEFAULT_LAYERS = {
    "voxels": LayerState(True, 0.5),
    "model": LayerState(True, 1.0),
    "points": LayerState(True, 1.0),
    "truth": LayerState(True, 1.0),
    "cameras": LayerState(True, 1.0),
    "floor": LayerState(True, 1.0),
}


class LayersMixin:
    """The layers' setters and getters of :class:`~core.app.document.Document`."""

    # -- layers ----------------------------------------------------------------------
    def layer(self, name: str) -> LayerState:
        self._check_layer(name)
        return self._layers[name]

    def set_visible(self, name: str, visible: bool) -> None:
        self._set_layer(name, visible=bool(visible))

    def set_opacity(self, name: str, opacity: float) -> None:
        opacity = float(opacity)
        if not 0.0 <= opacity <= 1.0:
            raise ValueError(f"opacity must be in [0, 1], got {opacity}")
        self._set_layer(name, opacity=opacity)

    @property
    def voxel_style(self) -> str:
        return self._voxel_style

    @property
    def part_scores(self):
        """Per segment, the share of its points on observed voxels for the shown pose (NaN: no points)."""
        return getattr(self, "_part_scores", None)

    @property
    def model_colouring(self) -> str:
        return getattr(self, "_model_colouring", "parts")

    def set_model_colouring(self, mode: str) -> None:
        """``"parts"`` (a colour per part) or ``"fit"`` (red to green by each part's overlap)."""
        if mode not in MODEL_COLOURINGS:
            raise WombatError(f"model colouring must be one of {', '.join(MODEL_COLOURINGS)}, got {mode!r}")
        if mode != self.model_colouring:
            self._model_colouring = mode
            self.layer_changed.emit("model")

    def set_voxel_style(self, style: str) -> None:
        if style not in VOXEL_STYLES:
            raise ValueError(f"voxel style must be one of {', '.join(VOXEL_STYLES)}, got {style!r}")
        if style != self._voxel_style:
            self._voxel_style = style
            self.layer_changed.emit("voxel_style")

    # -- internals -----------------------------------------------------------------
    def _check_layer(self, name: str) -> None:
        if name not in self._layers:
            raise ValueError(f"no layer {name!r}; layers are {', '.join(LAYERS)}")

    def _set_layer(self, name: str, **change) -> None:
        self._check_layer(name)
        new = replace(self._layers[name], **change)
        if new != self._layers[name]:
            self._layers[name] = new
            self.layer_changed.emit(name)

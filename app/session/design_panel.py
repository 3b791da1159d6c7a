"""The Design tab: the H2 weights (app.session.weights_panel) and the alpha grid of the design points."""

from __future__ import annotations

from typing import Any

from app.model.state import Settings, check_alpha
from app.model.weight_sliders import parse_floats
from app.session.panel import PanelHost
from app.session.weights_panel import WeightsPanel
from core.errors import InputError
from core.fleet.registry import vehicle as vehicle_named
from core.multirate.structure import H2Weights

MAX_ALPHA_DEG = 80.0  # a grid angle must lie within (-80, 80) deg
ALPHA_POINTS = (3, 40)  # how many grid angles the box takes


def own_weights(vehicle: str) -> str:
    """Why the weight controls are off for ``vehicle``: its design uses its own default weights."""
    title = vehicle_named(vehicle).title
    return (f"the {title}'s own default weights; the presets and sliders here are the X-Cell 60's (their "
            "ranges are the helicopter's inputs'), so they are off for this vehicle")


def alpha_grid_of(text: str) -> tuple[float, ...]:
    """The alpha grid [deg] typed in the box: sorted, without repeats; InputError naming the text otherwise."""
    grid = parse_floats("alpha grid", text, *ALPHA_POINTS)
    if any(abs(g) >= MAX_ALPHA_DEG for g in grid):
        raise InputError(f"alpha grid {text!r}: every angle must lie within (-{MAX_ALPHA_DEG:g}, {MAX_ALPHA_DEG:g}) deg")
    return tuple(sorted(set(grid)))


class DesignPanel:
    def __init__(self, gui: Any, host: PanelHost) -> None:
        self.host = host
        self.weights = WeightsPanel(gui, host.edit, lambda: host.state.requested.design.weights, self.set_weights)
        self.alpha_grid = gui.add_text("alpha grid [deg]", "", hint="flight-path angles of the design grid points")
        self.alpha_grid.on_update(lambda e: host.edit(e, self._set_alpha_grid))

    def set_weights(self, weights: H2Weights) -> None:
        """Request a design with ``weights`` (H2Weights named a bad entry already; DesignConfig checks the
        lengths) and show them; InputError for a vehicle other than the helicopter (:func:`own_weights`)."""
        s = self.host.state.requested
        if s.vehicle != "xcell60":
            raise InputError(f"weights: {own_weights(s.vehicle)}")
        self.host.state.update_design(weights=weights)
        with self.host.writing():
            self.weights.sync(self.host.state.requested.design.weights)

    def _set_alpha_grid(self) -> None:
        grid = alpha_grid_of(self.alpha_grid.value)
        check_alpha(self.host.state.requested.mission, grid)
        self.host.state.update_design(alpha_grid_deg=grid)
        self.host.sync_gui()  # the flight-path angle's box takes the new grid's range (its hint says it)

    def sync(self, s: Settings) -> None:
        helicopter = s.vehicle == "xcell60"
        self.weights.set_enabled(helicopter, "" if helicopter else own_weights(s.vehicle))
        if helicopter:
            self.weights.sync(s.design.weights)
        self.alpha_grid.value = ", ".join(f"{a:g}" for a in s.design.alpha_grid_deg)

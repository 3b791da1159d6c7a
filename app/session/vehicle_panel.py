"""The vehicle choice, above the tabs: which vehicle the session designs for and flies (core.fleet.registry).

Choosing one requests that vehicle's first view (app.model.state.Settings.initial: its start mission, its
default suite, weights and noise, multi-rate beside the single-rate twin), keeping the noise switch and the
seed; the 3-D view draws its mesh. The value is checked on the server against the vehicles offered, as any
other value (the guard's dropdown check first).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from app.model.state import Settings
from app.session.panel import PanelHost
from core.errors import InputError
from core.fleet.registry import VEHICLES

#: the dropdown's entries: the registry's names, in its order
NAMES = tuple(VEHICLES)


def vehicle_hint() -> str:
    return "the vehicle designed for and flown: " + "; ".join(f"{n}: {v.title}" for n, v in VEHICLES.items())


class VehiclePanel:
    def __init__(self, gui: Any, host: PanelHost, restore: Callable[[Settings], None]) -> None:
        """``restore(settings)``: make ``settings`` the request, every panel following (the session's)."""
        self.host, self._restore = host, restore
        self.choice = gui.add_dropdown("vehicle", NAMES, initial_value=host.state.requested.vehicle,
                                       hint=vehicle_hint())
        self.choice.on_update(lambda e: host.edit(e, self._choose))

    def _choose(self) -> None:
        name = self.choice.value
        if name not in VEHICLES:
            raise InputError(f"vehicle {name!r} is not one of {', '.join(NAMES)}")
        state = self.host.state
        s = state.requested
        if name == s.vehicle:
            return
        self._restore(dataclasses.replace(Settings.initial(vehicle=name), noise=s.noise, seed=s.seed))

    def sync(self, s: Settings) -> None:
        self.choice.value = s.vehicle

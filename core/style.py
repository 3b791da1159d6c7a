"""One colour scheme for every view of a run: the dashboard's 3-D scene and plots, and the exported figures.

Each role has one colour; the baseline (a pinned earlier result) is drawn dashed in the same hue family
wherever it appears. Colours are given as 0-255 RGB (viser's scene) and as hex (uPlot, matplotlib).
"""

from __future__ import annotations

#: role -> (r, g, b), 0-255
RGB: dict[str, tuple[int, int, int]] = {
    "reference": (90, 90, 90),      # the commanded path
    "multirate": (214, 64, 40),     # flown with the multi-rate design (position every t_sp)
    "single": (40, 110, 214),       # flown with the single-rate design (position every t_s)
    "baseline": (148, 103, 189),    # a pinned earlier result, dashed
    "gps": (20, 160, 60),           # the position fixes the multi-rate controller received
    "failure": (200, 0, 0),
    "marker": (68, 68, 68),         # a marked value on a plot axis: the current t_sp, the playback time
    "montecarlo": (232, 150, 130),  # the flights of a Monte Carlo of the design on screen (Robustness tab)
}

#: the dash of each run where runs overlay, as (on, off) lengths (uPlot takes them in px, matplotlib in
#: points); None is a solid line. The run on screen is solid, the single-rate run dashed, the baseline dotted.
DASH: dict[str, tuple[float, float] | None] = {"multirate": None, "single": (7.0, 3.0), "baseline": (2.0, 2.5)}

#: the colours of a plot's channels (x, y, z; the four actuators) for the run on screen, solid, and for its
#: single-rate twin, dashed (each channel's twin in its channel's colour). None is a role's colour, so the
#: baseline (drawn in its role's colour, dotted) is never taken for a channel.
CHANNEL_HEX: tuple[str, ...] = ("#ff7f0e", "#17becf", "#8c564b", "#bcbd22")

#: labels a legend shows for each role
LABELS: dict[str, str] = {
    "reference": "reference",
    "multirate": "flown, multi-rate",
    "single": "flown, single-rate",
    "baseline": "baseline (pinned)",
    "gps": "GPS fixes",
    "failure": "flight failure",
    "marker": "current value",
    "montecarlo": "Monte Carlo flights",
}


def hex_color(role: str) -> str:
    """``#rrggbb`` of ``role`` (KeyError naming the role when it is not one of RGB's keys)."""
    r, g, b = RGB[role]
    return f"#{r:02x}{g:02x}{b:02x}"


def mpl_linestyle(role: str) -> str | tuple[int, tuple[float, float]]:
    """matplotlib's linestyle of ``role``'s line (DASH): "-" when solid, else (0, (on, off))."""
    dash = DASH.get(role)
    return "-" if dash is None else (0, dash)


def uplot_dash(role: str) -> list[float] | None:
    """uPlot's ``dash`` of ``role``'s line (DASH): None when solid."""
    dash = DASH.get(role)
    return None if dash is None else list(dash)

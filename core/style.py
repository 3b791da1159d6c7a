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
    "montecarlo": (232, 150, 130),  # the flights of a Monte Carlo of the design on screen (Robustness tab)         # a flight that diverged or saturated: status, notification, time mark
}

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

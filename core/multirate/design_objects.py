"""A design family's systems, for other tools: each grid point's design plant and controller as periodic
systems, as python-control objects, and as a MATLAB ``.mat`` (or ``.npz``) file.

At grid point i (flight-path angle alpha_i) and tick k of the period h:

- the design plant P (core.multirate.structure.h2_plant on the linearization of Eq. 31 at alpha_i):
  inputs [w; y^C], outputs [z; y^A] in python-control's partition (the last ``ncon`` inputs are the
  controls y^C, the last ``nmeas`` outputs the measurements y^A); a measurement not sampled at tick k
  is a zero row there, as everywhere in the library (Gamma_k, Eq. 5);
- the controller K = C_K (h2syn's observer form, Eq. 21's C_K): y^A -> y^C, such that u = K y closes
  the loop, P lft K, at each point and tick; its closed loop w -> z has the point's H2 norm (Eq. 33).

The signals' names (:class:`ChannelNames`) come from the design's schedule: the error state x_e is the
measured channels' (y_m = x_e, C_dm = I), ``du:NAME`` the increment y^C of input NAME, ``yD:NAME`` the
differentiator's output for measured channel NAME and ``e:NAME`` the regulated error (a colon: python-control
keeps the dot for its subsystems' signals). The file's fields
(:func:`design_arrays`, docs/design-export.md) are arrays of shape (N, h, rows, cols).

Any vehicle's family (core.multirate.grid_design.GridFamily): ``linearize_at(config, alpha, trim)`` is the
vehicle's linearization, (A_d, B_d, C_dm, C_dr, trim) (core.rotorcraft.design_objects and the registry's
``Vehicle.linearize`` give the helicopter's and the quadrotor's).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from core.errors import InputError
from core.multirate.structure import h2_plant
from core.periodic.interop import lifted_statespace
from core.periodic.systems import PeriodicSS, lft

#: a vehicle's linearization at a grid point: (config, alpha [rad], trim) -> (A_d, B_d, C_dm, C_dr, trim)
Linearize = Callable[..., tuple]

__all__ = ["ChannelNames", "GridPointSystems", "design_systems", "design_arrays", "write_design", "read_design",
           "DESIGN_SUFFIXES"]

#: the file types :func:`write_design` writes
DESIGN_SUFFIXES = (".mat", ".npz")


@dataclass(frozen=True)
class ChannelNames:
    """The names of the design plant's and the controller's signals, in their order."""

    w: tuple[str, ...]    # the unit-variance noises (core.multirate.structure.h2_plant)
    du: tuple[str, ...]   # the controls y^C: each input's increment
    z: tuple[str, ...]    # the weighted outputs
    yA: tuple[str, ...]   # the measurements: [y^D; Gamma_r e]

    @classmethod
    def of(cls, family: Any) -> ChannelNames:
        sch = family.schedule
        pm = sch.n_measured
        measured, regulated = sch.output_names[:pm], sch.output_names[pm:]
        inputs = sch.input_names
        return cls(
            w=tuple([f"w_x:{s}" for s in measured] + [f"w_I:{u}" for u in inputs] + [f"v_m:{y}" for y in measured]
                    + [f"v_r:{r}" for r in regulated] + [f"v_D:{y}" for y in measured]),
            du=tuple(f"du:{u}" for u in inputs),
            z=tuple([f"z_x:{s}" for s in measured] + [f"z_I:{u}" for u in inputs] + [f"z_du:{u}" for u in inputs]),
            yA=tuple([f"yD:{y}" for y in measured] + [f"e:{r}" for r in regulated]),
        )


@dataclass(frozen=True)
class GridPointSystems:
    """One grid point's design plant and controller (module docstring), at base tick ``t_s`` [s]."""

    alpha: float  # [rad]
    plant: PeriodicSS
    controller: PeriodicSS
    names: ChannelNames
    t_s: float

    @property
    def nmeas(self) -> int:
        return len(self.names.yA)

    @property
    def ncon(self) -> int:
        return len(self.names.du)

    @property
    def closed_loop(self) -> PeriodicSS:
        """P lft K: w -> z, the loop the point's H2 norm is of."""
        return lft(self.plant, self.controller, self.nmeas, self.ncon)

    def statespaces(self) -> dict[str, Any]:
        """The plant, the controller and the closed loop lifted over one period (core.periodic.interop: dt =
        h t_s, signals ``name[k]`` tick-major), as ``control.StateSpace`` objects."""
        n = self.names
        return {
            "plant": lifted_statespace(self.plant, self.t_s, n.w + n.du, n.z + n.yA, name="P"),
            "controller": lifted_statespace(self.controller, self.t_s, n.yA, n.du, name="K"),
            "closed_loop": lifted_statespace(self.closed_loop, self.t_s, n.w, n.z, name="P_lft_K"),
        }


def design_systems(family: Any, linearize_at: Linearize) -> tuple[GridPointSystems, ...]:
    """Every grid point's systems: the design plant rebuilt from the family's trims (the linearization and
    the weights it was designed with), the controller as designed."""
    cfg = family.config
    names = ChannelNames.of(family)
    out = []
    for a, tr, K in zip(family.alphas, family.trims, family.controllers):
        Ad, Bd, Cm, Cr, _ = linearize_at(cfg, float(a), tr)
        P = h2_plant(Ad, Bd, Cm, Cr, family.schedule, cfg.weights)
        if P.ninputs != len(names.w) + len(names.du) or P.noutputs != len(names.z) + len(names.yA):
            raise InputError(f"design_systems: the plant has {P.ninputs} inputs and {P.noutputs} outputs, the names "
                             f"{len(names.w) + len(names.du)} and {len(names.z) + len(names.yA)}")
        out.append(GridPointSystems(float(a), P, K, names, cfg.base_period))
    return tuple(out)


def design_arrays(family: Any, linearize_at: Linearize) -> dict[str, Any]:
    """The design file's fields (docs/design-export.md): ``alpha`` (N) [rad], ``ts`` [s], ``h``, ``nmeas``,
    ``ncon``, ``norm`` (N, Eq. 33), the plant ``P_A, P_B, P_C, P_D`` and the controller ``K_A, K_B, K_C,
    K_D``, each (N, h, rows, cols), and the signal names ``plant_inputs``, ``plant_outputs``,
    ``controller_inputs``, ``controller_outputs``."""
    points = design_systems(family, linearize_at)
    n = points[0].names
    fields: dict[str, Any] = {
        "alpha": np.array([p.alpha for p in points]), "ts": float(family.config.base_period),
        "h": int(family.schedule.h), "nmeas": points[0].nmeas, "ncon": points[0].ncon,
        "norm": np.asarray(family.norms, dtype=float),
    }
    for prefix, pick in (("P", lambda p: p.plant), ("K", lambda p: p.controller)):
        for part in "ABCD":
            fields[f"{prefix}_{part}"] = np.stack([getattr(pick(p), part) for p in points])
    fields["plant_inputs"] = np.array(n.w + n.du)
    fields["plant_outputs"] = np.array(n.z + n.yA)
    fields["controller_inputs"] = np.array(n.yA)
    fields["controller_outputs"] = np.array(n.du)
    return fields


def write_design(family: Any, path: str | os.PathLike, linearize_at: Linearize) -> Path:
    """Write :func:`design_arrays` to ``path``: MATLAB's ``.mat`` (scipy.io.savemat, version 5, names as cell
    arrays of strings) or numpy's ``.npz`` (names as string arrays, no pickled object). Written whole to a
    temporary file beside it, then renamed into place."""
    import scipy.io

    path = Path(path)
    if path.suffix not in DESIGN_SUFFIXES:
        raise InputError(f"design file {str(path)!r}: the name must end in {' or '.join(DESIGN_SUFFIXES)}")
    fields = design_arrays(family, linearize_at)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            if path.suffix == ".mat":
                mat = {k: (np.array(list(v), dtype=object) if isinstance(v, np.ndarray) and v.dtype.kind == "U" else v)
                       for k, v in fields.items()}
                scipy.io.savemat(f, mat, do_compression=True, oned_as="column")
            else:
                np.savez_compressed(f, **fields)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_design(path: str | os.PathLike) -> dict[str, Any]:
    """A design file read back (a check, and for scripts): the fields of :func:`design_arrays`, numbers as
    float64 arrays (scalars as Python numbers), names as tuples of strings. Never unpickles."""
    import scipy.io

    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            raw = {k: z[k] for k in z.files}
    elif path.suffix == ".mat":
        raw = {k: v for k, v in scipy.io.loadmat(path, squeeze_me=False).items() if not k.startswith("__")}
    else:
        raise InputError(f"design file {str(path)!r}: the name must end in {' or '.join(DESIGN_SUFFIXES)}")
    out: dict[str, Any] = {}
    for k, v in raw.items():
        if k.endswith(("_inputs", "_outputs")):
            # .npz: a string array; .mat: a cell array, each cell a one-string array
            out[k] = tuple(str(np.asarray(s).ravel()[0]) for s in np.asarray(v).ravel())
        elif k in ("ts",):
            out[k] = float(np.asarray(v).ravel()[0])
        elif k in ("h", "nmeas", "ncon"):
            out[k] = int(np.asarray(v).ravel()[0])
        elif k in ("alpha", "norm"):
            out[k] = np.asarray(v, dtype=float).ravel()
        else:
            out[k] = np.asarray(v)
    return out

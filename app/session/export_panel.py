"""The Export tab (the 3-D view as PNG, the Fig. 6 figures as PNG or PDF, the run as .npz + JSON, the
maneuver as a GIF) and the Compare tab's session file (save / load the settings as TOML).

Each export runs on a thread of its own, waits for the export turn (app.runtime.export_runner: one export at a
time across the sessions, each in its own process with a time limit) and downloads at once in the
browser that asked (one click); a copy stays in the server's export folder, whose path is never shown.
"""

from __future__ import annotations

import threading
import traceback
from pathlib import Path
from typing import Any, Callable

import numpy as np

from app.model import session_file
from app.model.state import LIMITS, Published
from app.model.suite_edit import slower_rows
from app.session.panel import DashboardHost, PanelHost
from app.view import files, maneuver
from app.view.notices import notify
from app.view.scene import maneuver_spec
from app.view.text import md_text, noise_state
from core.errors import InputError, MRTrackError

GIF_FRAMES, GIF_FPS, GIF_MAX_PX = 40, 10.0, 640  # 4 s of animation at 10 frames a second
#: the largest render decoded in the server (64 MB as RGBA; the guard takes a reply only at the size asked)
MAX_RENDER_PIXELS = 4096 * 4096
RENDER_TIMEOUT_S = 20.0  # a browser that does not answer a render request within this is an export failure


def export_title(pub: Published) -> str:
    """The exported view's, figures' and animation's title: the mission, the sensors, whether the run was flown
    with sensor noise (app.view.text.noise_state), its status."""
    s = pub.settings
    slower = slower_rows(s.design)
    return (f"{s.mission.name}: GPS every {s.design.position_period:g} s (t_s = {s.design.base_period:g} s"
            + (f"; {slower}" if slower else "") + "), "
            f"{noise_state(s.noise, seed=s.seed)}, run {pub.run.status}")


class ExportPanel:
    """``session`` gives the scene (``scene``), the playback (``playback``), the dashboard (``host``: its
    export runner, guard and export folder) and the legend roles of the view (``view_roles()``)."""

    def __init__(self, gui: Any, session: Any) -> None:
        self.session: PanelHost = session
        self.export_name = gui.add_text("file name", "", hint="the files' name; empty: the mission's name")
        px_lo, px_hi = LIMITS["png_px"]
        self.render_w = gui.add_number("PNG width [px]", 1280, min=px_lo, max=px_hi, step=1)
        self.render_h = gui.add_number("PNG height [px]", 720, min=px_lo, max=px_hi, step=1)
        specs: tuple[tuple[str, Callable[[Any], Any]], ...] = (
            ("3-D view (PNG)", self.export_view),
            ("figures (PNG)", lambda c: self.export_figures(c, "png")),
            ("figures (PDF)", lambda c: self.export_figures(c, "pdf")),
            ("run (.npz + JSON + CSV)", self.export_run),
            ("design (MATLAB .mat)", self.export_design),
            ("maneuver (GIF)", self.export_animation),
        )
        for label, fn in specs:
            b = gui.add_button(label)
            b.on_click(lambda e, fn=fn: self.start(e, fn))
        self.export_md = gui.add_markdown("each export downloads at once; a copy stays in the server's export folder")
        self.exporting = threading.Lock()  # one export of this session at a time (app.runtime.export_runner: of all, too)

    @property
    def _dash(self) -> DashboardHost:
        return self.session.host

    def stem(self, mission_name: str) -> str:
        return files.file_stem(str(self.export_name.value), mission_name)

    # -- running an export -----------------------------------------------------------------------
    def start(self, event, fn: Callable[[Any], Any]) -> None:
        """Start one export for this session's browser on a thread of its own (a render or a wait for the
        export turn never holds one of viser's callback threads, which every session shares); a second
        one while it runs is refused, and any failure is told."""
        if self.session.closed or event.client is None:
            return
        client = self.session.client
        if not self.exporting.acquire(blocking=False):
            notify(client, "not applied", "export: an export is being made already: wait for it to finish")
            return
        threading.Thread(target=self._in_turn, args=(client, fn), name="mrtrack-export", daemon=True).start()

    def _in_turn(self, client, fn: Callable[[Any], Any]) -> None:
        """The export thread: wait for the export turn, make the export, release this session's lock."""
        try:
            with self._dash.exports.turn(self._waiting):
                if not self.session.closed:
                    fn(client)
        except Exception as exc:  # noqa: BLE001 - the browser is told; a bug is also logged
            if not isinstance(exc, (MRTrackError, TimeoutError, OSError)):
                traceback.print_exc()
            if not self.session.closed:
                notify(client, "failed", f"export: {type(exc).__name__}: {exc}" if str(exc) else
                       f"export: {type(exc).__name__}")
        finally:
            self.exporting.release()

    def _waiting(self, ahead: int) -> None:
        if not self.session.closed:
            self.export_md.content = f"*waiting for other sessions' exports ({ahead} ahead)*"

    def offer(self, client, filename: str, content: bytes) -> Path:
        """Save ``content`` in the export folder and download it in ``client`` at once."""
        path = files.save(self._dash.export_dir, filename, content)
        if not self.session.closed:  # a tab closed during its export gets the file in the folder only
            client.send_file_download(path.name, content, save_immediately=True)  # one click: the file downloads
            self.export_md.content = f"downloaded {md_text(path.name)} (a copy stays in the server's export folder)"
        return path

    def _require_run(self) -> Published:
        pub = self.session.state.published
        if pub is None:
            raise InputError("nothing to export yet: the first design is still running")
        return pub

    def render_view(self, client, width: int, height: int) -> np.ndarray:
        """This browser's view rendered by the browser, (height, width, 4): the guard takes its reply only
        as a PNG of exactly this size (app.guard.client_guard.ClientGuard.expect_render)."""
        lo, hi = LIMITS["png_px"]
        w, h = int(width), int(height)
        if not lo <= w <= hi or not lo <= h <= hi:
            raise InputError(f"PNG size {width} x {height} px is outside {lo}-{hi} px")
        if w * h > MAX_RENDER_PIXELS:  # the decoded render's memory: 4 bytes a pixel
            raise InputError(f"PNG size {w} x {h} px = {w * h} pixels exceeds the budget of {MAX_RENDER_PIXELS} pixels")
        with self._dash.guard.expect_render(client.client_id, w, h):
            img = client.get_render(h, w, transport_format="png", timeout=RENDER_TIMEOUT_S)
        if img.shape[:2] != (h, w):
            raise InputError(f"the browser's render is {img.shape[1]} x {img.shape[0]} px, not the {w} x {h} px asked")
        return img

    # -- the exports -------------------------------------------------------------------------------
    def export_view(self, client) -> Path:
        pub = self._require_run()
        img = self.render_view(client, int(self.render_w.value), int(self.render_h.value))
        content = self._dash.exports.run(files.view_png, img, export_title(pub), self.session.view_roles(),
                                         self.session.scene.deviation_text())
        del img  # the decoded render: gone before the file is offered
        return self.offer(client, self.stem(pub.settings.mission.name) + "-3d.png", content)

    def export_figures(self, client, fmt: str) -> Path:
        pub = self._require_run()
        content = self._dash.exports.run(files.figure_bytes, pub.run, fmt, export_title(pub), pub.single_run)
        return self.offer(client, self.stem(pub.settings.mission.name) + f"-fig6.{fmt}", content)

    def export_animation(self, client) -> Path:
        """The maneuver as an animated GIF: GIF_FRAMES frames drawn in an export process (app.view.maneuver) from
        what the 3-D view draws, the camera following the helicopter (drawn larger) evenly through the run,
        at GIF_FPS; at most GIF_MAX_PX wide. No browser render: the view and its camera stay as they are."""
        pub = self._require_run()
        w, h = int(self.render_w.value), int(self.render_h.value)
        scale = min(1.0, GIF_MAX_PX / max(w, h))
        w, h = max(64, int(w * scale) // 2 * 2), max(64, int(h * scale) // 2 * 2)
        spec = maneuver_spec(self.session.scene, GIF_FRAMES, w, h)
        self.export_md.content = f"*drawing the maneuver: {GIF_FRAMES} frames*"
        content = self._dash.exports.run(maneuver.maneuver_gif, spec, export_title(pub), GIF_FPS)
        return self.offer(client, self.stem(pub.settings.mission.name) + "-maneuver.gif", content)

    def export_design(self, client) -> Path:
        """The design on screen as a MATLAB ``.mat`` (docs/design-export.md: each grid point's plant and
        controller; a short .m script there rebuilds ``ss`` objects), made in an export process."""
        pub = self._require_run()
        content = self._dash.exports.run(files.design_bytes, pub.settings.design, ".mat")
        return self.offer(client, self.stem(pub.settings.mission.name) + "-design.mat", content)

    def export_run(self, client) -> list[Path]:
        pub = self._require_run()
        stem = self.stem(pub.settings.mission.name) + "-run"
        # the JSON records the design settings; the single-rate run, when flown, is saved beside it;
        # written in a folder of this export's own, then each file renamed into place (files.save): two
        # sessions exporting one name at once never mix their files, and each browser gets its own bytes
        parts = self._dash.exports.run(files.run_files, stem, pub.settings, pub.run, pub.single_run)
        out = [files.save(self._dash.export_dir, name, data, within_limit=False) for name, data in parts]
        files.prune(self._dash.export_dir, keep=tuple(out))
        for p, (_, data) in zip(out, parts):
            client.send_file_download(p.name, data, save_immediately=True)
        self.export_md.content = "downloaded " + ", ".join(md_text(p.name) for p in out)
        return out


class SessionFileControls:
    """The Compare tab's "Session" folder: the full settings saved as TOML, or loaded from one.
    ``restore(settings)`` makes loaded settings the request; ``exports()`` is the Export tab's panel
    (built after this one: the Compare tab comes first)."""

    def __init__(self, gui: Any, host: PanelHost, exports: Callable[[], ExportPanel],
                 restore: Callable[[Any], None]) -> None:
        self.host, self._exports, self._restore = host, exports, restore
        with gui.add_folder("Session"):
            self.save_session = gui.add_button("save session", hint="the full settings as a TOML file")
            self.save_session.on_click(lambda e: exports().start(e, self.export_session))
            self.load_session = gui.add_upload_button("load session TOML", mime_type=".toml,text/plain")
            self.load_session.on_upload(lambda e: host.edit(e, self._load_session))
            self.session_md = gui.add_markdown("mission, sensors, weights and alpha grid in one file")

    def export_session(self, client) -> Path:
        s = self.host.state.requested
        text = session_file.session_toml(s)
        exports = self._exports()
        path = exports.offer(client, exports.stem(s.mission.name) + "-session.toml", text.encode())
        self.session_md.content = f"saved {md_text(path.name)}"
        return path

    def _load_session(self) -> None:
        f = self.load_session.value
        name = files.sanitize(f.name)
        self._restore(session_file.session_from_toml(f.content, self.host.state.requested, source=name))
        self.session_md.content = f"loaded {md_text(name)}"

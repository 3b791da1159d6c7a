"""The dashboard server: one viser server, the shared workers, and a session per browser tab.

Shape of the app:

- every browser tab that connects gets its own :class:`app.session.Session` (its settings,
  result, GUI, 3-D scene and camera, through viser's per-client ``client.gui`` and
  ``client.scene``): nothing one visitor does changes another's view;
- the sessions share what costs: one :class:`app.runtime.worker.Dispatcher` (a bounded pool of worker
  processes and the design cache), one :class:`app.runtime.study_runner.StudyRunner` (one background study
  at a time), one :class:`app.runtime.export_runner.ExportRunner` (one export process at a time), the
  :class:`app.guard.client_guard.ClientGuard` and the export folder;
- at most ``max_sessions`` sessions at once: a browser beyond that gets a "busy" page and joins
  as soon as a session frees (first come, first served; at most WAITING_PER_SESSION x
  ``max_sessions`` wait, later ones get a "full" page); a session is freed when its tab
  closes, or after ``idle_timeout_s`` without an edit or a camera move from its browser;
- at start the dispatcher designs and flies the start mission once (no browser needed), so
  the first visitor's design comes from the cache.
"""

from __future__ import annotations

import errno
import os
import socket
import threading
import time
import traceback
from collections import deque
from pathlib import Path
from typing import Any

import viser

from app.guard.budget import MESSAGE_BYTES, MemoryBudget, budget_for
from app.guard.client_guard import ClientGuard
from app.guard.memory import fix_mmap_threshold
from app.guard.websocket_limits import WebsocketLimits
from app.guard.websocket_limits import install as install_websocket_limits
from app.model.state import Published, Settings
from app.runtime.export_runner import ExportRunner
from app.runtime.study_runner import StudyEvent, StudyRunner
from app.runtime.worker import Dispatcher
from app.server.limits import IDLE_TIMEOUT_S, MAX_SESSIONS, SESSION_LIMITS, WAITING_PER_SESSION
from app.session.gps_study import NAME as STUDY_NAME
from app.session.gps_study import START_STUDY_SEEDS, StudyCache, gps_period_study, study_request
from app.session.session import Session
from app.view.notices import notify
from app.view.page import serve_page
from app.view.theme import configure_theme
from core.cache_dir import cache_root
from core.errors import InputError
from core.flight.mission import MAX_FILE_BYTES

TICK_S = 0.05  # playback step
REAP_S = 1.0  # how often idle sessions are looked for


def _bound_cache(budget: MemoryBudget) -> None:
    """A design cache in memory (a tmpfs) is held to its share of the budget: the bound the server and its
    workers read (``MRTRACK_CACHE_MB``, spawned processes inherit it) is cut, and the cache evicted to it."""
    if not budget.cache_in_memory:
        return
    from core.rotorcraft.design_cache import cache_limit_bytes, evict_cache

    limit = min(cache_limit_bytes(), float(budget.cache_bytes))
    os.environ["MRTRACK_CACHE_MB"] = f"{limit / 1e6:.3f}"
    evict_cache(limit)


def busy_text(n: int) -> str:
    taken = "the only session is" if n == 1 else f"all {n} sessions are"
    return (f"**mrtrack is busy:** {taken} in use.  \nThis page joins by itself as soon as one "
            "frees (a session ends when its tab closes or after a while without use); "
            "leave it open, or come back later.")


def full_text(n: int, waiting: int) -> str:
    return (f"**mrtrack is full:** {n} sessions are in use and {waiting} tabs are waiting already.  \n"
            "Try again later (reload the page).")


def idle_text(minutes: float) -> str:
    return (f"**Session closed** after {minutes:g} min without use, to make room for other visitors.  \n"
            "Reload the page to start a new one.")


def check_host(host: str) -> None:
    """Refuse a --host that is no address or name (InputError naming it), before any port test."""
    if not isinstance(host, str) or not host or len(host) > 253:
        raise InputError(f"--host {host!r} is not an IP address or host name")
    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError):
        raise InputError(f"--host {host!r} is not an IP address or host name that resolves "
                         "(use 127.0.0.1, or 0.0.0.0 for every interface)") from None


def port_available(host: str, port: int) -> bool:
    """True when ``host:port`` can be bound now (viser itself would silently move to another port).

    An address that is not this machine's is an InputError naming the host, not "in use"."""
    check_host(host)
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                return False
            if exc.errno == errno.EACCES:
                raise InputError(f"port {port} on {host} needs privileges: use a port above 1023") from None
            raise InputError(f"--host {host!r} cannot be bound on this machine ({exc.strerror}): "
                             "give one of its addresses, 127.0.0.1 or 0.0.0.0") from None
    return True


class _Warm:
    """The dispatcher's first job, before any browser: the start mission designed and flown once, so
    the design (and its analyses) is cached for every session."""

    def __init__(self, state) -> None:
        self.state = state

    def publish(self, pub: Published) -> None:
        with self.state.cond:
            self.state.published = pub
            self.state.cond.notify_all()

    def notify_error(self, message: str) -> None:
        with self.state.cond:
            self.state.last_error = message
            self.state.cond.notify_all()

    def show_progress(self, busy: bool, fraction: float, text: str) -> None:
        pass

    def show_analysis(self, design: Any, analysis: dict) -> None:
        pass

    def revert_request(self, request_id: int) -> None:
        pass


class Dashboard:
    def __init__(self, host: str = "127.0.0.1", port: int = 8080, export_dir: str | Path = "exports",
                 mission: str | None = None, verbose: bool = False, max_sessions: int = MAX_SESSIONS,
                 idle_timeout_s: float = IDLE_TIMEOUT_S, workers: int = 1, precompute_study: bool = True,
                 memory_budget_mb: float | None = None, vehicle: str = "xcell60", **dispatcher_options: float) -> None:
        """``vehicle``, ``mission``: what every session starts with (app.model.state.Settings.initial: the
        vehicle's start mission when ``mission`` is None). ``precompute_study``: the GPS-period study of the
        start design is flown once the start design is ready, in the study worker, and kept for every
        session (its tab then shows it at once).
        ``memory_budget_mb``: the memory every bound is derived from (app.guard.budget); None: the
        cgroup limit, else the machine's memory."""
        for name, value in (("max_sessions", max_sessions), ("idle_timeout_s", idle_timeout_s), ("workers", workers)):
            lo, hi = SESSION_LIMITS[name]
            if not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise InputError(f"{name} = {value!r} is outside {lo:g}..{hi:g}")
        self.max_sessions, self.idle_timeout_s = int(max_sessions), float(idle_timeout_s)
        if not 0 < int(port) < 65536:
            raise InputError(f"--port {port} is not a TCP port (1-65535)")
        if not port_available(host, port):
            raise InputError(f"port {port} on {host} is in use: stop what holds it or pass --port")
        self.export_dir = Path(export_dir)
        self.start_settings = Settings.initial(mission, vehicle)
        self.budget = budget_for(memory_budget_mb, self.max_sessions, int(workers), cache_root())
        _bound_cache(self.budget)
        # the page's own script (app.view.page) in front of viser's page server
        install_websocket_limits(WebsocketLimits(MESSAGE_BYTES, self.budget.max_connections, pages=serve_page))
        self.server = viser.ViserServer(host=host, port=port, label="mrtrack: multi-rate tracking design",
                                        verbose=verbose)
        if self.server.get_port() != port:
            got = self.server.get_port()
            self.server.stop()
            raise InputError(f"port {port} on {host} could not be had (viser offered {got}); pass a free --port")
        self.precompute_study = bool(precompute_study)
        try:
            self._setup(int(workers), dispatcher_options)
        except BaseException:
            self.server.stop()
            raise

    def _setup(self, workers: int, dispatcher_options: dict) -> None:
        # before any GUI exists: every client message passes the guard (docs/security.md)
        self.guard = ClientGuard(self.server, MAX_FILE_BYTES, notify=self._notify_client,
                                 on_accept=self._used).install()
        configure_theme(self.server.gui)
        self._lock = threading.Lock()
        self.sessions: dict[int, Session | None] = {}  # client id -> session (None while it is built)
        self.waiting: list[Any] = []  # clients on the busy page, first come first
        self.freed: deque[tuple[int, str]] = deque(maxlen=200)  # (client id, why) of the sessions ended, newest last
        self._stop = threading.Event()
        self.dispatcher = Dispatcher(workers=workers, max_ticks=self.budget.flight_ticks,
                                     run_cache_bytes=self.budget.flight_cache_bytes, **dispatcher_options)
        self.studies = StudyRunner()
        self.study_cache = StudyCache()  # finished GPS-period studies, for every session
        self.exports = ExportRunner()  # one export process at a time across the sessions
        fix_mmap_threshold()  # a freed result's arrays go back to the system (app.guard.memory)
        self._warm = self.dispatcher.new_state(self.start_settings)
        self.dispatcher.attach(self._warm, _Warm(self._warm))
        self.dispatcher.start()
        self._warm.request(self.start_settings)
        if self.precompute_study:
            threading.Thread(target=self._precompute_study, name="mrtrack-start-study", daemon=True).start()
        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(self._on_disconnect)
        self._clock = threading.Thread(target=self._run_clock, name="mrtrack-playback", daemon=True)
        self._clock.start()

    # -- lifecycle -----------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.server.get_port()

    def wait_ready(self, timeout: float = 90.0) -> Published:
        """Block until the start mission is designed and flown (the cache every session starts from)."""
        st = self._warm
        with st.cond:
            if not st.cond.wait_for(lambda: st.published is not None or st.last_error is not None, timeout):
                raise TimeoutError(f"the start mission was not designed within {timeout} s")
            if st.published is None:
                raise TimeoutError(f"the start mission failed: {st.last_error}")
            return st.published

    def _precompute_study(self) -> None:
        """The start design's GPS-period study (the study tab's default seeds), once the start design is
        cached: shown by every session whose design on screen it is."""
        try:
            self.wait_ready(timeout=600.0)
        except TimeoutError:
            return  # the start design failed: the dashboard tells each session so already
        request = study_request(self.start_settings, START_STUDY_SEEDS)

        def done(ev: StudyEvent) -> None:
            if ev.kind == "done":
                self.study_cache.put(request, ev.result)
                for s in self.live_sessions():
                    s.study.redraw()  # a session with no study of its own shows this one
            if ev.kind in ("done", "error", "cancelled"):
                owner.close()

        owner = self.studies.owner(done)
        if not self._stop.is_set():
            owner.submit(STUDY_NAME, gps_period_study, **request)

    def live_sessions(self) -> list[Session]:
        with self._lock:
            return [s for s in self.sessions.values() if s is not None]

    def wait_session(self, exclude: tuple = (), timeout: float = 30.0) -> Session:
        """The newest session not in ``exclude`` (sessions or client ids), once it exists."""
        skip = {x.client.client_id if isinstance(x, Session) else int(x) for x in exclude}
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            found = [s for s in self.live_sessions() if s.client.client_id not in skip]
            if found:
                return found[-1]
            time.sleep(0.02)
        raise TimeoutError(f"no new session within {timeout} s ({len(self.live_sessions())} live, "
                           f"{len(self.waiting)} waiting)")

    def stop(self) -> None:
        """Stop the sessions, the workers and the server (idempotent)."""
        if self._stop.is_set():
            return
        self._stop.set()
        for s in self.live_sessions():
            s.close()
        self.studies.stop()
        self.dispatcher.stop()
        self.server.stop()
        self._clock.join(2.0)

    # -- sessions ------------------------------------------------------------------------
    def _on_connect(self, client) -> None:
        with self._lock:
            if self._stop.is_set():
                return
            if len(self.sessions) < self.max_sessions:
                self.sessions[client.client_id] = None  # the slot is taken while the GUI is built
            else:
                # written under the lock: a promotion (which resets this GUI) cannot come before it
                configure_theme(client.gui)
                if len(self.waiting) < WAITING_PER_SESSION * self.max_sessions:
                    self.waiting.append(client)
                    client.gui.add_markdown(busy_text(self.max_sessions))
                else:
                    client.gui.add_markdown(full_text(self.max_sessions, len(self.waiting)))
                return
        self._start_session(client)

    def _start_session(self, client) -> None:
        cid = client.client_id
        try:
            session = Session(self, client, self.start_settings)
        except Exception:  # the browser left while its GUI was built, or a bug: the slot is freed
            traceback.print_exc()
            with self._lock:
                self.sessions.pop(cid, None)
            self._promote()
            return
        with self._lock:
            alive = cid in self.sessions and not self._stop.is_set()
            if alive:
                self.sessions[cid] = session
        if not alive:  # the tab closed while its session was built
            session.close()

    def _on_disconnect(self, client) -> None:
        cid = client.client_id
        with self._lock:
            session = self.sessions.pop(cid, None)
            self.waiting = [c for c in self.waiting if c.client_id != cid]
        if session is not None:
            session.close()
            self.freed.append((cid, "closed"))
        self._promote()

    def _promote(self) -> None:
        """Waiting browsers take the free slots, first come first."""
        while True:
            with self._lock:
                if self._stop.is_set() or len(self.sessions) >= self.max_sessions or not self.waiting:
                    return
                client = self.waiting.pop(0)
                if client.client_id not in self.server.get_clients():
                    continue
                self.sessions[client.client_id] = None
            client.gui.reset()  # the busy note
            self._start_session(client)

    def _free_idle(self, now: float) -> None:
        idle = [s for s in self.live_sessions() if now - s.last_active > self.idle_timeout_s]
        for s in idle:
            with self._lock:
                if self.sessions.get(s.client.client_id) is not s:
                    continue
                self.sessions.pop(s.client.client_id)
            s.close(note=idle_text(self.idle_timeout_s / 60))
            self.freed.append((s.client.client_id, "idle"))
        if idle:
            self._promote()

    def _run_clock(self) -> None:
        """Playback of every session, and the idle check, on one thread."""
        last_reap = time.monotonic()
        while not self._stop.wait(TICK_S):
            self._tick_all()
            now = time.monotonic()
            if now - last_reap >= REAP_S:
                last_reap = now
                self._free_idle(now)

    def _tick_all(self) -> None:
        # a function of its own: its loop variable must not keep a freed session alive between ticks
        for s in self.live_sessions():
            try:
                s.tick(TICK_S)
            except Exception:  # one session's playback error never stops the others
                traceback.print_exc()

    def _used(self, client_id: int, handle: Any = None, value: Any = None) -> None:
        """``value`` from this browser was accepted for ``handle``: its session is in use, and keeps the
        value until the control's callback has run (app.session.Session.arrived)."""
        session = self.sessions.get(client_id)
        if session is not None:
            session.touch()
            if handle is not None:
                session.arrived(handle, value)

    def _notify_client(self, client_id: int, message: str) -> None:
        """A refusal of the guard, to the one browser whose message it refused."""
        client = self.server.get_clients().get(client_id)
        if client is not None:
            notify(client, "not applied", message)

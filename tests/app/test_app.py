"""Dashboard pieces without a browser: port handling, validation of browser values, names, state."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from app.model.state import AppState, Settings, segment_fields, segment_from_fields
from app.view.files import sanitize
from core.errors import InputError
from core.flight.mission import load_mission


def test_taken_port_fails_instead_of_moving():
    from app.server.dashboard import Dashboard

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(InputError, match=f"port {port}"):
            Dashboard(host="127.0.0.1", port=port)
        out = subprocess.run([sys.executable, "-m", "app.cli", "serve", "--port", str(port)],
                             capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert f"port {port} on 127.0.0.1 is in use" in out.stderr


def test_segment_fields_are_validated_on_the_server():
    seg = load_mission("paper-ramp").segments[1]
    assert segment_from_fields(segment_fields(seg)) == seg
    good = segment_fields(seg)
    for key, bad, word in (
        ("duration", 0.0, "duration = 0.0 s must be positive"),
        ("duration", float("nan"), "duration"),
        ("speed", 1e9, "speed = 1000000000.0 m/s is outside"),
        ("gamma_deg", "abc", "flight-path angle gamma = 'abc' is not a number"),  # the shown name, not the key
        ("kind", "loop", "kind = 'loop' is unknown"),
    ):
        with pytest.raises(InputError, match=word.replace("(", r"\(").replace(".", r"\.")):
            segment_from_fields({**good, key: bad})


def test_file_names_are_sanitized():
    assert sanitize("../../etc/passwd") == "etc_passwd"
    assert sanitize("my run (1)") == "my_run_1"
    assert sanitize("") == "export" and sanitize("...") == "export"
    assert len(sanitize("x" * 500)) == 80


def test_requests_coalesce_to_the_newest():
    st = AppState(requested=Settings.initial())
    first = st.request(st.requested)
    assert st.request(st.requested) == first  # the same settings again: no new request
    ids = [st.update_design(position_period=round(0.02 * k, 12)) for k in range(1, 11)]
    assert ids == list(range(first + 1, first + 11))
    assert st.requested.design.position_period == pytest.approx(0.2)
    with pytest.raises(InputError, match="position_period|period"):
        st.update_design(position_period=0.03)  # not a multiple of the 0.02 s tick
    assert st.requested.design.position_period == pytest.approx(0.2)  # a refused value changes nothing


def test_noise_levels_are_validated_and_converted_to_si():
    import math

    from app.model.state import NOISE_FIELDS, check_range

    st = AppState(requested=Settings.initial())
    shown = (0.05, 1.0, 0.2, 2.0)  # m/s, deg/s, m, deg as the Sensors tab shows them
    levels = tuple(check_range(label, v) * k for (label, k), v in zip(NOISE_FIELDS, shown))
    st.update(noise_std=levels)
    assert st.requested.noise_std == pytest.approx((0.05, math.radians(1.0), 0.2, math.radians(2.0)))
    with pytest.raises(InputError, match=r"noise p \[m\] = -1 is outside the allowed range"):
        check_range("noise p [m]", -1)


@pytest.mark.parametrize("flags, words", [
    (["--max-sessions", "0"], "--max-sessions 0 sessions is outside [1, 64] sessions"),
    (["--idle-minutes", "0.05"], "--idle-minutes 0.05 min is outside [0.166667, 10080] min"),
    (["--workers", "17"], "--workers 17 processes is outside [1, 16] processes"),
])
def test_serve_session_options_out_of_range_are_named_errors(flags, words):
    out = subprocess.run([sys.executable, "-m", "app.cli", "serve", "--port", "1", *flags],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and words in out.stderr, out.stderr
    assert "Traceback" not in out.stderr


def test_the_export_folder_is_kept_within_its_limit(tmp_path, monkeypatch):
    """Every session exports into one folder: the oldest files go once it is over the limit, never the
    file just written (a visitor choosing ever new names cannot fill the disk)."""
    import os
    import time

    from app.view.files import prune, save

    monkeypatch.setenv("MRTRACK_EXPORT_MB", "0.0025")  # 2500 bytes
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "inner.bin").write_bytes(b"x" * 5000)  # not this folder's own file: left alone
    written = []
    for k in range(5):
        written.append(save(tmp_path, f"run-{k}.png", bytes([k]) * 1000))
        os.utime(written[-1], (time.time() + k, time.time() + k))  # distinct, increasing ages
    left = sorted(p.name for p in tmp_path.iterdir() if p.is_file())
    assert left == ["run-3.png", "run-4.png"]  # 2000 bytes: within 2500, the newest kept
    assert (tmp_path / "sub" / "inner.bin").stat().st_size == 5000
    # a single export above the limit stays (it is the one just written), the rest goes
    big = save(tmp_path, "big.gif", b"y" * 4000)
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["big.gif"] and big.read_bytes() == b"y" * 4000
    assert prune(tmp_path, limit_bytes=1e9) == []


def test_the_strip_shows_both_runs_on_the_same_ticks():
    import numpy as np

    from app.view.plot_data import PLOT_POINTS, strip_data
    from core.flight.simulate import SimResult

    def run(n, scale):
        t = np.arange(n) * 0.02
        p = np.column_stack([np.sin(t), np.cos(t), t]) * scale
        z = np.zeros((n, 3))
        return SimResult(t=t, x=np.zeros((n, 16)), u=np.zeros((n, 4)), p_ref=z, x_e=np.zeros((n, 12)), p_E=p,
                         lambda_E=z, alpha=np.zeros(n), segment=np.zeros(n, int), gps_t=t[:1], gps_p=z[:1],
                         status="ok")

    a, b = run(3001, 2.0), run(3001, 1.0)
    t, multi, single = strip_data(a, b)
    assert len(t) <= PLOT_POINTS + 2 and t[-1] == a.t[-1]
    np.testing.assert_allclose(multi, 2.0 * single)
    short = run(1000, 1.0)  # a single-rate run that stopped early: a gap after its end
    _, _, s = strip_data(a, short)
    assert np.isnan(s[t > short.t[-1]]).all() and np.isfinite(s[t <= short.t[-1]]).all()
    assert len(strip_data(a, None)) == 2

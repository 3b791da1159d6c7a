"""``mrtrack serve --vehicle``: every session starts with that vehicle's first view (a real server, a raw
websocket client); an unknown vehicle is one line and exit 2."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.support.servers import running_dashboard
from tests.support.sessions import raw_session

pytestmark = pytest.mark.e2e


def test_a_server_started_on_the_quadrotor_starts_every_session_with_it(tmp_path):
    from app.model.state import Settings

    for host in running_dashboard(tmp_path, vehicle="hummingbird"):
        client = raw_session(host)
        try:
            pub = client.session.state.published
            assert pub.settings == Settings.initial(vehicle="hummingbird")
            assert pub.run.meta["vehicle"] == "hummingbird" and pub.single_run is not None
            assert client.session.scene.mesh == "quadrotor"
            choice = client.uuid_of("GuiDropdownMessage", "vehicle")
            assert choice and client.session.vehicle.choice.value == "hummingbird"
        finally:
            client.close()


def test_an_unknown_vehicle_is_one_line_and_exit_2():
    out = subprocess.run([sys.executable, "-m", "app.cli", "serve", "--vehicle", "quad"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].endswith("vehicle 'quad' is unknown; valid vehicles are xcell60, "
                                                         "hummingbird")

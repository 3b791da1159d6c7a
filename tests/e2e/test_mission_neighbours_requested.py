"""The missions one step of a segment box away (app.model.neighbours.mission_neighbours), through a real
dashboard and a raw websocket client: what the panel's own callback requests for the next step of a box is
the neighbour predicted (the steps by their shown values: tests/app/model/test_mission_neighbours.py)."""

from __future__ import annotations

import pytest

from app.model.neighbours import mission_neighbours, moved_field
from app.model.state import shown_segment_fields

pytestmark = pytest.mark.e2e  # a real dashboard server and a raw websocket client


def test_the_steps_equal_what_the_panels_callback_requests(tmp_path_factory):
    """Through a real dashboard: the duration box of segment 1 moved twice by one step by a raw client sending
    the browser's text (shown + step, taken once the typing pauses); the second request is exactly the
    neighbour predicted from the first."""
    from app.model.typed_number import number_text
    from tests.support.servers import running_dashboard, session_of
    from tests.support.viser_wire import RawClient

    for host in running_dashboard(tmp_path_factory.mktemp("exports")):
        client, session = session_of(host, lambda port=host.port: RawClient(port))
        try:
            client.pump(1.0)
            box = client.uuid_of("GuiTextMessage", "duration [s]")
            m0 = session.state.requested.mission
            shown = shown_segment_fields(m0.segments[0])["duration"]
            for target in (shown + 0.5, shown + 1.0):
                before = session.state.request_id
                client.send("GuiUpdateMessage", uuid=box, updates={"value": number_text(target, digits=None)})
                for _ in range(50):
                    client.pump(0.2)
                    if session.state.request_id > before:
                        break
                assert session.state.request_id > before, "the box's step was not requested"
                if target == shown + 0.5:
                    m1 = session.state.requested.mission
                    near = mission_neighbours(m1, m0, session.state.requested.design)
            m2 = session.state.requested.mission
            assert m2 in near and moved_field(m2, m1) == (0, "duration")
        finally:
            client.close()

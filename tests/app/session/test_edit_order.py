"""app.session.edit_order.EditOrder on real viser controls (a server, no browser)."""

from __future__ import annotations

import viser

from app.session.edit_order import EditOrder


def test_a_value_viser_casts_to_the_current_one_is_not_kept():
    """An int number box: 0.4 sent for 0 is cast to 0 by viser, which then runs no callback; the order must
    not keep 0.4 to put back on a later write-back. A value that differs once cast is kept for its callback;
    a text box keeps each new text."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        number = server.gui.add_number("n", 0, step=1)
        text = server.gui.add_text("t", "0")
        for h in (number, text):
            h.on_update(lambda e: None)
        order = EditOrder()
        order.arrived(number, 0.4)
        assert number._impl.uuid not in order and not order
        order.arrived(number, 2)
        assert number._impl.uuid in order
        order.arrived(text, "0")
        assert text._impl.uuid not in order  # the text it holds
        order.arrived(text, "0.")
        assert text._impl.uuid in order and [e.value for e in order.pending()] == [2, "0."]
    finally:
        server.stop()

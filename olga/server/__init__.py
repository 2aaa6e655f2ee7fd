"""``olga serve``: Olga as a service other programs drive over TCP.

Newline-delimited JSON (docs/server.md).  The parts:

- :mod:`olga.server.token`: the random token, written 0600 into the user's runtime folder;
- :mod:`olga.server.net`: the network thread (sockets, lines, limits, authentication); it never
  touches Tcl or the session and never waits for the animation loop;
- :mod:`olga.server.safe`: one Tcl safe interpreter per client, whose only commands beyond
  pure Tcl are aliases to the ``olga::`` command table;
- :mod:`olga.server.host`: the main-thread side: runs the clients' requests between frames,
  sends the replies and pushes events (speech, marks, gestures, BML feedback);
- :mod:`olga.server.cli`: ``olga serve`` and ``olga send``.

The client library is :mod:`olga.client`.
"""

DEFAULT_PORT = 7474
PROTOCOL = 1

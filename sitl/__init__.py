"""The fake MAVLink vehicle (``python -m sitl``): a point-mass fixed-wing aircraft that speaks
MAVLink 2 like a small ArduPlane (or the project's generic contract), for tests and demos.

Layers inside: ``vehicle`` (the aircraft, pure, simulated time) with ``control``, ``auto`` and
``nav``; ``autopilot`` (its MAVLink face, messages in and out, no sockets) with ``commands``,
``setpoints``, ``telemetry`` and the mission protocol in ``mission_server``; ``server`` (the
sockets and the clock). It uses ``carrot_mav``'s core and MAVLink edge only.
"""

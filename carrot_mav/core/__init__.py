"""The pure core: geometry, mission items, guidance laws, sequencing, the point-mass model.

No I/O, no clock, no MAVLink: everything here is a function of its arguments, so it runs in
simulated time. Every other layer builds on it; it imports nothing above it.

angles, geo (frames, WGS84, gravity), shapes (Line, Orbit), mission, mav_cmd, modes, errors;
guidance (the carrot law), l1 (ArduPilot's L1 law), l1_pilot (L1 over legs, ArduPlane's
switching), legs (mission -> legs), leg_geometry, sequencer (the active leg), pilot (law by
name), follower (one control step), metrics, model (point-mass aircraft and wind).
"""

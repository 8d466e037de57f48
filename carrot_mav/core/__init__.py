"""The pure core: geometry, mission items, guidance laws, sequencing, the point-mass model.

No I/O, no clock, no MAVLink: everything here is a function of its arguments, so it runs in
simulated time. Every other layer builds on it; it imports nothing above it.
"""

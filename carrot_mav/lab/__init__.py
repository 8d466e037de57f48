"""The offline lab: simulate a mission, compare laws, sweep gains. Drives the core's model
with settings from files; no link, no clock.
"""

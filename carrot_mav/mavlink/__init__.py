"""The MAVLink edge: the link (the only pymavlink user in carrot_mav), message decoding and
encoding, and the mission protocol. Builds on the core; knows nothing of files or the app.
"""

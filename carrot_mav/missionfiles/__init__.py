"""Mission file formats, one module each; the public entry points are in
``carrot_mav.mission_files``.

- ``common``: limits, decoding, number checks and the checks every format shares.
- ``wpl``: ``QGC WPL`` text (110, and the older 100 and 120 layouts).
- ``plan``: QGroundControl ``.plan`` JSON.
- ``yaml_format`` / ``yaml_items``: the project's own YAML missions.
"""

"""Files: mission formats (QGC .plan, QGC WPL 110, the project's YAML), the configuration and
its defaults, the flight log and plots. Builds on the core; knows nothing of MAVLink links.
"""

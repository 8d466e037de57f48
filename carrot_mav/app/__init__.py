"""The application: the command line and its subcommands, the companion loop and its output
profiles. The top layer: it may import every layer below, and nothing imports it.
"""

"""The subcommands of ``carrot-mav``, one module each (``register(subparsers)`` and ``run(args)``).

``carrot_mav.app.cli`` loads them by name; they import the output contract from
``carrot_mav.app.output``, never the CLI module itself.
"""

"""CLI subcommands; each module defines ``add_parser(subparsers)`` and ``run(args, config)``.

Modules here must stay cheap to import: heavy libraries are imported inside ``run``.
"""

"""Subcommands of the ``zmpmpc`` command line, one module each (see :mod:`zmpmpc.cli`)."""

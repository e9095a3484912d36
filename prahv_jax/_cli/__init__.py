"""Subcommands of the ``prahv`` CLI, one module each (discovered automatically)."""

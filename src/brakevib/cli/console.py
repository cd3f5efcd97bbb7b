"""The terminal output of the commands: text as written, so a unit in brackets
(``speed [km/h]``, ``k [kN/m]``) stays on screen instead of being read as rich markup and
dropped; what is unstable in red."""

from __future__ import annotations


def console(**options):
    """A rich console that prints strings as they are (no markup); ``options`` go to
    :class:`rich.console.Console` (``stderr``, ``highlight``)."""
    from rich.console import Console

    return Console(markup=False, **options)


def red(text: str):
    """``text`` in red, for a table cell or :func:`rich.text.Text.assemble`."""
    from rich.text import Text

    return Text(text, style="red")

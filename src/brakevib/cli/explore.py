"""``brakevib explore``: the interactive explorer in the browser (a local Bokeh server)."""

from __future__ import annotations

import click



@click.command()
@click.option("--host", default="127.0.0.1", show_default=True,
              help="address to listen on (the default serves this machine only)")
@click.option("--port", default=5006, show_default=True, type=click.IntRange(1, 65535), help="port to listen on")
@click.option("--no-browser", is_flag=True, help="do not open a web browser on the page")
def explore(host: str, port: int, no_browser: bool) -> None:
    """Interactive explorer of the brake in the browser (a local Bokeh server).

    Sliders and fields for the brake's parameters, selectors for the friction law and its
    treatment (with eps and delta); the time response, spectrum and phase
    plane of a short run, the modes of steady sliding with their stability verdict, and
    the operating point on the pressure-speed stability map. Runs until interrupted
    (Ctrl+C).
    """
    from ..explorer import serve

    serve(host=host, port=port, open_browser=not no_browser)

"""Entry point of the ``brakevib`` command. Every user error ends as one line on stderr
and a non-zero exit status; set BRAKEVIB_DEBUG=1 to see tracebacks of internal errors."""

from __future__ import annotations

import importlib
import os
import sys

import click

from .._version import __version__
from ..errors import BrakevibError


COMMANDS: dict[str, tuple[str, str]] = {
    "basins": (".basins", "Attractors and basin fractions across a parameter, from sampled initial states; the "
                          "critical disturbance of steady sliding."),
    "bifurcation": (".bifurcation", "Bifurcation (orbit) diagram: sampled coordinate and regime against one "
                                    "parameter."),
    "continuation": (".periodic", "Continue the branch of cycles born at a Hopf point: amplitude, period and "
                                  "stability against one parameter."),
    "ensemble": (".ensemble", "Sweep a system (the brake by default) over one or two parameters: many runs in one "
                              "compiled ensemble."),
    "explore": (".explore", "Interactive explorer of the brake in the browser (a local Bokeh server)."),
    "lyapunov": (".lyapunov", "Lyapunov exponents: the spectrum by tangent dynamics and the largest by two "
                              "trajectories."),
    "paper": (".paper", "Regenerate the paper's figures (now: the single-run Figures 6-11 and 15-20)."),
    "periodic-orbit": (".periodic", "One periodic orbit by shooting: period, amplitude, Floquet multipliers, "
                                    "stability."),
    "simulate": (".simulate", "Simulate a system once (the disc brake by default) and summarise the response."),
    "stability": (".stability", "Linear stability of steady sliding (complex eigenvalue analysis)."),
    "uq": (".uq", "Squeal propensity under scatter: the probability of instability of steady sliding."),
}  # fmt: skip
"""Every command: the module that defines it, as a plain ``click.command`` named like
the command (``periodic-orbit`` -> ``periodic_orbit``), and its short help, which
``brakevib --help`` lists without importing it. :class:`LazyGroup` attaches a command
to :data:`app` when it runs or shows its help; the command modules never import this
one, so the CLI has no import cycle."""


class LazyGroup(click.Group):
    """A group whose commands are imported when one runs or shows its help, so that a
    command loads only what it uses (``brakevib --help`` lists :data:`COMMANDS`)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(COMMANDS) | set(self.commands))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in self.commands and name in COMMANDS:
            module = importlib.import_module(COMMANDS[name][0], __package__)
            self.add_command(getattr(module, name.replace("-", "_")), name)
        return self.commands.get(name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        names = self.list_commands(ctx)
        if not names:
            return
        limit = formatter.width - 6 - max(len(name) for name in names)
        rows = []
        for name in names:
            # a command not imported yet is described by a stand-in with its short help
            command = self.commands.get(name) or click.Command(name, help=COMMANDS[name][1])
            rows.append((name, command.get_short_help_str(limit)))
        with formatter.section("Commands"):
            formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="brakevib")
def app() -> None:
    """Friction-induced vibration of disc brakes: simulate, analyse, reproduce the paper."""


def _register() -> None:
    """Import every command (for tools that read ``app.commands``, e.g. the docs)."""
    for name in COMMANDS:
        app.get_command(None, name)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: the process arguments); returns the exit status."""
    try:
        app.main(args=argv, prog_name="brakevib", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort:
        return _fail("aborted", 130)
    except click.ClickException as exc:
        return _fail(exc.format_message().replace("\n", " "), exc.exit_code)
    except BrakevibError as exc:
        return _fail(str(exc).replace("\n", " "), 2)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    except Exception as exc:  # an internal error: still one line unless debugging
        if os.environ.get("BRAKEVIB_DEBUG"):
            raise
        return _fail(f"internal error: {type(exc).__name__}: {exc} (set BRAKEVIB_DEBUG=1 for a traceback)", 3)
    return 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())


def _fail(message: str, status: int) -> int:
    print(f"brakevib: error: {message}", file=sys.stderr)
    return status


if __name__ == "__main__":
    run()

"""Entry point of the ``brakevib`` command. Every user error ends as one line on stderr
and a non-zero exit status; set BRAKEVIB_DEBUG=1 to see tracebacks of internal errors."""

from __future__ import annotations

import os
import sys

import click

from .._version import __version__
from ..errors import BrakevibError


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="brakevib")
def app() -> None:
    """Friction-induced vibration of disc brakes: simulate, analyse, reproduce the paper."""


def _register() -> None:
    # each command lives in its own module; importing it adds it to ``app``
    from . import bifurcation, lyapunov, paper, simulate  # noqa: F401
    from . import stability  # noqa: F401
    from . import explore  # noqa: F401
    from . import ensemble  # noqa: F401
    from . import periodic  # noqa: F401


def main(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: the process arguments); returns the exit status."""
    _register()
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

"""mkdocs hook: register every ``brakevib`` subcommand on the click group before
mkdocs-click reads ``brakevib.cli.main:app`` (the commands attach themselves when their
modules are imported, which ``brakevib.cli.main.main`` does at run time), and put
:mod:`docs_helpers` on the path for the pages' executed examples."""

import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
HERE = str(Path(__file__).resolve().parent)


def on_config(config):
    if HERE not in sys.path:
        sys.path.insert(0, HERE)
    from brakevib.cli.main import _register

    _register()
    return config


_ROLE = re.compile(r":(?:meth|func|class|attr|mod|data|exc|obj):<code>(~(?:\w+\.)*)?([\w.]+)</code>")


def on_page_content(html, page, config, files):
    # the docstrings cross-reference in Sphinx roles (:func:`x`); mkdocstrings renders
    # them as code after a stray role name: keep the code
    # (``~a.b.C`` shows as ``C``, as Sphinx does)
    return _ROLE.sub(lambda m: f"<code>{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}</code>", html)

"""``pidkit gui``: the interactive, animated GUI of thesis Section 5.6 (cart and rotary
inverted pendulums) as a local web app.

    pidkit gui [--port P] [--no-browser]

Serves on 127.0.0.1 only (default port 5006), prints the address and opens a browser tab
unless ``--no-browser``; runs until Ctrl+C.  Offline: the page's JavaScript, CSS and maths
fonts are served by the app itself.  See ``docs/gui.md``.
"""

from __future__ import annotations

import argparse

NAME = "gui"
#: The server runs for as long as the user keeps it; each GUI action guards its own numerics
#: (gui.model.GuiModel.action) so that a numerical failure becomes a message in the page.
NUMERIC_GUARD = False


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME, help="interactive animated GUI of the cart/rotary pendulums (Section 5.6)",
        description="Serve the interactive, animated GUI of thesis Section 5.6 on 127.0.0.1.")
    p.add_argument("--port", type=int, default=5006, help="port on 127.0.0.1 (default 5006)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser tab")
    p.set_defaults(func=run)
    return p


def run(args) -> dict:
    from derive.errors import InputError
    from gui.app import serve

    try:
        url = serve(args.port, open_browser=not args.no_browser)
    except InputError as exc:  # the library names its argument, the command line its flag
        if str(exc).startswith("port "):
            raise InputError(f"--{exc}") from None
        raise
    return {"address": url, "stopped": True}


def format_text(result: dict) -> str:
    return f"pidkit gui: stopped ({result['address']})"

"""Serve the Section 5.6 GUI locally: ``pidkit gui [--port P] [--no-browser]``.

The Bokeh/Panel server listens on 127.0.0.1 only and serves its own JavaScript, CSS and MathJax
(bundled with Panel and Bokeh): nothing is fetched from the internet at run time.  Every
browser tab gets its own :class:`gui.model.GuiModel`.  ``python -m gui.app`` does the same as
``pidkit gui``.
"""

from __future__ import annotations

import argparse
import sys

ADDRESS = "127.0.0.1"
DEFAULT_PORT = 5006
TITLE = "pidkit GUI: cart and rotary inverted pendulum (thesis 5.6)"


def create_app():
    """One session: a fresh model and its view."""
    import panel as pn

    from gui.view import GuiView

    # MathJax from Bokeh's own bundle (SVG glyphs: no font files; Panel's bundled KaTeX lacks
    # its fonts offline)
    pn.extension("mathjax", notifications=False)
    return GuiView().layout


def make_server(port: int = DEFAULT_PORT):
    """The (not yet started) server on ``127.0.0.1:port``."""
    import panel as pn

    origins = [f"{ADDRESS}:{port}", f"localhost:{port}"]
    return pn.serve({"/": create_app}, port=port, address=ADDRESS, websocket_origin=origins,
                    show=False, start=False, title=TITLE, verbose=False)


def serve(port: int = DEFAULT_PORT, open_browser: bool = True) -> str:
    """Start the server, print its address, open a browser tab unless told not to, and run
    until interrupted.  Returns the address."""
    from derive.errors import InputError

    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise InputError(f"port must be an integer 1..65535, got {port!r}")
    try:
        server = make_server(port)
    except OSError as exc:
        raise InputError(f"cannot listen on {ADDRESS}:{port}: {exc.strerror or exc}") from None
    url = f"http://{ADDRESS}:{port}/"
    server.start()
    _warm_in_background()
    print(f"pidkit gui: serving on {url} (Ctrl+C to stop)", flush=True)
    if open_browser:
        import webbrowser

        server.io_loop.add_callback(lambda: webbrowser.open(url))
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return url


def _warm_in_background() -> None:
    """Derive the symbolic models and generate their code while the first page loads (a
    daemon thread; a click that needs them first simply computes them itself)."""
    import threading

    def work():
        from gui.model import warm_up

        try:
            warm_up()
        except Exception:  # noqa: BLE001 - warming is an optimisation only
            pass

    threading.Thread(target=work, name="pidkit-gui-warm-up", daemon=True).start()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gui.app", description=TITLE)
    p.add_argument("--port", type=int, default=DEFAULT_PORT)
    p.add_argument("--no-browser", action="store_true")
    a = p.parse_args(argv)
    serve(a.port, not a.no_browser)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

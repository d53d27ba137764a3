"""The interactive, animated GUI of thesis Section 5.6 (cart and rotary inverted pendulums) as a
local web app: :mod:`gui.model` (state and logic, no browser), :mod:`gui.view` (the Panel
layout bound to it), :mod:`gui.app` (the server, ``pidkit gui``).  See ``docs/gui.md``."""

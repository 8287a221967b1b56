"""``panel serve app`` serves the explorer at /app; a link's query holds the scene."""

from .page import build_page, configure

configure()
build_page().servable(title="granpack explorer: grains in a column")

"""``panel serve app`` serves the explorer at /app; a link's query holds the scene.

The page is built into the session's document before this runs, on a worker thread
(``session_build.py``, installed by ``app_hooks.py``); should it not be there (the build
failed, or this file is served without its hooks), it is built here.
"""

import panel as pn

from .page import serve_into

if not pn.state.curdoc.roots:
    serve_into(pn.state.curdoc)

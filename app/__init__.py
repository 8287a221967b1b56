"""The granpack explorer, a Panel app: ``panel serve app`` serves it at /app.

``scene`` (what a person can ask for) -> ``solve`` (the one caller of granpack) ->
``solution`` (plain numbers) -> ``views`` (each updated in place); ``explorer`` holds one
session's state, ``page`` lays it out with its controls. Importing the package does
nothing: Bokeh runs this file before ``main.py`` when it serves the directory.
"""

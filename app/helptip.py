"""The "?" beside a control's label, and the words it opens on hover or keyboard focus.

The label, its "?" (a button) and its words are one element of the page, drawn by the
browser's CSS: the words show while the "?" is hovered or has the keyboard's focus, and
Escape hides them (:mod:`app.a11y`). The button is described by the words, so that a
screen reader reads them on reaching it. Panel's ``TooltipIcon`` opened its tooltip on
hover or a click only, out of the keyboard's reach, and each was three Bokeh models
beside the label's own and its row's: a page's seven labels are 28 models fewer so
(``assets/serving.md``).
"""

from __future__ import annotations

import html

import panel as pn

#: The class of the "?" (the browser tests find it by it) and of its words.
ICON_CLASS, TIP_CLASS = "help-icon", "help-tip"
#: The class of the "?" whose words Escape has hidden, until the pointer or the focus
#: comes back to it.
DISMISSED_CLASS = "dismissed"

#: The look of the label, the "?" (a grey ring, as Panel's was) and its words: under
#: the label, over what follows it, as wide as the label's row and at least 240 px
#: (220 px leftwards beside a checkbox, whose "?" ends a 250 px row of the sidebar);
#: over the label instead for a control under its picture, near the screen's bottom edge.
HELP_CSS = f"""
.labelled {{ position: relative; font-size: 16px; line-height: 1.3; }}
.{ICON_CLASS} {{ width: 17px; height: 17px; padding: 0; margin: 0 0 0 6px;
  border: 1.5px solid #6c6c6c; border-radius: 50%; background: #fff; color: #444;
  font: bold 11px/1 sans-serif; vertical-align: 1px; cursor: help; }}
.{TIP_CLASS} {{ display: none; position: absolute; z-index: 20; left: 0;
  width: max(100%, 240px); box-sizing: border-box; top: 100%; padding: 6px 8px;
  background: #fff; color: #1a1d21; font-size: 14px; font-weight: normal;
  line-height: 1.35; border: 1px solid #9a9a9a; border-radius: 4px;
  box-shadow: 0 2px 6px rgba(0, 0, 0, 0.2); }}
.alone .{TIP_CLASS} {{ left: auto; right: 0; width: 220px; }}
.above .{TIP_CLASS} {{ top: auto; bottom: 100%; }}
.{ICON_CLASS}:hover + .{TIP_CLASS}, .{ICON_CLASS}:focus-visible + .{TIP_CLASS},
.{TIP_CLASS}:hover {{ display: block; }}
.{ICON_CLASS}.{DISMISSED_CLASS} + .{TIP_CLASS} {{ display: none; }}
"""


def tip(words: str, about: str) -> str:
    """HTML of the "?" that opens ``words``; its name says what it is ``about``. The id
    its description refers to is the same in every label: each element is drawn in a
    shadow root of its own."""
    return (f'<button type="button" class="{ICON_CLASS}" aria-label="About '
            f'{html.escape(about)}" aria-describedby="help">?</button>'
            f'<span class="{TIP_CLASS}" id="help" role="tooltip">{html.escape(words)}</span>')


def labelled(label: str, words: str | None, *, bold: bool = False,
             above: bool = False) -> str:
    """HTML of ``label`` (plain text, bold if asked) and, when there are ``words``,
    the "?" after it, whose words open under the label (over it if ``above``)."""
    text = html.escape(label)
    shown = f"<b>{text}</b>" if bold else text
    help_part = "" if words is None else tip(words, label.rstrip(":"))
    where = " above" if above else ""
    return f'<div class="labelled{where}">{shown}{help_part}</div>'


def help_pane(words: str, about: str) -> pn.pane.HTML:
    """The "?" alone, opening ``words``, beside a control that shows its own label (a
    checkbox)."""
    return pn.pane.HTML(f'<div class="labelled alone">{tip(words, about)}</div>',
                        stylesheets=[HELP_CSS], margin=(0, 4), align="center")


def label_pane(label: str, words: str | None, *, bold: bool = True, above: bool = False,
               **params: object) -> pn.pane.HTML:
    """``label`` (in bold unless asked), its "?" after it, as one pane: a button
    group's label, or a number box's."""
    return pn.pane.HTML(labelled(label, words, bold=bold, above=above),
                        stylesheets=[HELP_CSS], **params)

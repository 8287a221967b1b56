"""Every stylesheet of the app that names Bokeh's CSS classes (``.bk-...``) or the inner
elements of Panel's layouts, in one place.

Bokeh's class names and Panel's inner elements are not an API: a release may rename
them. Kept here, a renamed one shows in one module, and the browser tests
(``tests/browser/``), which measure the page as drawn, fail on a layout it breaks.
"""

from __future__ import annotations

#: Fonts sized for a projector, inside each control's shadow root: labels, slider
#: titles, inputs and buttons.
PROJECTOR_CSS = """
:host { --base-font: 16px; }
.bk-input-group label, label, .bk-slider-title { font-size: 16px; font-weight: 600; }
input, select, .bk-btn { font-size: 16px !important; }
"""

#: A number box with no spin arrows from its first paint, a slider's or one of its own
#: (the seed's). :data:`FOCUS_CSS` hides them too, but only once the page's access layer
#: reaches the box's shadow root (up to 1.5 s after it is drawn); until then Bokeh's
#: 30 px arrows covered the last digit of a box left narrow by a long label ("15" read
#: "1$"), and were drawn over the seed's box as its fold opened.
NUMBER_BOX = ".bk-input-group .bk-spin-btn { display: none !important; }"

#: A slider's number box, besides :data:`NUMBER_BOX`: borderless and bold beside its
#: slider, as Panel draws the box of its own editable slider (its ``editable_slider.css``:
#: the box is Bokeh's own here, which Panel's stylesheets do not reach), its value
#: right-aligned, so that the values line up under each other.
SLIDER_BOX = (":host(.slider-edit) .bk-input-group .bk-input { border: 0; border-radius: 0; "
              "min-height: 0; padding-left: 0; padding-right: 0; font-weight: bold; "
              "box-shadow: unset; text-align: right; } "
              ":host(.slider-edit) .bk-input-group .bk-spin-wrapper { display: contents; }")

#: The lesson's buttons, in type a room reads.
LESSON_BUTTON = ".bk-btn { font-size: 17px !important; padding: 4px 14px; }"

#: Tab names wrap onto a second line rather than push the page sideways; their size is
#: the tabs' own, there from the first layout.
NARROW_TABS = (".bk-header, .bk-headers-wrapper, .bk-headers { flex-wrap: wrap; "
               "overflow: visible; } .bk-headers { display: flex; } "
               ".bk-tab { padding: 4px 8px; font-size: 15px; }")

#: A legend under its plot (``app.views.legend``'s markup), its rows side by side in one
#: or two lines, so that the plot keeps the height.
ROW_LEGEND = (".legend { display: flex; flex-wrap: wrap; column-gap: 16px; row-gap: 2px; } "
              ".legend > div { margin: 0 !important; }")

#: A button group whose buttons wrap onto a second line on a narrow screen, never
#: wider than it (the silo's five bulk solids on a phone).
WRAP_BUTTONS = (".bk-btn-group { flex-wrap: wrap; } "
                ".bk-btn-group > .bk-btn { flex: 1 0 auto; }")

#: The look of the page's CSV buttons (Panel's light buttons), on Bokeh's own button.
LIGHT_BUTTON = (".bk-btn-light { background-color: #f3f3f3; color: #1a1d21; } "
                ".bk-btn-light:hover { background-color: #e2e2e2; }")

#: The look of Panel's primary buttons (its blue, 5.2:1 under white text), on Bokeh's own
#: buttons (the presets'): Bokeh's lighter blue holds white text at 3.6:1 only.
PRIMARY_BUTTON = (".bk-btn.bk-btn-primary { background-color: var(--panel-primary-color, "
                  "#0072b5); border: 1.2px solid transparent; color: #fff; } "
                  ".bk-btn.bk-btn-primary:hover { background-color: #005e96; } "
                  ".bk-btn:active { transform: scale(0.98); }")

#: A focus ring of 3 px in a dark orange (5.4:1 on white) around whatever the keyboard
#: reaches, inside every shadow root; the number boxes' 8 px spin buttons are hidden
#: (arrow keys step the value) so that a control is one tab stop, not three.
FOCUS_CSS = """
:focus-visible, .noUi-handle:focus { outline: 3px solid #b3400a !important;
  outline-offset: 2px !important; }
.bk-spin-btn { display: none !important; }
"""
#: Bokeh's tabs (``Tabs``), the shown one's class, and a slider's handle (noUiSlider).
TAB, ACTIVE_TAB, SLIDER_HANDLE = ".bk-tab", "bk-active", ".noUi-handle"
#: Panel's HTML pane.
HTML_PANE = ".bk-panel-models-markup-HTML"
#: The button of a Panel ``Card``'s header, which folds and unfolds it.
CARD_HEADER = ".card-header"
#: The element inside a Panel ``FlexBox``'s shadow root that lays its items out (its id
#: begins with "flexbox").
FLEXBOX_INNER = "div[id^='flexbox']"

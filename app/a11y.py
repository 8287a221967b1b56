"""What the page needs for a keyboard and a screen reader that Panel 1.9 does not give.

Bokeh's ``Tabs`` draws its tabs as plain elements that no key opens, with no roles, and
Panel hides an inactive tab with ``aria-hidden`` while its controls stay focusable; a
slider's handle and a number box have no name. :class:`Access`, a component with no
look of its own, mends these in the browser, through the shadow roots Panel draws each
part in, whenever the page changes:

* the tabs of a tab strip become the ARIA tab pattern: ``role="tablist"``, ``"tab"``
  (``aria-selected``, one tab stop) and ``"tabpanel"``; arrow keys, Home and End move
  between tabs, Enter or Space opens one; a hidden panel is ``inert``;
* every control's handle and box is named by its label (``labels``), and a button
  its hover title (``titles``: the preset buttons, Bokeh's own, have none);
* the page's main column is the ``main`` landmark, and a pane that scrolls (a long
  legend or notice) is a region the keyboard reaches;
* a part marked :data:`DIMMED_CLASS` (a lesson's pictures before "Show me") is
  ``inert``: no tab stop, nothing read aloud;
* a card opened from its header keeps the focus there: the card draws its header again
  when its parts first arrive (they are made when first unfolded), and the focus fell
  to the page, so that the next Tab came back to the header;
* Escape hides the words of a "?" (:mod:`app.helptip`) that is hovered or focused;
* every shadow root gets the focus ring of :data:`~app.bokeh_css.FOCUS_CSS`.

It is a ``ReactiveHTML`` with a script, like the status line's parts
(``app.views.status``), not an ES-module component: the page then has none, and the
browser does not start its module loader (es-module-shims) for each page, about a
tenth of the time to the first painted picture.
"""

from __future__ import annotations

from typing import ClassVar

import param
from panel.reactive import ReactiveHTML

from .bokeh_css import ACTIVE_TAB, CARD_HEADER, FOCUS_CSS, HTML_PANE, SLIDER_HANDLE, TAB
from .helptip import DISMISSED_CLASS, ICON_CLASS

#: The class of a part shown too faint to read, and made inert while it is.
DIMMED_CLASS = "dimmed"
#: The class of the page's pictures, the part a lesson dims.
PICTURES_CLASS = "pictures"

#: The mending, run once the component is drawn (its script: ``model``, ``data``,
#: ``state`` and ``view`` are Panel's).
_RENDER = f"""
    const TAB = "{TAB}", ACTIVE = "{ACTIVE_TAB}", PANE = "{HTML_PANE}",
          HANDLE = "{SLIDER_HANDLE}", DIMMED = "{DIMMED_CLASS}",
          PICTURES = ".{PICTURES_CLASS}", HEADER = "{CARD_HEADER}",
          ICON = "{ICON_CLASS}", DISMISSED = "{DISMISSED_CLASS}";
    """ + """
    function roots(root, out) {
      out.push(root);
      for (const el of root.querySelectorAll("*")) if (el.shadowRoot) roots(el.shadowRoot, out);
      return out;
    }
    function deep(root, selector, out) {
      for (const el of root.querySelectorAll(selector)) out.push(el);
      for (const el of root.querySelectorAll("*"))
        if (el.shadowRoot) deep(el.shadowRoot, selector, out);
      return out;
    }
    let strips = 0;
    function tabs(strip) {
      const root = strip.getRootNode();
      const tabs = Array.from(strip.querySelectorAll(TAB));
      const panels = Array.from(root.children).filter(
        (el) => !["STYLE", "LINK"].includes(el.tagName) && !el.contains(strip));
      if (!strip.id) strip.id = `tablist-${strips++}`;
      strip.setAttribute("role", "tablist");
      tabs.forEach((tab, i) => {
        const on = tab.classList.contains(ACTIVE), id = `${strip.id}-tab-${i}`;
        tab.id = id;
        tab.setAttribute("role", "tab");
        tab.setAttribute("aria-selected", on ? "true" : "false");
        tab.tabIndex = on ? 0 : -1;
        const panel = panels[i];
        if (panel) {
          panel.id = `${strip.id}-panel-${i}`;
          tab.setAttribute("aria-controls", panel.id);
          panel.setAttribute("role", "tabpanel");
          panel.setAttribute("aria-labelledby", id);
          panel.inert = panel.getAttribute("aria-hidden") === "true";
        }
      });
      if (strip._keys) return;
      strip._keys = true;
      strip.addEventListener("keydown", (event) => {
        const all = Array.from(strip.querySelectorAll(TAB));
        const at = all.indexOf(event.target.closest(TAB));
        if (at < 0) return;
        const to = {ArrowRight: at + 1, ArrowDown: at + 1, ArrowLeft: at - 1, ArrowUp: at - 1,
                    Home: 0, End: all.length - 1}[event.key];
        if (to !== undefined) {
          event.preventDefault();
          const next = all[(to + all.length) % all.length];
          all.forEach((t) => { t.tabIndex = t === next ? 0 : -1; });
          next.focus();
        } else if (event.key === "Enter" || event.key === " ") {
          event.preventDefault();
          event.target.closest(TAB).click();
        }
      });
    }
    function name(host, label) {
      for (const el of deep(host.shadowRoot || host, `${HANDLE}, input, select`, [])) {
        if (el.type === "radio") continue;
        if (!el.getAttribute("aria-label")) el.setAttribute("aria-label", label);
      }
    }
    view.el.style.display = "none";
    const sheet = new CSSStyleSheet();
    sheet.replaceSync(data.focus_css);
    document.adoptedStyleSheets = [...document.adoptedStyleSheets, sheet];
    const mend = () => {
      for (const root of roots(document, [])) {
        if (root !== document && !root._ring) {
          root.adoptedStyleSheets = [...root.adoptedStyleSheets, sheet];
          root._ring = true;
        }
        // The strip is the tabs' parent (Bokeh 3.9 draws no wrapper of its own).
        const strips = new Set(Array.from(root.querySelectorAll(TAB), (t) => t.parentElement));
        for (const strip of strips) tabs(strip);
        for (const main of root.querySelectorAll(".main")) main.setAttribute("role", "main");
        for (const part of root.querySelectorAll(PICTURES))
          part.inert = part.classList.contains(DIMMED);
        // A pane that scrolls (a long legend, a long notice) is reached by the
        // keyboard, to scroll it.
        for (const [selector, label] of [[PANE, "legend"], [".notice", "notice"]]) {
          for (const pane of root.querySelectorAll(selector)) {
            if (pane.scrollHeight > pane.clientHeight + 1 && pane.tabIndex < 0) {
              pane.tabIndex = 0;
              pane.setAttribute("role", "region");
              pane.setAttribute("aria-label", label);
            }
          }
        }
        for (const [css, label] of Object.entries(data.labels))
          for (const host of root.querySelectorAll(`.${css}`)) name(host, label);
        for (const [css, title] of Object.entries(data.titles))
          for (const host of root.querySelectorAll(`.${css}`)) {
            const button = (host.shadowRoot || host).querySelector("button");
            if (button && !button.title) button.title = title;
          }
      }
    };
    let pending = false;
    const soon = () => {
      if (pending) return;
      pending = true;
      setTimeout(() => { pending = false; mend(); }, 200);
    };
    // Panel redraws parts of the page in shadow roots a document observer does not
    // see: a slow poll catches those, clicks and keys mend at once.
    mend();
    state.poll = setInterval(mend, 1500);
    state.soon = soon;
    document.addEventListener("click", soon, true);
    document.addEventListener("keyup", soon, true);
    // A card's header drawn again while it held the focus (its parts arriving): the
    // new header takes the focus back, if nothing else took it meanwhile (within 10 s:
    // a busy room may take seconds to send the parts).
    state.keep = (event) => {
      const header = event.composedPath().find(
        (el) => el instanceof Element && el.matches(HEADER));
      const host = header && header.getRootNode().host;
      if (!host) return;
      let tries = 0;
      const look = setInterval(() => {
        const now = host.shadowRoot.querySelector(HEADER);
        const lost = !document.activeElement || document.activeElement === document.body;
        if (now && now !== header && lost) now.focus();
        if ((now && now !== header) || ++tries > 100) clearInterval(look);
      }, 100);
    };
    document.addEventListener("click", state.keep, true);
    // Escape hides the words of a "?" hovered or focused, until the pointer or the
    // focus comes back to it (WCAG 1.4.13: dismissible without moving either).
    state.dismiss = (event) => {
      if (event.key !== "Escape") return;
      for (const icon of deep(document, `.${ICON}`, []))
        if (icon.matches(":hover, :focus")) icon.classList.add(DISMISSED);
    };
    state.undismiss = (event) => {
      for (const el of event.composedPath())
        if (el instanceof Element && el.classList.contains(ICON)) el.classList.remove(DISMISSED);
    };
    document.addEventListener("keydown", state.dismiss, true);
    document.addEventListener("mouseover", state.undismiss, true);
    document.addEventListener("focusin", state.undismiss, true);
    """


class Access(ReactiveHTML):
    """Roles, names, keys and the focus ring of the page (see the module)."""

    labels = param.Dict(default={}, doc="Each control's name, by its CSS class.")
    titles = param.Dict(default={}, doc="Each button's hover title, by its CSS class.")
    focus_css = param.String(FOCUS_CSS)

    _template = '<div id="access"></div>'
    _scripts: ClassVar[dict[str, str]] = {
        "render": _RENDER,
        "remove": """clearInterval(state.poll);
          document.removeEventListener("click", state.soon, true);
          document.removeEventListener("keyup", state.soon, true);
          document.removeEventListener("click", state.keep, true);
          document.removeEventListener("keydown", state.dismiss, true);
          document.removeEventListener("mouseover", state.undismiss, true);
          document.removeEventListener("focusin", state.undismiss, true);""",
    }
    _stylesheets: ClassVar[list[str]] = [":host { display: none; }"]

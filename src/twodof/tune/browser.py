"""What the design page reads from the browser, and the guard around its callbacks.

Every value the browser sends is untrusted: the browser can set any property of any
model (a Select's value and its options too). So the page keeps its own record of the
choices it offered and reads a choice only if it is one of them (:meth:`Browser._choice`),
reads typed text only up to a length and without NUL characters (:meth:`Browser._text`),
and turns every file name into a path only through :meth:`Browser._target`; whatever else
goes wrong in a callback is a message on the page (:func:`guarded`), never an exception in
the server's loop.
"""

from __future__ import annotations

import functools
import html
import logging
from pathlib import Path

from . import model as M

#: the longest text a field is read with (a file name may be 4096 bytes on Linux)
MAX_TEXT = 4096
#: choices the page offers beyond its widgets' own: robots whose joints the page can
#: model (rigid kinds and the URDF arms), the robot choice that reads a URDF file, the
#: digital methods of Table B.1
RIGID = ("scara4", "planar2", "ur3", "ur5", "ur10", "panda")
URDF_CHOICE = "URDF file…"
DIGITAL_METHODS = ("tustin", "zoh", "backward", "forward", "matched", "impulse")
#: the page's one logger (every module of the page writes to it, under the name a
#: logging configuration knows it by)
log = logging.getLogger("twodof.tune.page")


def guarded(method):
    """A callback of the page that cannot raise into Bokeh's loop (Bokeh would log a
    traceback and the browser would get an error reply): an exception no check of the page
    caught is shown on the page as an internal error, to be reported.

    Parameters
    ----------
    method : callable
        A method of the page, ``method(self, *args)``.

    Returns
    -------
    callable
        The method wrapped: an :class:`Exception` it raises is logged (warning, on the
        page's logger) and shown by ``self._show_error``; the call then returns None.
    """
    @functools.wraps(method)
    def call(self, *args):
        try:
            return method(self, *args)
        except Exception as e:     # noqa: BLE001 - the page must stay up whatever failed
            log.warning("design page: %s in %s: %s", type(e).__name__, method.__name__, e)
            self._show_error(f"<b>Internal error ({type(e).__name__} in {method.__name__}, a "
                             "check twodof lacks; please report it):</b> "
                             f"{html.escape(str(e)[:300])}")
    return call


class Browser:
    """The page's reads of its widgets (a mixin of :class:`twodof.tune.page.Page`, which
    holds the widgets `w` by key, the choices it offered `_offered` and the working
    folder `workdir`)."""

    w: dict
    _offered: dict
    workdir: Path

    def _title(self, key) -> str:
        return getattr(self.w[key], "title", None) or key

    def _offer(self, key, options, value):
        """Offer `options` in the Select `key` (and show `value`), and remember them."""
        self._offered[key] = tuple(options)
        self.w[key].options = list(options)
        self.w[key].value = value

    def _choice(self, key) -> str:
        """The value of a choice widget, if it is one the page offered: the browser can send
        any value (a Select's is Bokeh's AnyRef: a path, a number, a list), and change the
        options it shows as well."""
        v = self.w[key].value
        if not (isinstance(v, str) and v in self._offered[key]):
            raise M.TuneInputError(f"{self._title(key)}: {repr(v)[:80]} is not one of the "
                                   "choices this page offered")
        return v

    def _active(self, key) -> list:
        """The checked boxes of a CheckboxGroup, if they are boxes the page offered."""
        act = list(self.w[key].active)
        bad = [i for i in act if i not in self._offered[key]]
        if bad:
            raise M.TuneInputError(f"{self._title(key)}: box {bad[0]!r} is not one this page "
                                   "offered")
        return act

    def _text(self, key) -> str:
        """A text field's value: at most MAX_TEXT characters and no NUL character."""
        t = self.w[key].value
        if len(t) > MAX_TEXT:
            raise M.TuneInputError(f"{self._title(key)}: {len(t)} characters, more than the "
                                   f"{MAX_TEXT} a field takes")
        if "\x00" in t:
            raise M.TuneInputError(f"{self._title(key)}: cannot hold a NUL character")
        return t

    def _target(self, text: str) -> Path:
        """The path of a file inside the working folder the server was started in: the page
        reads and writes nowhere else (anyone who can reach the port can press Save). The
        name must name a file: not empty, not the folder itself or another folder ('.',
        '..', 'sub/', an existing directory), not leaving the folder once resolved (an
        absolute path, '..', a symbolic link pointing out), no NUL character."""
        t = text.strip()
        if not t:
            raise M.TuneInputError("give a file name")
        if "\x00" in t or len(t) > MAX_TEXT:
            raise M.TuneInputError("a file name cannot hold a NUL character or be that long")
        if t.endswith("/") or t.rsplit("/", 1)[-1] in (".", ".."):
            raise M.TuneInputError(f"{t}: names a folder, not a file")
        p = self.workdir / t
        try:
            real = p.resolve()
        except (OSError, RuntimeError) as e:
            raise M.TuneInputError(f"{t}: {e}") from None
        if self.workdir not in real.parents:
            raise M.TuneInputError(f"{t}: outside the working folder {self.workdir}")
        if real.is_dir():
            raise M.TuneInputError(f"{t}: names a folder, not a file")
        # the path as named (not resolved): the writer refuses a symbolic link there
        return p

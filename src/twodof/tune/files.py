"""The design page's Save and Load: controller files in the working folder only.

Save writes the design drawn (and, if asked, its digital equivalent by Table B.1) and
nothing while the page shows an error; Load puts an LQR design's plant and choices on the
page and designs it again, and shows any other controller's coefficients.
"""

from __future__ import annotations

import html
import math
from pathlib import PurePosixPath

import numpy as np

from ..control.digitize import discretize
from ..ctrlfile import load_controller, save_controller
from ..errors import TwoDOFError
from . import model as M
from .browser import Browser, guarded
from .readout import roots_text


class Files(Browser):
    """Save and Load of the page (a mixin of :class:`twodof.tune.page.Page`: it reads the
    design shown, `view`, and designs again with `update`)."""

    @guarded
    def save(self):
        """Save the design drawn to the file named, in the working folder (Save).

        With "also save the digital controller" checked, its digital equivalent by the
        chosen method of Table B.1 at the sample time T (s) goes beside it, to
        ``<stem>-digital<suffix>``. Nothing is saved while the page shows an error. The outcome,
        or why nothing (or only part) was saved, is shown under the button; a bad input
        or a file that cannot be written is a message there, never an exception.
        """
        if self.view is None or self._failed:
            self._save_text("not saved: the page shows an error, so its inputs are not the "
                            "design drawn; fix them first", bad=True)
            return
        done = []
        try:
            name = self._text("save_path").strip()
            path = self._target(name)
            ctrl = self.view.ctrl
            dc = dpath = None
            if 0 in self._active("digital"):
                T = M.parse_one(self._text("T"), "T")
                dc = discretize(ctrl, T, self._choice("method"))
                # the digital file's name from the name given, through the same check
                stem = PurePosixPath(name)
                dpath = self._target(str(stem.with_name(stem.stem + "-digital" + stem.suffix)))
            done.append(save_controller(ctrl, path, user_path=True))
            if dc is not None:
                done.append(save_controller(dc, dpath, user_path=True))
        except (TwoDOFError, OSError, ArithmeticError) as e:
            wrote = (" (written: " + ", ".join(str(p) for p in done) + ")") if done else ""
            self._save_text(f"not saved: {e}{wrote}", bad=True)
            return
        names = " and ".join(f"<code>{html.escape(str(p))}</code>" for p in done)
        self.save_msg.text = f"<span id='saved'>saved {names}</span>"

    def _save_text(self, text, bad=False):
        style = " style='color:#b00020'" if bad else ""
        self.save_msg.text = f"<span id='file_msg'{style}>{html.escape(text[:600])}</span>"

    @guarded
    def load(self):
        """Load the controller file named, in the working folder (Load).

        An LQR 2DOF design's plant and choices are put on the page and designed again, and
        the message says whether the page then shows the file's controller; any other
        controller's h, q, k are shown, not redesigned. A file that cannot be read is a
        message under the button, never an exception.
        """
        try:
            ctrl = load_controller(self._target(self._text("load_path")))
        except (TwoDOFError, OSError) as e:
            self._save_text(f"not loaded: {e}", bad=True)
            return
        data = getattr(ctrl, "data", None)
        if data is not None and getattr(data, "rho", None) is not None and \
                getattr(ctrl, "num", None) is not None:
            self._show_design(ctrl, data)
            return
        text = ", ".join(f"{n}: [{', '.join(f'{x:.6g}' for x in getattr(ctrl, n))}]"
                         for n in ("h", "q", "k"))
        self._save_text(f"loaded {type(ctrl).__name__} {getattr(ctrl, 'name', '')}: {text} "
                        "(not an LQR design: shown, not redesigned)")

    def _show_design(self, ctrl, data):
        """Put an LQR design's plant and every design choice on the page, design it again
        and say whether the page now shows the file's controller."""
        w = self.w
        fmt = lambda p: " ".join(repr(float(x)) for x in p)  # noqa: E731
        self._syncing = True
        try:
            w["source"].value = "transfer function"
            w["num"].value, w["den"].value = fmt(ctrl.num), fmt(ctrl.den)
            for which, v in (("rho", data.rho), ("sigma", data.sigma)):
                if v is None:
                    continue
                w[which].value = repr(float(v))
                sl, lv = w["log_" + which], math.log10(v)
                sl.start, sl.end = min(sl.start, math.floor(lv)), max(sl.end, math.ceil(lv))
                sl.value = lv
            if data.reference in ("step", "ramp", "sine"):
                w["reference"].value = data.reference
            if data.w0 is not None:
                w["w0"].value = repr(float(data.w0))
            w["poles"].value = data.poles if data.poles in ("extended", "separate") \
                else "extended"
            if data.delta_r is not None:
                w["delta_r"].value = fmt(data.delta_r)
            w["a_bar"].value = data.a_bar_method
            # a design with given observer roots records no sigma: the roots are the file's
            w["observer"].value = "" if data.sigma is not None else \
                roots_text(ctrl.observer_poles).replace(", ", " ")
        finally:
            self._syncing = False
        self._pending = False
        self.update()
        v = self.view
        same = v is not None and not self._failed and all(
            np.allclose(getattr(v.ctrl, n), getattr(ctrl, n), rtol=1e-9, atol=0)
            for n in ("h", "q", "k"))
        self._save_text("loaded the design: the page shows it, designed again from its "
                        "plant and choices" if same else
                        "loaded the file, but the page's design differs from it (see the "
                        "message above)", bad=not same)

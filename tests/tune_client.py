"""Drive the design page as a browser would, without one (test helpers, not tests).

:class:`DocPage` holds a :class:`twodof.tune.page.Page` on a bare Bokeh Document and sends it
changes the way the server's WebSocket handler does (``doc.apply_json_patch`` of a
PATCH-DOC from the browser: a model's property, or a button's click as a bokeh_event), then
runs the next-tick callbacks the server's loop would run. :class:`WSClient` speaks Bokeh's
protocol to a running ``twodof tune`` over a real WebSocket: it can send what no BokehJS
would (a value of the wrong type, a choice the page never offered).
"""

from __future__ import annotations

import asyncio
import json
import re
import urllib.request

from bokeh.core.serialization import Serializer
from bokeh.document import Document

from twodof.tune.page import Page


def encode(value):
    """A Python value as the browser's JSON has it (NaN as {"type": "number", ...})."""
    return Serializer().encode(value)


def change(model, attr, value, *, raw=False) -> dict:
    """The PATCH-DOC event of the browser setting `model.attr` (raw: `value` is already
    the JSON sent)."""
    return {"kind": "ModelChanged", "model": {"id": model if isinstance(model, str)
                                              else model.id},
            "attr": attr, "new": value if raw else encode(value)}


def click(model) -> dict:
    """The PATCH-DOC event of a button's click."""
    mid = model if isinstance(model, str) else model.id
    return {"kind": "MessageSent", "msg_type": "bokeh_event",
            "msg_data": {"type": "event", "name": "button_click",
                         "values": {"type": "map", "entries": [["model", {"id": mid}]]}}}


class DocPage:
    """A page on a bare Document, changed as the browser changes it."""

    def __init__(self, workdir):
        self.doc = Document()
        self.page = Page(self.doc, workdir)
        self.w = self.page.w

    def send(self, *events):
        """Apply events as the server applies a PATCH-DOC from the browser, then run the
        next-tick callbacks (the evaluation a change asks for)."""
        self.doc.apply_json_patch({"events": list(events)}, setter=self)
        self.settle()

    def set(self, key, value, **kw):
        self.send(change(self.w[key], "value" if key != "digital" else "active", value, **kw))

    def press(self, key):
        self.send(click(self.w[key]))

    def settle(self, rounds=20):
        for _ in range(rounds):
            cbs = list(self.doc.session_callbacks)
            if not cbs:
                return
            for cb in cbs:
                cb.callback()
        raise AssertionError("the page keeps asking for evaluations")

    # what the page shows
    @property
    def error(self) -> str:
        return self.page.error.text

    def shown(self, elem_id) -> str:
        """The text of the element `elem_id` in the readout's HTML (as the browser shows it)."""
        m = re.search(rf"id='{re.escape(elem_id)}'>(?:<b>)?(.*?)<", self.page.readout.text)
        return m.group(1) if m else ""

    @property
    def evaluation(self) -> int:
        return int(self.shown("evaluation"))


class WSClient:
    """One browser session of a running server over Bokeh's WebSocket protocol: GET the
    page for its token, connect, pull the document (for the models' ids), then send
    PATCH-DOC messages and read what the server sends back."""

    def __init__(self, url, host=None):
        self.url = url
        req = urllib.request.Request(url, headers={"Host": host} if host else {})
        with urllib.request.urlopen(req, timeout=60) as r:
            page = r.read().decode()
        self.token = re.search(r'"token":"([^"]+)"', page).group(1)
        self.ids, self.texts, self._n = {}, {}, 0
        self.loop = asyncio.new_event_loop()
        self.ws = None

    def run(self, coro, timeout=60):
        return self.loop.run_until_complete(asyncio.wait_for(coro, timeout))

    def connect(self):
        from tornado.websocket import websocket_connect

        async def go():
            self.ws = await websocket_connect(self.url.replace("http", "ws", 1) + "ws",
                                              subprotocols=["bokeh", self.token])
            hdr, _ = await self._recv()
            assert hdr["msgtype"] == "ACK", hdr
            await self._send("PULL-DOC-REQ", {})
            hdr, content = await self._recv()
            assert hdr["msgtype"] == "PULL-DOC-REPLY", hdr
            self._walk(content)
        self.run(go())
        return self

    def _walk(self, o):
        if isinstance(o, dict):
            a = o.get("attributes")
            if o.get("type") == "object" and isinstance(a, dict):
                if a.get("name"):
                    self.ids[a["name"]] = o["id"]
                if isinstance(a.get("text"), str):
                    self.texts[o["id"]] = a["text"]
            for v in o.values():
                self._walk(v)
        elif isinstance(o, list):
            for v in o:
                self._walk(v)

    async def _send(self, msgtype, content):
        self._n += 1
        for part in ({"msgid": f"t{self._n}", "msgtype": msgtype}, {}, content):
            await self.ws.write_message(json.dumps(part))

    async def _recv(self):
        parts = []
        while len(parts) < 3:
            m = await self.ws.read_message()
            if m is None:
                raise ConnectionError("the server closed the WebSocket")
            parts.append(m)
        hdr = json.loads(parts[0])
        for _ in range(hdr.get("num_buffers", 0)):     # a buffer: its header, then bytes
            await self.ws.read_message()
            await self.ws.read_message()
        return hdr, json.loads(parts[2])

    def _take(self, content):
        for ev in content.get("events", []):
            if ev.get("kind") == "ModelChanged" and ev.get("attr") == "text" and \
                    isinstance(ev.get("new"), str):
                self.texts[ev["model"]["id"]] = ev["new"]

    def patch(self, *events, wait_for=None, until=None, timeout=60):
        """Send a PATCH-DOC; read until its OK (or ERROR) reply, then, with `wait_for`,
        until the text of the Div named so changes, with `until`, until until(self) is
        true. Returns the reply's msgtype."""
        before = self.text(wait_for) if wait_for else None
        done = until or (lambda c: wait_for is None or c.text(wait_for) != before)

        async def go():
            await self._send("PATCH-DOC", {"events": list(events)})
            mid, reply = f"t{self._n}", None
            while True:
                hdr, content = await self._recv()
                if hdr["msgtype"] == "PATCH-DOC":
                    self._take(content)
                elif hdr["msgtype"] in ("OK", "ERROR") and hdr.get("reqid") == mid:
                    reply = hdr["msgtype"]
                if reply and done(self):
                    return reply
        return self.run(go(), timeout)

    def text(self, name) -> str:
        return self.texts.get(self.ids[name], "")

    @property
    def evaluation(self) -> int:
        m = re.search(r"id='evaluation'>(\d+)<", self.text("readout"))
        return int(m.group(1)) if m else 0

    def designed(self) -> bool:
        """The page shows a design, no message: its last evaluation succeeded."""
        return self.text("error") == "" and "failed" not in self.text("readout") and \
            "id='evaluation'" in self.text("readout")

    def close(self):
        if self.ws is not None:
            self.ws.close()
            self.run(asyncio.sleep(0.05))
        self.loop.close()

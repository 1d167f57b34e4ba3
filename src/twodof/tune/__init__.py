"""``twodof tune``: the interactive design page (Bokeh server).

:mod:`.model` computes what the page shows (pure functions), :mod:`.page` draws
it with Bokeh widgets, :mod:`.server` serves it on 127.0.0.1.
"""

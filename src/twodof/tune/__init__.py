"""``twodof tune``: the interactive design page (Bokeh server).

:mod:`.model` computes what the page shows (pure functions), :mod:`.page` draws
it with Bokeh widgets (built by :mod:`twodof.tune.layout`, read through :mod:`.browser`, the
numbers shown by :mod:`.readout`, Save and Load in :mod:`.files`, Simulate in
:mod:`.simulation`), :mod:`.server` serves it on 127.0.0.1.
"""

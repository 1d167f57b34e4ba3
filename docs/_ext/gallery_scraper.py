"""A sphinx-gallery image scraper for the figures twodof.plots returns.

twodof.plots makes matplotlib ``Figure`` objects without pyplot (no global state), so
the matplotlib scraper, which asks pyplot for its figures, does not see them. This one
shows each new ``Figure`` an example's code block leaves in its namespace. It runs before
the matplotlib scraper (conf.py), while pyplot's figures still have their manager, so a
pyplot figure is shown once, by that scraper.
"""


def _figure_scraper(block, block_vars, gallery_conf):
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = block_vars.setdefault("twodof_seen_figures", set())
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if not isinstance(value, Figure) or id(value) in seen:
            continue
        seen.add(id(value))
        if value.canvas.manager is None:          # not pyplot's: the matplotlib scraper's
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=100)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


def _get_sg_image_scraper():
    return _figure_scraper

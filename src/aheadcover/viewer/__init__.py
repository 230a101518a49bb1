"""The self-contained HTML viewer: a run's :class:`~aheadcover.viewer.scene.Scene` → one page.

:mod:`~aheadcover.viewer.scene` builds scenes from results, :mod:`~aheadcover.viewer.runfile`
saves and reads them, :mod:`~aheadcover.viewer.html` writes the page (plotly.js and the
hand-written ``viewer.js`` inside it).
"""

"""Fewer triangles for a mesh: vertex clustering [RB93] on a grid of cell h (m).

Every vertex moves to the mean of the vertices in its grid cell, so no point of the mesh
moves by more than the cell's diagonal, sqrt(3) h; triangles whose corners fall into
fewer than three cells vanish, and so do repeated ones. CAD meshes (the UR5's visual
meshes: 1.7e3-3e4 triangles a link, thin slivers, many separate shells) keep their shape
this way, where edge-collapse decimators (fast-simplification's quadrics, tried on them)
cut pieces off a link; and a software WebGL renderer (no GPU) draws a frame in a few ms
instead of a hundred.

[RB93] J. Rossignac, P. Borrel, "Multi-resolution 3D approximations for rendering
complex scenes", Modeling in Computer Graphics, Springer 1993, pp. 455-465.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cluster"]


def cluster(V, F, h: float):
    """(vertices float32 (V', 3), triangles uint32 (T', 3)) of the mesh (V (m), F) with
    its vertices merged per grid cell of edge h (m); h <= 0 keeps the mesh.

    Parameters
    ----------
    V : array_like, shape (V, 3)
        Vertex coordinates, m.
    F : array_like of int, shape (T, 3)
        Triangles as indices into V.
    h : float
        The grid's cell edge, m; <= 0: no clustering (the mesh only converted).

    Returns
    -------
    vertices : ndarray of float32, shape (V', 3)
        The cells' mean vertices that some triangle uses, m.
    triangles : ndarray of uint32, shape (T', 3)
        The triangles whose corners lie in three different cells, each once (its first
        winding kept), in their original order.

    References
    ----------
    Rossignac and Borrel (1993), vertex clustering.
    """
    V = np.asarray(V, float)
    F = np.asarray(F, np.int64)
    if h <= 0 or len(F) == 0:
        return V.astype(np.float32), F.astype(np.uint32)
    _, cid, count = np.unique(np.floor(V / h).astype(np.int64), axis=0, return_inverse=True,
                              return_counts=True)
    cid = cid.reshape(-1)
    C = np.zeros((count.size, 3))
    np.add.at(C, cid, V)
    C /= count[:, None]
    G = cid[F]
    G = G[(G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])]
    _, first = np.unique(np.sort(G, axis=1), axis=0, return_index=True)
    G = G[np.sort(first)]                        # each triangle once, its winding kept
    used, G = np.unique(G, return_inverse=True)  # only the vertices a triangle uses
    return C[used].astype(np.float32), G.reshape(-1, 3).astype(np.uint32)

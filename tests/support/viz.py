"""Viewer scenes read back as data, and a tiny URDF with mesh visuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robots.viz import Viewer

#: one triangle, as an ASCII STL file
STL = """solid tri
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 0.1 0 0
  vertex 0 0.1 0
 endloop
endfacet
endsolid tri
"""


def transforms(v: Viewer) -> dict[str, np.ndarray]:
    """Path -> 4x4 matrix of every set_transform in the scene."""
    out = {}
    for cmd in v.commands():
        if cmd["type"] == "set_transform":
            out[cmd["path"]] = np.array(cmd["matrix"], dtype=float).reshape(4, 4).T
    return out


def mesh_urdf(folder: Path, meshes: list[str], *, styled: bool = False) -> Path:
    """Write ``folder/meshy.urdf``: one revolute joint whose link shows ``meshes``.

    Args:
        folder: Where to write (created if missing).
        meshes: The mesh ``filename`` attributes, one visual each.
        styled: Scale every mesh by 2 and colour it red.

    Returns:
        The path of the written file.
    """
    scale = ' scale="2 2 2"' if styled else ""
    material = '<material name="red"><color rgba="1 0 0 1"/></material>'
    visuals = "".join(
        f'<visual><geometry><mesh filename="{m}"{scale}/></geometry>'
        f"{material if styled else ''}</visual>"
        for m in meshes
    )
    text = (
        '<robot name="meshy"><link name="base"/>'
        f'<link name="l1">{visuals}</link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "meshy.urdf"
    path.write_text(text)
    return path

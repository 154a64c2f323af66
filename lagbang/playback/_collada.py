"""Collada (DAE) meshes rewritten so that meshcat 0.3.2 draws every part of them.

meshcat's viewer merges the meshes of a DAE file into one geometry with one
material per mesh (``merge_geometries`` in its ``main.min.js``). A Collada
geometry with several primitive sets (``<triangles material="A">`` and
``<triangles material="B">`` in one ``<mesh>``) becomes one three.js mesh with
an *array* of materials, which that merge nests inside its own material array:
three.js then draws nothing for that mesh. The UR5 visuals of
example-robot-data are made of such geometries (the grey body of every link
but the base and the last wrist vanished).

:func:`single_material_geometries` splits each such geometry into one geometry
per primitive set, sharing nothing, and makes every node that instantiates it
instantiate all the parts, so every mesh reaches meshcat with one material.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET

#: Collada's primitive elements: each draws part of a ``<mesh>`` with one material.
PRIMITIVES = ("triangles", "polylist", "polygons", "lines", "linestrips", "tristrips", "trifans")


def _namespace(root: ET.Element) -> str:
    """The ``{uri}`` prefix of the document's element names ('' without a namespace)."""
    return root.tag[: root.tag.index("}") + 1] if root.tag.startswith("{") else ""


def single_material_geometries(dae: str) -> str:
    """The Collada document ``dae`` with no geometry holding more than one primitive set.

    A ``<geometry id="G">`` whose ``<mesh>`` has ``k > 1`` primitive elements
    becomes ``G``, ``G-part1``, ..., ``G-part{k-1}``, each with a copy of the
    mesh's sources and one primitive element, and every ``<instance_geometry
    url="#G">`` gains siblings for the parts (same material bindings). Documents
    without such geometries are returned unchanged.

    Parameters
    ----------
    dae
        Text of a Collada 1.4/1.5 file.

    Returns
    -------
    str
        The rewritten document.

    Raises
    ------
    xml.etree.ElementTree.ParseError
        If ``dae`` is not well-formed XML.
    """
    root = ET.fromstring(dae)
    ns = _namespace(root)
    parts: dict[str, list[str]] = {}  # geometry id -> ids of the geometries split off it
    for library in root.iter(f"{ns}library_geometries"):
        children: list[ET.Element] = []
        for geometry in library:
            children.append(geometry)
            mesh = geometry.find(f"{ns}mesh")
            if geometry.tag != f"{ns}geometry" or mesh is None:
                continue
            primitives = [child for child in mesh if child.tag[len(ns) :] in PRIMITIVES]
            if len(primitives) < 2:
                continue
            for primitive in primitives:
                mesh.remove(primitive)
            sources = copy.deepcopy(mesh)  # the mesh without its primitive sets
            mesh.append(primitives[0])
            split = parts[geometry.get("id", "")] = []
            for number, primitive in enumerate(primitives[1:], start=1):
                part = ET.Element(geometry.tag, geometry.attrib)
                part.set("id", f"{geometry.get('id')}-part{number}")
                part.append(copy.deepcopy(sources))
                part[0].append(primitive)
                split.append(part.get("id", ""))
                children.append(part)
        library[:] = children
    if not parts:
        return dae
    for node in root.iter(f"{ns}node"):
        for position, instance in reversed(list(enumerate(node))):
            if instance.tag != f"{ns}instance_geometry":
                continue
            for offset, part_id in enumerate(parts.get(instance.get("url", "")[1:], []), 1):
                sibling = copy.deepcopy(instance)
                sibling.set("url", f"#{part_id}")
                node.insert(position + offset, sibling)
    if ns:  # back to the unprefixed names of the input (ElementTree would write ns0:)
        for element in root.iter():
            element.tag = element.tag[len(ns) :]
        root.set("xmlns", ns[1:-1])
    return ET.tostring(root, encoding="unicode")

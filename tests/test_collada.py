"""Tests of lagbang.playback._collada: DAE geometries split to one material each."""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from lagbang.playback._collada import PRIMITIVES, single_material_geometries

NS = "{http://www.collada.org/2005/11/COLLADASchema}"
UR5_VISUALS = "cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual"

TWO_MATERIALS = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_geometries>
    <geometry id="body" name="body">
      <mesh>
        <source id="body-positions">
          <float_array id="p" count="12">0 0 0 1 0 0 0 1 0 0 0 1</float_array>
        </source>
        <vertices id="body-vertices">
          <input semantic="POSITION" source="#body-positions"/>
        </vertices>
        <triangles material="grey" count="1">
          <input semantic="VERTEX" source="#body-vertices" offset="0"/><p>0 1 2</p>
        </triangles>
        <triangles material="blue" count="2">
          <input semantic="VERTEX" source="#body-vertices" offset="0"/><p>0 1 3 1 2 3</p>
        </triangles>
      </mesh>
    </geometry>
    <geometry id="cap">
      <mesh><triangles material="blue" count="1"><p>0 1 2</p></triangles></mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="link">
        <matrix>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix>
        <instance_geometry url="#body">
          <bind_material><technique_common>
            <instance_material symbol="grey" target="#grey-material"/>
            <instance_material symbol="blue" target="#blue-material"/>
          </technique_common></bind_material>
        </instance_geometry>
        <instance_geometry url="#cap"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
</COLLADA>
"""


def primitives(geometry: ET.Element) -> list[ET.Element]:
    return [child for child in geometry.find(f"{NS}mesh") if child.tag[len(NS) :] in PRIMITIVES]


def test_a_two_material_geometry_becomes_two_geometries_drawn_by_the_same_node():
    root = ET.fromstring(single_material_geometries(TWO_MATERIALS))
    geometries = {g.get("id"): g for g in root.iter(f"{NS}geometry")}
    assert list(geometries) == ["body", "body-part1", "cap"]
    assert [[p.get("material") for p in primitives(g)] for g in geometries.values()] == [
        ["grey"],
        ["blue"],
        ["blue"],
    ]
    # each part keeps the sources its primitive indexes
    assert geometries["body-part1"].find(f"{NS}mesh/{NS}vertices").get("id") == "body-vertices"
    assert primitives(geometries["body-part1"])[0].find(f"{NS}p").text == "0 1 3 1 2 3"
    node = root.find(f".//{NS}node")
    instances = node.findall(f"{NS}instance_geometry")
    assert [i.get("url") for i in instances] == ["#body", "#body-part1", "#cap"]
    symbols = [m.get("symbol") for m in instances[1].iter(f"{NS}instance_material")]
    assert symbols == ["grey", "blue"]
    assert node.find(f"{NS}matrix") is node[0]  # the transform still comes first


def test_a_document_without_shared_geometries_is_returned_as_is():
    second = TWO_MATERIALS.index('<triangles material="blue" count="2">')
    end = TWO_MATERIALS.index("</triangles>", second) + len("</triangles>")
    single = TWO_MATERIALS[:second] + TWO_MATERIALS[end:]
    assert single.count("<triangles ") == 2  # one per geometry
    assert single_material_geometries(single) is single


def test_a_document_without_a_namespace_is_split_and_stays_without_one():
    bare = TWO_MATERIALS.replace(' xmlns="http://www.collada.org/2005/11/COLLADASchema"', "")
    out = single_material_geometries(bare)
    assert "xmlns" not in out
    root = ET.fromstring(out)
    assert [g.get("id") for g in root.iter("geometry")] == ["body", "body-part1", "cap"]
    assert [i.get("url") for i in root.iter("instance_geometry")] == [
        "#body",
        "#body-part1",
        "#cap",
    ]


def test_malformed_collada_raises():
    with pytest.raises(ET.ParseError):
        single_material_geometries("<COLLADA><library_geometries>")


@pytest.mark.parametrize("name", ["base", "shoulder", "upperarm", "forearm", "wrist1", "wrist3"])
def test_ur5_visuals_keep_every_triangle_with_one_material_per_geometry(name):
    path = Path(importlib.metadata.distribution("example-robot-data").locate_file(UR5_VISUALS))
    original = ET.fromstring((path / f"{name}.dae").read_text())
    split = ET.fromstring(single_material_geometries((path / f"{name}.dae").read_text()))

    def triangles(root: ET.Element) -> list[tuple[str, int]]:
        return sorted(
            (t.get("material"), int(t.get("count"))) for t in root.iter(f"{NS}triangles")
        )

    assert triangles(split) == triangles(original)
    assert all(len(primitives(g)) == 1 for g in split.iter(f"{NS}geometry"))
    drawn = [i.get("url")[1:] for i in split.iter(f"{NS}instance_geometry")]
    assert sorted(drawn) == sorted(g.get("id") for g in split.iter(f"{NS}geometry"))

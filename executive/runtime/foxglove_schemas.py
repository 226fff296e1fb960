"""JSON schemas (`jsonschema` encoding) of the messages in a mission's MCAP record and its live
view: Foxglove's well-known `foxglove.*` types, which Foxglove's panels draw (Image, 3D, Log),
and wireclear's own (joint states, the behaviour tree's status, events, planned motions).

Messages are JSON (`json` message encoding), so neither the record nor the live view needs a
protobuf build: Foxglove reads a JSON message by its schema's name, and the schema's fields give
its message paths (Plot, Raw Messages). The Foxglove types follow Foxglove's published schemas
field for field (names, enums, `bytes` fields as base64 strings); only the fields are written
here, not their documentation.
"""

from __future__ import annotations

import json
from collections.abc import Mapping

Schema = dict[str, object]


def _num() -> Schema:
    return {"type": "number"}


def _int(minimum: int | None = 0) -> Schema:
    return {"type": "integer"} if minimum is None else {"type": "integer", "minimum": minimum}


def _str() -> Schema:
    return {"type": "string"}


def _bool() -> Schema:
    return {"type": "boolean"}


def _bytes() -> Schema:
    return {"type": "string", "contentEncoding": "base64"}


def _array(items: Schema) -> Schema:
    return {"type": "array", "items": items}


def _enum(title: str, values: Mapping[str, int]) -> Schema:
    return {"title": title, "oneOf": [{"title": k, "const": v} for k, v in values.items()]}


def _object(title: str, properties: Mapping[str, Schema], *, required: bool = True,
            extra: bool = False) -> Schema:
    out: Schema = {"title": title, "type": "object", "properties": dict(properties)}
    if required:
        out["required"] = list(properties)
    if extra:
        out["additionalProperties"] = True
    return out


def _xyz(title: str) -> Schema:
    return _object(title, {"x": _num(), "y": _num(), "z": _num()})


TIME = _object("time", {"sec": _int(), "nsec": {"type": "integer", "minimum": 0,
                                                 "maximum": 999_999_999}})
DURATION = _object("duration", {"sec": _int(None), "nsec": {"type": "integer", "minimum": 0,
                                                            "maximum": 999_999_999}})
VECTOR3 = _xyz("foxglove.Vector3")
POINT3 = _xyz("foxglove.Point3")
POINT2 = _object("foxglove.Point2", {"x": _num(), "y": _num()})
QUATERNION = _object("foxglove.Quaternion", {"x": _num(), "y": _num(), "z": _num(), "w": _num()})
POSE = _object("foxglove.Pose", {"position": VECTOR3, "orientation": QUATERNION})
COLOR = _object("foxglove.Color", {"r": _num(), "g": _num(), "b": _num(), "a": _num()})
KEY_VALUE = _object("foxglove.KeyValuePair", {"key": _str(), "value": _str()})
NUMERIC_TYPE = _enum("foxglove.NumericType", {
    "UNKNOWN": 0, "UINT8": 1, "INT8": 2, "UINT16": 3, "INT16": 4, "UINT32": 5, "INT32": 6,
    "FLOAT32": 7, "FLOAT64": 8})
LOG_LEVEL = _enum("foxglove.LogLevel", {"UNKNOWN": 0, "DEBUG": 1, "INFO": 2, "WARNING": 3,
                                        "ERROR": 4, "FATAL": 5})

ARROW = _object("foxglove.ArrowPrimitive", {
    "pose": POSE, "shaft_length": _num(), "shaft_diameter": _num(), "head_length": _num(),
    "head_diameter": _num(), "color": COLOR})
CUBE = _object("foxglove.CubePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
SPHERE = _object("foxglove.SpherePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
CYLINDER = _object("foxglove.CylinderPrimitive", {
    "pose": POSE, "size": VECTOR3, "bottom_scale": _num(), "top_scale": _num(), "color": COLOR})
LINE = _object("foxglove.LinePrimitive", {
    "type": _enum("foxglove.LineType", {"LINE_STRIP": 0, "LINE_LOOP": 1, "LINE_LIST": 2}),
    "pose": POSE, "thickness": _num(), "scale_invariant": _bool(), "points": _array(POINT3),
    "color": COLOR, "colors": _array(COLOR), "indices": _array(_int())})
TRIANGLES = _object("foxglove.TriangleListPrimitive", {
    "pose": POSE, "points": _array(POINT3), "color": COLOR, "colors": _array(COLOR),
    "indices": _array(_int())})
TEXT = _object("foxglove.TextPrimitive", {
    "pose": POSE, "billboard": _bool(), "font_size": _num(), "scale_invariant": _bool(),
    "color": COLOR, "text": _str()})
MODEL = _object("foxglove.ModelPrimitive", {
    "pose": POSE, "scale": VECTOR3, "color": COLOR, "override_color": _bool(), "url": _str(),
    "media_type": _str(), "data": _bytes()})
SCENE_ENTITY = _object("foxglove.SceneEntity", {
    "timestamp": TIME, "frame_id": _str(), "id": _str(), "lifetime": DURATION,
    "frame_locked": _bool(), "metadata": _array(KEY_VALUE), "arrows": _array(ARROW),
    "cubes": _array(CUBE), "spheres": _array(SPHERE), "cylinders": _array(CYLINDER),
    "lines": _array(LINE), "triangles": _array(TRIANGLES), "texts": _array(TEXT),
    "models": _array(MODEL)})
SCENE_ENTITY_DELETION = _object("foxglove.SceneEntityDeletion", {
    "timestamp": TIME,
    "type": _enum("foxglove.SceneEntityDeletionType", {"MATCHING_ID": 0, "ALL": 1}),
    "id": _str()})
FRAME_TRANSFORM = _object("foxglove.FrameTransform", {
    "timestamp": TIME, "parent_frame_id": _str(), "child_frame_id": _str(),
    "translation": VECTOR3, "rotation": QUATERNION})
PACKED_FIELD = _object("foxglove.PackedElementField", {
    "name": _str(), "offset": _int(), "type": NUMERIC_TYPE})
POINTS_ANNOTATION = _object("foxglove.PointsAnnotation", {
    "timestamp": TIME,
    "type": _enum("foxglove.PointsAnnotationType", {
        "UNKNOWN": 0, "POINTS": 1, "LINE_LOOP": 2, "LINE_STRIP": 3, "LINE_LIST": 4}),
    "points": _array(POINT2), "outline_color": COLOR, "outline_colors": _array(COLOR),
    "fill_color": COLOR, "thickness": _num()})
CIRCLE_ANNOTATION = _object("foxglove.CircleAnnotation", {
    "timestamp": TIME, "position": POINT2, "diameter": _num(), "thickness": _num(),
    "fill_color": COLOR, "outline_color": COLOR})
TEXT_ANNOTATION = _object("foxglove.TextAnnotation", {
    "timestamp": TIME, "position": POINT2, "text": _str(), "font_size": _num(),
    "text_color": COLOR, "background_color": COLOR})

# ---- the message types of the record ---------------------------------------------------------
FOXGLOVE: dict[str, Schema] = {
    "foxglove.CompressedImage": _object("foxglove.CompressedImage", {
        "timestamp": TIME, "frame_id": _str(), "data": _bytes(), "format": _str()}),
    "foxglove.RawImage": _object("foxglove.RawImage", {
        "timestamp": TIME, "frame_id": _str(), "width": _int(), "height": _int(),
        "encoding": _str(), "step": _int(), "data": _bytes()}),
    "foxglove.CameraCalibration": _object("foxglove.CameraCalibration", {
        "timestamp": TIME, "frame_id": _str(), "width": _int(), "height": _int(),
        "distortion_model": _str(), "D": _array(_num()),
        "K": {**_array(_num()), "minItems": 9, "maxItems": 9},
        "R": {**_array(_num()), "minItems": 9, "maxItems": 9},
        "P": {**_array(_num()), "minItems": 12, "maxItems": 12}}),
    "foxglove.ImageAnnotations": _object("foxglove.ImageAnnotations", {
        "circles": _array(CIRCLE_ANNOTATION), "points": _array(POINTS_ANNOTATION),
        "texts": _array(TEXT_ANNOTATION)}),
    "foxglove.PointCloud": _object("foxglove.PointCloud", {
        "timestamp": TIME, "frame_id": _str(), "pose": POSE, "point_stride": _int(),
        "fields": _array(PACKED_FIELD), "data": _bytes()}),
    "foxglove.SceneUpdate": _object("foxglove.SceneUpdate", {
        "deletions": _array(SCENE_ENTITY_DELETION), "entities": _array(SCENE_ENTITY)}),
    "foxglove.FrameTransforms": _object("foxglove.FrameTransforms", {
        "transforms": _array(FRAME_TRANSFORM)}),
    "foxglove.Log": _object("foxglove.Log", {
        "timestamp": TIME, "level": LOG_LEVEL, "message": _str(), "name": _str(), "file": _str(),
        "line": _int()}),
}

_NULLABLE_NUMBER: Schema = {"type": ["number", "null"]}
_JOINTS = _array(_str())
_TRAJECTORY = _object("wireclear.Trajectory", {
    "name": _str(), "side": {"enum": ["left", "right"]}, "ok": _bool(), "reason": _str(),
    "joint_names": _JOINTS, "t_s": _array(_num()), "q_rad": _array(_array(_num()))})

WIRECLEAR: dict[str, Schema] = {
    "wireclear.ArmJointState": _object("wireclear.ArmJointState", {
        "timestamp": TIME, "side": {"enum": ["left", "right"]}, "stamp_s": _num(),
        "name": _JOINTS, "position": _array(_num()), "velocity": _array(_num()),
        "effort": _array(_num()), "gripper_opening_m": _num(), "gripper_effort_N": _num(),
        "estop": _bool()}),
    # one line of trace.jsonl per status change, as written there
    "wireclear.BehaviourStatus": _object("wireclear.BehaviourStatus", {
        "tick": _int(), "sim_s": _num(), "wall_s": _num(), "path": _str(), "kind": _str(),
        "from": _str(), "to": _str(), "message": _str(), "leaf": _bool()}),
    "wireclear.BehaviourTree": _object("wireclear.BehaviourTree", {
        "timestamp": TIME, "tick": _int(), "sim_s": _num(), "status": _str(),
        "nodes": _array(_object("wireclear.BehaviourNode", {
            "path": _str(), "kind": _str(), "status": _str(), "message": _str()}))}),
    # a trace.jsonl event line (start, outcome, motion_plans, end): `event` and its fields
    "wireclear.MissionEvent": _object("wireclear.MissionEvent", {"event": _str()},
                                      extra=True),
    "wireclear.PlannedMotions": _object("wireclear.PlannedMotions", {
        "timestamp": TIME, "source": _str(), "estimate_index": _int(None),
        "wire_arm": _str(), "target_arm": _str(), "motions": _array(_TRAJECTORY)}),
    "wireclear.TrajectoryGoal": _object("wireclear.TrajectoryGoal", {
        "timestamp": TIME, "side": {"enum": ["left", "right"]}, "sent_s": _NULLABLE_NUMBER,
        "joint_names": _JOINTS, "t_s": _array(_num()), "q_rad": _array(_array(_num()))}),
}

SCHEMAS: dict[str, Schema] = {**FOXGLOVE, **WIRECLEAR}


def schema_bytes(name: str) -> bytes:
    """The schema `name` as the bytes an MCAP Schema record (and the live view) carries."""
    return json.dumps(SCHEMAS[name], separators=(",", ":")).encode("utf-8")

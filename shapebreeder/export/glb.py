"""The glTF 2.0 binary container: accessors over one buffer, packed as a GLB.

Small on purpose: the animated export needs morph targets and an animation, which
trimesh's GLB writer does not write; everything else here is the glTF spec's
bookkeeping (4-byte alignment, min/max on POSITION and on animation input).
"""

from __future__ import annotations

import json
import struct

import numpy as np

ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
FLOAT = 5126
UNSIGNED_SHORT = 5123
UNSIGNED_INT = 5125
_TYPES = {1: "SCALAR", 3: "VEC3"}
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942


class GlbBuilder:
    """Collects binary data as accessors; ``pack(document)`` writes the GLB."""

    def __init__(self) -> None:
        self._chunks: list[bytes] = []
        self._length = 0
        self.buffer_views: list[dict] = []
        self.accessors: list[dict] = []

    def _view(self, data: bytes, target: int | None) -> int:
        view = {"buffer": 0, "byteOffset": self._length, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        padding = (-len(data)) % 4
        self._chunks.append(data + b"\0" * padding)
        self._length += len(data) + padding
        self.buffer_views.append(view)
        return len(self.buffer_views) - 1

    def floats(self, values: np.ndarray, target: int | None = ARRAY_BUFFER, bounds: bool = True) -> int:
        """An accessor of float32 SCALARs (1-D) or VEC3s ((N, 3)); min/max when ``bounds``."""
        array = np.ascontiguousarray(values, dtype="<f4")
        width = 1 if array.ndim == 1 else array.shape[1]
        accessor = {"bufferView": self._view(array.tobytes(), target), "componentType": FLOAT,
                    "count": int(array.shape[0]), "type": _TYPES[width]}
        if bounds:
            # From the float32 values themselves, so the validator's check is exact.
            column = array.reshape(array.shape[0], width)
            accessor["min"] = [float(v) for v in column.min(axis=0)]
            accessor["max"] = [float(v) for v in column.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def indices(self, faces: np.ndarray, vertex_count: int) -> int:
        dtype, component = ("<u2", UNSIGNED_SHORT) if vertex_count < 65535 else ("<u4", UNSIGNED_INT)
        flat = np.ascontiguousarray(faces.ravel(), dtype=dtype)
        self.accessors.append({"bufferView": self._view(flat.tobytes(), ELEMENT_ARRAY_BUFFER),
                               "componentType": component, "count": int(flat.size), "type": "SCALAR"})
        return len(self.accessors) - 1

    def pack(self, document: dict) -> bytes:
        document = {**document, "buffers": [{"byteLength": self._length}],
                    "bufferViews": self.buffer_views, "accessors": self.accessors}
        text = json.dumps(document, separators=(",", ":")).encode()
        text += b" " * ((-len(text)) % 4)
        binary = b"".join(self._chunks)
        total = 12 + 8 + len(text) + 8 + len(binary)
        return (struct.pack("<III", _GLB_MAGIC, 2, total) + struct.pack("<II", len(text), _JSON_CHUNK) + text
                + struct.pack("<II", len(binary), _BIN_CHUNK) + binary)

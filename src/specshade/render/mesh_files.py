r"""Mesh files read through trimesh, checked before and after: each becomes :class:`Mesh` es.

Any format trimesh reads (OBJ, PLY, STL, GLB, ...) becomes meshes with
:func:`load_mesh_file`; quads and n-gons arrive triangulated (trimesh fans them), and a file
with several materials or nodes gives one mesh per material and node. The file is refused,
with its name and the problem, before trimesh sees it where it is not a regular file, and an
OBJ is checked line by line (trimesh would skip or guess); normals are as
:mod:`specshade.render.mesh` says.
"""

from __future__ import annotations

import codecs
import io
import math
import os
import re
import stat
from pathlib import Path

import numpy as np

from .._validation import validate_choice
from .material import Material, material_from_trimesh
from .mesh import (
    DEFAULT_CREASE_ANGLE,
    DEFAULT_WELD_TOLERANCE,
    FORMAT_NAMES,
    MESH_EXTENSIONS,
    NORMAL_SOURCES,
    WEIGHTINGS,
    Mesh,
    as_positions,
    check_crease_angle,
    check_weld_tolerance,
    make_mesh,
)


def load_mesh_file(
    path,
    *,
    normals: str = "auto",
    crease_angle: float = DEFAULT_CREASE_ANGLE,
    weighting: str = "angle",
    weld_tolerance: float = DEFAULT_WELD_TOLERANCE,
    material=None,
) -> list[Mesh]:
    """Read a mesh file through trimesh: one :class:`Mesh` per material and node.

    Parameters
    ----------
    path
        A file trimesh reads: OBJ (with its MTL), PLY, STL, GLB/glTF, OFF, told apart by
        the extension. Text is read as UTF-8 (a byte-order mark is dropped) or, failing
        that, in the encoding ``charset_normalizer`` finds.
    normals
        ``"auto"`` (the file's normals where it has them, else computed), ``"file"`` (the
        file's normals, an error where it has none) or ``"compute"`` (always computed).
    crease_angle, weighting, weld_tolerance
        For computed normals, see :func:`make_mesh`.
    material
        A :class:`~specshade.render.scene.Material` for every mesh, instead of the file's.

    Returns
    -------
    list of Mesh
        One mesh per material and scene-graph node, positions in the file's world
        coordinates (node transforms applied).

    Raises
    ------
    ValueError
        Naming the file and the problem: a missing path; a directory, named pipe, socket or
        device (refused before it is opened, so a pipe cannot block the call); an extension
        of none of these formats; an empty or unreadable file; a file that is not valid in
        its format (for an OBJ, the line and the statement: a face index out of range, OBJ
        indices starting at 1, or one that is not an integer); a file without triangles;
        and every bad-mesh case of :func:`make_mesh`.
    """

    validate_choice(normals, NORMAL_SOURCES, "normals")
    if material is not None and not isinstance(material, Material):
        raise ValueError(f"material must be a Material, got {type(material).__name__}")
    check_crease_angle(crease_angle)
    check_weld_tolerance(weld_tolerance)
    validate_choice(weighting, WEIGHTINGS, "weighting")
    path = Path(os.fspath(path))
    data = _read_mesh_file(path)
    loaded, carried_normals = _parse_mesh_file(data, path.suffix.lower()[1:], path)
    meshes = []
    for node in loaded.graph.nodes_geometry:
        try:
            mesh = _node_mesh(
                loaded,
                node,
                path,
                carried_normals,
                normals,
                material,
                crease_angle=crease_angle,
                weighting=weighting,
                weld_tolerance=weld_tolerance,
            )
        except ValueError as error:
            raise ValueError(f"mesh file {path}: {error}") from None
        if mesh is not None:
            meshes.append(mesh)
    if not meshes:
        raise ValueError(f"mesh file {path} holds no triangles")
    return meshes


def _node_mesh(loaded, node, path, carried_normals, normals, material, **options):
    """The :class:`Mesh` of one scene node, or ``None`` for a node without triangles."""
    import trimesh

    transform, geometry_name = loaded.graph[node]
    geometry = loaded.geometry[geometry_name]
    if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
        return None
    name = f"{path.stem}:{geometry_name}" if len(loaded.geometry) > 1 else path.stem
    file_normals = carried_normals.get(geometry_name)
    if file_normals is not None and file_normals.shape != np.shape(geometry.vertices):
        file_normals = None
    if normals == "file" and file_normals is None:
        raise ValueError(f"it carries no vertex normals ({name})")
    if normals == "compute":
        file_normals = None
    linear = np.asarray(transform[:3, :3], dtype=np.float64)
    determinant = float(np.linalg.det(linear))
    if not math.isfinite(determinant) or determinant == 0.0:
        raise ValueError(f"node {node!r} has a singular transform")
    positions = as_positions(geometry.vertices, name) @ linear.T + transform[:3, 3]
    triangles = np.asarray(geometry.faces)
    if determinant < 0.0:  # a mirroring node turns counter-clockwise into clockwise
        triangles = triangles[:, ::-1]
    if file_normals is not None:
        # Normals transform by the inverse transpose; make_mesh renormalizes them.
        file_normals = file_normals @ np.linalg.inv(linear)
    return make_mesh(
        positions,
        triangles,
        file_normals,
        material=material if material is not None else material_from_trimesh(geometry),
        name=name,
        **options,
    )


def _read_mesh_file(path: Path) -> bytes:
    """The bytes of a regular file with a mesh extension; a clear ``ValueError`` otherwise."""
    try:
        status = path.stat()
    except FileNotFoundError:
        raise ValueError(f"mesh file not found: {path}") from None
    except OSError as error:
        raise ValueError(f"cannot read mesh file {path}: {error.strerror or error}") from None
    kind = _special_file_kind(status.st_mode)
    if kind is not None:
        raise ValueError(f"not a mesh file: {path} is {kind}, not a regular file")
    if path.suffix.lower() not in MESH_EXTENSIONS:
        what = f"its extension {path.suffix!r} is" if path.suffix else "it has no extension:"
        raise ValueError(
            f"cannot read mesh file {path}: {what} not one of the mesh formats "
            f"{', '.join(MESH_EXTENSIONS)}"
        )
    # Non-blocking, so that a file replaced by a named pipe since the check cannot block.
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        descriptor = os.open(path, flags)
    except OSError as error:
        raise ValueError(f"cannot read mesh file {path}: {error.strerror or error}") from None
    with os.fdopen(descriptor, "rb") as file:
        kind = _special_file_kind(os.fstat(file.fileno()).st_mode)
        if kind is not None:
            raise ValueError(f"not a mesh file: {path} is {kind}, not a regular file")
        try:
            data = file.read()
        except OSError as error:
            raise ValueError(f"cannot read mesh file {path}: {error.strerror or error}") from None
    if not data.strip():
        raise ValueError(f"mesh file {path} is empty")
    return data


def _special_file_kind(mode: int) -> str | None:
    """What a file that is not a regular file is, or ``None`` for a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "a special file"


def _parse_mesh_file(data: bytes, file_type: str, path: Path):
    """Parse through trimesh: return the scene and the vertex normals the file carried.

    The normals are taken from what trimesh's format loader returns (its ``vertex_normals``
    keyword for a geometry), before any geometry object is built, so that normals the
    file carried are never confused with normals computed on request.
    """
    import trimesh
    from trimesh.exchange.load import mesh_loaders
    from trimesh.resolvers import FilePathResolver

    label = FORMAT_NAMES[file_type]
    if file_type == "obj":
        source: io.StringIO | io.BytesIO = io.StringIO(_checked_obj_text(data, path))
    else:
        if file_type == "stl":
            _check_stl(data, path)
        source = io.BytesIO(data)
    try:
        parsed = mesh_loaders[file_type](
            file_obj=source, file_type=file_type, resolver=FilePathResolver(str(path))
        )
        if "geometry" not in parsed:  # a single mesh
            parsed = {"geometry": {path.name: parsed}}
        carried = {}
        for name, geometry in parsed["geometry"].items():
            if not isinstance(geometry, dict):
                continue
            geometry["process"] = False  # no merging: the file's vertices, as they are
            if geometry.get("vertex_normals") is not None and "faces" in geometry:
                carried[name] = np.array(geometry["vertex_normals"], dtype=np.float64)
        loaded = trimesh.load(parsed, force="scene")
    except Exception as error:  # trimesh raises many kinds for a malformed file
        raise ValueError(
            f"cannot read mesh file {path}: it is not a valid {label} file "
            f"({type(error).__name__}: {error})"
        ) from None
    return loaded, carried


def _check_stl(data: bytes, path: Path) -> None:
    """Refuse bytes that are neither binary nor ASCII STL (trimesh would find no triangles)."""
    if len(data) >= 84:
        count = int.from_bytes(data[80:84], "little")
        if 84 + 50 * count == len(data):
            return
    if data.lstrip()[:5].lower() == b"solid" and b"endsolid" in data.lower():
        return
    binary = (
        f"{count} triangles would take {84 + 50 * count} bytes, the file has {len(data)}"
        if len(data) >= 84
        else f"the file has {len(data)} bytes, fewer than the 84 of a header"
    )
    raise ValueError(
        f"cannot read mesh file {path}: it is not a valid STL file: neither binary STL "
        f"({binary}) nor ASCII STL (solid ... endsolid)"
    )


# --------------------------------------------------------------------------------------------
# OBJ text

# Every statement of the OBJ format; a file whose first statement is none of these is not one.
OBJ_STATEMENTS = frozenset(
    "v vt vn vp f l p o g s mg usemtl mtllib maplib usemap lod shadow_obj trace_obj bevel "
    "c_interp d_interp cstype deg bmat step curv curv2 surf parm trim hole scrv sp end con "
    "ctech stech call csh".split()
)
_OBJ_ELEMENTS = {"v": "vertices", "vt": "texture coordinates", "vn": "normals"}
_OBJ_INDEX_NAMES = {"v": "face index", "vt": "face texture index", "vn": "face normal index"}
_NUMBER_TEXT = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?i:nan|inf|infinity)"
_NUMBER = re.compile(_NUMBER_TEXT)
_INTEGER = re.compile(r"[+-]?\d+")
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0e-\x1f\x7f]")
_INDEX_TEXT = r"[1-9]\d{0,17}"  # positive, within int64
# A line of the common kind: space-separated numbers, positive indices of one form for the
# whole face, any other statement, a comment. A file of such lines only needs its indices'
# range checked; one line of any other kind sends the file through the line-by-line checks,
# which name the problem or write the statement out plainly.
_PLAIN_LINE = "|".join(
    (
        "",
        "#.*",
        rf"vn?(?: +(?:{_NUMBER_TEXT})){{3,}} *",
        rf"vt(?: +(?:{_NUMBER_TEXT})){{2,}} *",
        "f(?:"
        + "|".join(
            rf"(?: +{corner}){{3,}}"
            for corner in (
                _INDEX_TEXT,
                f"{_INDEX_TEXT}/{_INDEX_TEXT}",
                f"{_INDEX_TEXT}//{_INDEX_TEXT}",
                f"{_INDEX_TEXT}/{_INDEX_TEXT}/{_INDEX_TEXT}",
            )
        )
        + ") *",
        r"(?!(?:v|vt|vn|f)(?: |$))[a-z_][a-z_0-9]*(?: .*)?",
    )
)
_NOT_PLAIN_LINE = re.compile(rf"^(?!(?:{_PLAIN_LINE})$)", re.M)
_FIRST_STATEMENT = re.compile(r"^[ \t]*([^#\s]\S*)", re.M)
_FACE_INDICES = {
    "v": re.compile(r"(?<![/\d])(\d+)"),
    "vt": re.compile(r"\d/(\d+)"),
    "vn": re.compile(r"/\d*/(\d+)"),
}


def _decode_text(data: bytes, path: Path, label: str) -> str:
    """Text of a file: UTF-8 without its byte-order mark, UTF-16/32 by their marks, or the
    encoding ``charset_normalizer`` finds (a Latin-1 comment must not stop a file)."""
    for mark, codec in (
        (codecs.BOM_UTF32_LE, "utf-32"),
        (codecs.BOM_UTF32_BE, "utf-32"),
        (codecs.BOM_UTF16_LE, "utf-16"),
        (codecs.BOM_UTF16_BE, "utf-16"),
    ):
        if data.startswith(mark):
            try:
                return data.decode(codec)
            except UnicodeDecodeError as error:
                raise ValueError(
                    f"cannot read mesh file {path}: it is not a valid {label} file: it starts "
                    f"with a {codec.upper()} byte-order mark but is not {codec.upper()} ({error})"
                ) from None
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8) :]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        pass
    from charset_normalizer import from_bytes

    best = from_bytes(data).best()
    if best is None:
        raise ValueError(
            f"cannot read mesh file {path}: it is not a valid {label} file: it is not text "
            f"in any encoding"
        )
    return str(best)


def _checked_obj_text(data: bytes, path: Path) -> str:
    """The statements of an OBJ file, checked, for trimesh's parser.

    Raises a ``ValueError`` naming the file, the line and the problem for binary data, a
    first statement that is no OBJ statement, a coordinate that is not a number, a face with
    fewer than three corners, and a face index that is not an integer or is out of range.
    The text handed on holds its statements with the ``mtllib`` first, line continuations
    joined, and negative (relative) indices made absolute: trimesh would read them relative
    to the end of the file, not to the face's own line.
    """
    text = _decode_text(data, path, "OBJ")

    def invalid(problem: str) -> ValueError:
        return ValueError(f"cannot read mesh file {path}: it is not a valid OBJ file: {problem}")

    control = _CONTROL.search(text)
    if control is not None:
        line = text.count("\n", 0, control.start()) + 1
        raise invalid(f"it holds binary data (U+{ord(control.group()):04X} on line {line})")
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    first = _FIRST_STATEMENT.search(text)
    if first is not None and first.group(1) not in OBJ_STATEMENTS:
        line = text.count("\n", 0, first.start()) + 1
        raise invalid(f"line {line} starts with {first.group(1)[:40]!r}, no OBJ statement")
    if "\\\n" not in text and _NOT_PLAIN_LINE.search(text) is None:
        plain = _plain_obj_text(text)
        if plain is not None:
            return plain
    return _obj_statements(text.split("\n"), invalid)


def _plain_obj_text(text: str) -> str | None:
    """A file of plain lines with its ``mtllib`` first, or ``None`` where an index is out of
    range (the line-by-line checks then find the line)."""
    counts = {
        kind: text.count(f"\n{kind} ") + text.startswith(f"{kind} ") for kind in ("v", "vt", "vn")
    }
    faces = " ".join(re.findall(r"^f (.*)$", text, re.M))
    if "/" not in faces:  # vertex indices alone, the usual case: parsed in one call
        indices: dict = {"v": np.fromstring(faces, dtype=np.int64, sep=" ") if faces else []}
    else:
        indices = {
            kind: np.array(pattern.findall(faces), dtype=np.int64)
            for kind, pattern in _FACE_INDICES.items()
        }
    for kind, found in indices.items():
        if len(found) and int(np.max(found)) > counts[kind]:
            return None
    libraries = re.findall(r"^mtllib .*$", text, re.M)
    # trimesh reads the first "mtllib" anywhere in the text, a comment's included.
    return "\n".join(libraries + [text])


def _obj_statements(lines: list[str], invalid) -> str:
    """Check an OBJ file line by line; return one plain statement a line, comments dropped."""
    counts = {"v": 0, "vt": 0, "vn": 0}
    highest: dict = {}  # kind -> (largest positive index, its line)
    libraries, statements = [], []
    number = 0
    while number < len(lines):
        line_number = number + 1
        line = lines[number].strip()
        number += 1
        while line.endswith("\\") and number < len(lines):  # a continued line
            line = (line[:-1] + " " + lines[number]).strip()
            number += 1
        if not line or line[0] == "#":
            continue
        keyword = line.split(None, 1)[0]
        if keyword in counts:
            values = _checked_coordinates(keyword, line, line_number, invalid)
            counts[keyword] += 1
            statements.append(keyword + " " + " ".join(values))
        elif keyword == "f":
            corners = line.split("#", 1)[0].split()[1:]  # without a trailing comment
            statements.append(_checked_face(corners, line_number, counts, highest, invalid))
        elif keyword == "mtllib":
            libraries.append(line)
        else:  # names (usemtl, o, g) may hold a "#": the line is kept as it is
            statements.append(keyword + " " + line[len(keyword) :].strip())
    for kind, (index, line_number) in highest.items():
        if index > counts[kind]:
            raise invalid(
                f"line {line_number}: {_OBJ_INDEX_NAMES[kind]} {index} is out of range: the "
                f"file has {counts[kind]} {_OBJ_ELEMENTS[kind]}"
            )
    # trimesh reads the first "mtllib" anywhere in the text: put the statement first.
    return "\n".join(libraries + statements) + "\n"


def _checked_coordinates(keyword, line, line_number, invalid) -> list[str]:
    """The numbers of one ``v``, ``vt`` or ``vn`` statement, checked."""
    values = line.split("#", 1)[0].split()[1:]  # without a trailing comment
    needed = 1 if keyword == "vt" else 3
    if len(values) < needed:
        raise invalid(f"line {line_number}: {keyword!r} needs {needed} numbers, has {len(values)}")
    for value in values:
        if not _NUMBER.fullmatch(value):
            raise invalid(f"line {line_number}: coordinate {value[:40]!r} is not a number")
    if keyword == "vt" and len(values) == 1:  # u alone: trimesh reads (u, v) pairs
        values = [values[0], "0"]
    return values


def _checked_face(corners, line_number, counts, highest, invalid) -> str:
    """One ``f`` statement, checked, its relative indices made absolute."""
    if len(corners) < 3:
        raise invalid(
            f"line {line_number}: a face needs 3 corners or more, this one has {len(corners)}"
        )
    form = None
    written = []
    for corner in corners:
        parts = corner.split("/")
        shape = tuple(part == "" for part in parts)
        if len(parts) > 3 or parts[0] == "" or (form is not None and shape != form):
            raise invalid(
                f"line {line_number}: face corner {corner[:40]!r} is not of one form "
                f"v, v/vt, v//vn or v/vt/vn for the whole face"
            )
        form = shape
        for slot, (kind, part) in enumerate(zip(("v", "vt", "vn"), parts)):
            if part == "":
                continue
            what = _OBJ_INDEX_NAMES[kind]
            if not _INTEGER.fullmatch(part):
                raise invalid(f"line {line_number}: {what} {part[:40]!r} is not an integer")
            index = int(part)
            if index == 0:
                raise invalid(
                    f"line {line_number}: {what} 0 is out of range: OBJ indices start at 1"
                )
            if index < 0:
                absolute = counts[kind] + index + 1
                if absolute < 1:
                    raise invalid(
                        f"line {line_number}: {what} {index} is out of range: only "
                        f"{counts[kind]} {_OBJ_ELEMENTS[kind]} precede it"
                    )
                parts[slot] = str(absolute)
            elif index > highest.get(kind, (0, 0))[0]:
                highest[kind] = (index, line_number)
        written.append("/".join(parts))
    return "f " + " ".join(written)

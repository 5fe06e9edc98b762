"""Build plates: the printed parts packed flat on the bed, one 3MF per plate (DESIGN §4).

**Packing.** Every part lies in its print pose (the STL's mesh, z ≥ 0). Parts go on
plates in order of decreasing footprint depth (then width and name, so the order is
total), left to right in shelves along the bed's x, each shelf as deep as its deepest part, with
``MARGIN_MM`` between parts and from the bed's edges; a part that does not fit the bed's
x as it lies is turned 90° about z, and so is one that fits more copies on an empty plate
turned; a part that fits no open plate is tried the other way round before a new
plate is opened. A part that fits no empty plate is an error (verify has checked that every part
fits the bed).

**3MF.** Core 3MF, one build per file: ``<knot>.3mf``, or ``<knot>-plate-N.3mf`` when one
plate is not enough. Each part is a named object with its colour (core ``basematerials``),
meshed from the STL's bytes read back with corners merged by position — the same mesh
verify checks — and placed by its build item's transform. The XML comes from
``templates/3mf_model.xml.j2``; coordinates are written with ``%.9g`` (every float32 value
round-trips), and the zip is stored (no compression, whose bytes could depend on the
zlib version) with fixed timestamps and order: the same parts give the same bytes.
"""

from __future__ import annotations

import io
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MARGIN_MM = 5.0
TEMPLATES = Path(__file__).resolve().parent.parent / "templates"
DATA_FILES = ("templates/3mf_model.xml.j2",)  # part of this module's code version (pipeline.dag)
ZIP_TIME = (1980, 1, 1, 0, 0, 0)
CONTENT_TYPES = ('<?xml version="1.0" encoding="UTF-8"?>\n'
                 '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
                 '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
                 '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
                 '</Types>\n')
RELS = ('<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/></Relationships>\n')


@dataclass(frozen=True)
class Placement:
    """A part on a plate: turned ``turn_deg`` (0 or 90) about z, then moved by ``at``
    (mm) so its footprint's corner lies there."""

    part: str
    plate: int
    turn_deg: float
    at: tuple
    size: tuple  # footprint (x, y) mm as placed

    def matrix(self, fp) -> np.ndarray:
        """3×4 [R | t] taking the part's print-pose vertices (footprint ``fp`` = x_lo,
        y_lo, x_hi, y_hi) to the plate."""
        x_lo, y_lo, _, y_hi = fp
        if self.turn_deg:  # (x, y) → (−y, x): the footprint's corner becomes (−y_hi, x_lo)
            r = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
            t = np.array([self.at[0] + y_hi, self.at[1] - x_lo, 0.0])
        else:
            r = np.eye(3)
            t = np.array([self.at[0] - x_lo, self.at[1] - y_lo, 0.0])
        return np.column_stack([r, t])


def pack(footprints: dict, bed) -> list:
    """Placements of every part (name → (x_lo, y_lo, x_hi, y_hi)) on plates of ``bed``
    (x, y) mm (module docstring)."""
    bx, by = float(bed[0]), float(bed[1])
    sizes = {}
    for name, (x0, y0, x1, y1) in footprints.items():
        w, d = x1 - x0, y1 - y0
        turn = _orientation(w, d, bx, by)
        sizes[name] = (d, w, turn) if turn else (w, d, turn)
    order = sorted(sizes, key=lambda n: (-sizes[n][1], -sizes[n][0], n))
    plates, out = [], []  # per plate: list of shelves [y, depth, x_next]
    for name in order:
        w, d, turn = sizes[name]
        ways = [(w, d, turn)]
        if d <= bx - 2 * MARGIN_MM and w <= by - 2 * MARGIN_MM:
            ways.append((d, w, 90.0 - turn))  # the other way round, before opening a plate
        placed = None
        for k, shelves in enumerate(plates):
            for ww, dd, tt in ways:
                got = _fit(shelves, ww, dd, bx, by)
                if got:
                    placed, (w, d, turn) = (k,) + got, (ww, dd, tt)
                    break
            if placed:
                break
        if placed is None:
            plates.append([])
            got = _fit(plates[-1], w, d, bx, by)
            if got is None:
                raise ValueError(f"part {name} ({w:.0f} × {d:.0f} mm) does not fit the {bx:.0f} × {by:.0f} mm bed")
            placed = (len(plates) - 1,) + got
        k, x, y = placed
        out.append(Placement(name, k, turn, (float(x), float(y)), (float(w), float(d))))
    return sorted(out, key=lambda p: (p.plate, p.at[1], p.at[0], p.part))


def _orientation(w, d, bx, by) -> float:
    """0 or 90: the way round that fits the bed (with margins if it can) and, of those,
    the one that would fit more copies on an empty plate (as it lies on a tie)."""
    m = MARGIN_MM

    def copies(a, b):
        if a > bx - 2 * m + 1e-9 or b > by - 2 * m + 1e-9:
            return 0
        return int((bx - m) // (a + m)) * int((by - m) // (b + m))

    flat, turned = copies(w, d), copies(d, w)
    if flat == 0 and turned == 0:  # only without the margins: as it lies if it fits so
        return 0.0 if (w <= bx and d <= by) else 90.0
    return 90.0 if turned > flat else 0.0


def _fit(shelves, w, d, bx, by):
    """(x, y) for a w × d footprint on the plate's shelves (adding a shelf if needed), or None."""
    m = min(MARGIN_MM, max(0.0, (bx - w) / 2), max(0.0, (by - d) / 2))  # a part as large as the bed sits alone
    for shelf in shelves:
        y, depth, x_next = shelf
        if d <= depth + 1e-9 and x_next + w <= bx - m + 1e-9:
            shelf[2] = x_next + w + MARGIN_MM
            return x_next, y
    y = (shelves[-1][0] + shelves[-1][1] + MARGIN_MM) if shelves else m
    if y + d > by - m + 1e-9 or m + w > bx - m + 1e-9:
        return None
    shelves.append([y, d, m + w + MARGIN_MM])
    return m, y


def plate_file(knot_name: str, k: int, count: int) -> str:
    """The file of plate ``k`` (0-based) of ``count``: ``<knot>.3mf`` or ``<knot>-plate-N.3mf``."""
    return f"{knot_name}.3mf" if count == 1 else f"{knot_name}-plate-{k + 1}.3mf"


def plate_number(knot_name: str, file: str) -> int:
    """The 1-based number of a plate file :func:`plate_file` named."""
    return 1 if file == f"{knot_name}.3mf" else int(file[len(f"{knot_name}-plate-"):-len(".3mf")])


def _num(values) -> list:
    return ["%.9g" % v for v in values]


def model_xml(title: str, generator: str, objects) -> bytes:
    """The 3D model part: ``objects`` = [(name, colour, vertices (n, 3), triangles (m, 3),
    3×4 transform)]."""
    import jinja2

    colours = sorted({c for _, c, _, _, _ in objects})
    materials = [{"name": c, "colour": c.upper()} for c in colours]
    items = []
    for k, (name, colour, v, t, m) in enumerate(objects, 1):  # ids share one namespace: 1 is the materials
        v = np.asarray(v, dtype=np.float64)
        xs, ys, zs = _num(v[:, 0]), _num(v[:, 1]), _num(v[:, 2])
        verts = "\n".join(f'     <vertex x="{a}" y="{b}" z="{c}"/>' for a, b, c in zip(xs, ys, zs))
        tris = "\n".join(f'     <triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in np.asarray(t).tolist())
        transform = " ".join(_num(np.asarray(m, dtype=np.float64).T.reshape(-1)))
        items.append({"id": k + 1, "name": name, "pindex": colours.index(colour), "vertices": verts, "triangles": tris,
                      "transform": transform})
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                             keep_trailing_newline=True)
    page = env.get_template("3mf_model.xml.j2").render(title=title, generator=generator, materials=materials,
                                                        objects=items)
    return page.encode("utf-8")


def package(model: bytes) -> bytes:
    """The 3MF zip: content types, relationships, the model; stored, fixed times."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as z:
        for name, data in (("[Content_Types].xml", CONTENT_TYPES.encode()), ("_rels/.rels", RELS.encode()),
                           ("3D/3dmodel.model", model)):
            info = zipfile.ZipInfo(name, date_time=ZIP_TIME)
            info.external_attr = 0o644 << 16
            info.create_system = 3
            z.writestr(info, data)
    return buf.getvalue()


def plate_files(knot_name: str, title: str, generator: str, parts, stl_bytes: dict, bed) -> tuple:
    """({file name: 3MF bytes}, placements): every part in ``parts`` (name → colour) packed
    and written (module docstring); ``stl_bytes``: name → the part's STL bytes."""
    from pipeline.geom.meshcheck import read_binary_stl

    meshes, prints = {}, {}
    for name in parts:
        v, t = read_binary_stl(stl_bytes[name])
        meshes[name] = (v, t)
        lo, hi = np.asarray(v, dtype=np.float64).min(axis=0), np.asarray(v, dtype=np.float64).max(axis=0)
        prints[name] = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    placements = pack(prints, bed)
    count = 1 + max((p.plate for p in placements), default=-1)
    files = {}
    for k in range(count):
        objects = []
        for p in (q for q in placements if q.plate == k):
            v, t = meshes[p.part]
            objects.append((p.part, parts[p.part], v, t, p.matrix(prints[p.part])))
        name = plate_file(knot_name, k, count)
        files[name] = package(model_xml(f"{title}, plate {k + 1} of {count}", generator, objects))
    return files, placements


def read_plate(data: bytes) -> list:
    """A 3MF's objects as written: [(name, vertices (n, 3) float64 placed on the plate,
    triangles (m, 3))], for verify and the tests."""
    import xml.etree.ElementTree as ET

    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        root = ET.fromstring(z.read("3D/3dmodel.model"))
    objs = {}
    for o in root.find("m:resources", ns).findall("m:object", ns):
        mesh = o.find("m:mesh", ns)
        v = np.array([[float(e.get(a)) for a in ("x", "y", "z")] for e in mesh.find("m:vertices", ns)])
        t = np.array([[int(e.get(a)) for a in ("v1", "v2", "v3")] for e in mesh.find("m:triangles", ns)])
        objs[o.get("id")] = (o.get("name"), v, t)
    out = []
    for item in root.find("m:build", ns).findall("m:item", ns):
        name, v, t = objs[item.get("objectid")]
        m = np.array([float(x) for x in item.get("transform").split()]).reshape(4, 3).T
        out.append((name, v @ m[:, :3].T + m[:, 3], t))
    return out


def check_plates(export, printer) -> list:
    """Verify's checks of the 3MF plates, read back from their bytes: every printed part
    (``parts/*.stl``) is on exactly one plate, with its STL's triangles, inside the bed, on
    it (lowest point z = 0), and no two parts' footprints on a plate overlap. Returns
    (name, value, limit, unit) rows; raises KnotError on the first failure."""
    from pipeline.errors import KnotError
    from pipeline.geom.meshcheck import read_binary_stl

    def fail(what):
        raise KnotError(f"the build plates fail verify: {what}", where="printer.bed_mm", fix="report this knot")

    stls = {rel[len("parts/"):-len(".stl")]: data for rel, data in export.files
            if rel.startswith("parts/") and rel.endswith(".stl")}
    plates = [(rel, data) for rel, data in export.files if rel.endswith(".3mf")]
    if not stls:
        return []
    bx, by = float(printer.bed_mm[0]), float(printer.bed_mm[1])
    seen, rows, worst_edge = {}, [], math.inf
    for rel, data in plates:
        boxes = []
        for name, v, t in read_plate(data):
            if name in seen:
                fail(f"part {name} is on {seen[name]} and on {rel}")
            seen[name] = rel
            if name not in stls:
                fail(f"{rel} holds {name}, which is not a printed part")
            want = len(read_binary_stl(stls[name])[1])
            if len(t) != want:
                fail(f"{name} has {len(t)} triangles in {rel}, {want} in its STL")
            lo, hi = v.min(axis=0), v.max(axis=0)
            if abs(lo[2]) > 1e-4:
                fail(f"{name} does not rest on the bed in {rel} (lowest z {lo[2]:.4f} mm)")
            edge = min(lo[0], lo[1], bx - hi[0], by - hi[1])
            worst_edge = min(worst_edge, edge)
            if edge < -1e-4:
                fail(f"{name} reaches {-edge:.2f} mm past the bed's edge in {rel}")
            boxes.append((name, lo, hi))
        for i, (a, la, ha) in enumerate(boxes):
            for b, lb, hb in boxes[i + 1:]:
                if la[0] < hb[0] - 1e-6 and lb[0] < ha[0] - 1e-6 and la[1] < hb[1] - 1e-6 and lb[1] < ha[1] - 1e-6:
                    fail(f"{a} and {b} overlap on {rel}")
    missing = sorted(set(stls) - set(seen))
    if missing:
        fail(f"{', '.join(missing)} on no plate")
    rows.append(("plates: printed parts each on one plate", len(seen), len(stls), "parts"))
    rows.append(("plates: least distance to the bed's edge", round(float(worst_edge), 6), 0.0, "mm"))
    return rows

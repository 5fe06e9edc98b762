"""Artifacts: the frozen values that flow between stages.

Each stage returns one of these; they are pickled into the cache and shown as JSON
by ``knotfix show``. They hold plain tuples and read-only numpy arrays only, so
they are picklable, hashable in content, and cheap to fingerprint. Lengths in mm,
in the diagram frame: x right, y up, looking down on the fixture (z up).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any


def to_jsonable(value: Any) -> Any:
    """Plain JSON-able form of an artifact (dataclasses, tuples, numpy arrays)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        if hasattr(value, "to_dict"):  # the type knows its JSON form (e.g. TautPath)
            return to_jsonable(value.to_dict())
        out = {}
        for f in dataclasses.fields(value):
            if f.metadata.get("json") is False:
                continue
            out[f.name] = to_jsonable(getattr(value, f.name))
        return out
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "tolist"):  # numpy array or scalar, without importing numpy
        return to_jsonable(value.tolist())
    return value


# --------------------------------------------------------------------------- input


@dataclass(frozen=True)
class Visit:
    """One visit of a Gauss code: ``4+`` is label 4, this strand over.

    Attributes
    ----------
    label : int
    over : bool
        True for ``+`` (this pass is the over-strand).
    hand : int
        +1 (``r``, right-handed / positive crossing), -1 (``l``), 0 when not given.
    """

    label: int
    over: bool
    hand: int = 0

    @property
    def token(self) -> str:
        return f"{self.label}{'+' if self.over else '-'}"


@dataclass(frozen=True)
class StrandSpec:
    """A traced strand: centreline in px (image frame, y down) and its code."""

    id: str
    points_px: tuple  # ((x, y), ...) px
    gauss: tuple  # (Visit, ...)


@dataclass(frozen=True)
class LengthConstraint:
    """Length along the string between two crossing visits, mm (thesis §4.3)."""

    from_visit: str
    to_visit: str
    length_mm: float
    index: int  # position in the file's constraints list (for error messages)


@dataclass(frozen=True)
class StationaryConstraint:
    """Rods at these crossings' cells must not move."""

    labels: tuple
    index: int


@dataclass(frozen=True)
class KnotSpec:
    """A validated knot file, defaults and ``extends:`` applied.

    ``marks`` maps key paths to 1-based lines for error messages; it is left out of
    the fingerprint (a comment added to the file changes no result). The parameter
    groups (``material``, ``fixture``, ``printer``, ``tolerance``, ``printing``) are split off by the
    runner into artifacts of their own (:meth:`drawing`), so that a stage's cache key
    holds exactly the groups it declares.
    """

    name: str
    title: str
    derivation: str
    file: str
    mm_per_px: float
    photo: str | None
    strands: tuple
    constraints: tuple
    material: Any  # params.Material
    fixture: Any  # params.Fixture
    printer: Any  # params.Printer
    tolerance: Any  # params.Tolerance
    extends: str | None = None
    marks: dict = field(default_factory=dict, compare=False, metadata={"json": False})
    printing: Any = field(default=None, metadata={"json": False})  # params.Printing, split off like the groups above

    PARAM_GROUPS = ("material", "fixture", "printer", "tolerance", "printing")

    def drawing(self) -> "KnotSpec":
        """This spec without its parameter groups (the ``knot`` artifact).

        ``file`` keeps only the file's name: the path as shown depends on the working
        folder and on how ``--knots-dir`` was written, and cache keys must depend on
        content only (errors are located with the full spec, not this artifact).
        """
        name = self.file.replace("\\", "/").rsplit("/", 1)[-1]
        return dataclasses.replace(self, file=name, material=None, fixture=None, printer=None, tolerance=None,
                                   printing=None)

    def line_of(self, path) -> int | None:
        """Line of the deepest known prefix of ``path``."""
        path = tuple(path)
        while path:
            if path in self.marks:
                return self.marks[path]
            path = path[:-1]
        return None


# ------------------------------------------------------------------------- diagram


@dataclass(frozen=True)
class Crossing:
    """A crossing of the drawing.

    Attributes
    ----------
    label : int
        The Gauss-code label.
    position : (2,) float, mm
    over_strand, under_strand : int
        Strand indices of the over and under pass.
    over_s, under_s : float, mm
        Arc length along those strands where the crossing lies.
    handedness : int
        +1 right-handed (positive: cross(d_over, d_under) > 0 in the y-up frame), -1 left.
    angle_deg : float
        The acute angle between the two passes.
    """

    label: int
    position: tuple
    over_strand: int
    under_strand: int
    over_s: float
    under_s: float
    handedness: int
    angle_deg: float


@dataclass(frozen=True)
class Cell:
    """A bounded face of the drawing.

    Attributes
    ----------
    index : int
        1-based, ordered by the position of the inscribed-circle centre (top to bottom, left to right).
    boundary : (n, 2) float, mm
        Closed ring (first point repeated), counter-clockwise.
    area_mm2 : float
    crossings : tuple of int
        Labels of the crossings on the boundary, in ring order.
    inscribed_centre : (2,) float, mm
    inscribed_radius_mm : float
        Radius of the largest inscribed circle (distance to the string centreline).
    """

    index: int
    boundary: Any
    area_mm2: float
    crossings: tuple
    inscribed_centre: tuple
    inscribed_radius_mm: float


@dataclass(frozen=True)
class CPath:
    """A stretch of one strand between consecutive crossing visits (thesis §6.1).

    ``start``/``end`` are visit tokens or ``"end"`` for the open ends.
    """

    strand: int
    start: str
    end: str
    s_start: float
    s_end: float

    @property
    def length_mm(self) -> float:
        return self.s_end - self.s_start


@dataclass(frozen=True)
class KnotUnit:
    """A knot unit: a stretch of one strand's code in which every label appears twice.

    ``first``/``last`` are indices into that strand's visits; ``atomic`` when it
    contains no smaller unit; ``parent`` is the index of the smallest unit that
    strictly contains it, or -1.
    """

    strand: int
    first: int
    last: int
    labels: tuple
    atomic: bool
    parent: int


@dataclass(frozen=True)
class Strand:
    """A strand in mm with its visits in order."""

    id: str
    points: Any  # (n, 2) float, mm, y up
    length_mm: float
    visits: tuple  # (token, ...) in order along the strand
    visit_s: tuple  # arc length of each visit, mm


@dataclass(frozen=True)
class Diagram:
    """Stage ``diagram``: the knot's planar diagram in mm (thesis §3, §6.1)."""

    name: str
    mm_per_px: float
    strands: tuple
    crossings: tuple  # ordered by label
    cells: tuple
    cpaths: tuple
    units: tuple
    bridges: tuple  # indices into cpaths
    components: int  # connected components of the drawing
    simplified: tuple = ()  # geom.simplify.Simplified per dense strand simplified before the checks

    @property
    def crossing_count(self) -> int:
        return len(self.crossings)

    def crossing(self, label: int) -> Crossing:
        for c in self.crossings:
            if c.label == label:
                return c
        raise KeyError(label)

    def signed_code(self):
        """Per strand: ((label, over, handedness), ...) — the certificate later stages keep."""
        hand = {c.label: c.handedness for c in self.crossings}
        out = []
        for strand in self.strands:
            code = []
            for token in strand.visits:
                label, over = int(token[:-1]), token[-1] == "+"
                code.append((label, over, hand[label]))
            out.append(tuple(code))
        return tuple(out)


# ---------------------------------------------------------------------------- rods


@dataclass(frozen=True)
class Rod:
    """A rod of the tightening fixture, standing vertically (a disc in plan).

    Attributes
    ----------
    id : int
        Index in :attr:`RodSet.rods`.
    centre : (2,) float, mm
        In the working frame (the diagram scaled by :attr:`RodSet.scale`).
    cell : int
        The cell it was placed in (1-based :attr:`Cell.index`).
    origin : int
        The cell's rod it was doubled from (its own cell index when not doubled).
    stationary : bool
        Holds a distance constraint or was named stationary; it stands in both configurations.
    contacts : tuple of (strand, pass_index, wrap_rad)
        The passes of the taut string that touch it (one after doubling).
    """

    id: int
    centre: tuple
    cell: int
    origin: int
    stationary: bool
    contacts: tuple


@dataclass(frozen=True)
class RodSet:
    """Stage ``rods``: RodPlacement, removal and doubling (thesis §4.3.3, Theorem 3).

    Attributes
    ----------
    scale : float
        Factor applied to the diagram (about ``scale_centre``) for the working frame.
    min_scale : float
        Smallest scale at which every cell holds its rod with clearance.
    scale_centre : (2,) float, mm
    rod_radius_mm, disc_radius_mm : float
        The rod, and the disc the string's centreline must stay out of
        (rod radius + string radius + clearance).
    strands : tuple of (n, 2) float, mm
        The traced strands in the working frame (the taut solver's input curves).
    placed : tuple of (2,) float, mm
        One rod per cell, at its inscribed-circle centre (cell order).
    removed : tuple of int
        Cells whose rod was removed (no cell collapses without it).
    doubled : tuple of (cell, copies)
        Cells whose rod was split (Theorem 3) so that each copy carries one pass.
    shared : tuple of int
        Rods still touched by several passes (a split did not fit at this scale); the
        layout stage re-checks them at its final scale.
    rods : tuple of Rod
        The final set.
    taut : tuple of TautPath
        The taut string among the final rods, per strand.
    traced_length_mm, taut_length_mm : tuple of float
        Rope length per strand before and after tautening.
    solves : int
        Taut-string solves spent.
    """

    scale: float
    min_scale: float
    scale_centre: tuple
    rod_radius_mm: float
    disc_radius_mm: float
    strands: tuple
    placed: tuple
    removed: tuple
    doubled: tuple
    shared: tuple
    rods: tuple
    taut: tuple
    traced_length_mm: tuple
    taut_length_mm: tuple
    solves: int


# --------------------------------------------------------------------------- curve


@dataclass(frozen=True)
class RodContact:
    """One pass of the string on one rod (thesis §4.2: contacts and wrap angles).

    ``side`` is ``ccw`` when the rod is on the string's left; ``wrap_deg`` the
    angle wrapped; ``s_start_mm``/``s_end_mm`` where along the taut string.
    """

    rod: int
    strand: int
    pass_index: int
    side: str
    wrap_deg: float
    s_start_mm: float
    s_end_mm: float


@dataclass(frozen=True)
class TautCrossing:
    """A crossing of the taut curves: label, position (mm) and handedness (+1 right)."""

    label: int
    position: tuple
    handedness: int


@dataclass(frozen=True)
class Curve:
    """Stage ``curve``: the taut string among the rods, with its certificates.

    Attributes
    ----------
    paths : tuple of TautPath
        Per strand: tangent segments and arcs (exact geometry), mm.
    rope_length_mm : tuple of float
        Exact length per strand.
    input_length_mm : tuple of float
        Length of the curve it was tautened from.
    contacts : tuple of RodContact
        In order along each strand.
    crossings : tuple of TautCrossing
    code_preserved : bool
        The signed Gauss code (labels, over/under, handedness) equals the input's.
    """

    paths: tuple
    rope_length_mm: tuple
    input_length_mm: tuple
    contacts: tuple
    crossings: tuple
    code_preserved: bool


# -------------------------------------------------------------------------- layout


@dataclass(frozen=True)
class LayoutRod:
    """A rod as a cylinder in both configurations (for the arrangement and drive stages).

    ``loose``/``tight`` are plan positions (mm, working frame), ``group`` the
    tightening group (−1 for stationary rods), ``finish_t`` the motion parameter at
    which it reaches ``tight``, ``height_mm`` its free length above the base, ``tilt_deg``
    its tilt from vertical (0: straight).
    """

    id: int
    stationary: bool
    loose: tuple
    tight: tuple
    group: int
    finish_t: float
    height_mm: float
    tilt_deg: float


@dataclass(frozen=True)
class Layout:
    """Stage ``layout``: loose and tight configurations, tracks, order, pull schedule.

    Attributes
    ----------
    tight_mode : str
        ``traced`` or ``reduce``.
    loose_scale : float
        λ: the loose layout is the tight one scaled by λ about each unit centre.
    unit_centres : tuple of (2,) float, mm
    tight_strands, loose_strands : tuple of (n, 2) float, mm
        The string's plan curves (homotopy representatives) in each configuration;
        the loose one is the arrangement channel's centreline in plan.
    rods : tuple of LayoutRod
    loose_paths, tight_paths : tuple of TautPath
    loose_length_mm, tight_length_mm, pull_length_mm : float
        Rope length over all strands when taut in each configuration; pull = loose − tight.
    deviation_mm : float
        Hausdorff distance between the tight taut string and the trace (working frame).
    constraints : tuple of (from, to, target_mm, achieved_mm, error_pct, how)
    stacking : str
        The passes' stacking the constraints were measured with (:mod:`pipeline.geom.stacking`).
    variant : str
        The variant the loose layout is for (``four-piece``, ``six-piece`` or ``spool``).
    channel_mm : float
        Its channel size (0 for the spool plan).
    fits_bed : bool
        Whether the loose layout fits one print bed; when no candidate does, the most
        compact one is kept and the arrangement stage must tile it or build modules.
    vertical_sections : tuple of dict
        Per layer change: c-path index, visits, position and axis interval.
    occlusion : pipeline.geom.occlusion.OcclusionPlan or None
        The occlusion plan (axis, stretch, slack, placements); None for the spool plan.
    occlusion_elements : int
    forced_block_length_mm : float
        The least block length the vertical elements force along the cut axis.
    candidates : tuple of (variant, channel_mm, block_length_mm, fits_bed, note)
        The candidates tried, in ``auto``'s order, with why each was taken or not.
    tracks : tuple of (rod id, (x0, y0), (x1, y1))
    backoffs : tuple of (rod id, fraction of its track kept)
    backoff_loss_mm : float
        Rope length the back-offs give up, all together.
    slot_conflicts : tuple of (rod a, rod b, distance mm)
        Pairs of tracks nearer than a slot plus a wall (their slots would merge): the
        drive stage must move them apart.
    shared_sliders : tuple of tuple of int
        Rods that would otherwise have had merging slots, each group riding one slider
        (moving by the group's mean displacement, so its tracks are parallel).
    groups : tuple of (finish_t, rod ids)
    order_note : str
        How the order was chosen (and, if the ordered motion failed, why not).
    schedule : tuple of (t, rope length mm)
        The pull schedule: total rope length against the motion parameter.
    steps : int
        Motion steps sampled (each one certified).
    tension : tuple of (strand, rod, T / T_end)
    low_tension_rods : tuple of int
        Rods where the capstan estimate falls below the threshold: power them.
    """

    tight_mode: str
    loose_scale: float
    unit_centres: tuple
    tight_strands: tuple
    loose_strands: tuple
    rods: tuple
    loose_paths: tuple
    tight_paths: tuple
    loose_length_mm: float
    tight_length_mm: float
    pull_length_mm: float
    deviation_mm: float
    constraints: tuple
    stacking: str
    variant: str
    channel_mm: float
    fits_bed: bool
    vertical_sections: tuple
    occlusion: Any
    occlusion_elements: int
    forced_block_length_mm: float
    candidates: tuple
    tracks: tuple
    backoffs: tuple
    backoff_loss_mm: float
    slot_conflicts: tuple
    shared_sliders: tuple
    groups: tuple
    order_note: str
    schedule: tuple
    steps: int
    tension: tuple
    low_tension_rods: tuple


# --------------------------------------------------------------------- arrangement


@dataclass(frozen=True)
class Part:
    """A printed part, as a mesh in print pose (lying on the bed, z ≥ 0).

    Attributes
    ----------
    name : str
        File stem (``parts/<name>.stl``), e.g. ``middle-front``.
    role : str
        ``arrangement-top`` / ``arrangement-middle`` / ``arrangement-bottom``.
    colour : str
        ``#rrggbb`` for the 3MF and previews.
    vertices : (n, 3) float32, mm
    triangles : (m, 3) uint32
    assembly_transform : tuple of 4 tuples of 4 floats
        Row-major 4×4: print pose → assembly pose.
    removal_order : int
        1-based position in the removal sequence (0: not removed, e.g. a tile's twin).
    moves : tuple of (dx, dy, dz), mm
        Translations applied one after another (assembly frame) that take the piece clear.
    piece : str
        The fixture piece it belongs to (a piece larger than the bed prints as tiles).
    """

    name: str
    role: str
    colour: str
    vertices: Any = field(repr=False)
    triangles: Any = field(repr=False)
    assembly_transform: tuple
    removal_order: int
    moves: tuple
    piece: str

    def to_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
               if f.name not in ("vertices", "triangles")}
        out["vertex_count"], out["triangle_count"] = len(self.vertices), len(self.triangles)
        return out


@dataclass(frozen=True)
class BlockFrame:
    """Where the arrangement's assembly frame sits in the layout's plan frame: assembly
    (x, y) = R(−axis_deg) · layout (x, y) − offset.

    Attributes
    ----------
    axis_deg : float
        The layout-frame angle of the assembly x axis (the occlusion plan's cut axis).
    offset : (2,) float
        mm.
    """

    axis_deg: float
    offset: tuple


@dataclass(frozen=True)
class Heights:
    """The arrangement block's named heights (mm above its bottom face, rounded to 1e-6).

    Attributes
    ----------
    f : float
        The floor under the bottom layer's grooves.
    zb, zt : float
        The bottom and the top layer's channel centrelines.
    h1, h2 : float
        The bottom piece's top, the middle's top (the cut planes between the slabs).
    H : float
        The block's top.
    """

    f: float
    zb: float
    h1: float
    h2: float
    zt: float
    H: float


@dataclass(frozen=True)
class SliderFit:
    """The leading slider (the ball or bead the string is pulled through the channel by)
    the bends were chosen for (mm).

    Attributes
    ----------
    diameter_mm, length_mm : float
    min_bend_radius_mm : float
        The least centreline bend radius it passes (:func:`pipeline.geom.channel.slider_min_radius`).
    """

    diameter_mm: float
    length_mm: float
    min_bend_radius_mm: float


@dataclass(frozen=True)
class TestRig:
    """The thesis' channel test rig the channel is compared with (§4.1.1).

    Attributes
    ----------
    travel_mm : float
        The rig's channel length.
    turns_per_470_mm : float
        Its 90° turns per 47 cm module.
    """

    __test__ = False  # not a pytest class, whatever its name

    travel_mm: float
    turns_per_470_mm: float


@dataclass(frozen=True)
class ChannelStats:
    """The arrangement channel's length and turns against the thesis' test rig (mm, degrees).

    Attributes
    ----------
    channel_length_mm : tuple of float
        Per strand, inlet to outlet.
    channel_length_total_mm : float
    vertical_bends : int
        Two per vertical section.
    plan_turning_deg : float
        Total turning of the plan runs.
    turns_90_equivalent : float
        Vertical bends plus plan turning in 90° turns.
    turns_per_470_mm : float
        The same per 47 cm of channel (the rig's module).
    rig : TestRig
    min_plan_radius_mm : float or None
        The tightest plan bend (None without one).
    bend_radius_mm, slider_min_radius_mm : float
    air_inlets : int
        Extra air inlets along the channel (thesis Fig 4.2).
    """

    channel_length_mm: tuple
    channel_length_total_mm: float
    vertical_bends: int
    plan_turning_deg: float
    turns_90_equivalent: float
    turns_per_470_mm: float
    rig: TestRig
    min_plan_radius_mm: Any
    bend_radius_mm: float
    slider_min_radius_mm: float
    air_inlets: int


@dataclass(frozen=True)
class Arrangement:
    """Stage ``arrangement``: the arrangement fixture (or the spool plan).

    All lengths in mm, in the assembly frame: x along the cut axis (the layout's
    occlusion axis), y across it, z up; the block's corner at the origin.

    Attributes
    ----------
    variant : str
        ``four-piece``, ``six-piece`` or ``spool``.
    channel_mm : float
    frame : BlockFrame or None
        The assembly frame in the layout's; None for the spool plan.
    block_mm : (3,) float
        Block size (x, y, z); 0 for the spool plan.
    heights : Heights or None
        Named heights: floor, bottom layer, bottom piece top, middle top, top layer, block
        top; None for the spool plan.
    bend_radius_mm, slider : float, SliderFit or None
        The bends' centreline radius and the leading slider it was chosen for.
    string_path : tuple of (strand id, (n, 3) float)
        The string's centreline from inlet to outlet.
    plan_runs : tuple of (strand, layer, (n, 2) float)
        Horizontal channel runs (for previews and the spacing certificate).
    sections : tuple of dict
        Vertical sections: key, strand, hole centre, direction, layers.
    cut : tuple of (x0, x1, y)
        The staircase y = f(x) between the middle halves, through every vertical element.
    cut_outer : tuple of (x0, x1, y)
        The staircase between the top and between the bottom halves (six-piece): through
        the rods only, stepping clear of the grooves; equal to ``cut`` for four pieces.
    rods : tuple of (rod id, (x, y))
        Rod axes through the block (six-piece), loose positions.
    rod_radius_mm, rod_z_mm : float, (z0, z1)
        Rods as straight cylinders for the separation check (z0 the base plane).
    bolts : tuple of (x, y, diameter)
        Clamp bolts through the stack (hardware; taken out first).
    alignment_keys : tuple of dict
        The alignment ribs: the piece carrying the rib, the piece with the slot, box corners.
    inlets : tuple of dict
        Channel ends on the block faces (strand, end, point, face) and extra air inlets.
    parts : tuple of Part
    tiles : tuple of (x, (tab y, ...))
        Where the pieces are cut into tiles for the bed (planes x = const) and the
        dovetails across each joint; empty when every piece fits whole.
    tiles_y : tuple of (x0, x1, y, (tab x, ...))
        For a block wider than the bed too: where the strip x0..x1 (mm) is cut across
        (plane y = const) and the dovetails across that joint; else empty.
    voids : tuple of (name, vertices, triangles)
        The declared voids (channel, holes, clearances) as meshes in assembly pose, built
        from their own primitives: verify checks block − pieces equals their union.
    free_below_mm, rods_straight_above_mm : float
        What the drive must honour: free space below the block for the bottom pieces'
        drop, and how far above the block the rods must stand straight.
    removal_notes : tuple of str
        The removal sequence in words (hardware steps included).
    stats : ChannelStats or None
        Channel length and turns against the thesis' test rig, bends, inlets.
    spool : Any
        The threading plan (``spool`` variant), else None.
    notes : tuple of str
    """

    variant: str
    channel_mm: float
    frame: Any
    block_mm: tuple
    heights: Any
    bend_radius_mm: float
    slider: Any
    string_path: tuple
    plan_runs: tuple
    sections: tuple
    cut: tuple
    cut_outer: tuple
    rods: tuple
    rod_radius_mm: float
    rod_z_mm: tuple
    bolts: tuple
    alignment_keys: tuple
    inlets: tuple
    parts: tuple
    tiles: tuple
    tiles_y: tuple
    voids: tuple = field(repr=False, metadata={"json": False})
    free_below_mm: float
    rods_straight_above_mm: float
    removal_notes: tuple
    stats: Any
    spool: Any
    notes: tuple


# --------------------------------------------------------------------------- drive


@dataclass(frozen=True)
class DriveCheck:
    """The drive's kinematic certificate as the stage recorded it (``Drive.report``):
    :func:`pipeline.geom.mechanism.check.kinematic_report` (or the tilted rods'
    :func:`pipeline.geom.mechanism.tilted.report`) with the assembly's measures, every
    float rounded to 1e-6. The manifest's ``drive.check`` is :meth:`to_dict` without
    ``failures``.

    Attributes
    ----------
    end_error_mm : float
        Largest distance of a slider's end from its tight position.
    monotone : float
        Largest step of a slider back towards loose, mm (0 for a monotone motion).
    hold_mm : float
        Largest move of a slider after its group finished.
    order_ok : bool
        The sliders finish in the layout's group order.
    pressure_deg : float
        Worst pressure angle (the tilted rods: steepest lean).
    clearance_mm : float
        Least clearance between moving parts, and ``clash``: which (or None).
    cam_radius_mm : float or None
        A turning cam plate's radius.
    steps : int
        Input steps simulated (1°; the tilted rods: 0.5 mm of lowering).
    failures : tuple of str
        Why it fails; empty when it passes.
    cam_slot_margin_mm, cam_guide_margin_mm, cam_sweep_gap_mm, cam_mesh_margin_mm, cam_travel_mm : float or None
        A sliding cam plate's margins (:mod:`pipeline.geom.mechanism.slide_check`).
    slot_offset_mm : float or None
        The tilted rods: farthest a rod leaves its slot at the deck.
    seat_mm, seat_drop_clearance_mm : float or None
        The six-piece block's seat height, and how far its bottom halves clear the
        carriages after their drop.

    The fields after ``failures`` are measured only for some mechanisms: None means not
    measured, and the manifest leaves them out.
    """

    end_error_mm: float
    monotone: float
    hold_mm: float
    order_ok: bool
    pressure_deg: float
    clearance_mm: float
    clash: Any
    cam_radius_mm: Any
    steps: int
    failures: tuple = ()
    cam_slot_margin_mm: Any = None
    cam_guide_margin_mm: Any = None
    cam_sweep_gap_mm: Any = None
    cam_mesh_margin_mm: Any = None
    cam_travel_mm: Any = None
    slot_offset_mm: Any = None
    seat_mm: Any = None
    seat_drop_clearance_mm: Any = None

    @classmethod
    def of(cls, report: dict) -> "DriveCheck":
        """From a certificate's dict (its keys are the fields; floats rounded to 1e-6)."""
        return cls(**{k: (round(v, 6) if isinstance(v, float) else tuple(v) if k == "failures" else v)
                      for k, v in report.items()})

    def to_dict(self) -> dict:
        """Every field measured: those every certificate has always (None too), the
        optional ones (default None) when not None."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.default is not None or getattr(self, f.name) is not None}


@dataclass(frozen=True)
class Drive:
    """Stage ``drive``: the tightening fixture's hardware (:mod:`pipeline.drive.stage`).

    All lengths in mm, in the layout's plan frame, z = 0 on the base plate's top.

    Attributes
    ----------
    mechanism : str
        ``passive``, ``linkage``, ``cam``, or ``none`` (no moving rods, or nothing passed).
    reasons : tuple of (kind, passed, note)
        The mechanisms tried, in order, and why each was taken or not.
    mech : pipeline.geom.mechanism.synthesis.Mechanism or None
        Shafts, input range (degrees), turning sense and per slider its track, group,
        layer and crank/coupler/cam numbers.
    stack : pipeline.geom.mechanism.stack.Stack or None
        The parts' sizes and heights.
    report : DriveCheck or None
        The kinematic certificate as recorded (None: no drive).
    fixed : tuple of (name, (x, y), radius)
        Mount columns and legs under the plate.
    schedule : tuple of (θ degrees, rope length mm)
        The taut string followed at the mechanism's own schedule.
    pull_length_mm, torque_nm, torque_at_deg : float
        Rope pulled in over the motion; the motor torque needed (with margin) and where.
    parts : tuple of Part
    joints : tuple of (kind, position mm, tab centres mm)
        The base plate's tile joints (``x``: a plane x = const; ``y``: within a strip).
    hardware : tuple of (item, quantity, spec)
    kinematics : tuple of (θ, s₁, s₂, …)
        Every slider's offset from its tight position (mm), every 10° of input.
    rod_length_mm : tuple of (rod id, length)
    stationary : tuple of (rod id, (x, y))
    plate_outline : tuple of (x, y)
    notes : tuple of str
    seat_notes : tuple of str
        Those of ``notes`` on the six-piece block's seat, for the assembly steps.
    """

    mechanism: str
    reasons: tuple
    mech: Any
    stack: Any
    report: Any
    fixed: tuple
    schedule: tuple
    pull_length_mm: float
    torque_nm: float
    torque_at_deg: float
    parts: tuple
    joints: tuple
    hardware: tuple
    kinematics: tuple
    rod_length_mm: tuple
    stationary: tuple
    plate_outline: tuple
    notes: tuple
    seat_notes: tuple = ()

    @classmethod
    def none(cls, why: str, reasons=()) -> "Drive":
        """No drive: ``why`` says so."""
        return cls(mechanism="none", reasons=tuple(reasons), mech=None, stack=None, report=None, fixed=(),
                   schedule=(), pull_length_mm=0.0, torque_nm=0.0, torque_at_deg=0.0, parts=(), joints=(),
                   hardware=(), kinematics=(), rod_length_mm=(), stationary=(), plate_outline=(), notes=(why,))


@dataclass(frozen=True)
class Sheet:
    """Stage ``sheet``: the assembly sheet, the build README and the tables they share with
    the manifest (:mod:`pipeline.sheet.stage`).

    Attributes
    ----------
    files : tuple of (relative path, bytes)
        ``<knot>-assembly.pdf`` and ``README.md``.
    parts : tuple of dict
        Per printed part: name, file, quantity, plate, role, colour, material, settings,
        supports, overhang_mm2, volume_mm3, size_mm, filament_g, filament_m, time_min.
    plates : tuple of dict
        Per build plate: file, parts, filament_g, filament_m, time_min.
    hardware : tuple of (item, quantity, spec, for)
        Everything bought, arrangement first, then the tightening fixture.
    steps : tuple of (heading, (step, ...))
        From printing to a tied knot.
    fit : tuple of str
        Fit and tolerances.
    settings : str
        The print settings every part shares.
    summary : tuple of (what, value)
    estimate_rule : str
        How filament and time are estimated.
    """

    files: tuple = field(repr=False)
    parts: tuple
    plates: tuple
    hardware: tuple
    steps: tuple
    fit: tuple
    settings: str
    summary: tuple
    estimate_rule: str


@dataclass(frozen=True)
class Verification:
    """Stage ``verify``: the certificates the fixture passed (a :class:`Rejected` when one
    of the arrangement's fails; a failed drive, coupon or plate check is an error).

    ``checks`` holds (name, value, limit, unit) per check: each passed.
    """

    variant: str
    checks: tuple
    min_wall_mm: float
    min_axis_gap_mm: float


@dataclass(frozen=True)
class Rejected:
    """What the ``arrangement`` or ``verify`` stage returns for a candidate it turns down
    (:mod:`pipeline.candidates`): the runner stops that candidate's chain there and
    runs again with ``(variant, channel_mm, what)`` added to the ``rejected`` root, so
    the layout plans the next candidate. Cached like any result, so a rebuild does not
    design a turned-down candidate again.

    Attributes
    ----------
    stage : str
        The stage that turned it down.
    variant : str
    channel_mm : float
        The candidate's arrangement (mm; 0.0 for the spool plan).
    what : str
        Why, in a user's words (the layout's candidate table and, when no candidate is
        left, its error quote it).
    """

    stage: str
    variant: str
    channel_mm: float
    what: str

    @property
    def row(self) -> tuple:
        """``(variant, channel_mm, what)``: the ``rejected`` root's entry for it."""
        return (self.variant, float(self.channel_mm), self.what)


@dataclass(frozen=True)
class Encoded:
    """Stage ``export``: the bytes of every output file but the manifest, encoded before
    ``verify`` so that verify judges what will be written (DESIGN §5).

    Attributes
    ----------
    files : tuple of (str, bytes)
        (path relative to ``build/<name>/``, bytes), sorted by path: ``parts/<part>.stl``,
        ``string-path.json``, ``previews/<stage>.svg``.
    parts : tuple of str
        The part names, in the arrangement's order (``parts/<name>.stl``).
    plates : tuple of (part name, 3MF file)
        The plate each printed part was packed on (verify reads the plates back itself).
    coupon : tuple of Part
        The fit-test coupon's parts (:mod:`pipeline.coupon`), written as
        ``parts/<name>.stl`` and packed with the others whenever the knot prints anything.
    """

    files: tuple = field(repr=False)
    parts: tuple = ()
    plates: tuple = ()
    coupon: tuple = field(default=(), repr=False)

    def file(self, rel: str) -> bytes:
        """The bytes of one file (KeyError when absent)."""
        for name, data in self.files:
            if name == rel:
                return data
        raise KeyError(rel)

    def to_dict(self):
        return {"files": {rel: len(data) for rel, data in self.files}, "parts": list(self.parts),
                "coupon": [p.name for p in self.coupon]}

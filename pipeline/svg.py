"""SVG drawing helpers: a frame (jinja2 template) and a few primitives, in mm.

The drawing frame maps diagram mm (y up) to SVG user units of 1 mm (y down).
Numbers are written with fixed precision so the bytes are deterministic.

Under the drawing the frame writes a footer: the scale bar, the legend and the
caption. The legend is built from what was drawn: a drawing declares its possible
entries with :meth:`Frame.define`, tags the elements it draws with ``key=`` (written as
``data-key``), and only the entries whose key was drawn appear (``data-legend``), so
a legend cannot name what is not on the page. Free labels go through the greedy
placer of :mod:`pipeline.svg_labels` (``class="label"``).
"""

from __future__ import annotations

from pathlib import Path

from pipeline.geom.grid import snap_float
from pipeline.svg_labels import TEXT_EM, LabelPlacer, text_box

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"
DATA_FILES = ("templates/svg_frame.svg.j2",)  # part of this module's code version (pipeline.dag)
PALETTE = ("#fde2c8", "#d5ecd4", "#d6e4f5", "#f4d6e6", "#efeac4", "#dcd6f2", "#cfeeee", "#f2dcd2")
STRAND_COLOURS = ("#1f3b73", "#9b2d20", "#2e6b30", "#6b2e6b")
NICE_STEPS = (1.0, 2.0, 5.0)  # a scale bar is 1, 2 or 5 × a power of ten mm
ROW = 1.9  # footer row height, × the caption font


def escape(text: str) -> str:
    """``xml.sax.saxutils.escape``, whose import (it pulls in urllib.request, http, email
    and ssl) was 25 ms of every build that draws a preview: &, > and < as entities."""
    return text.replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")


def num(x: float) -> str:
    """Fixed-precision number (0.001 mm) of the value on the grid, no negative zero
    (:mod:`pipeline.geom.grid`: snapping first keeps last-bit noise from a rounding edge)."""
    text = f"{snap_float(x):.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def nice_length(extent: float, share: float = 0.2) -> float:
    """The largest 1/2/5 × 10^k mm length not above ``share`` × ``extent`` (mm), at least 1 mm."""
    import math

    target = max(extent * share, 1.0)
    power = 10.0 ** math.floor(math.log10(target) + 1e-9)
    return max(power * s for s in NICE_STEPS if power * s <= target * (1 + 1e-9))


def _attrs(dash, key, cls) -> str:
    return ((f' stroke-dasharray="{dash}"' if dash else "") + (f' data-key="{key}"' if key else "")
            + (f' class="{cls}"' if cls else ""))


class Frame:
    """Maps mm (y up) into an SVG page with a margin; collects elements, drawn keys and labels."""

    def __init__(self, bounds, margin: float):
        (x0, y0), (x1, y1) = bounds
        self.x0, self.y1, self.margin = x0, y1, margin
        self.extent = float(max(x1 - x0, y1 - y0))
        self.width = (x1 - x0) + 2 * margin
        self.height = (y1 - y0) + 2 * margin  # the drawing; the footer goes below
        self.items: list = []
        self.drawn: set = set()
        self.entries: list = []  # (key, text, swatch) in the order defined
        self.labels = LabelPlacer((0.0, 0.0, self.width, self.height))

    def xy(self, p) -> tuple:
        return (p[0] - self.x0 + self.margin, self.y1 - p[1] + self.margin)

    def _tag(self, key) -> None:
        if key:
            self.drawn.add(key)

    def path_d(self, points, closed=False) -> str:
        pairs = [f"{num(x)} {num(y)}" for x, y in (self.xy(p) for p in points)]
        # a point repeated as written is dropped: whether two samples coincide exactly
        # must not depend on the last bit of a sine
        pairs = [q for k, q in enumerate(pairs) if k == 0 or q != pairs[k - 1]]
        d = "M" + " L".join(pairs)
        return d + (" Z" if closed else "")

    def polyline(self, points, stroke, width, *, closed=False, fill="none", dash=None, extra="", key=None):
        self._tag(key)
        self.items.append(f'<path d="{self.path_d(points, closed)}" fill="{fill}" stroke="{stroke}" '
                          f'stroke-width="{num(width)}" stroke-linecap="round" stroke-linejoin="round"'
                          f'{_attrs(dash, key, None)}{extra}/>')

    def circle(self, centre, r, *, fill="none", stroke="none", width=0.0, dash=None, key=None):
        self._tag(key)
        x, y = self.xy(centre)
        self.items.append(f'<circle cx="{num(x)}" cy="{num(y)}" r="{num(r)}" fill="{fill}" stroke="{stroke}" '
                          f'stroke-width="{num(width)}"{_attrs(dash, key, None)}/>')

    def text(self, at, text, size, *, fill="#000000", anchor="middle", weight="normal", key=None, cls=None):
        self._tag(key)
        x, y = self.xy(at)
        self.items.append(f'<text x="{num(x)}" y="{num(y + size * 0.35)}" font-size="{num(size)}" '
                          f'text-anchor="{anchor}" font-weight="{weight}" fill="{fill}"{_attrs(None, key, cls)}>'
                          f'{escape(text)}</text>')

    def avoid_disc(self, centre, r) -> None:
        """Keep labels off a disc of radius ``r`` mm (a rod, a marker drawn elsewhere)."""
        x, y = self.xy(centre)
        self.labels.block((x - r, y - r, x + r, y + r))

    def label(self, anchor, text, size, *, fill="#000000", weight="normal", clear=0.0, leader=None, key=None,
              prefer=None, halo=False):
        """A free text label placed near ``anchor`` (mm) where it overlaps no other label.

        ``clear`` (mm) is kept between the anchor and the text box; ``leader`` (a colour)
        draws a thin line back to the anchor when the label had to move away; ``prefer``
        (mm, y up) the direction tried first; ``halo`` lays a translucent white box under
        the text so lines under it do not cross it. Returns the chosen centre in mm.
        """
        ax, ay = self.xy(anchor)
        w, h = text_box(text, size)
        way = None if prefer is None else (prefer[0], -prefer[1])
        (cx, cy), far = self.labels.place((ax, ay), w, h, clear, way)
        if leader and far:
            self.items.append(f'<path d="M{num(ax)} {num(ay)} L{num(cx)} {num(cy)}" stroke="{leader}" '
                              f'stroke-width="{num(size * 0.06)}" fill="none"/>')
        if halo:
            self.items.append(f'<rect x="{num(cx - w / 2)}" y="{num(cy - h / 2)}" width="{num(w)}" '
                              f'height="{num(h)}" fill="#ffffff" fill-opacity="0.8" stroke="none"/>')
        at = (cx + self.x0 - self.margin, self.y1 + self.margin - cy)
        self.text(at, text, size, fill=fill, weight=weight, key=key, cls="label")
        return at

    def marker(self, anchor, text, r, *, fill, ink, ring, width, clear=0.0, leader=None, key=None,
               weight="bold", size=None, centred=False, square=False, leader_from=None):
        """A numbered disc (or ``square``) of radius ``r`` mm placed near ``anchor`` like
        :meth:`label` (one ``<g class="label">``); ``centred``: on the anchor if it is
        free; ``leader_from`` (mm): a thin ``leader`` line always runs from there to the
        marker. Returns its centre in mm."""
        ax, ay = self.xy(anchor)
        (cx, cy), far = self.labels.place((ax, ay), 2 * r, 2 * r, clear, centred=centred)
        if leader_from is not None:
            ax, ay = self.xy(leader_from)
        if leader and (far or clear > 0 or leader_from is not None):
            self.items.append(f'<path d="M{num(ax)} {num(ay)} L{num(cx)} {num(cy)}" stroke="{leader}" '
                              f'stroke-width="{num(width * 0.8)}" fill="none"/>')
        self._tag(key)
        size = r * (1.0 if len(text) < 3 else 0.8) if size is None else size
        shape = (f'<rect x="{num(cx - r)}" y="{num(cy - r)}" width="{num(2 * r)}" height="{num(2 * r)}"' if square
                 else f'<circle cx="{num(cx)}" cy="{num(cy)}" r="{num(r)}"')
        self.items.append(f'<g class="label"{_attrs(None, key, None)}>{shape} '
                          f'fill="{fill}" stroke="{ring}" stroke-width="{num(width)}"/>'
                          f'<text x="{num(cx)}" y="{num(cy + size * 0.35)}" font-size="{num(size)}" '
                          f'text-anchor="middle" font-weight="{weight}" fill="{ink}">{escape(text)}</text></g>')
        return (cx + self.x0 - self.margin, self.y1 + self.margin - cy)

    def define(self, key: str, text: str, swatch: tuple) -> None:
        """Declare a legend entry; it appears only if an element with this key is drawn.

        ``swatch``: ``("line", colour, width, dash)``, ``("band", colour)``,
        ``("disc", fill, stroke)``, ``("ring", colour, dash)``, ``("rect", fill, stroke)``
        or ``("arrow", colour)``; widths in units of the legend font.
        """
        self.entries.append((key, text, swatch))

    def render(self, title: str, caption: str, font: float, *, scale: bool = True) -> bytes:
        """The page: drawing, then scale bar and legend rows, then the caption, which
        wraps to the page width (≈ 0.55 font-size per character)."""
        import textwrap

        import jinja2

        from pipeline.svg_notes import legend_items

        undefined = self.drawn - {k for k, _, _ in self.entries}
        if undefined:
            raise ValueError(f"drawn without a legend entry: {sorted(undefined)}")
        footer, rows = legend_items(self, font, scale)
        # Previews size their font to the drawing, so this ratio often sits on an
        # integer (100 for a plan wider than tall): within 1e-6 of one it counts as that
        # integer, or a last-bit difference between CPUs would wrap a word earlier.
        per_line = max(20, int((self.width - 2 * self.margin) / (0.55 * font) + 1e-6))
        lines = textwrap.wrap(caption, per_line) or [""]
        first_y = self.height + rows * font * ROW + font * 1.2
        height = first_y + (len(lines) - 1) * font * 1.3 + self.margin * 0.5
        env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=False,
                                 keep_trailing_newline=True)
        page = env.get_template("svg_frame.svg.j2").render(
            width=num(self.width), height=num(height), margin=num(self.margin), title=escape(title),
            body="\n".join(self.items + footer), font=num(font),
            caption_lines=[{"y": num(first_y + i * font * 1.3), "text": escape(t)} for i, t in enumerate(lines)])
        return page.encode("utf-8")


__all__ = ["Frame", "PALETTE", "STRAND_COLOURS", "TEXT_EM", "nice_length", "num"]

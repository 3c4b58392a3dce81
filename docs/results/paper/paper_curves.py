"""Extract the learning curves plotted in the paper's pgfplots figures into CSV files.

The paper ("Transfer RL across Observation Feature Spaces via Model-Based
Regularization", ICLR 2022) draws its learning curves with pgfplots/TikZ code
exported from matplotlib. Its LaTeX source, with the figure files inlined,
is one text file in which each inlined file begins with a line
``%% file: <path>``. That file is not part of this repository, so its path is
a required argument.

For every figure handled here the script

* reads each ``\\addplot [...] table {...};`` block (the plotted mean curve)
  and the ``\\addlegendentry{...}`` that follows it (pgfplots assigns legend
  entries to plots in order; ``\\path`` fills are not plots and get none);
* reads each ``\\path [fill=<colour>, ...] (axis cs:x,y) -- ... -- cycle;``
  polygon (the shaded band). Matplotlib's ``fill_between(x, y1, y2)`` exports
  the polygon as ``(x0, y2[0])``, then ``y1`` going forward in x, then ``y2``
  coming back; the script splits it into its forward and backward halves and
  calls the smaller value at each x ``lower`` and the larger ``upper``;
* attaches a band to the curve drawn in the same colour;
* converts the axis coordinate to steps (or episodes for CartPole) with the
  linear map fitted to the axis's ``xtick``/``xticklabels`` (for example tick
  5 labelled ``250k`` gives 50,000 steps per unit);
* writes ``<out>/<figure>.csv`` and prints what it found.

Example:
    python docs/results/paper/paper_curves.py <path to the paper source> \\
        --out docs/results/paper
"""

from __future__ import annotations

import argparse
import csv
import itertools
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

#: Figures extracted, as named after ``%% file: figs/`` (without ``.tex``).
FIGURES: tuple[str, ...] = (
    "acrobot",
    "cheetah_run",
    "hopper_ablation",
    "walker2d_ablation",
    "halfcheetah_ablation",
    "cart_new_baseline_smooth",
)

#: Normalised short names for the legend entries, tried in order.
SERIES_KEYS: tuple[tuple[str, str], ...] = (
    (r"^source", "source"),
    (r"^transfer \$\\hat\{P\}\$", "transfer_P_only"),
    (r"^transfer \$\\hat\{R\}\$", "transfer_R_only"),
    (r"^transfer \(ours\)|^with transfer|^our method", "transfer"),
    (r"^single|^without transfer", "single"),
    (r"^auxiliary", "auxiliary"),
    (r"^fine-?tune", "finetune"),
    (r"^time-aligned", "time_aligned"),
)

#: ``\addplot`` options that are line styles rather than a colour.
STYLE_WORDS: frozenset[str] = frozenset(
    {
        "very thick",
        "ultra thick",
        "thick",
        "thin",
        "very thin",
        "semithick",
        "dashed",
        "dotted",
        "densely dashed",
        "densely dotted",
        "loosely dashed",
        "solid",
        "mark=none",
        "forget plot",
    }
)

NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
COORD_RE = re.compile(rf"\(axis cs:\s*({NUMBER})\s*,\s*({NUMBER})\s*\)")
PATH_RE = re.compile(r"\\path\s*\[([^\]]*)\](.*?)--\s*cycle\s*;", re.S)
ADDPLOT_RE = re.compile(
    r"\\addplot\s*\[([^\]]*)\]\s*table\s*\{%?(.*?)\}\s*;"
    r"(?:\s*\\addlegendentry\{((?:[^{}]|\{[^{}]*\})*)\})?",
    re.S,
)


@dataclass
class Band:
    """A shaded band: lower and upper bound at each x coordinate.

    Attributes:
        colour: The band's fill colour name.
        lower: Map from x coordinate to the lower bound.
        upper: Map from x coordinate to the upper bound.
    """

    colour: str
    lower: dict[float, float] = field(default_factory=dict)
    upper: dict[float, float] = field(default_factory=dict)


@dataclass
class Curve:
    """One plotted curve.

    Attributes:
        legend: The legend text exactly as ``\\addlegendentry`` gives it.
        key: A normalised short name (``transfer``, ``single``, ...).
        colour: The colour named in the ``\\addplot`` options.
        points: ``(x, y)`` pairs of the plotted table, in file order.
        band: The band drawn in the same colour, if any.
    """

    legend: str
    key: str
    colour: str
    points: list[tuple[float, float]]
    band: Band | None = None


@dataclass
class Figure:
    """One figure's axis metadata and curves.

    Attributes:
        name: Figure name, e.g. ``acrobot``.
        title: The axis title with LaTeX markup removed.
        unit: ``steps`` or ``episodes``.
        scale: Units (steps or episodes) per axis coordinate.
        offset: Units at axis coordinate 0.
        xticks: ``(coordinate, label)`` pairs of the axis ticks.
        curves: The plotted curves in ``\\addplot`` order.
    """

    name: str
    title: str
    unit: str
    scale: float
    offset: float
    xticks: list[tuple[float, str]]
    curves: list[Curve]

    def to_unit(self, x: float) -> float:
        """Convert an axis coordinate to steps or episodes.

        Args:
            x: The axis coordinate.

        Returns:
            The coordinate in the figure's unit.
        """
        return self.offset + self.scale * x


def split_sections(text: str) -> dict[str, str]:
    """Split the concatenated paper source into its inlined files.

    Args:
        text: The whole paper source.

    Returns:
        Map from the path after ``%% file:`` to that file's text.
    """
    sections: dict[str, str] = {}
    parts = re.split(r"^%% file: (.+?)\s*$", text, flags=re.M)
    for i in range(1, len(parts) - 1, 2):
        sections[parts[i]] = parts[i + 1]
    return sections


def axis_option(body: str, key: str) -> str | None:
    """Return the value of ``key={...}`` or ``key=...`` in the axis options.

    Args:
        body: The figure's text.
        key: Option name, e.g. ``xticklabels``.

    Returns:
        The option value without braces, or ``None`` if absent.
    """
    match = re.search(rf"(?<![\w ]){re.escape(key)}=\{{((?:[^{{}}]|\{{[^{{}}]*\}})*)\}}", body)
    if match:
        return match.group(1)
    match = re.search(rf"(?<![\w ]){re.escape(key)}=([^,\n\]]+)", body)
    return match.group(1).strip() if match else None


def strip_latex(text: str) -> str:
    """Remove simple LaTeX markup (``\\Large``, ``\\textbf{...}``, braces).

    Args:
        text: LaTeX text.

    Returns:
        Plain text.
    """
    text = re.sub(r"\\(?:Large|large|small|textbf|emph)\b", "", text)
    return re.sub(r"[{}]", "", text).strip()


def tick_value(label: str) -> float:
    """Parse a tick label such as ``250k``, ``1M`` or ``150``.

    Args:
        label: The tick label.

    Returns:
        Its numeric value.

    Raises:
        ValueError: If the label is not a number with an optional k/M suffix.
    """
    match = re.fullmatch(rf"\s*({NUMBER})\s*([kKmM]?)\s*", label)
    if not match:
        raise ValueError(f"cannot parse tick label {label!r}")
    factor = {"": 1.0, "k": 1e3, "m": 1e6}[match.group(2).lower()]
    return float(match.group(1)) * factor


def fit_ticks(ticks: list[tuple[float, str]]) -> tuple[float, float]:
    """Fit ``value = offset + scale * coordinate`` to the axis ticks.

    Args:
        ticks: ``(coordinate, label)`` pairs.

    Returns:
        ``(scale, offset)``.

    Raises:
        ValueError: If the ticks are not on one straight line.
    """
    xs = [x for x, _ in ticks]
    vs = [tick_value(label) for _, label in ticks]
    scale = (vs[-1] - vs[0]) / (xs[-1] - xs[0])
    offset = vs[0] - scale * xs[0]
    for x, v in zip(xs, vs, strict=True):
        if abs(offset + scale * x - v) > 1e-6 * max(1.0, abs(v)):
            raise ValueError(f"ticks are not linear: {ticks}")
    return scale, offset


def parse_band(options: str, body: str) -> Band:
    """Parse one ``\\path [fill=...]`` polygon into a lower/upper band.

    Args:
        options: The ``\\path`` options, e.g. ``fill=ourcolor, fill opacity=0.2``.
        body: The polygon text between the options and ``--cycle;``.

    Returns:
        The band.

    Raises:
        ValueError: If the polygon has no fill colour or is not a
            forward-then-backward outline.
    """
    fill = re.search(r"(?:^|,)\s*fill=([^,\]]+)", options)
    if not fill:
        raise ValueError(f"path without fill colour: [{options}]")
    points = [(float(x), float(y)) for x, y in COORD_RE.findall(body)]
    # matplotlib starts the outline at (x0, y2[0]) and closes it there again.
    if len(points) > 1 and points[0] == points[-1]:
        points = points[1:]
    turn = 1
    while turn < len(points) and points[turn][0] > points[turn - 1][0]:
        turn += 1
    forward, backward = points[:turn], points[turn:]
    if any(b[0] > a[0] for a, b in itertools.pairwise(backward)):
        raise ValueError("band outline does not come back monotonically")
    side1 = dict(forward)
    side2: dict[float, float] = {}
    for x, y in backward:
        if x in side2 and side2[x] != y:
            raise ValueError(f"band has two return values at x={x}")
        side2[x] = y
    if set(side1) != set(side2):
        raise ValueError("band halves cover different x coordinates")
    band = Band(colour=fill.group(1).strip())
    for x in sorted(side1):
        band.lower[x] = min(side1[x], side2[x])
        band.upper[x] = max(side1[x], side2[x])
    return band


def plot_colour(options: str) -> str:
    """Pick the colour out of ``\\addplot`` options.

    Args:
        options: e.g. ``very thick, dashed, sourcecolor``.

    Returns:
        The colour name (the option that is neither a style word nor key=value).

    Raises:
        ValueError: If no single colour option is found.
    """
    candidates = [
        opt.strip()
        for opt in options.split(",")
        if opt.strip() and "=" not in opt and opt.strip() not in STYLE_WORDS
    ]
    if len(candidates) != 1:
        raise ValueError(f"cannot tell the colour in [{options}]")
    return candidates[0]


def series_key(legend: str) -> str:
    """Map a legend entry to a normalised short name.

    Args:
        legend: The legend text.

    Returns:
        The short name, or a slug of the legend if no rule matches.
    """
    for pattern, key in SERIES_KEYS:
        if re.search(pattern, legend.strip(), flags=re.I):
            return key
    return re.sub(r"[^a-z0-9]+", "_", legend.lower()).strip("_")


def parse_figure(name: str, body: str) -> Figure:
    """Parse one pgfplots figure.

    Args:
        name: Figure name (``acrobot``, ...).
        body: The figure file's text.

    Returns:
        The parsed figure.

    Raises:
        ValueError: If the figure lacks ticks, curves, or has unmatched bands.
    """
    xtick = axis_option(body, "xtick")
    labels = axis_option(body, "xticklabels")
    if xtick is None or labels is None:
        raise ValueError(f"{name}: no xtick/xticklabels")
    ticks = list(
        zip(
            [float(v) for v in xtick.split(",")],
            [v.strip() for v in labels.split(",")],
            strict=True,
        )
    )
    scale, offset = fit_ticks(ticks)
    xlabel = strip_latex(axis_option(body, "xlabel") or "")
    unit = "episodes" if xlabel.lower().startswith("episode") else "steps"
    title = strip_latex(axis_option(body, "title") or name)

    bands: dict[str, Band] = {}
    for options, path_body in PATH_RE.findall(body):
        band = parse_band(options, path_body)
        if band.colour in bands:
            raise ValueError(f"{name}: two bands in colour {band.colour}")
        bands[band.colour] = band

    curves: list[Curve] = []
    for options, table, legend in ADDPLOT_RE.findall(body):
        points = [
            (float(x), float(y))
            for x, y in re.findall(rf"^\s*({NUMBER})\s+({NUMBER})\s*$", table, flags=re.M)
        ]
        colour = plot_colour(options)
        legend = legend.strip() or f"(no legend: {colour})"
        curves.append(
            Curve(
                legend=legend,
                key=series_key(legend),
                colour=colour,
                points=points,
                band=bands.pop(colour, None),
            )
        )
    if not curves:
        raise ValueError(f"{name}: no \\addplot tables found")
    if bands:
        raise ValueError(f"{name}: bands without a curve: {sorted(bands)}")
    return Figure(name, title, unit, scale, offset, ticks, curves)


def format_number(value: float) -> str:
    """Format a number for the CSV without losing the file's precision.

    Args:
        value: The number.

    Returns:
        ``repr``-style text, with integral values written without ``.0``.
    """
    return str(int(value)) if float(value).is_integer() else repr(value)


def write_csv(figure: Figure, out_dir: Path) -> Path:
    """Write one figure's curves to ``<out_dir>/<figure.name>.csv``.

    Columns: ``series`` (legend text), ``series_key``, ``colour``,
    ``x_index`` (axis coordinate), ``steps`` or ``episodes``, ``mean``,
    ``lower`` and ``upper`` (empty where the curve has no band).

    Args:
        figure: The parsed figure.
        out_dir: Output folder.

    Returns:
        The path written.
    """
    path = out_dir / f"{figure.name}.csv"
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(
            ["series", "series_key", "colour", "x_index", figure.unit, "mean", "lower", "upper"]
        )
        for curve in figure.curves:
            for x, y in curve.points:
                lower = upper = ""
                if curve.band is not None and x in curve.band.lower:
                    lower = format_number(curve.band.lower[x])
                    upper = format_number(curve.band.upper[x])
                writer.writerow(
                    [
                        curve.legend,
                        curve.key,
                        curve.colour,
                        format_number(x),
                        format_number(round(figure.to_unit(x), 6)),
                        format_number(y),
                        lower,
                        upper,
                    ]
                )
    return path


def describe(figure: Figure) -> str:
    """Summarise a figure's axis and curve/legend/band mapping for printing.

    Args:
        figure: The parsed figure.

    Returns:
        A multi-line description.
    """
    xs = sorted({x for curve in figure.curves for x, _ in curve.points})
    lines = [
        f"{figure.name}: {figure.title!r}",
        f"  x: {len(xs)} coordinates {format_number(xs[0])}..{format_number(xs[-1])}; "
        f"ticks {[(format_number(x), lab) for x, lab in figure.xticks]} -> "
        f"{format_number(round(figure.scale, 6))} {figure.unit} per unit "
        f"(last point = {format_number(round(figure.to_unit(xs[-1]), 3))} {figure.unit})",
    ]
    for i, curve in enumerate(figure.curves, 1):
        band = "band" if curve.band else "no band"
        if curve.band:
            widths = [
                (curve.band.upper[x] - y, y - curve.band.lower[x])
                for x, y in curve.points
                if x in curve.band.lower
            ]
            outside = sum(1 for up, down in widths if up < 0 or down < 0)
            band += f" ({len(widths)} pts, mean outside band at {outside})"
        lines.append(
            f"  addplot {i}: colour={curve.colour:<12} legend={curve.legend!r:<22} "
            f"key={curve.key:<16} {len(curve.points)} pts, {band}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Parse the paper source and write one CSV per figure.

    Args:
        argv: Command-line arguments (defaults to ``sys.argv[1:]``).

    Returns:
        Process exit status.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paper", type=Path, help="the paper's LaTeX source with figures inlined")
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(__file__).resolve().parent,
        help="output folder (default: this script's folder)",
    )
    parser.add_argument(
        "--figures",
        nargs="+",
        default=list(FIGURES),
        help="figure names under figs/ to extract (default: %(default)s)",
    )
    args = parser.parse_args(argv)

    sections = split_sections(args.paper.read_text(encoding="utf-8"))
    args.out.mkdir(parents=True, exist_ok=True)
    status = 0
    for name in args.figures:
        body = sections.get(f"figs/{name}.tex")
        if body is None:
            print(f"{name}: figs/{name}.tex is not inlined in {args.paper.name}", file=sys.stderr)
            status = 1
            continue
        figure = parse_figure(name, body)
        print(describe(figure))
        print(f"  wrote {write_csv(figure, args.out)}")
    return status


if __name__ == "__main__":
    sys.exit(main())

"""``aerowarp render STRUCTURE.npz --out structure.png``: a structure drawn off-screen (thesis
Fig. 23). ``aerowarp render RESULT_DIR --out curve.png``: the result's stress-strain curve with its
bond breaks and detachments (``figures.bond_breaks_figure``)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..outputs import atomic_file


def register(subparsers) -> None:
    parser = subparsers.add_parser("render", help="draw a structure (.npz) or a result folder to a PNG, off-screen")
    parser.add_argument("source", type=Path, help="a structure .npz, or a result folder")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    parser.add_argument("--window-size", metavar="WxH", default="1000x1000", help="picture size in pixels (structures)")
    parser.add_argument("--svg", action="store_true", help="also write an SVG (result figures)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing picture")
    parser.set_defaults(func=run)


def run(args) -> int:
    source, out = Path(args.source), Path(args.out)
    if out.suffix.lower() != ".png":
        raise InputError(str(out), None, "--out does not end in .png", "name the picture FILE.png")
    if not source.exists():
        raise InputError(str(source), None, "not found", "give a structure .npz or a result folder")
    if source.is_dir():
        from ..record.figures import bond_breaks_figure

        bond_breaks_figure(source, out, overwrite=args.overwrite, svg=args.svg)
    else:
        from viewer.rerun_viewer import parse_window_size

        from ..record.snapshots import render_structure
        from ..structure import load_structure

        structure = load_structure(source)
        size = parse_window_size(args.window_size)
        with atomic_file(out, args.overwrite) as tmp:
            render_structure(structure, tmp, window_size=size)
    print(f"wrote {out}")
    return 0

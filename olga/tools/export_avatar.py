"""``olga export CHARACTER --blendshapes arkit -o avatar.glb``: bake Olga's deformation into
ARKit's 52 blendshapes (docs/avatars.md)."""

from __future__ import annotations


def configure(parser) -> None:
    parser.add_argument("character", help="a character file (.glb)")
    parser.add_argument("-o", "--output", required=True, help="the avatar to write (.glb)")
    parser.add_argument("--blendshapes", choices=["arkit"], default="arkit",
                        help="the blendshape set (default arkit: the 52 ARKit names)")


def main(args) -> int:
    from olga import avatar, charfile

    c = charfile.load(args.character)
    fig = avatar.export_arkit(c, args.output)
    err = fig["viseme_error_mm"]
    worst = max(err, key=err.get)
    print(f"wrote {args.output}: {c.n_vertices} vertices, 52 ARKit blendshapes "
          f"({fig['active_targets']} driven by Olga's parameters), {fig['bytes'] / 1024:.0f} KiB")
    print(f"linear basis fitted on {fig['fitted_on']} poses; largest vertex error against "
          f"Olga's own deformation on the viseme poses: {err[worst]:.2f} mm ({worst})")
    out = fig["viseme_error_outside_mm"]
    wo = max(out, key=out.get)
    print(f"  outside the mouth (skin, lips, eyes): {out[wo]:.2f} mm ({wo})")
    print("  per viseme class, mm (all / outside the mouth):")
    for cls in sorted(err, key=err.get, reverse=True)[:10]:
        print(f"    {cls:<14} {err[cls]:6.2f} {out[cls]:6.2f}")
    return 0

"""`sbopt catalogue conductors|dampers`: the shipped, cited catalogues."""

from __future__ import annotations

from sbopt.cli.common import table_out


def _cmd_conductors(args) -> int:
    from sbopt.catalogues import WIRE_PROPERTIES
    from sbopt.io.catalogue_tables import conductor_table

    notes = {"units": "diameter mm, mass kg/m, RTS kN, area mm^2, EI N m^2, modulus GPa "
                      "(final), expansion 1/K",
             "derived": "EI_min, EI_max from the stranding; modulus and expansion by the rule of "
                        "mixtures with " + ", ".join(f"{m} {e / 1e9:g} GPa {a:g}/K" for m, (e, a)
                                                     in WIRE_PROPERTIES.items())
                        + "; bending_stiffness (the span dynamics' EI) = EI_max unless "
                          "measured (Drake: the thesis's 1602 N m^2)",
             "use": '[conductor] catalogue = "Drake" (code word or full name, any case); keys '
                    "given beside it override the entry"}
    table_out(conductor_table(), args.format, args.output, notes)
    return 0


def _cmd_dampers(args) -> int:
    from sbopt.io.catalogue_tables import damper_table

    notes = {"units": "mass kg, clamp-to-counterweight lengths m (the model's counterweight sits "
                      "at the messenger tip), resonances Hz, messenger EI N m^2",
             "resonances": "natural frequencies with the clamp held (undamped): the c_d peaks "
                           "of an IEC 61897 shaker test at constant clamp velocity",
             "families": "sbopt-* entries are sbopt's parametric families derived from a "
                         "measured damper by a documented similarity rule, not commercial "
                         "products; messenger loss factor 0.1 assumed unless calibrated",
             "use": '[damper] catalogue = "barry-4r" in a problem, or [[dampers]] catalogue = '
                    '"..." with a position in a span file; keys given beside it override'}
    table_out(damper_table(), args.format, args.output, notes)
    return 0


def register(sub) -> None:
    c = sub.add_parser("catalogue", help="list the shipped catalogues (cited data)")
    which = c.add_subparsers(dest="catalogue", required=True)
    for name, what, run in (
            ("conductors", "conductors: stranding, mass, strength, source", _cmd_conductors),
            ("dampers", "dampers: model parameters, mass, resonances, source", _cmd_dampers)):
        p = which.add_parser(name, help=what)
        p.add_argument("--format", choices=("table", "csv", "json"), default="table")
        p.add_argument("--output", help="write to this file (atomically)")
        p.set_defaults(run=run)

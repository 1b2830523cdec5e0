"""The industry's energy balance method beside its two-way (undamped modes) and exact coupled
forms.

For the thesis test span (27.25 m, one damper) and the 366 m span (two dampers):
1. antinode amplitude and clamp strain per mode, one-way vs two-way vs coupled, bare vs
   damped (CIGRE wind power, thesis Eq 2.8 self-damping);
2. the worst clamp strain over 1-7 m/s for every wind power curve x self-damping law, every
   coupling, as heat maps (how much the choice of law and curve alone moves the answer).
Writes PNGs and summary.md.

Usage: python scripts/ebm_vs_coupled.py [--out results/ebm]   (needs matplotlib)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from sbopt.analysis import ebm_tables  # noqa: E402
from sbopt.io.span_file import load_span  # noqa: E402
from sbopt.physics.wind.ebm import ebm_coupled, ebm_one_way, ebm_two_way  # noqa: E402
from sbopt.physics.wind.self_damping import self_damping_law  # noqa: E402
from sbopt.physics.wind.wind_power import CURVES  # noqa: E402

plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3})
CASES = (("test span 27.25 m", "thesis-test-span-27840N.toml"),
         ("366 m span", "thesis-366m-two-dampers.toml"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "ebm"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# EBM one-way vs two-way (undamped modes) vs coupled (exact)", ""]
    for tag, (case, file) in zip(("27m", "366m"), CASES):
        span = load_span(ROOT / "problems" / file)
        d = span.conductor.diameter_m
        law = self_damping_law("thesis-eq-2.8", span.conductor)
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
        for s, label, style in ((span.with_dampers(()), "bare", "k"), (span, "with dampers", "C")):
            two = ebm_two_way(s, CURVES["cigre"], law, 7.1, 49.7)
            one = ebm_one_way(s, two.frequency_hz, CURVES["cigre"], law)
            cpl = ebm_coupled(s, two.frequency_hz, CURVES["cigre"], law)
            for r, mk, col in ((one, "o", "C0"), (two, "s", "C3"), (cpl, "^", "C2")):
                if label == "bare" and r is not one:
                    continue
                lab = f"{label}, {r.coupling}" if label != "bare" else "bare (all forms agree)"
                c = "k" if label == "bare" else col
                ax[0].semilogy(r.frequency_hz, r.amplitude_m / d, mk, ms=3, color=c, label=lab)
                ax[1].semilogy(r.frequency_hz, r.clamp_strain.max(axis=1) * 1e6, mk, ms=3,
                               color=c, label=lab)
        ax[0].set_ylabel("antinode amplitude / D")
        ax[1].set_ylabel("suspension-clamp strain, microstrain")
        ax[1].axhline(150, color="k", lw=0.8, ls="--")
        for a in ax:
            a.set_xlabel("mode frequency, Hz")
            a.legend(fontsize=8)
        fig.suptitle(f"EBM, CIGRE wind power, thesis Eq 2.8 self-damping: {case}")
        fig.tight_layout()
        fig.savefig(out / f"{tag}-one-way-vs-two-way-vs-coupled.png", dpi=120)
        plt.close(fig)

        summary, _ = ebm_tables(span)
        fig, ax = plt.subplots(1, 3, figsize=(19, 4.8))
        for a, coupling in zip(ax, ("one-way", "two-way", "coupled")):
            sub = summary[summary.coupling == coupling].pivot(
                index="law", columns="curve", values="max_clamp_strain_microstrain")
            im = a.imshow(sub.values, cmap="viridis", aspect="auto")
            a.set_xticks(range(sub.shape[1]), sub.columns, rotation=40, ha="right")
            a.set_yticks(range(sub.shape[0]), sub.index)
            for i in range(sub.shape[0]):
                for j in range(sub.shape[1]):
                    a.text(j, i, f"{sub.values[i, j]:.0f}", ha="center", va="center",
                           color="w", fontsize=7)
            a.set_title(f"{coupling}: worst clamp strain, microstrain")
            a.grid(False)
            fig.colorbar(im, ax=a)
        fig.suptitle(f"Worst suspension-clamp strain over 1-7 m/s: {case}")
        fig.tight_layout()
        fig.savefig(out / f"{tag}-curves-x-laws.png", dpi=120)
        plt.close(fig)
        one = summary[summary.coupling == "one-way"]["max_clamp_strain_microstrain"]
        lines += [f"## {case}", "",
                  f"- worst clamp strain, one-way: {one.min():.0f}-{one.max():.0f} microstrain "
                  f"over the {len(CURVES)} curves x {len(one) // len(CURVES)} laws"]
        for coupling in ("two-way", "coupled"):
            key = coupling.replace("-", "_")
            val = summary[summary.coupling == coupling]["max_clamp_strain_microstrain"]
            ratio = summary.loc[summary.coupling == coupling, f"{key}_over_one_way_strain"]
            na = int(ratio.isna().sum())
            ratio = ratio.dropna()
            lines += [f"- {coupling}: {val.min():.0f}-{val.max():.0f} microstrain; "
                      f"{coupling} / one-way {ratio.min():.2f}-{ratio.max():.2f} (median "
                      f"{ratio.median():.2f}); n/a in {na} combinations, where the one-way EBM "
                      "predicts no vibration"]
        lines.append("")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"plots in {out}")


if __name__ == "__main__":
    main()

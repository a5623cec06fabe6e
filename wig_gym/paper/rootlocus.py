"""Fig. 1: root locus of the linearised longitudinal motion against height."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..physics import X113, VehicleParams, root_locus

#: Heights of the locus, h/c (log-spaced, as the note's branches span decades).
HEIGHTS = np.geomspace(0.05, 5.0, 160)
_MARK = (5.0, 2.0, 1.0, 0.5, 0.2, 0.1, 0.05)


def summary(params: VehicleParams = X113, heights: np.ndarray = HEIGHTS) -> dict[str, Any]:
    """The numbers behind the Fig. 1 conclusions, for the report and docs."""
    rl = root_locus(heights, params)
    p = rl.mode("P")
    unstable = heights[p.real > 0]
    tau = rl.time_constant()
    i_min = int(np.argmin(tau))
    return {
        "mu": params.mu,
        "iy_over_c": params.iy_over_c,
        "P_unstable_from_h": float(unstable.min()) if len(unstable) else None,
        "P_unstable_to_h": float(unstable.max()) if len(unstable) else None,
        "max_real_part_h_le_0.5": float(rl.all_roots[heights <= 0.5].real.max()),
        "alpha_branch_freq_h5_h005": [float(rl.frequency("alpha")[-1]),
                                      float(rl.frequency("alpha")[0])],
        "alpha_branch_damping_h5_h005": [float(rl.damping("alpha")[-1]),
                                         float(rl.damping("alpha")[0])],
        "aperiodic_time_constant_min": float(tau[i_min]),
        "aperiodic_time_constant_min_at_h": float(heights[i_min]),
        "aperiodic_time_constant_h5_h005": [float(tau[-1]), float(tau[0])],
    }


def make(out_dir: Path, params: VehicleParams = X113) -> dict[str, Any]:
    import matplotlib.pyplot as plt

    rl = root_locus(HEIGHTS, params)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), constrained_layout=True)
    styles = {"alpha": ("tab:blue", r"$\alpha$-branch (short period)"),
              "P": ("tab:red", "P-branch (phugoid)"),
              "aperiodic": ("tab:green", "aperiodic root")}
    transition = (HEIGHTS > 0.5) & (HEIGHTS < 2.0)
    views = [(axes[0], ("alpha", "P", "aperiodic"), None),
             (axes[1], ("P", "aperiodic"), ((-1.7, 0.25), (-0.15, 4.3)))]
    for ax, names, lims in views:
        for name in names:
            color, label = styles[name]
            r = rl.mode(name)
            ax.plot(r.real, r.imag, "-", color=color, lw=1.6, label=label)
            ax.plot(r.real[transition], r.imag[transition], "-", color=color, lw=6, alpha=0.25)
            for hm in _MARK:
                k = int(np.argmin(np.abs(HEIGHTS - hm)))
                ax.plot(r.real[k], r.imag[k], "o", color=color, ms=3.5)
                if name != "aperiodic" or lims is not None:
                    ax.annotate(f"{hm:g}", (r.real[k], r.imag[k]), textcoords="offset points",
                                xytext=(3, 4), fontsize=7, color=color)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.axhline(0.0, color="k", lw=0.4)
        ax.set_xlabel(r"Re $\lambda$  (per $\tau = t/t_n$)")
        ax.set_ylabel(r"Im $\lambda$")
        if lims is not None:
            ax.set_xlim(*lims[0])
            ax.set_ylim(*lims[1])
    axes[0].plot([], [], "-", color="grey", lw=6, alpha=0.25,
                 label=r"transition regime $0.5 < h/\bar c < 2$")
    axes[0].legend(loc="lower left", fontsize=8)
    axes[0].set_title(rf"Fig. 1: root locus, labels $h/\bar c$; $C_{{L0}}=0.9$, "
                      rf"$\mu={params.mu:g}$, $i_y/\bar c={params.iy_over_c:g}$", fontsize=10)
    axes[1].set_title("near the origin: P-branch unstable in the transition regime",
                      fontsize=10)
    path = Path(out_dir) / "rootlocus.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"file": str(path), **summary(params)}

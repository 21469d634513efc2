"""Drive the softswitch FMU from FMPy: four periods of the baseline with its PWM command from an
input table, then plot both chamber pressures and the piston displacement.

    crates/fmu/build.sh                      # crates/fmu/dist/softswitch.fmu
    pip install fmpy matplotlib
    python examples/python/fmu_baseline.py [--step 1e-4] [--out out/fmu-baseline.png]
"""

import argparse
from pathlib import Path

import fmpy
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default=str(ROOT / "crates" / "fmu" / "dist" / "softswitch.fmu"))
    ap.add_argument("--step", type=float, default=1e-4, help="communication step, s")
    ap.add_argument("--out", default="out/fmu-baseline.png")
    args = ap.parse_args()

    period, duty, periods = 0.15, 0.60, 4
    rows = []
    for k in range(periods):  # repeated times are steps of the command
        rows += [(k * period, True), ((k + duty) * period, True), ((k + duty) * period, False),
                 ((k + 1) * period, False)]
    # the pump flow and load pressure inputs could vary too; here they keep the baseline's values
    rows = [(t, c, 3.79, 5.62) for t, c in rows]
    command = np.array(rows, dtype=[("time", np.float64), ("valve_command", np.bool_), ("pump_flow_lpm", np.float64),
                                    ("load_pressure_mpa", np.float64)])
    res = fmpy.simulate_fmu(args.fmu, stop_time=periods * period, output_interval=args.step, input=command,
                            output=["p_switch_pa", "p_back_pa", "x_piston_m", "energy_pump_j", "energy_load_j"])

    t = res["time"] * 1e3
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    ax1.plot(t, res["p_switch_pa"] * 1e-6, label="P_switch")
    ax1.plot(t, res["p_back_pa"] * 1e-6, label="P_back")
    ax1.set_ylabel("pressure (MPa)")
    ax1.legend(loc="upper right")
    ax1.grid(alpha=0.3)
    ax2.plot(t, res["x_piston_m"] * 1e3, color="C2")
    ax2.set_ylabel("piston (mm)")
    ax2.set_xlabel("time (ms)")
    ax2.grid(alpha=0.3)
    eff = (res["energy_load_j"][-1] - res["energy_load_j"][-1 - round(period / args.step)]) / (
        res["energy_pump_j"][-1] - res["energy_pump_j"][-1 - round(period / args.step)])
    fig.suptitle(f"softswitch FMU in FMPy: baseline, PWM from an input table (last period {100 * eff:.1f} % efficient)")
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
